#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <stdexcept>

#include "results/profile_blob.hpp"

namespace vdvp::results {
namespace {

Profile sample() {
  Profile p;
  p.name = "dc1";
  p.phi_deg = {0.0, 1.5, 3.0};
  p.columns = {"p_bar", "v_cc"};
  p.values = {1.0, 2.0, 3.0, 4.0, 5.0, std::numeric_limits<double>::quiet_NaN()};
  return p;
}

TEST(ProfileBlob, HeaderIsDocumentedLittleEndianLayout) {
  const std::string b = encode_profile(sample());
  ASSERT_EQ(b.size(), 16u + 8u * 3u * 3u);
  EXPECT_EQ(b.substr(0, 4), "VDPF");
  const unsigned char* u = reinterpret_cast<const unsigned char*>(b.data());
  EXPECT_EQ(u[4], 1);  // version 1, little-endian
  EXPECT_EQ(u[5] | u[6] | u[7], 0);
  EXPECT_EQ(u[8], 3);   // rows
  EXPECT_EQ(u[12], 2);  // value columns
  // Row 1 is [phi=1.5, 3.0, 4.0]: the float64 at offset 16 + 3*8 is 1.5 (LE IEEE 754).
  uint64_t bits = 0;
  for (int i = 0; i < 8; ++i) bits |= static_cast<uint64_t>(u[16 + 24 + i]) << (8 * i);
  double phi1;
  std::memcpy(&phi1, &bits, 8);
  EXPECT_EQ(phi1, 1.5);
}

TEST(ProfileBlob, RoundTripsBitwiseIncludingNaN) {
  const Profile in = sample();
  Profile out;
  decode_profile(encode_profile(in), out);
  EXPECT_EQ(out.phi_deg, in.phi_deg);
  ASSERT_EQ(out.values.size(), in.values.size());
  EXPECT_EQ(std::memcmp(out.values.data(), in.values.data(), 8 * in.values.size()), 0);
}

TEST(ProfileBlob, EmptyProfileIsHeaderOnly) {
  Profile p;
  p.name = "empty";
  EXPECT_EQ(encode_profile(p).size(), 16u);
}

TEST(ProfileBlob, MalformedBlobsThrow) {
  std::string b = encode_profile(sample());
  Profile out;
  EXPECT_THROW(decode_profile(b.substr(0, 20), out), std::runtime_error);
  std::string bad_magic = b;
  bad_magic[0] = 'X';
  EXPECT_THROW(decode_profile(bad_magic, out), std::runtime_error);
  std::string bad_version = b;
  bad_version[4] = 2;
  EXPECT_THROW(decode_profile(bad_version, out), std::runtime_error);
}

}  // namespace
}  // namespace vdvp::results

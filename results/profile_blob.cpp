#include "results/profile_blob.hpp"

#include <bit>
#include <cassert>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace vdvp::results {
namespace {

void put_u32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFFu);
}

uint32_t get_u32(std::string_view b, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<uint32_t>(static_cast<uint8_t>(b[at + i])) << (8 * i);
  return v;
}

void put_f64(std::string& out, double x) {
  uint64_t u = std::bit_cast<uint64_t>(x);
  char bytes[8];
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>((u >> (8 * i)) & 0xFFu);
  out.append(bytes, 8);
}

double get_f64(std::string_view b, size_t at) {
  uint64_t u = 0;
  for (int i = 0; i < 8; ++i)
    u |= static_cast<uint64_t>(static_cast<uint8_t>(b[at + i])) << (8 * i);
  return std::bit_cast<double>(u);
}

}  // namespace

std::string encode_profile(const Profile& p) {
  const size_t rows = p.phi_deg.size();
  const size_t cols = p.columns.size();
  assert(p.values.size() == rows * cols && "profile values must be rows x columns");
  std::string out;
  out.reserve(kProfileHeaderBytes + 8 * rows * (1 + cols));
  out.append(kProfileMagic, 4);
  put_u32(out, kProfileFormatVersion);
  put_u32(out, static_cast<uint32_t>(rows));
  put_u32(out, static_cast<uint32_t>(cols));
  for (size_t r = 0; r < rows; ++r) {
    put_f64(out, p.phi_deg[r]);
    for (size_t c = 0; c < cols; ++c) put_f64(out, p.values[r * cols + c]);
  }
  return out;
}

void decode_profile(std::string_view blob, Profile& p) {
  if (blob.size() < kProfileHeaderBytes || std::memcmp(blob.data(), kProfileMagic, 4) != 0)
    throw std::runtime_error("profile BLOB: bad magic (expected VDPF)");
  if (get_u32(blob, 4) != kProfileFormatVersion)
    throw std::runtime_error("profile BLOB: unsupported format version " +
                             std::to_string(get_u32(blob, 4)));
  const size_t rows = get_u32(blob, 8);
  const size_t cols = get_u32(blob, 12);
  if (blob.size() != kProfileHeaderBytes + 8 * rows * (1 + cols))
    throw std::runtime_error("profile BLOB: length does not match its header");
  p.phi_deg.resize(rows);
  p.values.resize(rows * cols);
  size_t at = kProfileHeaderBytes;
  for (size_t r = 0; r < rows; ++r) {
    p.phi_deg[r] = get_f64(blob, at);
    at += 8;
    for (size_t c = 0; c < cols; ++c, at += 8) p.values[r * cols + c] = get_f64(blob, at);
  }
}

}  // namespace vdvp::results

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/random.hpp"

namespace vdvp {
namespace {

TEST(Rng, PinnedOutputs) {
  // splitmix64(0) is the published first output; the rest are from an independent Python
  // transcription of the algorithms. A change here means a seed no longer reproduces a study.
  uint64_t state = 0;
  EXPECT_EQ(splitmix64(state), 0xe220a8397b1dcdafULL);
  Rng r0(0);
  EXPECT_EQ(r0.next(), 0x99ec5f36cb75f2b4ULL);
  EXPECT_EQ(r0.next(), 0xbf6e1f784956452aULL);
  EXPECT_EQ(r0.next(), 0x1a5f849d4933e6e0ULL);
  Rng r42(42);
  EXPECT_EQ(r42.uniform(), 0.08386297105988216);
  EXPECT_EQ(r42.uniform(), 0.3789802506626686);
  EXPECT_EQ(r42.uniform(), 0.6800434110281394);
}

TEST(Rng, BelowIsInRangeAndCoversIt) {
  Rng r(1);
  std::vector<int> count(7, 0);
  for (int i = 0; i < 7000; ++i) {
    const uint64_t k = r.below(7);
    ASSERT_LT(k, 7u);
    ++count[k];
  }
  for (int c : count) EXPECT_NEAR(c, 1000, 150);
  EXPECT_EQ(r.below(1), 0u);
}

TEST(Rng, UniformInRange) {
  Rng r(7);
  double lo = 1.0, hi = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double u = r.uniform(-2.0, 3.0);
    ASSERT_GE(u, -2.0);
    ASSERT_LT(u, 3.0);
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  EXPECT_LT(lo, -1.99);
  EXPECT_GT(hi, 2.99);
  // uniform(lo, hi) is lo + (hi - lo) * uniform() on the same stream.
  Rng a(9), b(9);
  EXPECT_EQ(a.uniform(10.0, 20.0), 10.0 + 10.0 * b.uniform());
}

TEST(Rng, NormalHasUnitMomentsAndIsBoxMuller) {
  Rng r(11);
  const int n = 200000;
  double sum = 0.0, sum2 = 0.0, sum4 = 0.0;
  int beyond2 = 0;
  for (int i = 0; i < n; ++i) {
    const double z = r.normal();
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sum2 += z * z;
    sum4 += z * z * z * z;
    beyond2 += std::abs(z) > 2.0;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(var, 1.0, 0.01);
  EXPECT_NEAR(sum4 / n, 3.0, 0.05);                              // kurtosis of a normal
  EXPECT_NEAR(static_cast<double>(beyond2) / n, 0.0455, 0.002);  // P(|Z| > 2)
  // One pair of uniforms gives two normals: u1 = 1 - U1 (never 0), u2 = U2.
  Rng s(5), u(5);
  const double u1 = 1.0 - u.uniform(), u2 = u.uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  EXPECT_DOUBLE_EQ(s.normal(), radius * std::cos(2.0 * M_PI * u2));
  EXPECT_DOUBLE_EQ(s.normal(), radius * std::sin(2.0 * M_PI * u2));
  EXPECT_EQ(s.next(), u.next());  // the second normal drew nothing
}

}  // namespace
}  // namespace vdvp

namespace vdvp {
namespace {

// The raw SplitMix64 stream of the shipped synthetic data: its outputs are splitmix64 of the
// seed, its uniforms never 0 or 1, and its normals Box-Muller pairs of those uniforms.
TEST(SplitMix64Stream, IsTheRawSplitMix64SequenceWithOpenUniforms) {
  uint64_t state = 54;
  SplitMix64Stream s(54);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(s.next(), splitmix64(state));
  SplitMix64Stream u(1), v(1);
  for (int i = 0; i < 1000; ++i) {
    const double x = u.uniform();
    EXPECT_GT(x, 0.0);
    EXPECT_LT(x, 1.0);
  }
  const double u1 = v.uniform(), u2 = v.uniform();
  SplitMix64Stream w(1);
  double second = 0;
  EXPECT_EQ(w.normal(), box_muller(u1, u2, &second));
  EXPECT_EQ(w.normal(), second);
}

}  // namespace
}  // namespace vdvp

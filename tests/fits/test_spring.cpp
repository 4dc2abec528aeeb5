#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "engine/adjustment.hpp"
#include "engine/io/pump_io.hpp"
#include "fits/spring.hpp"
#include "fits/synthetic.hpp"
#include "common/error.hpp"
#include "tests/support.hpp"

namespace vdvp::fits {
namespace {

constexpr double kDeg = M_PI / 180.0;
const std::vector<double> kEq67 = {34.5e3, 3.5e3, 60.0, 4.08};  // (6.7) in N/m
const double kBetaMax = 5.6 * kDeg;

using test_support::error_of;

TEST(SpringLaw, DerivativesMatchFiniteDifferences) {
  for (double b : {0.0, 0.03, 0.068, 0.09}) {
    const double h = 1e-7;
    double bp = b + h, bm = b - h;
    EXPECT_NEAR(spring_rate_dbeta(SpringKind::progressive, kEq67.data(), b),
                (spring_rate(SpringKind::progressive, kEq67.data(), bp) -
                 spring_rate(SpringKind::progressive, kEq67.data(), bm)) /
                    (2 * h),
                1e-3);
    double d[4];
    spring_rate_dtheta(SpringKind::progressive, kEq67.data(), b, d);
    for (int j = 0; j < 4; ++j) {
      std::vector<double> tp = kEq67, tm = kEq67;
      const double hj = 1e-6 * std::max(1.0, std::abs(kEq67[j]));
      tp[j] += hj;
      tm[j] -= hj;
      EXPECT_NEAR(d[j],
                  (spring_rate(SpringKind::progressive, tp.data(), b) -
                   spring_rate(SpringKind::progressive, tm.data(), b)) /
                      (2 * hj),
                  1e-5 * (std::abs(d[j]) + 1.0));
    }
  }
}

TEST(SpringPoints, NoiseFreeRecoversEq67) {
  const auto c = fit_spring_points(
      synthetic_spring_points(SpringKind::progressive, kEq67, 15, 0.0, kBetaMax, 0.0, 1));
  ASSERT_TRUE(c.progressive.ok) << c.progressive.status;
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(c.progressive.params[j] / kEq67[j], 1.0, 1e-6) << j;
}

// 25 points over 0..5.6 deg, sigma = 0.1 N/mm (0.3 % of k). Stated tolerances: every
// parameter within 4 standard errors of the truth and a, b within 0.3 N/mm, c within 10 %,
// d within 0.4; the progressive law clearly preferred over the constant rate.
TEST(SpringPoints, NoisyPointsRecoverEq67) {
  const auto c = fit_spring_points(
      synthetic_spring_points(SpringKind::progressive, kEq67, 25, 0.0, kBetaMax, 0.1, 42));
  const auto& p = c.progressive;
  ASSERT_TRUE(p.ok) << p.status;
  ASSERT_TRUE(p.std_errors_valid);
  for (int j = 0; j < 4; ++j)
    EXPECT_LT(std::abs(p.params[j] - kEq67[j]), 4.0 * p.std_errors[j]) << p.names[j];
  EXPECT_NEAR(p.params[0] * 1e-3, 34.5, 0.3);
  EXPECT_NEAR(p.params[1] * 1e-3, 3.5, 0.3);
  EXPECT_NEAR(p.params[2], 60.0, 6.0);
  EXPECT_NEAR(p.params[3], 4.08, 0.4);
  EXPECT_NEAR(p.rmse * 1e-3, 0.1, 0.03);
  EXPECT_EQ(c.preferred, "progressive");
  EXPECT_GT(c.linear.rmse, 10 * p.rmse);
  EXPECT_GT(c.linear.bic - p.bic, 50.0);
  const auto j = to_json(c);
  EXPECT_NEAR(j["progressive"]["params"]["a_N_per_mm"].get<double>(), 34.5, 0.3);
  EXPECT_TRUE(j["progressive"]["std_errors"]["c_per_rad"].is_number());
}

TEST(SpringPoints, ConstantRatePrefersLinear) {
  const auto c = fit_spring_points(
      synthetic_spring_points(SpringKind::linear, {30e3}, 20, 0.0, kBetaMax, 0.1, 5));
  EXPECT_EQ(c.preferred, "linear") << c.reason;
  EXPECT_NEAR(c.linear.params[0] * 1e-3, 30.0, 0.1);
  EXPECT_NEAR(c.linear.std_errors[0] * 1e-3, 0.1 / std::sqrt(20.0), 0.01);
}

TEST(SpringPoints, IncreasingRateIsReportedWithNonNegativeB) {
  const std::vector<double> rising = {30e3, -3e3, 50.0, 2.5};  // k grows with beta
  const auto c = fit_spring_points(
      synthetic_spring_points(SpringKind::progressive, rising, 20, 0.0, kBetaMax, 0.0, 1));
  const auto& p = c.progressive;
  EXPECT_GE(p.params[1], 0.0);
  for (double b : {0.0, 0.05, 0.09})
    EXPECT_NEAR(spring_rate(SpringKind::progressive, p.params.data(), b),
                spring_rate(SpringKind::progressive, rising.data(), b), 1e-3);
  // ... and the engine reads it (it requires b >= 0).
  const auto s = engine::parse_spring(to_engine_json(p), "test");
  EXPECT_NEAR(s.rate(0.05), spring_rate(SpringKind::progressive, rising.data(), 0.05), 1e-3);
}

TEST(SpringPoints, EngineJsonShapesRoundTrip) {
  const auto c = fit_spring_points(
      synthetic_spring_points(SpringKind::progressive, kEq67, 25, 0.0, kBetaMax, 0.1, 42));
  const auto j = to_engine_json(c.progressive, "from test");
  EXPECT_EQ(j["model"], "progressive");
  EXPECT_TRUE(j.contains("a_N_per_mm") && j.contains("b_N_per_mm") && j.contains("c_per_rad") &&
              j.contains("d"));
  const auto s = engine::parse_spring(j, "test");
  for (double b : {0.0, 0.04, 0.09})
    EXPECT_NEAR(s.rate(b), spring_rate(SpringKind::progressive, c.progressive.params.data(), b),
                1e-6);
  const auto jl = to_engine_json(c.linear);
  EXPECT_EQ(jl, (nlohmann::json{{"model", "linear"}, {"k_N_per_mm", c.linear.params[0] * 1e-3}}));
  EXPECT_NEAR(engine::parse_spring(jl, "test").rate(0.0), c.linear.params[0], 1e-9);
}

TEST(SpringPointsBadInput, TooFewNonFiniteAndUnits) {
  auto d = synthetic_spring_points(SpringKind::progressive, kEq67, 4, 0.0, kBetaMax, 0.0, 1);
  EXPECT_NE(error_of([&] { fit_spring_points(d); }).find("needs at least 5 points"),
            std::string::npos);
  d = synthetic_spring_points(SpringKind::progressive, kEq67, 10, 0.0, kBetaMax, 0.0, 1);
  d.columns[1][3] = NAN;
  EXPECT_NE(
      error_of([&] { fit_spring_points(d); }).find("synthetic point 4, 'k_N_per_mm': value is NaN"),
      std::string::npos);
  d = synthetic_spring_points(SpringKind::progressive, kEq67, 10, 0.0, kBetaMax, 0.0, 1);
  for (auto& k : d.columns[1]) k *= 1e3;  // N/m in the N/mm column
  EXPECT_NE(error_of([&] { fit_spring_points(d); }).find("looks like N/m"), std::string::npos);
  d = synthetic_spring_points(SpringKind::progressive, kEq67, 10, 0.0, kBetaMax, 0.0, 1);
  for (auto& b : d.columns[0]) b *= kDeg;  // rad in the deg column
  EXPECT_NE(error_of([&] { fit_spring_points(d); }).find("looks like radians"), std::string::npos);
  d = synthetic_spring_points(SpringKind::progressive, kEq67, 10, 0.0, kBetaMax, 0.0, 1);
  for (auto& b : d.columns[0]) b = 2.0;
  EXPECT_NE(error_of([&] { fit_spring_points(d); }).find("share one beta"), std::string::npos);
}

}  // namespace
}  // namespace vdvp::fits

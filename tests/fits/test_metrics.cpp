#include <gtest/gtest.h>

#include "fits/metrics.hpp"

namespace vdvp::fits {
namespace {

// The straight line through (0,1) (1,3) (2,4) (3,8): fitted 0.7 2.9 5.1 7.3, leverages
// 0.7 0.3 0.3 0.7 (see tests/solvers/test_least_squares.cpp). By hand: SSE 1.8, SST 26,
// R2 = 1 - 1.8/26, adj R2 = 1 - (1.8/26) * 3/2, RMSE sqrt(0.45), relative errors
// 0.3, 0.1/3, 0.275, 0.0875; PRESS = 1 + (1/7)^2 + (11/7)^2 + (7/3)^2.
TEST(Metrics, LineByHand) {
  Eigen::VectorXd y(4), f(4), h(4);
  y << 1, 3, 4, 8;
  f << 0.7, 2.9, 5.1, 7.3;
  h << 0.7, 0.3, 0.3, 0.7;
  const auto m = training_metrics(y, f, 2, h);
  EXPECT_EQ(m.n, 4);
  EXPECT_FALSE(m.exactly_determined);
  EXPECT_NEAR(*m.r2, 1.0 - 1.8 / 26.0, 1e-12);
  EXPECT_NEAR(*m.adj_r2, 1.0 - 1.8 / 26.0 * 1.5, 1e-12);
  EXPECT_NEAR(*m.rmse, std::sqrt(0.45), 1e-12);
  EXPECT_NEAR(*m.mean_rel_error, (0.3 + 0.1 / 3.0 + 0.275 + 0.0875) / 4.0, 1e-12);
  EXPECT_NEAR(*m.max_rel_error, 0.3, 1e-12);
  const double press = 1.0 + 1.0 / 49.0 + 121.0 / 49.0 + 49.0 / 9.0;
  EXPECT_NEAR(*m.press, press, 1e-12);
  EXPECT_NEAR(*m.loo_rmse, std::sqrt(press / 4.0), 1e-12);
  EXPECT_NEAR(*m.q2, 1.0 - press / 26.0, 1e-12);
}

TEST(Metrics, ExactlyDeterminedLeavesAdjustedAndPressUndefined) {
  Eigen::VectorXd y(3), h = Eigen::VectorXd::Ones(3);
  y << 1, 2, 5;
  const auto m = training_metrics(y, y, 3, h);
  EXPECT_TRUE(m.exactly_determined);
  EXPECT_NEAR(*m.r2, 1.0, 1e-15);
  EXPECT_FALSE(m.adj_r2.has_value());
  EXPECT_FALSE(m.press.has_value());
  const auto j = to_json(m);
  EXPECT_TRUE(j["adj_r2"].is_null());
  EXPECT_TRUE(j["press"].is_null());
  EXPECT_TRUE(j["loo_rmse"].is_null());
  EXPECT_EQ(j["exactly_determined"], true);
  EXPECT_EQ(j["n"], 3);
}

TEST(Metrics, UnitLeverageInOverdeterminedFitLeavesPressUndefined) {
  Eigen::VectorXd y(4), f(4), h(4);
  y << 1, 2, 3, 5;
  f << 1, 2.1, 2.9, 5;
  h << 1.0, 0.5, 0.5, 0.5;  // one point pins a coefficient alone
  const auto m = training_metrics(y, f, 2, h);
  EXPECT_TRUE(m.adj_r2.has_value());
  EXPECT_FALSE(m.press.has_value());
}

TEST(Metrics, ValidationAndZeroResponses) {
  Eigen::VectorXd y(3), f(3);
  y << 0.0, 2.0, 4.0;
  f << 0.1, 2.2, 3.6;
  const auto m = validation_metrics(y, f);
  EXPECT_EQ(m.rel_error_excluded, 1);  // y = 0 has no relative error
  EXPECT_NEAR(*m.mean_rel_error, 0.1, 1e-12);
  EXPECT_NEAR(*m.max_rel_error, 0.1, 1e-12);
  EXPECT_NEAR(*m.r2, 1.0 - (0.01 + 0.04 + 0.16) / 8.0, 1e-12);
  const auto j = to_json(m);
  EXPECT_FALSE(j.contains("press"));  // no PRESS for points the fit did not see
  // Constant response: R2 undefined, not NaN.
  Eigen::VectorXd c = Eigen::VectorXd::Constant(3, 2.0);
  EXPECT_FALSE(validation_metrics(c, f).r2.has_value());
  EXPECT_TRUE(to_json(validation_metrics(c, f))["r2"].is_null());
}

}  // namespace
}  // namespace vdvp::fits

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "solvers/least_squares.hpp"

namespace vdvp::solvers {
namespace {

// Straight line through 4 hand-picked points: solution, residuals and leverages by hand.
// x = 0,1,2,3; y = 1,3,4,8. Normal equations: [4 6; 6 14] [a b]' = [16 35]'
// -> b = 2.2, a = 0.7; fitted 0.7 2.9 5.1 7.3; residuals 0.3 0.1 -1.1 0.7; RSS 1.8.
// Leverage of a line: h_i = 1/n + (x_i - xbar)^2 / Sxx = 0.25 + (x_i - 1.5)^2 / 5.
TEST(LeastSquares, LineByHand) {
  Eigen::MatrixXd A(4, 2);
  A << 1, 0, 1, 1, 1, 2, 1, 3;
  Eigen::VectorXd b(4);
  b << 1, 3, 4, 8;
  const auto r = solve_linear_lsq(A, b);
  ASSERT_TRUE(r.full_rank());
  EXPECT_NEAR(r.x(0), 0.7, 1e-12);
  EXPECT_NEAR(r.x(1), 2.2, 1e-12);
  EXPECT_NEAR(r.rss, 1.8, 1e-12);
  EXPECT_NEAR(r.residuals(2), -1.1, 1e-12);
  const double h[4] = {0.7, 0.3, 0.3, 0.7};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.leverage(i), h[i], 1e-12);
  EXPECT_NEAR(r.leverage.sum(), 2.0, 1e-12);  // trace(H) = rank
  EXPECT_TRUE(r.dependent_columns.empty());
  EXPECT_GT(r.condition, 1.0);
}

TEST(LeastSquares, ConditionOfDiagonalMatrix) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3, 3);
  A.diagonal() << 1.0, 1e-3, 10.0;
  const auto r = solve_linear_lsq(A, Eigen::VectorXd::Ones(3));
  EXPECT_NEAR(r.condition, 1e4, 1e-6);
  EXPECT_NEAR(r.x(1), 1e3, 1e-9);
}

TEST(LeastSquares, ReportsDependentColumnAndMinimumNorm) {
  // Column 2 = column 0 + column 1: rank 2. Solutions of A x = A [1 1 0]' are
  // [1 1 0] + t [1 1 -1]; 2 (1 + t)^2 + t^2 is least at t = -2/3: x = [1/3 1/3 2/3].
  Eigen::MatrixXd A(5, 3);
  for (int i = 0; i < 5; ++i) {
    A(i, 0) = 1.0;
    A(i, 1) = i * 0.5;
    A(i, 2) = A(i, 0) + A(i, 1);
  }
  Eigen::VectorXd x_true(3);
  x_true << 1.0, 1.0, 0.0;
  const Eigen::VectorXd b = A * x_true;
  const auto r = solve_linear_lsq(A, b);
  EXPECT_EQ(r.rank, 2);
  EXPECT_FALSE(r.full_rank());
  ASSERT_EQ(r.dependent_columns.size(), 1u);
  EXPECT_LT(r.rss, 1e-20);
  EXPECT_NEAR(r.x(0), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.x(1), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.x(2), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.leverage.sum(), 2.0, 1e-12);
}

TEST(LeastSquares, ToleranceTreatsNearCollinearAsDependent) {
  Eigen::MatrixXd A(4, 2);
  A << 1, 1 + 1e-9, 1, 1 - 1e-9, 1, 1, 1, 1 + 2e-9;
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(4);
  EXPECT_EQ(solve_linear_lsq(A, b).rank, 2);  // exact arithmetic: independent
  LinearLsqOptions o;
  o.rank_tolerance = 1e-6;
  const auto r = solve_linear_lsq(A, b, o);
  EXPECT_EQ(r.rank, 1);
  EXPECT_EQ(r.dependent_columns.size(), 1u);
}

TEST(LeastSquares, ExactlyDeterminedHasUnitLeverage) {
  Eigen::MatrixXd A(3, 3);
  A << 1, 0, 0, 1, 1, 1, 1, 2, 4;
  Eigen::VectorXd b(3);
  b << 1, 2, 5;
  const auto r = solve_linear_lsq(A, b);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.leverage(i), 1.0, 1e-12);
  EXPECT_LT(r.rss, 1e-24);
}

TEST(LeastSquares, SizeMismatchThrows) {
  EXPECT_THROW(solve_linear_lsq(Eigen::MatrixXd::Ones(3, 2), Eigen::VectorXd::Ones(2)),
               std::invalid_argument);
}

}  // namespace
}  // namespace vdvp::solvers

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "solvers/ipopt_nls.hpp"

namespace vdvp::solvers {
namespace {

// NIST StRD nonlinear regression "Misra1a" (lower difficulty): y = b1 (1 - exp(-b2 x)).
// Certified values: b1 = 2.3894212918E+02 (sd 2.7070075241E+00),
// b2 = 5.5015643181E-04 (sd 7.2668688436E-06), residual sum of squares 1.2455138894E-01.
const double kMisraX[14] = {77.6,  114.9, 141.1, 190.8, 239.9, 289.0, 332.8,
                            378.4, 434.8, 477.3, 536.8, 593.1, 689.1, 760.0};
const double kMisraY[14] = {10.07, 14.73, 17.94, 23.93, 29.61, 35.18, 40.02,
                            44.82, 50.76, 55.05, 61.01, 66.40, 75.47, 81.78};

NlsProblem misra(bool analytic_jacobian) {
  NlsProblem p;
  p.num_params = 2;
  p.num_residuals = 14;
  p.residuals = [](const double* b, double* r) {
    for (int i = 0; i < 14; ++i) r[i] = b[0] * (1.0 - std::exp(-b[1] * kMisraX[i])) - kMisraY[i];
    return true;
  };
  if (analytic_jacobian)
    p.jacobian = [](const double* b, double* J) {
      for (int i = 0; i < 14; ++i) {
        const double e = std::exp(-b[1] * kMisraX[i]);
        J[2 * i] = 1.0 - e;
        J[2 * i + 1] = b[0] * kMisraX[i] * e;
      }
      return true;
    };
  p.x0 = {500.0, 1e-4};  // NIST start 1
  p.lower = {0.0, 0.0};
  p.upper = {1e4, 1.0};
  p.names = {"b1", "b2"};
  return p;
}

void expect_misra_certified(const NlsResult& r) {
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.x(0) / 2.3894212918e+02, 1.0, 1e-6);
  EXPECT_NEAR(r.x(1) / 5.5015643181e-04, 1.0, 1e-6);
  EXPECT_NEAR(r.rss / 1.2455138894e-01, 1.0, 1e-6);
  ASSERT_TRUE(r.covariance_valid);
  EXPECT_NEAR(r.std_errors(0) / 2.7070075241e+00, 1.0, 1e-4);
  EXPECT_NEAR(r.std_errors(1) / 7.2668688436e-06, 1.0, 1e-4);
  EXPECT_EQ(r.dof, 12);
  EXPECT_FALSE(r.at_bound[0] || r.at_bound[1]);
}

TEST(IpoptNls, MisraCertifiedAnalyticJacobian) { expect_misra_certified(solve_nls(misra(true))); }

TEST(IpoptNls, MisraCertifiedFiniteDifferences) { expect_misra_certified(solve_nls(misra(false))); }

TEST(IpoptNls, MisraCertifiedLimitedMemory) {
  NlsOptions o;
  o.hessian = HessianMode::limited_memory;
  o.max_iter = 2000;
  expect_misra_certified(solve_nls(misra(true), o));
}

TEST(IpoptNls, ActiveUpperBoundIsReported) {
  NlsProblem p = misra(true);
  p.upper = {200.0, 1.0};  // below the certified b1
  p.x0 = {150.0, 1e-3};
  const auto r = solve_nls(p);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.x(0), 200.0, 1e-4);
  EXPECT_TRUE(r.at_bound[0]);
  EXPECT_FALSE(r.at_bound[1]);
}

// Rosenbrock as least squares, r = (10 (x2 - x1^2), 1 - x1): zero residual at (1, 1); the
// exact Hessian adds w1 * d2r1/dx1^2 = -20 w1.
TEST(IpoptNls, RosenbrockExactHessian) {
  NlsProblem p;
  p.num_params = 2;
  p.num_residuals = 2;
  p.residuals = [](const double* x, double* r) {
    r[0] = 10.0 * (x[1] - x[0] * x[0]);
    r[1] = 1.0 - x[0];
    return true;
  };
  p.jacobian = [](const double* x, double* J) {
    J[0] = -20.0 * x[0];
    J[1] = 10.0;
    J[2] = -1.0;
    J[3] = 0.0;
    return true;
  };
  p.residual_hessian = [](const double*, const double* w, double* H) {
    H[0] = -20.0 * w[0];
    H[1] = H[2] = H[3] = 0.0;
    return true;
  };
  p.x0 = {-1.2, 1.0};
  NlsOptions o;
  o.hessian = HessianMode::exact;
  const auto r = solve_nls(p, o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.x(0), 1.0, 1e-8);
  EXPECT_NEAR(r.x(1), 1.0, 1e-8);
  EXPECT_FALSE(r.covariance_valid);  // m == n: no residual degrees of freedom
}

TEST(IpoptNls, CovarianceOfStraightLineMatchesClosedForm) {
  // r_i = a + b x_i - y_i is linear, so (J^T J)^-1 sigma^2 is the textbook OLS covariance.
  const double x[5] = {0, 1, 2, 3, 4}, y[5] = {0.1, 0.9, 2.2, 2.8, 4.1};
  Eigen::MatrixXd J(5, 2);
  Eigen::VectorXd r(5);
  for (int i = 0; i < 5; ++i) {
    J(i, 0) = 1.0;
    J(i, 1) = x[i];
    r(i) = 0.0;
  }
  // Fit by hand: xbar = 2, Sxx = 10, b = sum (x - 2) y / 10 = 9.9 / 10, a = ybar - 2 b.
  const double b = 0.99, a = 2.02 - 2.0 * b;
  for (int i = 0; i < 5; ++i) r(i) = a + b * x[i] - y[i];
  Eigen::MatrixXd cov;
  Eigen::VectorXd se;
  double s2 = 0.0;
  ASSERT_TRUE(nls_covariance(J, r, &cov, &se, &s2));
  EXPECT_NEAR(s2, r.squaredNorm() / 3.0, 1e-15);
  EXPECT_NEAR(se(1), std::sqrt(s2 / 10.0), 1e-12);
  EXPECT_NEAR(se(0), std::sqrt(s2 * (1.0 / 5.0 + 4.0 / 10.0)), 1e-12);
}

TEST(IpoptNls, ZeroResidualStartReturnsAtOnce) {
  NlsProblem p = misra(true);
  const double b1 = 240.0, b2 = 5.5e-4;
  double y[14];
  for (int i = 0; i < 14; ++i) y[i] = b1 * (1.0 - std::exp(-b2 * kMisraX[i]));
  p.residuals = [y, b1, b2](const double* b, double* r) {
    for (int i = 0; i < 14; ++i) r[i] = b[0] * (1.0 - std::exp(-b[1] * kMisraX[i])) - y[i];
    return true;
  };
  p.x0 = {b1, b2};
  const auto r = solve_nls(p);
  EXPECT_EQ(r.status, NlsStatus::converged);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.x(0), b1);
  EXPECT_EQ(r.rss, 0.0);
}

TEST(IpoptNls, InvalidProblemAndCallbackErrors) {
  NlsProblem p = misra(true);
  p.x0 = {500.0};
  EXPECT_THROW(solve_nls(p), std::invalid_argument);
  p = misra(true);
  p.x0 = {-1.0, 1e-4};
  EXPECT_THROW(solve_nls(p), std::invalid_argument);  // outside bounds
  p = misra(true);
  int calls = 0;
  p.residuals = [&calls](const double*, double* r) {
    if (++calls > 3) throw std::runtime_error("model blew up");
    for (int i = 0; i < 14; ++i) r[i] = 1.0;
    return true;
  };
  EXPECT_THROW(solve_nls(p), std::runtime_error);
}

}  // namespace
}  // namespace vdvp::solvers

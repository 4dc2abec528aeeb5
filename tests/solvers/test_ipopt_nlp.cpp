// The generic constrained NLP wrapper on Hock-Schittkowski problem 71 (the Ipopt textbook
// example, known optimum f* = 17.0140173 at x* = (1, 4.7429994, 3.8211503, 1.3794082)) with the
// exact Hessian and with limited-memory BFGS, an infeasible problem, and malformed input.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "solvers/ipopt_nlp.hpp"

namespace vdvp::solvers {
namespace {

// min x1 x4 (x1 + x2 + x3) + x3  s.t.  x1 x2 x3 x4 >= 25,  sum x_i^2 = 40,  1 <= x <= 5.
NlpProblem hs071() {
  NlpProblem p;
  p.n = 4;
  p.m = 2;
  p.x0 = {1, 5, 5, 1};
  p.x_lo.assign(4, 1.0);
  p.x_hi.assign(4, 5.0);
  p.g_lo = {25.0, 40.0};
  p.g_hi = {INFINITY, 40.0};
  p.objective = [](const double* x, double* f) {
    *f = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
    return true;
  };
  p.gradient = [](const double* x, double* g) {
    g[0] = x[3] * (2 * x[0] + x[1] + x[2]);
    g[1] = x[0] * x[3];
    g[2] = x[0] * x[3] + 1;
    g[3] = x[0] * (x[0] + x[1] + x[2]);
    return true;
  };
  p.constraints = [](const double* x, double* g) {
    g[0] = x[0] * x[1] * x[2] * x[3];
    g[1] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
    return true;
  };
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 4; ++j) p.jac_rows.push_back(i), p.jac_cols.push_back(j);
  p.jacobian = [](const double* x, double* v) {
    v[0] = x[1] * x[2] * x[3];
    v[1] = x[0] * x[2] * x[3];
    v[2] = x[0] * x[1] * x[3];
    v[3] = x[0] * x[1] * x[2];
    for (int j = 0; j < 4; ++j) v[4 + j] = 2 * x[j];
    return true;
  };
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j <= i; ++j) p.hess_rows.push_back(i), p.hess_cols.push_back(j);
  p.hessian = [](const double* x, double s, const double* l, double* v) {
    // Lower triangle row by row: (0,0) (1,0) (1,1) (2,0) (2,1) (2,2) (3,0) (3,1) (3,2) (3,3).
    v[0] = s * 2 * x[3] + l[1] * 2;
    v[1] = s * x[3] + l[0] * x[2] * x[3];
    v[2] = l[1] * 2;
    v[3] = s * x[3] + l[0] * x[1] * x[3];
    v[4] = l[0] * x[0] * x[3];
    v[5] = l[1] * 2;
    v[6] = s * (2 * x[0] + x[1] + x[2]) + l[0] * x[1] * x[2];
    v[7] = s * x[0] + l[0] * x[0] * x[2];
    v[8] = s * x[0] + l[0] * x[0] * x[1];
    v[9] = l[1] * 2;
    return true;
  };
  return p;
}

void expect_hs071_optimum(const NlpResult& r) {
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.f, 17.0140173, 1e-6);
  const double xs[4] = {1.0, 4.7429994, 3.8211503, 1.3794082};
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(r.x[j], xs[j], 1e-5) << j;
  EXPECT_NEAR(r.g[1], 40.0, 1e-7);
  EXPECT_GE(r.g[0], 25.0 - 1e-6);  // Ipopt relaxes bounds by 1e-8 relative
}

TEST(IpoptNlp, Hs071ExactHessian) {
  const NlpResult r = solve_nlp(hs071());
  expect_hs071_optimum(r);
  EXPECT_LT(r.iterations, 30);
}

TEST(IpoptNlp, Hs071LimitedMemory) {
  NlpOptions o;
  o.force_limited_memory = true;
  expect_hs071_optimum(solve_nlp(hs071(), o));
}

TEST(IpoptNlp, InfeasibleIsAStatus) {
  NlpProblem p = hs071();
  p.g_lo[1] = p.g_hi[1] = 200.0;  // sum x^2 = 200 needs some x_i > 5
  const NlpResult r = solve_nlp(p);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.status, NlpStatus::infeasible) << r.message;
}

TEST(IpoptNlp, MalformedProblemsAndCallbackErrors) {
  NlpProblem p = hs071();
  p.x0[0] = 0.0;
  EXPECT_THROW(solve_nlp(p), std::invalid_argument);
  p = hs071();
  p.jac_cols[3] = 7;
  EXPECT_THROW(solve_nlp(p), std::invalid_argument);
  p = hs071();
  p.hess_rows[1] = 0, p.hess_cols[1] = 1;  // upper triangle
  EXPECT_THROW(solve_nlp(p), std::invalid_argument);
  p = hs071();
  p.objective = [](const double*, double*) -> bool { throw std::runtime_error("boom"); };
  EXPECT_THROW(solve_nlp(p), std::runtime_error);
}

}  // namespace
}  // namespace vdvp::solvers

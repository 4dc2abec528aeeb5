#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "solvers/nlopt_min.hpp"

namespace vdvp::solvers {
namespace {

// f = 100 (y - x^2)^2 + (1 - x)^2, minimum 0 at (1, 1).
MinProblem rosenbrock() {
  MinProblem p;
  p.num_params = 2;
  p.objective = [](const double* x, double* g) {
    const double a = x[1] - x[0] * x[0], b = 1.0 - x[0];
    if (g != nullptr) {
      g[0] = -400.0 * a * x[0] - 2.0 * b;
      g[1] = 200.0 * a;
    }
    return 100.0 * a * a + b * b;
  };
  p.x0 = {-1.2, 1.0};
  p.lower = {-2.0, -2.0};
  p.upper = {2.0, 2.0};
  return p;
}

TEST(NloptMin, RosenbrockGradientBased) {
  for (const char* alg : {"LD_LBFGS", "LD_SLSQP"}) {
    MinOptions o;
    o.algorithm = alg;
    const auto r = minimize_bounded(rosenbrock(), o);
    ASSERT_TRUE(r.ok()) << alg << ": " << r.message;
    EXPECT_NEAR(r.x[0], 1.0, 1e-6) << alg;
    EXPECT_NEAR(r.x[1], 1.0, 1e-6) << alg;
    EXPECT_LT(r.f, 1e-12) << alg;
    EXPECT_GT(r.evaluations, 0);
  }
}

TEST(NloptMin, RosenbrockDerivativeFree) {
  MinOptions o;
  o.algorithm = "LN_BOBYQA";
  o.xtol_rel = 1e-12;
  const auto r = minimize_bounded(rosenbrock(), o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.x[0], 1.0, 1e-6);
  EXPECT_NEAR(r.x[1], 1.0, 1e-6);
}

// With x <= 0.5 the constrained minimum lies on the bound: minimise 100 (y - 0.25)^2 +
// 0.25 over y -> (0.5, 0.25), f = 0.25.
TEST(NloptMin, RosenbrockActiveBound) {
  MinProblem p = rosenbrock();
  p.upper = {0.5, 2.0};
  const auto r = minimize_bounded(p);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.x[0], 0.5, 1e-8);
  EXPECT_NEAR(r.x[1], 0.25, 1e-6);
  EXPECT_NEAR(r.f, 0.25, 1e-10);
}

TEST(NloptMin, EvaluationLimitIsAStatus) {
  MinOptions o;
  o.max_evaluations = 5;
  const auto r = minimize_bounded(rosenbrock(), o);
  EXPECT_EQ(r.status, MinStatus::max_evaluations);
  EXPECT_FALSE(r.ok());
}

TEST(NloptMin, BadInput) {
  MinOptions o;
  o.algorithm = "LD_NOPE";
  EXPECT_THROW(minimize_bounded(rosenbrock(), o), std::invalid_argument);
  MinProblem p = rosenbrock();
  p.x0 = {3.0, 0.0};
  EXPECT_THROW(minimize_bounded(p), std::invalid_argument);
  p = rosenbrock();
  p.objective = [](const double*, double*) -> double { throw std::runtime_error("boom"); };
  EXPECT_THROW(minimize_bounded(p), std::runtime_error);
}

// min x + y on the unit disc: (-1/sqrt 2, -1/sqrt 2), the constraint active.
MinProblem disc_problem() {
  MinProblem p;
  p.num_params = 2;
  p.objective = [](const double* x, double*) { return x[0] + x[1]; };
  p.x0 = {0.5, 0.2};
  p.lower = {-2, -2};
  p.upper = {2, 2};
  p.inequality.push_back([](const double* x) { return x[0] * x[0] + x[1] * x[1] - 1.0; });
  return p;
}

TEST(NloptMin, InequalityConstraintCobyla) {
  MinOptions o;
  o.algorithm = "LN_COBYLA";
  o.xtol_rel = 1e-8;
  const auto r = minimize_bounded(disc_problem(), o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.x[0], -std::sqrt(0.5), 1e-5);
  EXPECT_NEAR(r.x[1], -std::sqrt(0.5), 1e-5);
  EXPECT_NEAR(r.f, -std::sqrt(2.0), 1e-6);
}

TEST(NloptMin, InequalityConstraintAugLag) {
  MinOptions o;
  o.algorithm = "AUGLAG";
  o.local_algorithm = "LN_BOBYQA";
  o.xtol_rel = 1e-8;
  o.ftol_rel = 1e-12;
  const auto r = minimize_bounded(disc_problem(), o);
  EXPECT_NEAR(r.f, -std::sqrt(2.0), 1e-4) << r.message;
  EXPECT_LE(r.x[0] * r.x[0] + r.x[1] * r.x[1], 1.0 + 1e-4);
}

TEST(NloptMin, ConstraintsRefusedByUnconstrainedAlgorithm) {
  MinOptions o;
  o.algorithm = "LN_BOBYQA";
  EXPECT_THROW(minimize_bounded(disc_problem(), o), std::invalid_argument);
  o.algorithm = "AUGLAG";
  o.local_algorithm = "LN_NOPE";
  EXPECT_THROW(minimize_bounded(disc_problem(), o), std::invalid_argument);
}

}  // namespace
}  // namespace vdvp::solvers

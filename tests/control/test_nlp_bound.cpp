// The Ipopt collocation bound on the smallest valve for one event: on the constructed event of
// test_flow_gain (closed-form physics), where a drop independent of beta makes the constant-rate
// ramp optimal and the bound equal to the 8.1-8.4 requirement; with the spring's beta-dependence
// against the exact optimum (the fastest admissible rate at every beta, one quadrature),
// converging under node refinement; an event no valve can meet; bad input.
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/flow_gain.hpp"
#include "control/nlp_bound.hpp"
#include "tests/control/sizing_fixture.hpp"

namespace vdvp::control {
namespace {

namespace fx = sizing_fixture;

NlpBound bound(const DutySystem& s, const DutyCycle& c, int nodes) {
  NlpBoundOptions o;
  o.nodes = nodes;
  return nlp_bound(s, c, 0, o);
}

TEST(NlpBound, ConstantDropMakesTheRampOptimalAndEqualsTheRequirement) {
  // A spring of negligible rate: p_D* = (M_1 - C_S beta') / |tau_RC| does not depend on beta,
  // so the capacity needed depends on beta' alone and the constant rate is optimal.
  const double m1 = 20.0;
  const DutySystem s = fx::system(m1, 1e-6);
  const DutyCycle c = fx::cycle(6, 10);
  const double r = (fx::beta_ss(10) - fx::beta_ss(6)) / fx::kRise;
  const double dp = fx::p_d_star(s, m1, fx::beta_ss(8), r);
  const double q_n = 1e-4 * r * std::sqrt(5e5 / dp) / units::kM3sPerLpm;  // closed form [L/min]
  const EventFlowGain fg = flow_gain_requirement(s, c, {}).events.at(0);
  EXPECT_NEAR(fg.rated_flow_lpm_at_5bar, q_n, 1e-6 * q_n);
  for (int n : {10, 40}) {
    const NlpBound b = bound(s, c, n);
    ASSERT_TRUE(b.feasible) << b.message;
    EXPECT_EQ(b.direction, -1);
    EXPECT_NEAR(b.rated_flow_lpm_at_5bar, q_n, 1e-6 * q_n) << n;
    // The ideal trajectory is the ramp.
    const std::size_t mid = b.t_s.size() / 2;
    EXPECT_NEAR(b.beta_rad[mid], 0.5 * (fx::beta_ss(6) + fx::beta_ss(10)), 1e-6);
    EXPECT_NEAR(b.p_d_Pa[mid], dp, 1e-3 * dp);
    EXPECT_NEAR(b.t_s.back() - b.t_s.front(), fx::kRise, 1e-12);
  }
}

// The exact optimum with the spring: at capacity K the fastest admissible rate at beta is u(beta)
// with |dV_D/dbeta| u = K sqrt(dp(beta, u) / 5 bar), dp = (A(beta) - C_S u) / |tau_RC|, a
// quadratic in u; the least K whose travel time int dbeta / u(beta) is T_k is the bound.
double exact_bound_lpm(const DutySystem& s, double m1, double b0, double b1, double T) {
  const engine::AdjustmentSystem& a = s.pump->adjustment;
  const double tau = -a.tau_rc, vd = -a.dVD_dbeta, dpn = 5e5;
  auto travel = [&](double K) {
    auto u = [&](double beta) {
      const double A = fx::p_d_star(s, m1, beta, 0.0) * tau;  // M_spring + M_1
      const double qa = vd * vd, qb = K * K * a.C_S / (tau * dpn), qc = K * K * A / (tau * dpn);
      return (-qb + std::sqrt(qb * qb + 4 * qa * qc)) / (2 * qa);
    };
    const int n = 2000;  // Simpson
    const double h = (b1 - b0) / n;
    double sum = 1 / u(b0) + 1 / u(b1);
    for (int i = 1; i < n; ++i) sum += (i % 2 ? 4 : 2) / u(b0 + i * h);
    return sum * h / 3;
  };
  double lo = 1e-9, hi = 1e-2;
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(lo * hi);
    (travel(mid) > T ? lo : hi) = mid;
  }
  return hi / units::kM3sPerLpm;
}

TEST(NlpBound, MatchesTheExactOptimumAndConvergesUnderRefinement) {
  const double m1 = 3.0;
  const DutySystem s = fx::system(m1);
  const DutyCycle c = fx::cycle(6, 10);
  const double exact = exact_bound_lpm(s, m1, fx::beta_ss(6), fx::beta_ss(10), fx::kRise);
  double last_err = INFINITY;
  for (int n : {5, 10, 20, 40}) {
    const NlpBound b = bound(s, c, n);
    ASSERT_TRUE(b.feasible) << b.message;
    const double err = std::abs(b.rated_flow_lpm_at_5bar - exact) / exact;
    std::printf("nodes %d: bound %.6f L/min, exact %.6f, rel. error %.2e\n", n,
                b.rated_flow_lpm_at_5bar, exact, err);
    EXPECT_LT(err, last_err) << n;
    last_err = err;
  }
  EXPECT_LT(last_err, 1e-5);  // second order: the error falls 4x per doubling
  // The constant-rate ramp is admissible, so the requirement along it bounds from above; the
  // optimum moves fast where the spring still holds p_D* high and slows where it falls.
  const EventFlowGain fg = flow_gain_requirement(s, c, {}).events.at(0);
  EXPECT_LT(exact, fg.rated_flow_lpm_at_5bar);
  const NlpBound b = bound(s, c, 40);
  EXPECT_GT(b.beta_dot_rad_s.front(), b.beta_dot_rad_s.back());
}

TEST(NlpBound, FillingEventIsBoundedByItsRamp) {
  const DutySystem s = fx::system(3.0);
  const DutyCycle c = fx::cycle(10, 6);
  const NlpBound b = bound(s, c, 40);
  ASSERT_TRUE(b.feasible) << b.message;
  EXPECT_EQ(b.direction, +1);
  const EventFlowGain fg = flow_gain_requirement(s, c, {}).events.at(0);
  EXPECT_GT(b.rated_flow_lpm_at_5bar, 0.0);
  EXPECT_LE(b.rated_flow_lpm_at_5bar, fg.rated_flow_lpm_at_5bar * (1 + 1e-6));
  EXPECT_NEAR(b.beta_rad.back(), fx::beta_ss(6), 1e-9);
}

TEST(NlpBound, AnEventNoValveMeetsIsInfeasible) {
  // M_1 = -19 N m: at 4 deg the spring holds less than M_1 takes, so holding the end point
  // already needs p_D below tank, whatever the valve.
  const DutySystem s = fx::system(-19.0);
  const NlpBound b = bound(s, fx::cycle(6, 10), 20);
  EXPECT_FALSE(b.feasible);
  EXPECT_NE(b.message.find("no trajectory"), std::string::npos) << b.message;
}

TEST(NlpBound, BadInput) {
  const DutySystem s = fx::system(3.0);
  EXPECT_THROW(nlp_bound(s, fx::cycle(6, 10), 3, {}), InputError);
  NlpBoundOptions o;
  o.nodes = 1;
  EXPECT_THROW(nlp_bound(s, fx::cycle(6, 10), 0, o), InputError);
}

}  // namespace
}  // namespace vdvp::control

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "engine/adjustment.hpp"
#include "engine/io/pump_io.hpp"
#include "fits/leakage.hpp"
#include "fits/synthetic.hpp"
#include "common/error.hpp"
#include "tests/support.hpp"

namespace vdvp::fits {
namespace {

using test_support::error_of;

// Largest relative deviation of c1(mu), c2(mu) from the truth over 5..180 cP.
void deviation(const LeakageCoefficients& c, const LeakageCoefficients& t, double* d1, double* d2) {
  *d1 = *d2 = 0.0;
  for (double mu = 5.0; mu <= 180.0; mu *= 1.02) {
    *d1 = std::max(*d1, std::abs(c.c1_of(mu) / t.c1_of(mu) - 1.0));
    *d2 = std::max(*d2, std::abs(c.c2_of(mu) / t.c2_of(mu) - 1.0));
  }
}

TEST(Leakage, DissertationCoefficientsAsPrinted) {
  const LeakageCoefficients c;
  // (6.15) at mu = 10 cP (log10 = 1): 0.217 - 0.62 + 0.22 + 0.83; (6.16) at 10 cP.
  EXPECT_NEAR(c.c1_of(10.0), 0.647, 1e-12);
  EXPECT_NEAR(c.c2_of(10.0), 6.73e-3 + 4.37e-2 + 0.196, 1e-12);
  // (6.14) at 7 bar, 46 cP (Fig. 53's case) and (6.17) at 0.5 bar, by hand.
  const double c1 = c.c1_of(46.0), c2 = c.c2_of(46.0);
  EXPECT_NEAR(c.pivot_flow_lpm(7.0, 46.0), std::sqrt(7.0 * c1 + c2 * c2) - c2, 1e-12);
  EXPECT_NEAR(c.case_drain_flow_lpm(0.5), std::sqrt(48.71 + 0.0361) - 0.19, 1e-12);
  // Same numbers as the engine's leakage model.
  const engine::LeakageModel e;
  EXPECT_NEAR(e.c1_of(46.0), c1, 1e-12);
  EXPECT_NEAR(e.c2_of(46.0), c2, 1e-12);
}

TEST(Leakage, NoiseFreeRecoversExactly) {
  const LeakageCoefficients truth;
  LeakageDesign des;
  des.noise_rel = 0.0;
  for (bool joint : {false, true}) {
    LeakageOptions o;
    o.joint_refine = joint;
    const auto f = fit_leakage(synthetic_leakage(truth, des, 1), o);
    for (int j = 0; j < 4; ++j) EXPECT_NEAR(f.coefficients.c1[j], truth.c1[j], 1e-9);
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(f.coefficients.c2[j], truth.c2[j], 1e-9);
    EXPECT_NEAR(f.coefficients.c3, truth.c3, 1e-8);
    EXPECT_NEAR(f.coefficients.c4, truth.c4, 1e-9);
    EXPECT_NEAR(f.pivot.r2_overall, 1.0, 1e-12);
  }
}

// The shipped design (7 viscosities 5..180 cP, 10 pivot and 7 case-drain pressures) with
// 0.3 % scatter in Q, three seeds. Stated tolerances: c1(mu) within 2.5 % and c2(mu) within
// 3 % of (6.15)-(6.16) over 5..180 cP after the joint refinement; case-drain flow within
// 0.5 % of (6.17) over 0.05..1 bar, c3 within 1 %; every R^2 >= 0.999.
TEST(Leakage, NoisyPointsRecoverDissertationModel) {
  const LeakageCoefficients truth;
  const LeakageDesign des;
  double worst_two_stage = 0.0, worst_joint = 0.0;
  for (uint64_t seed : {1, 2, 3}) {
    const Dataset d = synthetic_leakage(truth, des, seed);
    const auto f = fit_leakage(d);
    ASSERT_TRUE(f.pivot.refined) << seed;
    double d1, d2;
    deviation(f.coefficients, truth, &d1, &d2);
    EXPECT_LT(d1, 0.025) << seed;
    EXPECT_LT(d2, 0.03) << seed;
    worst_joint = std::max({worst_joint, d1, d2});
    deviation(f.two_stage, truth, &d1, &d2);
    worst_two_stage = std::max({worst_two_stage, d1, d2});
    EXPECT_NEAR(f.coefficients.c3 / truth.c3, 1.0, 0.01) << seed;
    for (double dp = 0.05; dp <= 1.0; dp += 0.05)
      EXPECT_NEAR(f.coefficients.case_drain_flow_lpm(dp) / truth.case_drain_flow_lpm(dp), 1.0,
                  0.005);
    EXPECT_GE(f.pivot.r2_overall, 0.999);
    EXPECT_GE(f.pivot.r2_model_mean, 0.999);
    for (double r2 : f.pivot.r2_model) EXPECT_GE(r2, 0.999);
    for (const auto& v : f.pivot.per_viscosity) EXPECT_GE(v.r2_flow, 0.999);
    EXPECT_GE(f.case_drain.r2, 0.999);
    EXPECT_LT(f.case_drain.c3_spread, 0.05);  // insensitive to mu, as Fig. 55
    EXPECT_EQ(f.pivot.per_viscosity.size(), 7u);
  }
  EXPECT_LT(worst_joint, worst_two_stage);  // why the joint refinement is the default
}

TEST(Leakage, EngineJsonShapeLoadsIntoEngine) {
  const auto f = fit_leakage(synthetic_leakage(LeakageCoefficients{}, LeakageDesign{}, 4));
  const auto j = to_engine_json(f, "test");
  ASSERT_TRUE(j["pivot"]["c1_log10mu_cubic"].is_array());
  EXPECT_EQ(j["pivot"]["c1_log10mu_cubic"].size(), 4u);
  EXPECT_EQ(j["pivot"]["c2_mu_quadratic"].size(), 3u);
  EXPECT_TRUE(j["case_drain"]["c3"].is_number());
  const auto e = engine::parse_leakage(j, "test");
  EXPECT_NEAR(e.c1_of(46.0), f.coefficients.c1_of(46.0), 1e-12);
  EXPECT_NEAR(e.c2_of(46.0), f.coefficients.c2_of(46.0), 1e-12);
  EXPECT_DOUBLE_EQ(e.c3, f.coefficients.c3);
  EXPECT_DOUBLE_EQ(e.c4, f.coefficients.c4);
  const auto report = to_json(f);
  EXPECT_EQ(report["pivot"]["per_viscosity"].size(), 7u);
  EXPECT_TRUE(report["pivot"]["two_stage"]["c1_log10mu_cubic"].is_array());
}

TEST(LeakageBadInput, Classes) {
  const LeakageCoefficients t;
  LeakageDesign des;
  Dataset d = synthetic_leakage(t, des, 1);
  d.source = "leak.csv";
  // viscosity in Pa s
  Dataset bad = d;
  for (auto& mu : bad.columns[2]) mu *= 1e-3;
  EXPECT_NE(error_of([&] { fit_leakage(bad); }).find("look like Pa s"), std::string::npos);
  // pressure in Pa
  bad = d;
  for (auto& p : bad.columns[0]) p *= 1e5;
  EXPECT_NE(error_of([&] { fit_leakage(bad); }).find("(not Pa)"), std::string::npos);
  // flow in m^3/s
  bad = d;
  for (auto& q : bad.columns[1]) q /= 60000.0;
  EXPECT_NE(error_of([&] { fit_leakage(bad); }).find("looks like m^3/s"), std::string::npos);
  // NaN
  bad = d;
  bad.columns[1][12] = NAN;
  EXPECT_NE(error_of([&] { fit_leakage(bad); }).find("synthetic leakage point 13, 'q_lpm'"),
            std::string::npos);
  // unknown path
  bad = d;
  bad.texts[0][3] = "pivto";
  EXPECT_NE(error_of([&] { fit_leakage(bad); }).find("'pivto' is not a leakage path"),
            std::string::npos);
  // too few viscosities for the cubic
  des.mu_cP = {10, 46, 180};
  EXPECT_NE(error_of([&] { fit_leakage(synthetic_leakage(t, des, 1)); }).find("needs at least 4"),
            std::string::npos);
  // too few points at one viscosity
  des = LeakageDesign{};
  des.dp_pivot_bar = {1.0, 5.0};
  EXPECT_NE(error_of([&] { fit_leakage(synthetic_leakage(t, des, 1)); }).find("at least 3 per"),
            std::string::npos);
  // straight (laminar-only) points with dp and Q swapped: R_t <= 0
  bad = d;
  std::swap(bad.columns[0], bad.columns[1]);
  const auto msg = error_of([&] { fit_leakage(bad); });
  EXPECT_TRUE(msg.find("R_t") != std::string::npos || msg.find("outside") != std::string::npos)
      << msg;
}

}  // namespace
}  // namespace vdvp::fits

// The flow-gain requirement (8.1-8.4) on a constructed event with a closed-form answer (both
// directions), the rate-infeasible event, the governing event and margin, the model-predicted
// beta on the shipped sizing event, and bad input.
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/flow_gain.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/io/system_io.hpp"
#include "engine/pump_components.hpp"
#include "tests/control/sizing_fixture.hpp"
#include "tests/support.hpp"

namespace vdvp::control {
namespace {

namespace fx = sizing_fixture;
using units::deg_to_rad;

constexpr double kDt = 1e-3;

// The closed-form maximum over the ramp's interior samples beta_i = beta_0 + r i dt (i = 1..99,
// where the central difference is exactly r), as flow_gain_requirement samples it.
struct Expected {
  double k_v = 0, rated = 0, t = 0;
};
Expected closed_form(const DutySystem& s, double m1, double p0, double p1) {
  const double b0 = fx::beta_ss(p0), b1 = fx::beta_ss(p1), r = (b1 - b0) / fx::kRise;
  const double vd = s.pump->adjustment.dVD_dbeta;
  const double q = vd * r;  // (8.3), solid pivot: the flow into D
  Expected e;
  for (int i = 1; i < 100; ++i) {
    const double beta = b0 + r * i * kDt;
    const double pd = fx::p_d_star(s, m1, beta, r);
    const double pa = units::bar_to_pa(fx::kB * fx::kC1 * units::rad_to_deg(beta));
    const double dp = q > 0 ? pa - pd : pd;  // (8.1), tank at 0 bar gauge
    const double kv = std::abs(q) / dp;      // (8.4)
    if (kv > e.k_v) {
      e.k_v = kv;
      e.rated = std::abs(q) * std::sqrt(5e5 / dp);
      e.t = fx::kStepAt + i * kDt;
    }
  }
  return e;
}

TEST(FlowGain, DrainingRampMatchesTheClosedForm) {
  const double m1 = 3.0;
  const DutySystem s = fx::system(m1);
  const DutyCycle c = fx::cycle(6, 10);
  FlowGainOptions o;
  o.margin = 1.25;
  const FlowGainReport r = flow_gain_requirement(s, c, o);
  ASSERT_EQ(r.events.size(), 1u);
  const EventFlowGain& e = r.events[0];
  EXPECT_TRUE(e.rate_feasible);
  EXPECT_EQ(e.direction, -1);  // beta rises: D drains to tank
  EXPECT_NEAR(e.beta0_rad, fx::beta_ss(6), 1e-10);
  EXPECT_NEAR(e.beta1_rad, fx::beta_ss(10), 1e-10);
  EXPECT_DOUBLE_EQ(e.rise_time_s, fx::kRise);
  const Expected x = closed_form(s, m1, 6, 10);
  EXPECT_NEAR(e.k_v_lin_m3_per_s_Pa, x.k_v, 1e-6 * x.k_v);
  EXPECT_NEAR(e.flow_gain_lpm_per_bar, x.k_v / units::kM3sPerLpm * 1e5, 1e-6 * 1e6 * x.k_v);
  EXPECT_NEAR(e.rated_flow_lpm_at_5bar, x.rated / units::kM3sPerLpm,
              1e-6 * x.rated / units::kM3sPerLpm);
  EXPECT_NEAR(e.t_at_max_s, x.t, 1e-9);  // the end of the ramp, where the spring holds least
  // Order of magnitude as printed: about 1 (L/min)/bar at p_D ~ 1.8 bar with this chamber.
  EXPECT_GT(e.flow_gain_lpm_per_bar, 0.5);
  EXPECT_LT(e.flow_gain_lpm_per_bar, 2.0);
  // The trace: a ramp, and no flow needed once the stator has arrived.
  const FlowGainTrace& t = e.trace;
  EXPECT_NEAR(t.beta_rad.back(), fx::beta_ss(10), 1e-12);
  EXPECT_NEAR(t.beta_dot_rad_s[50], (fx::beta_ss(10) - fx::beta_ss(6)) / fx::kRise, 1e-6);
  EXPECT_EQ(t.direction.back(), 0);
  EXPECT_EQ(t.k_v_m3_per_s_Pa.back(), 0.0);
  // Report: governing x margin.
  EXPECT_TRUE(r.rate_feasible);
  EXPECT_EQ(r.governing, 0u);
  EXPECT_NEAR(r.flow_gain_lpm_per_bar, 1.25 * e.flow_gain_lpm_per_bar, 1e-12);
  EXPECT_NEAR(r.rated_flow_lpm_at_5bar, 1.25 * e.rated_flow_lpm_at_5bar, 1e-12);
}

TEST(FlowGain, FillingRampMatchesTheClosedForm) {
  const double m1 = 3.0;
  const DutySystem s = fx::system(m1);
  const FlowGainReport r = flow_gain_requirement(s, fx::cycle(10, 6), {});
  const EventFlowGain& e = r.events.at(0);
  EXPECT_TRUE(e.rate_feasible);
  EXPECT_EQ(e.direction, +1);  // beta falls: D fills from A, dp = p_A - p_D*
  const Expected x = closed_form(s, m1, 10, 6);
  EXPECT_NEAR(e.k_v_lin_m3_per_s_Pa, x.k_v, 1e-6 * x.k_v);
  EXPECT_NEAR(e.rated_flow_lpm_at_5bar, x.rated / units::kM3sPerLpm,
              1e-6 * x.rated / units::kM3sPerLpm);
  EXPECT_NEAR(e.t_at_max_s, x.t, 1e-9);
}

TEST(FlowGain, RateLimitFollowsTheTarget) {
  // Half the rise time: twice the rate, twice the flow, a lower p_D* (C_S beta').
  const double m1 = 3.0;
  const DutySystem s = fx::system(m1);
  DutyCycle c = fx::cycle(6, 10);
  c.events[0].targets.rise_time_s = 0.05;
  const EventFlowGain e = flow_gain_requirement(s, c, {}).events.at(0);
  const double r = (fx::beta_ss(10) - fx::beta_ss(6)) / 0.05;
  EXPECT_NEAR(e.trace.beta_dot_rad_s[20], r, 1e-6);
  EXPECT_NEAR(e.t_at_max_s, fx::kStepAt + 0.049, 1e-9);
  const double pd = fx::p_d_star(s, m1, fx::beta_ss(10) - r * kDt, r);
  EXPECT_NEAR(e.k_v_lin_m3_per_s_Pa, 1e-4 * r / pd, 1e-6 * 1e-4 * r / pd);
  // Without a target the default 0.1 s applies.
  c.events[0].targets.rise_time_s.reset();
  FlowGainOptions o;
  o.default_rise_time_s = 0.2;
  EXPECT_DOUBLE_EQ(flow_gain_requirement(s, c, o).events[0].rise_time_s, 0.2);
}

TEST(FlowGain, VanishingDropIsRateInfeasibleNotDivided) {
  // M_1 = -19 N m: the stator is held by p_D* of only ~0.4-0.7 bar, and moving at the target
  // rate takes C_S beta' = 2.1 N m more than that: p_D* would have to fall below tank.
  const double m1 = -19.0;
  const DutySystem s = fx::system(m1);
  // Up at 1 s (draining, infeasible), back down at 2 s (filling, feasible).
  DutyCycle c = fx::cycle(6, 10);
  c.t = {0.0, 1.0, 2.0, 3.0};
  for (int k = 0; k < kColumnCount; ++k) {
    auto& v = c.values[k];
    if (!v.empty()) v.push_back(v.back());
  }
  c.values[static_cast<int>(Column::kPRef)] = {6e5, 10e5, 6e5, 6e5};
  CycleEvent down = c.events[0];
  down.t_start_s = 2.0, down.t_end_s = 2.5, down.direction = Direction::kDown;
  c.events.push_back(down);
  const FlowGainReport r = flow_gain_requirement(s, c, {});
  ASSERT_EQ(r.events.size(), 2u);
  const EventFlowGain& up = r.events[0];
  EXPECT_FALSE(up.rate_feasible);
  EXPECT_GT(up.infeasible_at_s, 1.0);
  EXPECT_LE(up.infeasible_at_s, 1.1);
  // Where p_D* first reaches tank, closed form: the first interior sample with p_D* <= 1 kPa.
  const double rate = (fx::beta_ss(10) - fx::beta_ss(6)) / fx::kRise;
  double t_expected = NAN;
  for (int i = 1; i < 100 && std::isnan(t_expected); ++i)
    if (fx::p_d_star(s, m1, fx::beta_ss(6) + rate * i * kDt, rate) <= 1e3)
      t_expected = 1.0 + i * kDt;
  EXPECT_NEAR(up.infeasible_at_s, t_expected, 1e-9);
  EXPECT_TRUE(std::isfinite(up.flow_gain_lpm_per_bar));
  bool nan_seen = false;
  for (double k : up.trace.k_v_m3_per_s_Pa) nan_seen = nan_seen || std::isnan(k);
  EXPECT_TRUE(nan_seen);
  EXPECT_TRUE(r.events[1].rate_feasible);
  EXPECT_EQ(r.events[1].direction, +1);
  EXPECT_FALSE(r.rate_feasible);
  EXPECT_EQ(r.first_infeasible, 0u);
  EXPECT_EQ(r.governing, 1u);  // the figures are the feasible event's
  EXPECT_DOUBLE_EQ(r.rated_flow_lpm_at_5bar, r.events[1].rated_flow_lpm_at_5bar);
}

TEST(FlowGain, GroovedPivotAddsTheLeakage) {
  const double m1 = 3.0;
  DutySystem s = fx::system(m1);
  const EventFlowGain solid = flow_gain_requirement(s, fx::cycle(6, 10), {}).events.at(0);
  s.plant.pivot = PivotLeakage::kGrooved;
  const EventFlowGain grooved = flow_gain_requirement(s, fx::cycle(6, 10), {}).events.at(0);
  // Draining: the leakage out of D helps, so less valve flow is needed; after the ramp the
  // valve must now fill D to hold the stator against the leakage.
  EXPECT_LT(grooved.k_v_lin_m3_per_s_Pa, solid.k_v_lin_m3_per_s_Pa);
  EXPECT_EQ(grooved.trace.direction.back(), +1);
  engine::Case cs;
  cs.pump = s.pump;
  cs.op.temperature_C = 50;  // the cycle's
  cs.op.air_fraction = 0.03;
  const double mu = engine::case_fluid(cs).mu;
  const double pd = grooved.trace.p_d_Pa.back();
  EXPECT_NEAR(grooved.trace.q_m3_s.back(), s.pump->adjustment.leakage.pivot_flow(pd, mu), 1e-15);
  EXPECT_GT(grooved.trace.q_m3_s.back(), 1e-6);  // the 6.14 leakage is of order 1 L/min
}

TEST(FlowGain, ModelPredictedBetaOnTheShippedSizingEvent) {
  const std::string dir = std::string(VDVP_SOURCE_DIR) + "/studies/";
  const DutySystem s = load_duty_system(dir + "control/baseline.json");
  CycleReadOptions ro;
  ro.range = range_from_surrogates(*s.surrogates, s.surrogate_source);
  DutyCycle c = read_duty_cycle(dir + "cycles/transmission.csv", ro);
  std::vector<CycleEvent> keep;
  for (const CycleEvent& e : c.events)
    if (e.label.rfind("sizing event", 0) == 0) keep.push_back(e);
  ASSERT_EQ(keep.size(), 1u);
  c.events = keep;
  FlowGainOptions o;
  o.desired = DesiredBeta::kModel;
  const FlowGainReport r = flow_gain_requirement(s, c, o);
  const EventFlowGain& e = r.events.at(0);
  // The baseline's stator rises by about 30 % (README, calibration (a)) and drains D to do it.
  const std::vector<double>& b = e.trace.beta_rad;
  EXPECT_GT(b.back() / b.front(), 1.2);
  // 8.3 plus the grooved pivot's leakage (baseline.json) at every sample: Q_D - dV_D/dbeta
  // beta' is the 6.14 flow at p_D*. After the rise the leakage must be made up by filling D,
  // and that governs this event's maximum (the rise itself drains only a little more than
  // the leakage carries away: README, calibration (a)).
  engine::Case cs;
  cs.pump = s.pump;
  cs.op.temperature_C = c.meta.temperature_C;
  cs.op.air_fraction = c.meta.air_fraction;
  const double mu = engine::case_fluid(cs).mu;
  for (std::size_t i = 0; i < e.trace.t_s.size(); i += 50)
    EXPECT_NEAR(e.trace.q_m3_s[i] - s.pump->adjustment.dVD_dbeta * e.trace.beta_dot_rad_s[i],
                s.pump->adjustment.leakage.pivot_flow(e.trace.p_d_Pa[i], mu), 1e-12);
  EXPECT_EQ(e.direction, +1);
  EXPECT_TRUE(e.rate_feasible);
  EXPECT_GT(e.flow_gain_lpm_per_bar, 0.05);
  EXPECT_LT(e.flow_gain_lpm_per_bar, 5.0);
  EXPECT_EQ(r.desired, DesiredBeta::kModel);
}

TEST(FlowGain, BadInput) {
  const DutySystem s = fx::system(3.0);
  const std::string e1 =
      test_support::error_of([&] { flow_gain_requirement(s, fx::cycle(6, 10, false), {}); });
  EXPECT_NE(e1.find("events"), std::string::npos) << e1;
  EXPECT_NE(e1.find("constructed"), std::string::npos) << e1;
  FlowGainOptions o;
  o.margin = 0.5;
  EXPECT_THROW(flow_gain_requirement(s, fx::cycle(6, 10), o), InputError);
  DutySystem none = s;
  none.surrogates.reset();
  EXPECT_THROW(flow_gain_requirement(none, fx::cycle(6, 10), {}), InputError);
}

}  // namespace
}  // namespace vdvp::control

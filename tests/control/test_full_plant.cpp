// The full model as a duty-cycle plant (control/full_plant.hpp): speed and load from the cycle,
// the valve's flow into the control chamber, against the constant-speed full model.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "common/units.hpp"
#include "control/full_plant.hpp"
#include "engine/full_model.hpp"
#include "engine/io/case_io.hpp"
#include "engine/pump_components.hpp"
#include "engine/simulate.hpp"
#include "engine/transient.hpp"
#include "full_plant_setup.hpp"
#include "tests/engine/fixtures.hpp"

namespace vdvp::control {
namespace {

using engine::Case;
using engine::System;
using engine::SystemBuilder;
using engine::TableSource;
using engine::TimeTable;
using engine::TransientOptions;
using engine::TransientResult;
using test_support::constant_table;

constexpr double kBarPerLpm2 = 1e5 / (1.0 / 60000 * 1.0 / 60000);  // Pa/(m^3/s)^2 per bar/(L/min)^2
constexpr double kBarPerLpm = 1e5 / (1.0 / 60000);                 // Pa/(m^3/s) per bar/(L/min)

// The Table 2 pump with a free stator at `fraction` of full displacement, p_D0 [bar], the load
// p = a Q^2 + b Q (bar, L/min) as the case's impedance (for the constant-speed model) and a
// control flow q_d [L/min] from t = 0.
Case plant_case(double fraction, double p_d0_bar, double a, double b, double q_d_lpm,
                const nlohmann::json& outlet = {}) {
  nlohmann::json j = engine::testing::table2_json();
  j["operating_point"]["displacement_fraction"] = fraction;
  j["model"]["stator"] = {
      {"mode", "free"}, {"Q_D_lpm", {{0.0, q_d_lpm}, {1.0, q_d_lpm}}}, {"p_D0_bar", p_d0_bar}};
  j["model"]["outlet"] =
      outlet.is_null()
          ? nlohmann::json{{"type", "impedance"}, {"a_bar_per_lpm2", a}, {"b_bar_per_lpm", b}}
          : outlet;
  return engine::parse_case(j, "plant test", VDVP_SOURCE_DIR);
}

struct Plant {
  std::unique_ptr<System> sys;
  PlantSignals s;
};

// The plant with its cycle inputs from tables: speed [rad/s], a, b [SI], and q_d [m^3/s].
Plant make_plant(const Case& c, TimeTable omega, double a_si, double b_si, TimeTable q_d,
                 std::optional<PivotLeakage> pivot = std::nullopt) {
  SystemBuilder b("plant test");
  b.add(std::make_unique<TableSource>("speed", "omega", "rad/s", std::move(omega)));
  b.add(std::make_unique<TableSource>("load_a", "v", "Pa/(m^3/s)^2", constant_table(a_si)));
  b.add(std::make_unique<TableSource>("load_b", "v", "Pa/(m^3/s)", constant_table(b_si)));
  b.add(std::make_unique<TableSource>("valve", "q_d", "m^3/s", std::move(q_d)));
  Plant p;
  p.s = add_full_plant(b, c, engine::build_geometry_tables(c),
                       engine::build_area_table(*c.pump, c.run.tables),
                       {"speed.omega", "load_a.v", "load_b.v", ""}, pivot);
  b.connect("valve.q_d", p.s.q_d_input);
  p.sys = b.build();
  return p;
}

TransientResult run(System& s, double t_end, double dt, const std::vector<std::string>& sig,
                    double max_step) {
  TransientOptions o;
  o.t_end = t_end;
  o.dt_out = dt;
  o.outputs = sig;
  o.ode.rtol = 1e-5;
  o.ode.max_step = max_step;
  return run_transient(s, o);
}

// Trapezoid mean of samples [first, last] of a recorded signal.
double mean(const std::vector<double>& v, size_t first, size_t last) {
  double m = 0;
  for (size_t i = first; i < last; ++i) m += 0.5 * (v[i] + v[i + 1]);
  return m / static_cast<double>(last - first);
}

TEST(FullPlant, AtConstantSpeedTheMeanFlowIsTheConstantSpeedModels) {
  const Case c = plant_case(0.6, 3.0, 2e-3, 0.05, 0.5);
  const double T = 2 * units::kPi / c.op.omega;
  Plant p = make_plant(c, constant_table(c.op.omega), c.outlet.a, c.outlet.b, c.stator.drive);
  engine::FullPumpModel fixed(c, engine::build_geometry_tables(c),
                              engine::build_area_table(*c.pump, c.run.tables));
  const std::vector<std::string> sig = {"outlet.q_a", "stator.beta", "chambers.p_d_gauge"};
  const auto a = run(fixed.system(), 3 * T, T / 720, sig, T / 180);
  const auto b = run(*p.sys, 3 * T, T / 720, sig, T / 180);
  ASSERT_EQ(a.t.size(), b.t.size());
  const size_t n = a.t.size();
  const double qa = mean(a.values[0], n - 721, n - 1), qb = mean(b.values[0], n - 721, n - 1);
  // rtol 1e-5; measured 3e-6 (Q_A), 1e-6 (beta), 8e-5 (p_D).
  EXPECT_NEAR(qb, qa, 1e-4 * qa);
  EXPECT_NEAR(b.values[1].back(), a.values[1].back(), 1e-4 * std::abs(a.values[1].front()));
  EXPECT_NEAR(b.values[2].back(), a.values[2].back(), 3e-4 * std::abs(a.values[2].back()) + 1.0);
  EXPECT_EQ(p.s.q_a, "outlet.q_a");
}

TEST(FullPlant, UnderASpeedRampTheDeliveredFlowFollowsTheSpeed) {
  // The stator on its stop (spring, no control flow, p_D drained): a fixed beta. 1000 rpm, a
  // ramp to 2000 rpm in 50 ms, then held; the mean flow over a revolution scales with n.
  const double a = 1e-3, b = 0.05;
  const Case c = plant_case(1.0, 0.0, a, b, 0.0);
  const double w0 = units::rpm_to_rad_per_s(1000), w1 = units::rpm_to_rad_per_s(2000);
  const double T0 = 2 * units::kPi / w0, T1 = 2 * units::kPi / w1;
  const double t0 = 3 * T0, t1 = t0 + 0.05, t_end = t1 + 4 * T1;
  Plant p = make_plant(c, {{0.0, t0, t1, 10.0}, {w0, w0, w1, w1}}, a * kBarPerLpm2, b * kBarPerLpm,
                       constant_table(0.0));
  const double dt = T1 / 720;
  const auto r = run(*p.sys, t_end, dt, {p.s.q_a, p.s.beta, p.s.p_d_gauge}, T1 / 180);
  const size_t n = r.t.size(), i0 = static_cast<size_t>(std::floor(t0 / dt));
  const double q_slow = mean(r.values[0], i0 - 1440, i0),
               q_fast = mean(r.values[0], n - 721, n - 1);
  // After the ramp: the constant-speed model's flow at 2000 rpm with the same load (measured
  // 3e-6); against 1000 rpm nearly twice (2.4 % short: the higher load pressure and speed).
  Case c1 = c;
  c1.op.speed_rpm = 2000;
  c1.op.omega = w1;
  engine::FullPumpModel fixed(c1, engine::build_geometry_tables(c1),
                              engine::build_area_table(*c1.pump, c1.run.tables));
  const auto f = run(fixed.system(), 4 * T1, dt, {"outlet.q_a"}, T1 / 180);
  const size_t nf = f.t.size();
  EXPECT_NEAR(q_fast, mean(f.values[0], nf - 721, nf - 1), 1e-4 * q_fast);
  EXPECT_NEAR(q_fast / q_slow, 2.0, 0.05 * 2.0);
  for (size_t i = 0; i < n; ++i) {
    ASSERT_NEAR(r.values[1][i], c.pump->geometry.beta_max, 0.02 * units::kRadPerDeg) << r.t[i];
    ASSERT_LT(r.values[2][i], 0.5e5) << r.t[i];  // p_D stays drained
  }
  // The flow follows within the ramp too: at its middle, between the two plateaus' flows.
  const size_t im = static_cast<size_t>(std::floor((t0 + 0.025) / dt));
  const double q_mid = mean(r.values[0], im - 360, im + 360);
  EXPECT_GT(q_mid, 1.3 * q_slow);
  EXPECT_LT(q_mid, 1.7 * q_slow);
}

TEST(FullPlant, ControlFlowIntoTheChamberDecreasesBetaAndOutOfItIncreasesIt) {
  // From the same start (60 % displacement, 8 bar in D), a step of the flow into D at 10 ms to
  // +1.5, 0 or -1.5 L/min: 70 ms later beta is ordered the other way round (tau_RC < 0, 6.1).
  const double a = 2e-3, b = 0.05;
  const Case c = plant_case(0.6, 8.0, a, b, 0.0);
  const double t_end = 0.08;
  std::vector<double> beta_end, pd_end;
  for (double q_lpm : {1.5, 0.0, -1.5}) {
    const double q = units::lpm_to_m3_per_s(q_lpm);
    Plant p = make_plant(c, constant_table(c.op.omega), a * kBarPerLpm2, b * kBarPerLpm,
                         {{0.0, 0.01, 0.0101, 1.0}, {0.0, 0.0, q, q}});
    const auto r = run(*p.sys, t_end, 1e-3, {p.s.beta, p.s.p_d_gauge}, 1e-4);
    beta_end.push_back(r.values[0].back());
    pd_end.push_back(r.values[1].back());
  }
  EXPECT_LT(beta_end[0], beta_end[1] - 0.2 * units::kRadPerDeg);  // in: p_D up, beta down
  EXPECT_GT(beta_end[2], beta_end[1] + 0.2 * units::kRadPerDeg);  // out: p_D down, beta up
  EXPECT_GT(pd_end[0], pd_end[1]);
  EXPECT_GT(pd_end[1], pd_end[2]);
}

TEST(FullPlant, TheCycleLoadHoldsItsPressureFlowLaw) {
  const double a = 2e-3, b = 0.08, a_si = a * kBarPerLpm2, b_si = b * kBarPerLpm;
  // Directly behind the load orifice: p_A = a Q|Q| + b Q at every instant.
  {
    const Case c = plant_case(1.0, 0.0, 0.0, 0.01, 0.0);  // the case's own load is not used
    Plant p = make_plant(c, constant_table(c.op.omega), a_si, b_si, constant_table(0.0));
    const double T = 2 * units::kPi / c.op.omega;
    const auto r = run(*p.sys, 2 * T, T / 90, {p.s.q_a, p.s.p_a_gauge}, T / 180);
    for (size_t i = 0; i < r.t.size(); ++i) {
      const double q = r.values[0][i];
      EXPECT_NEAR(r.values[1][i], a_si * q * std::abs(q) + b_si * q, 1e-9 * r.values[1][i] + 1e-6);
    }
  }
  // Behind a line with a relief valve (closed here): at steady state the means satisfy it.
  {
    const nlohmann::json line = {
        {"type", "line"},
        {"volume_cc", 100},
        {"relief", {{"crack_bar", 40}, {"full_flow_bar", 45}, {"full_flow_lpm", 60}}},
        {"load", {{"type", "fixed_pressure"}}}};
    const Case c = plant_case(1.0, 0.0, 0.0, 0.0, 0.0, line);
    Plant p = make_plant(c, constant_table(c.op.omega), a_si, b_si, constant_table(0.0));
    const double T = 2 * units::kPi / c.op.omega;
    const auto r =
        run(*p.sys, 12 * T, T / 720, {p.s.q_a, p.s.p_a_gauge, "outlet.q_relief"}, T / 180);
    const size_t n = r.t.size();
    const double q = mean(r.values[0], n - 721, n - 1), pa = mean(r.values[1], n - 721, n - 1);
    EXPECT_GT(pa, 1e5);
    EXPECT_NEAR(pa, a_si * q * q + b_si * q, 1e-3 * pa);  // measured 6e-5 (ripple)
    EXPECT_EQ(r.values[2].back(), 0.0);
  }
}

TEST(FullPlant, ReportsTheControlChamberAndTheInternalMoment) {
  const Case c = plant_case(0.6, 5.0, 2e-3, 0.05, 0.0);
  Plant p = make_plant(c, constant_table(c.op.omega), 2e-3 * kBarPerLpm2, 0.05 * kBarPerLpm,
                       constant_table(0.0));
  std::vector<double> y(p.sys->size());
  p.sys->initial_state(y.data());
  ASSERT_TRUE(p.sys->observe(0.0, y.data()));
  const engine::AdjustmentSystem& adj = c.pump->adjustment;
  const engine::CaseFluid f = engine::case_fluid(c);
  const double pd = p.sys->value(p.sys->signal(p.s.p_d_gauge));
  EXPECT_NEAR(pd, 5e5, 1e-6);
  EXPECT_EQ(p.sys->value(p.sys->signal(p.s.k_mix_d)), f.k_mix(pd + engine::kAtmosphere));
  EXPECT_DOUBLE_EQ(p.sys->value(p.sys->signal(p.s.v_d)), adj.V_D0 + adj.dVD_dbeta * c.op.beta);
  // M_1 = M_DC + M_vo (3.82), engine sign.
  const double m1 = p.sys->value(p.sys->signal(p.s.m1_star));
  const double m_dc = p.sys->value(p.sys->signal("dc.m_dc"));
  const double m_vo = p.sys->value(p.sys->signal("stator.m_vo"));
  EXPECT_DOUBLE_EQ(m1, m_dc + m_vo);
  for (const std::string& s : {p.s.beta, p.s.beta_dot, p.s.p_a_gauge, p.s.q_a})
    EXPECT_TRUE(p.sys->has_signal(s)) << s;
}

// The system's pivot overrides the pump file's leakage model: the solid pin has no Q_SE,D (Ch. 8,
// L1664), the grooved one the 6.14 flow the pump file gives (its default, kept without a pivot).
TEST(FullPlant, ThePivotOptionSetsTheControlChamberLeakage) {
  const Case c = plant_case(0.6, 5.0, 2e-3, 0.05, 0.0);
  ASSERT_TRUE(c.pump->adjustment.leakage.pivot_enabled);
  std::vector<double> q;
  for (std::optional<PivotLeakage> pivot :
       {std::optional<PivotLeakage>(), std::optional(PivotLeakage::kGrooved),
        std::optional(PivotLeakage::kSolid)}) {
    Plant p = make_plant(c, constant_table(c.op.omega), 2e-3 * kBarPerLpm2, 0.05 * kBarPerLpm,
                         constant_table(0.0), pivot);
    std::vector<double> y(p.sys->size());
    p.sys->initial_state(y.data());
    ASSERT_TRUE(p.sys->observe(0.0, y.data()));
    q.push_back(p.sys->value(p.sys->signal("chambers.q_se")));
  }
  const engine::CaseFluid f = engine::case_fluid(c);
  EXPECT_GT(q[0], units::lpm_to_m3_per_s(0.1));  // 5 bar in D against the spring chamber
  EXPECT_NEAR(q[0], c.pump->adjustment.leakage.pivot_flow(5e5, f.mu), 0.01 * q[0]);  // p_SC at tank
  EXPECT_EQ(q[1], q[0]);
  EXPECT_EQ(q[2], 0.0);
  EXPECT_TRUE(c.pump->adjustment.leakage.pivot_enabled);  // the case's pump is not changed
}

// System Jacobian against central differences of the right-hand side at reached states.
TEST(FullPlant, JacobianMatchesFiniteDifferences) {
  const nlohmann::json line = {
      {"type", "line"},
      {"volume_cc", 50},
      {"relief", {{"crack_bar", 8}, {"full_flow_bar", 12}, {"full_flow_lpm", 60}}},
      {"load", {{"type", "fixed_pressure"}}}};
  const Case c = plant_case(0.7, 4.0, 0.0, 0.0, 0.0, line);
  const double w0 = units::rpm_to_rad_per_s(3000);
  Plant p = make_plant(c, {{0.0, 1.0}, {w0, w0 + 500}}, 2e-3 * kBarPerLpm2, 0.05 * kBarPerLpm,
                       constant_table(units::lpm_to_m3_per_s(0.4)));
  const double T = 2 * units::kPi / w0;
  test_support::check_jacobian(*p.sys, {0.41 * T, 1.7 * T, 3.3 * T});
}

}  // namespace
}  // namespace vdvp::control

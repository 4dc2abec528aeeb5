// The outlet line with a relief valve (engine/line_load.hpp): a new component in front of
// today's loads, added without touching the chamber or stator components.
#include <gtest/gtest.h>

#include <cmath>

#include "common/units.hpp"
#include "engine/full_model.hpp"
#include "engine/io/case_io.hpp"
#include "engine/line_load.hpp"
#include "engine/simulate.hpp"
#include "engine/transient.hpp"
#include "tests/engine/fixtures.hpp"
#include "tests/support.hpp"

namespace vdvp::engine {
namespace {

using testing::table2_json;

nlohmann::json impedance() {
  return {{"type", "impedance"}, {"a_bar_per_lpm2", 2e-3}, {"b_bar_per_lpm", 0.05}};
}

Case with_outlet(const nlohmann::json& outlet) {
  nlohmann::json j = table2_json();
  j["model"]["outlet"] = outlet;
  return parse_case(j, "line test", VDVP_SOURCE_DIR);
}

// The last revolution's mean of each recorded signal from a transient run of `revs` revolutions.
std::vector<double> last_rev_means(const Case& c, int revs, const std::vector<std::string>& sig) {
  FullPumpModel m(c, build_geometry_tables(c), build_area_table(*c.pump, c.run.tables));
  TransientOptions o;
  const double T = 2 * units::kPi / c.op.omega;
  o.t_end = revs * T;
  o.dt_out = T / 720;
  o.outputs = sig;
  o.ode.rtol = c.solver.rtol;
  o.ode.max_step = c.solver.max_step_deg / 360 * T;
  const TransientResult r = run_transient(m.system(), o);
  std::vector<double> mean(sig.size(), 0.0);
  const size_t n = r.t.size(), first = n - 721;
  for (size_t k = 0; k < sig.size(); ++k) {
    for (size_t i = first; i + 1 < n; ++i)  // trapezoid over exactly one revolution
      mean[k] += 0.5 * (r.values[k][i] + r.values[k][i + 1]) / 720;
  }
  return mean;
}

TEST(LineLoad, BehindAFixedPressureLoadBelowCrackingResultsEqualTodays) {
  const SimulationResult plain = simulate(with_outlet({{"type", "fixed_pressure"}}));
  const Case lc =
      with_outlet({{"type", "line"},
                   {"volume_cc", 200},
                   {"relief", {{"crack_bar", 12}, {"full_flow_bar", 15}, {"full_flow_lpm", 40}}},
                   {"load", {{"type", "fixed_pressure"}}}});
  const SimulationResult line = simulate(lc);
  const auto a = plain.scalars(lc), b = line.scalars(lc);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].first == "wall_time_s") continue;
    EXPECT_EQ(a[i].second, b[i].second) << a[i].first;
  }
}

TEST(LineLoad, SmallLineInFrontOfAnImpedanceConvergesToTheDirectLoad) {
  const SimulationResult plain = simulate(with_outlet(impedance()));
  double previous = 1e9;
  for (double v_cc : {20.0, 2.0, 0.2}) {
    const SimulationResult line =
        simulate(with_outlet({{"type", "line"}, {"volume_cc", v_cc}, {"load", impedance()}}));
    const double dq = std::abs(line.q_a.mean / plain.q_a.mean - 1);
    const double dp = std::abs((line.p_a_mean - plain.p_a_mean) / (plain.p_a_mean - kAtmosphere));
    EXPECT_LT(dq, 2e-3) << v_cc << " cc";
    EXPECT_LT(dp, 2e-2) << v_cc << " cc";
    EXPECT_LE(dp, previous * 1.05) << v_cc << " cc: no convergence as the line shrinks";
    previous = dp;
  }
}

TEST(LineLoad, AboveCrackingTheReliefHoldsThePressureAndTheFlowsBalance) {
  // A stiff load: about 28 bar at the Table 2 flow without relief.
  const nlohmann::json stiff = {
      {"type", "impedance"}, {"a_bar_per_lpm2", 0.02}, {"b_bar_per_lpm", 0.05}};
  const ReliefValve v{units::bar_to_pa(10), units::bar_to_pa(14), units::lpm_to_m3_per_s(60), 0};
  const Case none = with_outlet({{"type", "line"}, {"volume_cc", 50}, {"load", stiff}});
  const Case relief =
      with_outlet({{"type", "line"},
                   {"volume_cc", 50},
                   {"relief", {{"crack_bar", 10}, {"full_flow_bar", 14}, {"full_flow_lpm", 60}}},
                   {"load", stiff}});
  const std::vector<std::string> sig = {"outlet.q_a", "outlet.p_a", "outlet.q_relief",
                                        "outlet.q_load"};
  const auto m0 = last_rev_means(none, 6, sig);
  const auto m1 = last_rev_means(relief, 6, sig);
  const double p0 = units::pa_to_bar(m0[1] - kAtmosphere),
               p1 = units::pa_to_bar(m1[1] - kAtmosphere);
  EXPECT_GT(p0, 20.0);            // the load alone would push it well past cracking
  EXPECT_GT(p1, 10.0);            // the relief holds it on its characteristic:
  EXPECT_LT(p1, 14.0);            // open, not beyond full flow
  EXPECT_GT(m1[2], 0.1 * m1[0]);  // a real share of the flow goes over the relief
  EXPECT_NEAR(m0[2], 0.0, 1e-12);
  // Volume conservation over a steady revolution: what enters the line leaves it.
  EXPECT_NEAR(m1[0], m1[2] + m1[3], 2e-3 * m1[0]);
  EXPECT_NEAR(m0[0], m0[3], 2e-3 * m0[0]);
  // The relief flow is the characteristic at the line pressure, sample by sample.
  FullPumpModel m(relief, build_geometry_tables(relief),
                  build_area_table(*relief.pump, relief.run.tables));
  TransientOptions o;
  const double T = 2 * units::kPi / relief.op.omega;
  o.t_end = 3 * T;
  o.dt_out = T / 90;
  o.outputs = {"outlet.p_a", "outlet.q_relief", "outlet.q_load"};
  const TransientResult r = run_transient(m.system(), o);
  for (size_t i = 0; i < r.t.size(); ++i) {
    const double p = r.values[0][i];
    EXPECT_DOUBLE_EQ(r.values[1][i],
                     relief_flow(v, relief_opening(v, p), p, relief.pump->lines.p_tank));
  }
  // The corners of the characteristic are located as events.
  bool cracked = false;
  for (const auto& e : r.events) cracked = cracked || e.name == "outlet.relief_cracks";
  EXPECT_TRUE(cracked);
}

TEST(LineLoad, ReliefOpeningAndFlowFollowTheirDefinition) {
  const ReliefValve v{units::bar_to_pa(10), units::bar_to_pa(14), units::lpm_to_m3_per_s(60), 0};
  const double pt = kAtmosphere;
  EXPECT_EQ(relief_opening(v, kAtmosphere + units::bar_to_pa(9.9)), 0.0);
  EXPECT_DOUBLE_EQ(relief_opening(v, kAtmosphere + units::bar_to_pa(12)), 0.5);
  EXPECT_EQ(relief_opening(v, kAtmosphere + units::bar_to_pa(20)), 1.0);
  EXPECT_DOUBLE_EQ(relief_flow(v, 1.0, kAtmosphere + v.p_full, pt), v.q_full);
  EXPECT_EQ(relief_flow(v, 0.0, kAtmosphere + units::bar_to_pa(30), pt), 0.0);
}

TEST(LineLoad, LoadCoefficientsFromInputsGiveTheConfiguredImpedancesFlows) {
  // The same line and relief valve with the impedance's a, b from the case or from the inputs
  // (a duty cycle's load): the same outputs and derivatives, and the load law holds.
  const nlohmann::json line = {
      {"type", "line"},
      {"volume_cc", 50},
      {"relief", {{"crack_bar", 10}, {"full_flow_bar", 14}, {"full_flow_lpm", 60}}},
      {"load", impedance()}};
  const Case c = with_outlet(line);
  const CaseFluid f = case_fluid(c);
  const LineLoad fixed("outlet", c, f);
  Case other = c;  // the inputs replace whatever load the case names behind the line
  other.outlet.load_kind = OutletModel::Kind::kFixedPressure;
  const LineLoad in("outlet", other, f, LoadCoefficients::kInputs);
  ASSERT_EQ(in.num_states(), fixed.num_states());
  ASSERT_EQ(in.input_index("load_a"), 1);
  ASSERT_EQ(in.input_index("load_b"), 2);
  for (double pg : {3e5, 11e5, 20e5}) {
    const double x[1] = {kAtmosphere + pg};
    const double u0[1] = {kAtmosphere + pg + 2e5}, u1[3] = {u0[0], c.outlet.a, c.outlet.b};
    double y0[6], y1[6], f0[1], f1[1];
    ASSERT_TRUE(fixed.evaluate_outputs({0.0, x, u0}, nullptr, y0));
    ASSERT_TRUE(in.evaluate_outputs({0.0, x, u1}, nullptr, y1));
    ASSERT_TRUE(fixed.derivatives({0.0, x, u0}, nullptr, f0));
    ASSERT_TRUE(in.derivatives({0.0, x, u1}, nullptr, f1));
    for (int i = 0; i < 6; ++i) EXPECT_EQ(y1[i], y0[i]) << i;
    EXPECT_EQ(f1[0], f0[0]);
    const double q = y1[LineLoad::kQload];
    EXPECT_NEAR(y1[LineLoad::kPaGauge], c.outlet.a * q * q + c.outlet.b * q, 1e-9 * pg);
  }
}

TEST(LineLoad, BadReliefInputNamesTheKey) {
  auto err = [](const nlohmann::json& relief) {
    return test_support::error_of([&] {
      with_outlet({{"type", "line"}, {"volume_cc", 5}, {"relief", relief}, {"load", impedance()}});
    });
  };
  std::string m = err({{"crack_bar", 12}, {"full_flow_bar", 10}, {"full_flow_lpm", 40}});
  EXPECT_NE(m.find("relief.full_flow_bar"), std::string::npos) << m;
  m = err({{"crack_bar", 12}, {"full_flow_bar", 15}});
  EXPECT_NE(m.find("full_flow_lpm"), std::string::npos) << m;
  m = err({{"crack_bar", 12}, {"full_flow_bar", 15}, {"full_flow_lpm", 40}, {"lag_ms", 2}});
  EXPECT_NE(m.find("lag_ms"), std::string::npos) << m;
  EXPECT_NE(m.find("lag_s"), std::string::npos) << m;
  m = test_support::error_of([&] {
    with_outlet({{"type", "line"}, {"volume_cc", 5}, {"load", {{"type", "line"}}}});
  });
  EXPECT_NE(m.find("load.type"), std::string::npos) << m;
}

}  // namespace
}  // namespace vdvp::engine

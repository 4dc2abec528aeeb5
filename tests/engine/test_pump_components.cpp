// The pump's components (engine/pump_components.hpp) in their options: the chambers turning at a
// speed given as an input (shaft angle a state), the outlet whose load coefficients are inputs,
// the control chamber's K_mix and V_D outputs.
#include <gtest/gtest.h>

#include <cmath>

#include "common/units.hpp"
#include "engine/full_model.hpp"
#include "engine/io/case_io.hpp"
#include "engine/pump_components.hpp"
#include "engine/simulate.hpp"
#include "engine/transient.hpp"
#include "full_plant_setup.hpp"
#include "tests/engine/fixtures.hpp"

namespace vdvp::engine {
namespace {

using test_support::check_jacobian;
using test_support::constant_table;
using testing::table2_json;

Case table2() { return parse_case(table2_json(), "test", VDVP_SOURCE_DIR); }

// A speed that is a state (omega' = alpha), so the chambers' omega input depends on a state and
// the composer must differentiate the chambers in it.
class SpeedState final : public Component {
 public:
  SpeedState(double omega0, double alpha) : Component("shaft"), omega0_(omega0), alpha_(alpha) {
    add_state({"omega", "rad/s", 1e-6, 0, 1e4, 100.0});
  }
  void initial_state(double* x) const override { x[0] = omega0_; }
  bool evaluate_outputs(const Context&, Scratch*, double*) const override { return true; }
  bool derivatives(const Context&, Scratch*, double* xdot) const override {
    xdot[0] = alpha_;
    return true;
  }

 private:
  double omega0_, alpha_;
};

// The full model's components at the case's settings with the chambers' speed from a table.
std::unique_ptr<System> speed_driven(const Case& c, TimeTable omega) {
  SystemBuilder b("speed test");
  add_pump(b, c, case_fluid(c), build_geometry_tables(c), build_area_table(*c.pump, c.run.tables),
           {c.stator.kind, ShaftSpeed::kInput, LoadCoefficients::kCase});
  b.add(std::make_unique<TableSource>("speed", "omega", "rad/s", std::move(omega)));
  b.connect("speed.omega", "dc.omega");
  return b.build();
}

// Mean of `signal` over the last revolution (at speed omega_end) of a run to t_end, from samples
// at 1/720 of that revolution (trapezoid).
double last_rev_mean(System& s, double t_end, double omega_end, const std::string& signal,
                     double rtol = 1e-5, int per_rev = 720) {
  const double T = 2 * units::kPi / omega_end;
  TransientOptions o;
  o.t_end = t_end;
  o.dt_out = T / per_rev;
  o.outputs = {signal};
  o.ode.rtol = rtol;
  o.ode.max_step = 2.0 / 360 * T;
  const TransientResult r = run_transient(s, o);
  const auto& v = r.values[0];
  const size_t n = v.size();
  double m = 0;
  for (size_t i = n - per_rev - 1; i + 1 < n; ++i) m += 0.5 * (v[i] + v[i + 1]) / per_rev;
  return m;
}

TEST(DisplacementChambers, SpeedInputAtTheCaseSpeedGivesTheConstantSpeedMeans) {
  const Case c = table2();
  const double T = 2 * units::kPi / c.op.omega;
  FullPumpModel fixed(c, build_geometry_tables(c), build_area_table(*c.pump, c.run.tables));
  auto driven = speed_driven(c, constant_table(c.op.omega));
  EXPECT_EQ(driven->size(), fixed.size() + 1);  // the shaft angle
  // M_1's port-opening spikes are narrower than 0.5 deg: a 720-sample trapezoid of it moves by
  // ~3e-4 with the last bits of the step sequence (a 1e-13 change of K), so it is sampled at
  // 0.05 deg here.
  for (const char* sig : {"outlet.q_a", "balance.m_1", "dc.m_p"}) {
    // At rtol 1e-6: at the default 1e-5 the constant-speed run's M_1 itself is 2.2e-4 off its
    // converged value (the driven one 5e-5), so the comparison would measure the tolerance.
    const double a = last_rev_mean(fixed.system(), 3 * T, c.op.omega, sig, 1e-6, 7200);
    const double b = last_rev_mean(*driven, 3 * T, c.op.omega, sig, 1e-6, 7200);
    EXPECT_NEAR(b, a, 1e-4 * std::abs(a)) << sig;  // measured <= 2.9e-5 (m_1)
  }
}

TEST(DisplacementChambers, UnderASpeedRampTheFlowFollowsTheSpeed) {
  // 1500 rpm for three revolutions, a ramp to 2500 rpm in 20 ms (about 5e3 rad/s^2), then held:
  // four revolutions later the mean delivered flow is the constant-speed case's at 2500 rpm.
  Case c = table2();
  const double w0 = c.op.omega, w1 = units::rpm_to_rad_per_s(2500);
  const double t0 = 3 * 2 * units::kPi / w0, t1 = t0 + 0.02, t_end = t1 + 4 * 2 * units::kPi / w1;
  auto driven = speed_driven(c, {{0.0, t0, t1, 10.0}, {w0, w0, w1, w1}});
  const double q_ramp = last_rev_mean(*driven, t_end, w1, "outlet.q_a");
  Case c1 = c;
  c1.op.speed_rpm = 2500;
  c1.op.omega = w1;
  FullPumpModel fixed(c1, build_geometry_tables(c1), build_area_table(*c1.pump, c1.run.tables));
  const double q_fixed = last_rev_mean(fixed.system(), 4 * 2 * units::kPi / w1, w1, "outlet.q_a");
  const double q_start = last_rev_mean(*driven, t0, w0, "outlet.q_a");
  EXPECT_NEAR(q_ramp, q_fixed, 2e-4 * q_fixed);  // measured 5e-6
  // Nearly proportional to the speed at a fixed angle and outlet pressure.
  EXPECT_NEAR(q_ramp / q_start, w1 / w0, 0.01 * w1 / w0);
}

// System Jacobian (chain rule of the components' blocks) against central differences of the
// right-hand side, at states reached by a short run: test_support::check_jacobian.
TEST(DisplacementChambers, JacobianWithSpeedInputMatchesFiniteDifferences) {
  // A free stator driven by a control flow, the chambers' speed a state (accelerating), the
  // outlet's load coefficients inputs: the phi column (the chambers' own difference) and the
  // omega input (the composer's) both enter.
  nlohmann::json j = table2_json();
  j["operating_point"]["displacement_fraction"] = 0.6;
  j["model"]["stator"] = {
      {"mode", "free"}, {"Q_D_lpm", {{0.0, 0.5}, {1.0, 0.5}}}, {"p_D0_bar", 3.0}};
  const Case c = parse_case(j, "test", VDVP_SOURCE_DIR);
  SystemBuilder b("jacobian test");
  add_pump(b, c, case_fluid(c), build_geometry_tables(c), build_area_table(*c.pump, c.run.tables),
           {StatorMode::Kind::kFreeFlow, ShaftSpeed::kInput, LoadCoefficients::kInputs});
  b.add(std::make_unique<SpeedState>(c.op.omega, 3000.0));
  b.add(std::make_unique<TableSource>("drive", "q_d", "m^3/s", c.stator.drive));
  b.add(std::make_unique<TableSource>("load_a", "v", "Pa/(m^3/s)^2", constant_table(2e12)));
  b.add(std::make_unique<TableSource>("load_b", "v", "Pa/(m^3/s)", constant_table(5e8)));
  b.connect("shaft.omega", "dc.omega");
  b.connect("drive.q_d", "chambers.q_d");
  b.connect("load_a.v", "outlet.load_a");
  b.connect("load_b.v", "outlet.load_b");
  auto s = b.build();
  const double T = 2 * units::kPi / c.op.omega;
  check_jacobian(*s, {0.37 * T, 0.61 * T, 1.23 * T});
}

TEST(Outlet, LoadCoefficientsFromInputsSolveTheImpedanceExactly) {
  Case c = table2();
  c.outlet.kind = OutletModel::Kind::kImpedance;
  c.outlet.a = 3e12;
  c.outlet.b = 4e8;
  const CaseFluid f = case_fluid(c);
  const Outlet fixed("outlet", c, f, c.outlet);
  const Outlet in("outlet", c, f, c.outlet, LoadCoefficients::kInputs);
  ASSERT_EQ(in.input_index("load_a"), 1);
  ASSERT_EQ(in.input_index("load_b"), 2);
  const double k = f.orifice_c * c.pump->lines.A_load;
  for (double pg : {-2e5, 0.5e5, 3e5, 18e5}) {
    const double u0[1] = {kAtmosphere + pg}, u1[3] = {kAtmosphere + pg, c.outlet.a, c.outlet.b};
    double y0[4], y1[4];
    ASSERT_TRUE(fixed.evaluate_outputs({0.0, nullptr, u0}, nullptr, y0));
    ASSERT_TRUE(in.evaluate_outputs({0.0, nullptr, u1}, nullptr, y1));
    for (int i = 0; i < 4; ++i) EXPECT_EQ(y1[i], y0[i]) << i;  // the same closed form
    // p_A = a Q|Q| + b Q and the orifice drop (Q/k)^2 in series add to the upstream gauge.
    const double q = y1[0], pa = y1[3];
    EXPECT_NEAR(pa, c.outlet.a * q * std::abs(q) + c.outlet.b * q, 1e-9 * std::abs(pg));
    EXPECT_NEAR(pa + (q / k) * std::abs(q / k), pg, 1e-9 * std::abs(pg));
    // g_a against a difference in p_hp.
    const double u2[3] = {u1[0] + 1.0, u1[1], u1[2]};
    double y2[4];
    ASSERT_TRUE(in.evaluate_outputs({0.0, nullptr, u2}, nullptr, y2));
    EXPECT_NEAR(y1[2], y2[0] - y1[0], 1e-3 * y1[2]);
  }
}

TEST(AdjustmentChambers, OutputsTheBulkModulusAndVolumeOfTheControlChamber) {
  const Case c = table2();
  const CaseFluid f = case_fluid(c);
  const AdjustmentChambers a("chambers", c, f, true);
  const AdjustmentSystem& adj = c.pump->adjustment;
  const double beta = 0.05, x[2] = {kAtmosphere, kAtmosphere + 8e5}, u[3] = {beta, 0.0, 0.0};
  double y[6];
  ASSERT_TRUE(a.evaluate_outputs({0.0, x, u}, nullptr, y));
  EXPECT_EQ(y[AdjustmentChambers::kKmixD], f.k_mix(x[1]));  // (3.21) at p_D abs
  EXPECT_DOUBLE_EQ(y[AdjustmentChambers::kVd], adj.V_D0 + adj.dVD_dbeta * beta);  // (6.9)
  EXPECT_EQ(y[AdjustmentChambers::kPd], 8e5);
}

}  // namespace
}  // namespace vdvp::engine

// End-to-end checks of the full model on the reference pump: conservation, the DESIGN.md targets
// (Table 2 and Table 3 rows, stator dynamics) and convergence under refinement.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "common/error.hpp"
#include "engine/case.hpp"
#include "engine/geometry.hpp"
#include "engine/io/case_io.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/pump_components.hpp"
#include "engine/simulate.hpp"
#include "engine/stator.hpp"
#include "tests/engine/fixtures.hpp"

namespace vdvp::engine {
namespace {

constexpr double kLpm = 1e-3 / 60.0;

using testing::table2_json;

Case make_case(const nlohmann::json& j) { return parse_case(j, "test case", VDVP_SOURCE_DIR); }

const SimulationResult& table2_result() {
  static const SimulationResult r = simulate(make_case(table2_json()));
  return r;
}

TEST(Simulate, Table2PointReachesPeriodicSteadyState) {
  const SimulationResult& r = table2_result();
  EXPECT_TRUE(r.steady);
  EXPECT_LT(r.revolutions, 20);
  EXPECT_EQ(r.last_revolution.size(), 720u);
}

// DESIGN.md reference-pump targets for the Table 2 point.
TEST(Simulate, Table2Targets) {
  const SimulationResult& r = table2_result();
  EXPECT_NEAR(r.displacement * 1e6, 25.0, 0.05);
  EXPECT_NEAR(r.q_theoretical / kLpm, 37.5, 0.05);
  EXPECT_NEAR(r.q_a.mean / kLpm, 35.3, 0.5);  // Table 2 simulated flow
  EXPECT_NEAR(r.m_p_text_mean, 2.42, 0.05);   // Table 2 simulated torque, (3.41) as printed
  EXPECT_NEAR(r.eta_v, 0.94, 0.01);
  EXPECT_GT(r.m_p_text_mean, 2.06);               // above the theoretical torque
  EXPECT_GT(r.m_p_mean, 2.06);                    // the energy-consistent one too
  EXPECT_LT(r.m_p_mean, r.m_p_text_mean);         // (3.28) ignores the vane tip loads
  EXPECT_NEAR(r.q_floor_mean / kLpm, 0.0, 1e-3);  // the 0.3 bar floor is not needed here
  // Seven vanes: Q_A and M_1 ripple at 7x the shaft frequency (Eq. 8.16).
  EXPECT_NEAR(r.q_a.frequency_hz, 7 * 1500 / 60.0, 1e-9);
  EXPECT_NEAR(r.m_1.frequency_hz, 7 * 1500 / 60.0, 1e-9);
}

// Volume conservation over a steady revolution: what the DCs push into the delivery port leaves
// through Q_A, what the suction port gives the DCs enters through Q_in (port storage is periodic).
TEST(Simulate, MassConservationOverSteadyRevolution) {
  const SimulationResult& r = table2_result();
  EXPECT_NEAR(r.q_delivery_mean / r.q_a.mean, 1.0, 0.005);
  EXPECT_NEAR(r.q_suction_mean / r.q_in_mean, 1.0, 0.005);
  // With constant-r_air mixing (3.21) the volume drawn in exceeds the volume delivered by the
  // integral of dp/K_mix from suction to delivery (~ r_air ln(p_d/p_s) + dp/K_oil): 5.5 % at 3 %
  // air between ~1 and 6.2 bar abs.
  const double p_s = r.p_lp_mean, p_d = r.p_hp_mean;
  const double expected = std::exp(0.03 * std::log(p_d / p_s) + (p_d - p_s) / 1.3e9);
  EXPECT_NEAR(r.q_in_mean / r.q_a.mean, expected, 0.01);
}

// Without air and with a constant bulk modulus the pump is a near-incompressible volume
// machine: flow in equals flow out to within dp/K over a steady revolution.
TEST(Simulate, InflowEqualsOutflowForStiffOil) {
  nlohmann::json j = table2_json();
  std::ifstream in(std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json");
  nlohmann::json pump = nlohmann::json::parse(in);
  pump["oil"] = {{"model", "constant"},
                 {"density_kg_m3", 860},
                 {"bulk_modulus_bar", 15000},
                 {"viscosity_cP", 20}};
  j["pump"] = pump;
  j["operating_point"]["air_fraction"] = 0.0;
  const SimulationResult r = simulate(make_case(j));
  EXPECT_TRUE(r.steady);
  EXPECT_NEAR(r.q_in_mean / r.q_a.mean, 1.0, 1e-3);
  EXPECT_NEAR(r.q_delivery_mean / r.q_a.mean, 1.0, 1e-3);
}

TEST(Simulate, FloorSourceKeepsBalanceWhenSuctionStarves) {
  nlohmann::json j = table2_json();
  std::ifstream in(std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json");
  nlohmann::json pump = nlohmann::json::parse(in);
  pump["lines"]["A_filter_mm2"] = 40.0;  // a clogged filter: the DCs cannot fill
  j["pump"] = pump;
  // With upstream density (the default) the mass balance closes with the make-up; the volume
  // balances below hold in the text's form, where every orifice passes one volume.
  const SimulationResult m = simulate(make_case(j));
  EXPECT_GT(m.mass_floor_mean, 0.0);
  EXPECT_NEAR((m.mass_in_mean + m.mass_floor_mean) / m.mass_out_mean, 1.0, 1e-3);
  j["model"]["solver"] = {{"orifice_density", "text"}};
  const SimulationResult r = simulate(make_case(j));
  EXPECT_GT(r.q_floor_mean / kLpm, 0.1);
  for (const auto& o : r.last_revolution)
    for (double p : o.p_dc) EXPECT_GT(p, 0.3e5 - 0.05e5);
  // The make-up source is accounted for: every DC's balance closes with it, so the suction port
  // still passes exactly what the filter lets in.
  EXPECT_NEAR(r.q_suction_mean / r.q_in_mean, 1.0, 0.005);
  EXPECT_NEAR(r.q_delivery_mean / r.q_a.mean, 1.0, 0.005);
  EXPECT_LT(r.q_a.mean, table2_result().q_a.mean);
}

Case sensitivity_case(const std::string& which) {
  nlohmann::json j = table2_json();
  auto& op = j["operating_point"];
  if (which == "air") op["air_fraction"] = 0.06;
  if (which == "temperature") op["temperature_C"] = 80;
  if (which == "pressure") op["p_out_bar"] = 10.0;
  if (which == "speed") op["speed_rpm"] = 3000;
  if (which == "displacement") op["displacement_fraction"] = 0.5;
  return make_case(j);
}

// Table 3 flow directions (DESIGN.md).
TEST(Simulate, Table3FlowDirections) {
  const double base = table2_result().q_a.mean;
  const SimulationResult air = simulate(sensitivity_case("air"));
  const SimulationResult temp = simulate(sensitivity_case("temperature"));
  const SimulationResult pres = simulate(sensitivity_case("pressure"));
  const SimulationResult speed = simulate(sensitivity_case("speed"));
  const SimulationResult disp = simulate(sensitivity_case("displacement"));
  EXPECT_LT(air.q_a.mean, base);
  EXPECT_LT(air.eta_v, table2_result().eta_v);
  EXPECT_LT(pres.q_a.mean, base);
  EXPECT_GT(pres.q_a.mean, 0.9 * base);  // "slightly"
  EXPECT_NEAR(temp.q_a.mean / base, 1.0, 0.01);
  EXPECT_NEAR(speed.q_a.mean / base, 2.0, 0.05);
  EXPECT_NEAR(disp.q_a.mean / base, 0.5, 0.05);
  for (const auto* r : {&air, &temp, &pres, &speed, &disp}) {
    EXPECT_TRUE(r->steady);
    EXPECT_NEAR(r->q_floor_mean / kLpm, 0.0, 1e-3);
  }
}

// --- issue 11, item 3: the corrected forces against independent computations ----------------

// Cross-check: the model's revolution-mean inertial moment (tables, lumped accelerations) equals
// d<T>/dbeta of the kinetic energy of the vanes and of the oil turning with the rotor, computed
// from the printed lambda (3.6) alone (tests/engine/fixtures.hpp).
TEST(Simulate, MeanInertialMomentIsTheBetaDerivativeOfTheKineticEnergy) {
  const Case c = make_case(table2_json());
  const SimulationResult& r = table2_result();
  const PumpGeometry& g = c.pump->geometry;
  const double rho = case_fluid(c).rho, w = c.op.omega, h = 1e-5;
  auto T = [&](double beta) {
    double t = testing::vane_kinetic_energy(g, beta, w, 360);
    for (int j = 0; j < 360; ++j)
      for (int i = 0; i < g.n_dc(); ++i)
        t += testing::oil_kinetic_energy(g, i, 2 * std::numbers::pi * j / 360, beta, rho, w) / 360;
    return t;
  };
  const double dT = (T(c.op.beta + h) - T(c.op.beta - h)) / (2 * h);
  EXPECT_NEAR(r.m_vo_mean / dT, 1.0, 2e-3) << "M_vo " << r.m_vo_mean << " dT/dbeta " << dT;
}

// The shaft's work over a steady revolution is the DCs' pressure work: mean(M_p w) =
// mean(sum_i -p_i dV_i/dt) plus the mean inertial power (the oil's angular momentum carried in
// and out; the vanes' is zero), with dV/dphi from the closed-form geometry at the sampled
// pressures. (3.41) as printed misses it by ~7 %: it leaves out the vane tip loads.
TEST(Simulate, ShaftTorqueClosesTheEnergyBalance) {
  const Case c = make_case(table2_json());
  const SimulationResult& r = table2_result();
  const PumpGeometry& g = c.pump->geometry;
  const double rho = case_fluid(c).rho, w = c.op.omega, beta = c.op.beta;
  double p_work = 0, inertial = 0;
  for (const Observables& o : r.last_revolution)
    for (int i = 0; i < g.n_dc(); ++i) {
      const DcGeometry d = dc_geometry(g, g.alpha[i], o.phi + g.offset[i], beta);
      p_work -= (o.p_dc[i] - kAtmosphere) * d.V_phi * w;
      inertial += rho * d.V * d.ro * 2 * d.ro_phi * w * w * w;  // oil, 2 r' phi' of (3.33)
    }
  const double n = static_cast<double>(r.last_revolution.size());
  const double shaft = r.m_p_mean * w, work = (p_work + inertial) / n;
  EXPECT_NEAR(shaft / work, 1.0, 2e-3) << "shaft " << shaft << " W, p dV work " << work << " W";
  EXPECT_GT(r.m_p_text_mean / r.m_p_mean, 1.05);
  // The balance's other side: the hydraulic power and the orifice losses stay below it.
  EXPECT_LT(r.q_a.mean * (r.p_a_mean - c.pump->lines.p_tank), shaft);
}

// Mass conservation (upstream density, the default): over a steady revolution the mass drawn
// from the tank leaves through the outlet to 1e-4. With the text's form (one volume flow into
// volumes of different density) it does not.
TEST(Simulate, MassInEqualsMassOutWithUpstreamDensity) {
  const SimulationResult& r = table2_result();
  EXPECT_NEAR(r.mass_floor_mean, 0.0, 1e-12);
  EXPECT_NEAR(r.mass_out_mean / r.mass_in_mean, 1.0, 1e-4);
  nlohmann::json j = table2_json();
  j["model"]["solver"] = {{"orifice_density", "text"}};
  const SimulationResult t = simulate(make_case(j));
  EXPECT_GT(std::abs(t.mass_out_mean / t.mass_in_mean - 1.0), 2e-3);
  // The two forms differ in Q_A by about the mass error.
  EXPECT_NEAR(t.q_a.mean / r.q_a.mean, 1.0, 0.03);
}

// The balance with its storage term (the mass in the DCs and ports at the window's ends) closes
// over any window: a one-revolution run that is still filling the volumes conserves mass too.
TEST(Simulate, MassBalanceWithStorageClosesBeforeSteadyState) {
  nlohmann::json j = table2_json();
  j["model"]["run"]["max_revolutions"] = 1;
  j["model"]["run"]["min_revolutions"] = 1;
  const Case c = make_case(j);
  const SimulationResult r = simulate(c);
  double error = NAN;
  for (const auto& [k, v] : r.scalars(c))
    if (k == "mass_balance_error") error = v;
  const double in = r.mass_in_mean;
  EXPECT_NEAR(error, 0.0, 1e-4);
  EXPECT_NEAR(error, (r.mass_out_mean + r.mass_stored_rate - in - r.mass_floor_mean) / in, 1e-15);
  EXPECT_NE(r.mass_stored_rate, 0.0);
}

// With masses as the chambers' and ports' states and the mass flows integrated inside the Newton
// system, the mass balance is an invariant of the integrator, whatever its step sequence: at the
// default tolerances it closes to round-off. With pressure states and quadratures it missed 1e-4
// at these 20 % displacement points (up to -3.0e-4 at 2233 rpm / 9.3 bar), and by 7.6e-6 at
// Table 2; free stator too (the DC volumes then move with beta).
TEST(Simulate, MassIsConservedToRoundOffAtTheDefaultTolerances) {
  struct Point {
    double rpm, bar, fraction;
  };
  for (const Point& q : {Point{600, 9.3333, 0.2}, Point{600, 18, 0.2}, Point{2233.33, 9.3333, 0.2},
                         Point{3866.67, 18, 0.2}, Point{1500, 5.2, 1.0}}) {
    nlohmann::json j = table2_json();
    j["operating_point"]["speed_rpm"] = q.rpm;
    j["operating_point"]["p_out_bar"] = q.bar;
    j["operating_point"]["displacement_fraction"] = q.fraction;
    const Case c = make_case(j);
    const SimulationResult r = simulate(c);
    double error = NAN;
    for (const auto& [k, v] : r.scalars(c))
      if (k == "mass_balance_error") error = v;
    EXPECT_NEAR(error, 0.0, 1e-12) << q.rpm << " rpm, " << q.bar << " bar, " << q.fraction;
  }
  nlohmann::json j = table2_json();
  j["operating_point"]["displacement_fraction"] = 0.6;
  j["model"]["stator"] = {
      {"mode", "free"}, {"Q_D_lpm", {{0.0, 0.5}, {1.0, 0.5}}}, {"p_D0_bar", 3.0}};
  j["model"]["run"]["duration_s"] = 0.05;
  const Case c = make_case(j);
  const SimulationResult r = simulate(c);
  for (const auto& [k, v] : r.scalars(c))
    if (k == "mass_balance_error") EXPECT_NEAR(v, 0.0, 1e-12) << "free stator";
}

TEST(Simulate, OrificeDensityOptionIsChecked) {
  nlohmann::json j = table2_json();
  j["model"]["solver"] = {{"orifice_density", "downstream"}};
  try {
    make_case(j);
    FAIL() << "accepted orifice_density downstream";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("orifice_density"), std::string::npos) << e.what();
  }
}

// Sec. 6.4 with the vane and oil inertia: sqrt(b_L^2 k / (I_S + I_vo)) / 2 pi.
TEST(Simulate, StatorNaturalFrequencyWithTheRotatingGroup) {
  const Case c = make_case(table2_json());
  const SimulationResult& r = table2_result();
  const AdjustmentSystem& a = c.pump->adjustment;
  const double i_vo = rotor_added_inertia(c.pump->geometry, case_fluid(c).rho, r.beta_mean);
  EXPECT_GT(i_vo, 0.0);
  EXPECT_NEAR(r.stator_natural_hz,
              natural_frequency_hz(a, r.beta_mean) * std::sqrt(a.I_S / (a.I_S + i_vo)), 1e-9);
  EXPECT_LT(r.stator_natural_hz, natural_frequency_hz(a, r.beta_mean));
}

// Halving the table step must shrink the change of the mean outputs (second-order interpolation).
TEST(Simulate, TableResolutionConvergence) {
  std::vector<double> q, m;
  for (double d : {2.0, 1.0, 0.5}) {
    nlohmann::json j = table2_json();
    j["model"]["tables"] = {{"dphi_deg", d}, {"n_beta", 100}};
    j["model"]["solver"] = {{"rtol", 1e-6}, {"atol_Pa", 1.0}};
    const SimulationResult r = simulate(make_case(j));
    q.push_back(r.q_a.mean);
    m.push_back(r.m_1.mean);
  }
  EXPECT_LT(std::abs(q[2] - q[1]), std::abs(q[1] - q[0]));
  EXPECT_LT(std::abs(q[2] - q[1]) / q[2], 1e-3);
  EXPECT_LT(std::abs(m[2] - m[1]) / std::abs(m[2]), 5e-3);
}

// Outlet through a load line (3.25): at steady state the mean line pressure follows R_Line Q_A.
TEST(Simulate, LoadLineOutlet) {
  nlohmann::json j = table2_json();
  j["model"]["outlet"] = {{"type", "load_line"}, {"R_line_bar_per_lpm", 0.15}};
  const SimulationResult r = simulate(make_case(j));
  const double pa_g = (r.p_a_mean - kAtmosphere) / 1e5;
  EXPECT_NEAR(pa_g, 0.15 * r.q_a.mean / kLpm, 0.02 * pa_g);
  EXPECT_GT(pa_g, 3.0);
}

// Issue 11: at small load-orifice drops the Q_A ripple is set by p_HP - p_A of tens of Pa, which
// the default weight rtol |p_HP| + atol did not resolve (30.8 against 16.75 L/min at 5500 rpm,
// 13.3 against 6.1 at 600 rpm). The defaults must give it within 2 % of a 100x tighter run.
Case doe_point(double rpm, double p_bar, double fraction, double tol_scale) {
  nlohmann::json j = table2_json();
  j["operating_point"]["speed_rpm"] = rpm;
  j["operating_point"]["p_out_bar"] = p_bar;
  j["operating_point"]["displacement_fraction"] = fraction;
  Case c = make_case(j);
  c.solver.rtol *= tol_scale;
  c.solver.atol_pressure *= tol_scale;
  return c;
}

void expect_ripple_converged(double rpm, double p_bar, double fraction) {
  const SimulationResult a = simulate(doe_point(rpm, p_bar, fraction, 1.0));
  const SimulationResult b = simulate(doe_point(rpm, p_bar, fraction, 0.01));
  EXPECT_NEAR(a.q_a.amplitude / b.q_a.amplitude, 1.0, 0.02) << rpm << " rpm, " << p_bar << " bar";
  EXPECT_NEAR(a.q_a.mean / b.q_a.mean, 1.0, 0.02);
  EXPECT_NEAR(a.m_1.amplitude / b.m_1.amplitude, 1.0, 0.02);
  EXPECT_NEAR(a.m_p_mean / b.m_p_mean, 1.0, 0.02);
}

TEST(Simulate, DefaultTolerancesResolveTheRippleAtHighSpeedAndSmallDisplacement) {
  expect_ripple_converged(5500, 18, 0.2);
}

TEST(Simulate, DefaultTolerancesResolveTheRippleAtLowSpeedAndSmallDisplacement) {
  expect_ripple_converged(600, 5 + 26.0 / 3, 0.2);  // the DOE level 13.67 bar
}

// Issue 12: the transient is gone after one revolution, so the steady test discards it and
// stops on successive revolutions (it used to force 2 x 3 + 1 = 7), with the outputs as a long
// run gives them.
TEST(Simulate, SteadyTestStopsAfterThreeRevolutionsWithTheLongRunsOutputs) {
  const SimulationResult& r = table2_result();
  EXPECT_TRUE(r.steady);
  EXPECT_LE(r.revolutions, 4);
  Case c = make_case(table2_json());
  c.run.min_revolutions = 12;
  const SimulationResult l = simulate(c);
  EXPECT_EQ(l.revolutions, 12);
  EXPECT_NEAR(r.q_a.mean / l.q_a.mean, 1.0, 0.02);
  EXPECT_NEAR(r.q_a.amplitude / l.q_a.amplitude, 1.0, 0.02);
  EXPECT_NEAR(r.m_1.mean / l.m_1.mean, 1.0, 0.02);
  EXPECT_NEAR(r.m_1.amplitude / l.m_1.amplitude, 1.0, 0.02);
  EXPECT_NEAR(r.m_p_mean / l.m_p_mean, 1.0, 0.02);
  EXPECT_NEAR(r.eta_v / l.eta_v, 1.0, 0.02);
}

// The steady test moves a one-revolution window in eighths of a revolution: the start-up
// transient has left it after about a quarter revolution more, so the Table 2 point stops before
// two revolutions (1.25; whole revolutions needed three), with the outputs of a 12-revolution run.
TEST(Simulate, SteadyTestStopsBetweenWholeRevolutionsWithTheLongRunsOutputs) {
  const SimulationResult& r = table2_result();
  EXPECT_TRUE(r.steady);
  EXPECT_LT(r.revolutions, 2.0);
  EXPECT_EQ(r.last_revolution.size(), 720u);
  Case c = make_case(table2_json());
  c.run.min_revolutions = 12;
  const SimulationResult l = simulate(c);
  EXPECT_EQ(l.revolutions, 12.0);
  EXPECT_NEAR(r.q_a.mean / l.q_a.mean, 1.0, 1e-4);
  EXPECT_NEAR(r.q_a.amplitude / l.q_a.amplitude, 1.0, 1e-3);
  EXPECT_NEAR(r.m_1.mean / l.m_1.mean, 1.0, 1e-3);
  EXPECT_NEAR(r.m_1.amplitude / l.m_1.amplitude, 1.0, 1e-3);
  EXPECT_NEAR(r.p_hp_mean / l.p_hp_mean, 1.0, 1e-5);
  // The final state continues the run where it stopped (a warm start's source).
  ASSERT_EQ(r.final_state.size(), l.final_state.size());
}

// Where mean M_1 nearly vanishes (55 and 110 degC with 1 % air: ~0.2 N m against a ~12 N m
// ripple) its change is measured on the size of its parts M_DC and M_vo (3.82), not on the
// 0.01 N m floor: 110 degC ran 99 revolutions (not steady at 60) with whole-revolution means.
TEST(Simulate, SteadyTestSettlesWhereMeanM1IsNearZero) {
  for (double T : {55.0, 110.0}) {
    nlohmann::json j = table2_json();
    j["operating_point"]["temperature_C"] = T;
    j["operating_point"]["air_fraction"] = 0.01;
    const SimulationResult r = simulate(make_case(j));
    EXPECT_TRUE(r.steady) << T;
    // 1.25-2.125 revolutions: where in that range it stops moves with the last bits of the step
    // sequence (a round-off change of the geometry tables moved 55 degC from 1.25 to 2.125).
    EXPECT_LE(r.revolutions, 2.5) << T;
    EXPECT_LT(std::abs(r.m_1.mean), 0.05 * r.m_1.amplitude) << T;  // the case is the one meant
    if (T == 110.0) {
      j["model"] = {{"run", {{"min_revolutions", 8}}}};
      const SimulationResult l = simulate(make_case(j));
      EXPECT_NEAR(r.m_1.mean, l.m_1.mean, 0.01);
      EXPECT_NEAR(r.q_a.mean / l.q_a.mean, 1.0, 1e-4);
    }
  }
}

// A warm start from a neighbouring finished case lands on the same steady state as a cold start.
TEST(Simulate, WarmStartFromANeighbourGivesTheColdStartsResult) {
  const SimulationResult& from = table2_result();
  // Seven DC masses, the ports', the integrated mass flows; the pressures of the DCs and ports.
  ASSERT_EQ(from.final_state.size(), 7u + 2u + 3u);
  ASSERT_EQ(from.final_pressures.size(), 7u + 2u);
  nlohmann::json j = table2_json();
  j["operating_point"]["p_out_bar"] = 8.0;
  j["operating_point"]["speed_rpm"] = 1800;
  const Case c = make_case(j);
  const SimulationResult cold = simulate(c);
  SimulateOptions o;
  o.warm_start = WarmStart{from.final_state, from.final_pressures, make_case(table2_json()).op};
  const SimulationResult warm = simulate(c, o);
  EXPECT_TRUE(warm.steady);
  EXPECT_LE(warm.revolutions, cold.revolutions);
  EXPECT_NEAR(warm.q_a.mean / cold.q_a.mean, 1.0, 0.02);
  EXPECT_NEAR(warm.q_a.amplitude / cold.q_a.amplitude, 1.0, 0.02);
  EXPECT_NEAR(warm.m_1.mean / cold.m_1.mean, 1.0, 0.02);
  EXPECT_NEAR(warm.m_p_mean / cold.m_p_mean, 1.0, 0.02);
  EXPECT_NEAR((warm.p_hp_mean - cold.p_hp_mean) / 1e5, 0.0, 0.01);
}

}  // namespace
}  // namespace vdvp::engine

namespace vdvp::engine {
namespace {

// Fitted spring and leakage models (vdvp fit spring / leakage) load in place of the defaults,
// inline or as a file next to the pump.
TEST(PumpFile, FittedSpringAndLeakageLoadFromFiles) {
  const std::string dir = ::testing::TempDir() + "vdvp_pump_models";
  std::filesystem::create_directories(dir);
  std::ifstream in(std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json");
  nlohmann::json pump = nlohmann::json::parse(in);
  std::ofstream(dir + "/spring.json") << R"({"model":"linear","k_N_per_mm":30.0})";
  std::ofstream(dir + "/leakage.json")
      << R"({"pivot":{"c1_log10mu_cubic":[0,0,0,1.0],"c2_mu_quadratic":[0,0,0.5]},"case_drain":{"c3":50,"c4":0.2}})";
  pump["adjustment"]["spring"] = "spring.json";
  pump["adjustment"]["leakage"] = "leakage.json";
  std::ofstream(dir + "/pump.json") << pump.dump();
  const Pump p = load_pump(dir + "/pump.json");
  EXPECT_EQ(p.adjustment.spring.kind, SpringModel::Kind::kLinear);
  EXPECT_DOUBLE_EQ(p.adjustment.spring.rate(0.05), 30e3);
  EXPECT_DOUBLE_EQ(p.adjustment.leakage.c1_of(20.0), 1.0);
  EXPECT_DOUBLE_EQ(p.adjustment.leakage.c3, 50.0);
  pump["adjustment"]["spring"] = "missing.json";
  std::ofstream(dir + "/pump2.json") << pump.dump();
  EXPECT_THROW(load_pump(dir + "/pump2.json"), InputError);
}

}  // namespace
}  // namespace vdvp::engine

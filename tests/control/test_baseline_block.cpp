#include <gtest/gtest.h>

#include <cmath>

#include "../support.hpp"
#include "common/error.hpp"
#include "common/units.hpp"
#include "control/baseline_block.hpp"
#include "control/io/baseline_io.hpp"
#include "engine/linear_block.hpp"
#include "engine/system.hpp"
#include "engine/transient.hpp"
#include "solvers/ode.hpp"

namespace vdvp::control {
namespace {

using engine::Context;
using engine::JacobianBlocks;

const std::string kShipped =
    std::string(VDVP_SOURCE_DIR) + "/studies/control/baseline-schedules.csv";

const BaselineSchedules& shipped() {
  static const BaselineSchedules s = read_baseline_schedules(kShipped);
  return s;
}

// Outputs p_a_gauge, p_d_gauge [Pa] as functions of time: a plant that holds the pressures.
class PressureSource final : public engine::Component {
 public:
  PressureSource(std::function<double(double)> p_a, std::function<double(double)> p_d)
      : Component("plant"), p_a_(std::move(p_a)), p_d_(std::move(p_d)) {
    add_input({"q_d", "m^3/s", false, 1e-5});
    add_output({"p_a_gauge", "Pa"});
    add_output({"p_d_gauge", "Pa"});
  }
  bool evaluate_outputs(const Context& c, engine::Scratch*, double* y) const override {
    y[0] = p_a_(c.t);
    y[1] = p_d_(c.t);
    return true;
  }

 private:
  std::function<double(double)> p_a_, p_d_;
};

// The smallest plant that closes the loop: the control chamber with the stator as one integrator
// of the net flow into D, d eps/dt = -(Q_D - Q_SE,D) / V_swept (filling D reduces the
// displacement fraction eps), a load line p_A,g = 4 bar + 16 bar * eps, and p_D at the pressure
// that holds the stator, the line the K_O schedule was built from (so sigma = 1/2 balances the
// leakage exactly at rest).
class IntegratorPlant final : public engine::Component {
 public:
  IntegratorPlant(double eps0, double v_swept) : Component("plant"), eps0_(eps0), v_(v_swept) {
    add_state({"eps", "-", 1e-9});
    add_input({"q_d", "m^3/s", false, 1e-5});
    add_output({"p_a_gauge", "Pa"});
    add_output({"p_d_gauge", "Pa"});
    add_output({"q_leak", "m^3/s"});
  }
  void initial_state(double* x) const override { x[0] = eps0_; }
  double p_a_bar(double eps) const { return 4.0 + 16.0 * eps; }
  double p_d_bar(double eps) const { return 2.9032 - 0.11511 * p_a_bar(eps); }
  double leak(double eps) const {
    return leakage_.pivot_flow(units::bar_to_pa(p_d_bar(eps)), 0.0171054);  // (6.14)
  }
  bool evaluate_outputs(const Context& c, engine::Scratch*, double* y) const override {
    y[0] = units::bar_to_pa(p_a_bar(c.x[0]));
    y[1] = units::bar_to_pa(p_d_bar(c.x[0]));
    y[2] = leak(c.x[0]);
    return true;
  }
  bool derivatives(const Context& c, engine::Scratch*, double* xdot) const override {
    xdot[0] = -(c.u[0] - leak(c.x[0])) / v_;
    return true;
  }

 private:
  engine::LeakageModel leakage_;
  double eps0_, v_;
};

PlantSignals plant_signals() {
  PlantSignals s;
  s.p_a_gauge = "plant.p_a_gauge";
  s.p_d_gauge = "plant.p_d_gauge";
  s.q_d_input = "plant.q_d";
  return s;
}

double bar_g(double p_abs_bar) { return p_abs_bar - 1.0; }

// Jacobian blocks of a stateless component against central differences of its outputs.
void expect_jacobian_matches(const engine::Component& comp, std::vector<double> u) {
  const int ny = comp.num_outputs(), nu = comp.num_inputs();
  JacobianBlocks J;
  J.fx = Eigen::MatrixXd::Zero(0, 0);
  J.fu = Eigen::MatrixXd::Zero(0, nu);
  J.gx = Eigen::MatrixXd::Zero(ny, 0);
  J.gu = Eigen::MatrixXd::Zero(ny, nu);
  J.u_known.assign(nu, 0);
  J.u_own.assign(nu, 0);
  Context c{0.0, nullptr, u.data()};
  ASSERT_TRUE(comp.jacobian(c, nullptr, J));
  for (int k = 0; k < nu; ++k) {
    EXPECT_TRUE(J.u_known[k]) << comp.name() << " input " << k;
    const double h = 1e-6 * std::max(1.0, std::abs(u[k]));
    std::vector<double> up = u, um = u, yp(ny), ym(ny);
    up[k] += h;
    um[k] -= h;
    Context cp{0.0, nullptr, up.data()}, cm{0.0, nullptr, um.data()};
    ASSERT_TRUE(comp.evaluate_outputs(cp, nullptr, yp.data()));
    ASSERT_TRUE(comp.evaluate_outputs(cm, nullptr, ym.data()));
    for (int i = 0; i < ny; ++i) {
      const double fd = (yp[i] - ym[i]) / (2 * h);
      EXPECT_NEAR(J.gu(i, k), fd, 1e-6 * std::max(1.0, std::abs(fd)))
          << comp.name() << " output " << i << " input " << k;
    }
  }
}

TEST(BaselineBlock, TransferFunctionsHaveUnitStaticGainAndThePrintedCoefficients) {
  const BaselineTransferFunctions g = baseline_transfer_functions(BaselineParams{});
  for (const auto* tf : {&g.g2, &g.g3a, &g.g3b, &g.g3f, &g.gf, &g.g1})
    EXPECT_NEAR(tf->dc_gain(), 1.0, 1e-12);
  const auto den = [](const solvers::TransferFunction& tf) { return tf.normalised().den(); };
  const auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(b); };
  EXPECT_LT(rel(den(g.g2)[1], 573.026), 1e-5);  // 7.2
  EXPECT_LT(rel(den(g.g2)[2], 2.28027e5), 1e-5);
  EXPECT_LT(rel(den(g.g3a)[1], 659.7339), 1e-5);  // 7.3
  EXPECT_LT(rel(den(g.g3a)[2], 2.2207e5), 1e-4);
  EXPECT_LT(rel(den(g.g3b)[1], 28.2743), 1e-5);  // 7.4
  EXPECT_LT(rel(den(g.g3b)[2], 246.7397), 1e-5);
  EXPECT_LT(rel(den(g.g3f)[1], 94.2478), 1e-6);  // 7.5
  EXPECT_LT(rel(den(g.gf)[1], 314.159), 1e-5);   // 7.7
  ASSERT_EQ(den(g.g1).size(), 4u);               // 7.8, printed to 4 digits
  EXPECT_LT(rel(den(g.g1)[1], 986.5), 1e-3);
  EXPECT_LT(rel(den(g.g1)[2], 2.349e5), 1e-3);
  EXPECT_LT(rel(den(g.g1)[3], 1.823e8), 1e-3);
}

TEST(BaselineBlock, V1FillsDWhenThePilotSaysOpenAndDrainsOtherwise) {
  const BaselineParams p;
  const BaselineV1 v1("v1", p, shipped());
  const double p_a = 11.0, p_d = 3.0;
  const double k_o = shipped().k_o.value(p_a);
  double y[3];
  // Line pressure above the pilot's setting (y > 0): V1 opens A -> D, Q_D > 0 into D.
  std::vector<double> u = {0.5, p_a, p_a, p_d};
  ASSERT_TRUE(v1.evaluate_outputs(Context{0, nullptr, u.data()}, nullptr, y));
  EXPECT_GT(y[BaselineV1::kSigma], 0.9999);
  EXPECT_GT(y[BaselineV1::kQd], 0.0);
  EXPECT_NEAR(y[BaselineV1::kQdLpm], 0.114 * (p_a - p_d - k_o), 1e-4);
  EXPECT_NEAR(y[BaselineV1::kQd], units::lpm_to_m3_per_s(y[BaselineV1::kQdLpm]), 1e-18);
  // The printed 7.9 gives the opposite sign (control-notes Sec. 0.2).
  const double sigma = y[BaselineV1::kSigma];
  const double printed = 0.114 * (sigma * (k_o + p_d - p_a) + (1 - sigma) * (p_d - 1.0));
  EXPECT_NEAR(y[BaselineV1::kQdLpm], -printed, 1e-12);
  // Below the setting (y < 0): V1 connects D to tank and drains it, Q_D < 0.
  u[0] = -0.5;
  ASSERT_TRUE(v1.evaluate_outputs(Context{0, nullptr, u.data()}, nullptr, y));
  EXPECT_LT(y[BaselineV1::kSigma], 1e-4);
  EXPECT_LT(y[BaselineV1::kQd], 0.0);
  EXPECT_NEAR(y[BaselineV1::kQdLpm], 0.114 * (1.0 - p_d), 1e-4);
  // Half open at y = 0.
  u[0] = 0.0;
  ASSERT_TRUE(v1.evaluate_outputs(Context{0, nullptr, u.data()}, nullptr, y));
  EXPECT_DOUBLE_EQ(y[BaselineV1::kSigma], 0.5);
}

TEST(BaselineBlock, StaticComponentsHaveExactJacobians) {
  const BaselineParams p;
  expect_jacobian_matches(BaselineInputs("in", shipped(), 1.0), {9.3e5, 2.1e5});
  expect_jacobian_matches(BaselineInputs("in", shipped(), 1.0), {14.4e5, 1.7e5});
  expect_jacobian_matches(BaselineV3Gains("v3", shipped()), {7.3, 6.1});
  expect_jacobian_matches(BaselineV3Gains("v3", shipped()), {9.96, 3.7});
  expect_jacobian_matches(WeightedDifference("d", 2.819, "bar"), {11.0, 3.9});
  for (double y : {-0.3, -0.02, 0.0, 0.05, 0.4})
    expect_jacobian_matches(BaselineV1("v1", p, shipped()), {y, 10.7, 10.9, 3.1});
}

TEST(BaselineBlock, SteadyMapRoundTripsAndSpansTheNotesCommandRange) {
  const BaselineSteadyMap map(BaselineParams{}, shipped());
  EXPECT_NEAR(map.cmd_for(5.0), 10.0 - 5.0 / 2.819, 1e-3);    // 8.23 V
  EXPECT_NEAR(map.cmd_for(18.0), 10.0 - 18.0 / 2.819, 1e-3);  // 3.61 V
  EXPECT_GT(map.cmd_for(5.0), 8.2);
  EXPECT_LT(map.cmd_for(18.0), 3.62);
  double prev = map.cmd_for(1.0);
  for (double p = 1.05; p <= 30.0; p += 0.05) {
    EXPECT_LT(map.cmd_for(p), prev) << p;  // monotone: one regulated pressure per command
    prev = map.cmd_for(p);
  }
  for (double p = 5.0; p <= 18.0; p += 0.37) {
    const double cmd = map.cmd_for(p);
    EXPECT_NEAR(map.p_a_for(cmd), p, 1e-9) << p;
    EXPECT_NEAR(p, 2.819 * map.p_c(p, cmd), 1e-9) << p;  // p_A = K_A p_C
    const double h = 1e-6;
    EXPECT_NEAR(map.cmd_for_dpa(p), (map.cmd_for(p + h) - map.cmd_for(p - h)) / (2 * h), 1e-6);
  }
  // The pump-off set has its own map.
  BaselineParams off;
  off.pump_off = true;
  const BaselineSteadyMap moff(off, shipped());
  for (double p : {3.0, 6.0, 9.0, 12.0}) EXPECT_NEAR(moff.p_a_for(moff.cmd_for(p)), p, 1e-9);
  EXPECT_NEAR(moff.cmd_for(9.0), (0.58 * 10.0 - 9.0 / 2.819) / 0.40, 1e-3);
  EXPECT_THROW(map.p_a_for(50.0), SolverError);
}

// The block held at a line pressure with the transmission controller's command for it settles
// where the map says: G1's input (y) goes to zero and p_C to p_A / K_A.
TEST(BaselineBlock, BlockSteadyStateIsTheInvertedMap) {
  const double p_ref_g = 11.5e5;
  engine::SystemBuilder b("baseline steady");
  b.add(std::make_unique<PressureSource>([&](double) { return p_ref_g; },
                                         [](double) { return 2.3e5; }));
  BaselineSources src;
  src.p_ref_gauge_pa = [&](double) { return p_ref_g; };
  BaselineStart start;
  start.p_a_gauge_pa = 6e5;  // the filters start away from the answer
  const BaselineSignals sig =
      add_baseline_block(b, BaselineParams{}, shipped(), plant_signals(), src, start);
  EXPECT_NEAR(sig.p_a0_bar, 7.0, 1e-12);
  auto sys = b.build();
  engine::TransientOptions o;
  o.t_end = 4.0;
  o.dt_out = 0.5;
  o.outputs = {sig.y, sig.p_c, sig.p_b, sig.cmd, sig.sigma};
  o.ode.rtol = 1e-10;
  o.system_tolerances = false;  // tighter than the blocks' 1e-6 bar, for a sharp comparison
  o.ode.atol = {1e-11};
  const engine::TransientResult r = engine::run_transient(*sys, o);
  const double p_a = 12.5;
  const BaselineSteadyMap map(BaselineParams{}, shipped());
  EXPECT_NEAR(r.values[3].back(), map.cmd_for(p_a), 1e-12);
  EXPECT_NEAR(r.values[0].back(), 0.0, 1e-7);
  EXPECT_NEAR(r.values[1].back(), p_a / 2.819, 1e-8);
  EXPECT_NEAR(r.values[2].back(), shipped().p_b_static(p_a), 1e-8);
  EXPECT_NEAR(r.values[4].back(), 0.5, 1e-6);
  // And the map's own start: with no explicit start the block begins at rest there.
  engine::SystemBuilder b2("baseline at rest");
  b2.add(std::make_unique<PressureSource>([&](double) { return p_ref_g; },
                                          [](double) { return 2.3e5; }));
  const BaselineSignals sig2 =
      add_baseline_block(b2, BaselineParams{}, shipped(), plant_signals(), src);
  EXPECT_NEAR(sig2.p_a0_bar, p_a, 1e-9);
  auto sys2 = b2.build();
  o.t_end = 0.5;
  o.outputs = {sig2.y, sig2.p_c};
  const engine::TransientResult r2 = engine::run_transient(*sys2, o);
  for (double v : r2.values[0]) EXPECT_NEAR(v, 0.0, 1e-9);
  for (double v : r2.values[1]) EXPECT_NEAR(v, p_a / 2.819, 1e-9);
}

// 7.4's e^(-0.03 s): a CMD step at t_s reaches p_C exactly 30 ms later, not before.
TEST(BaselineBlock, CommandDelayIsExact) {
  const double t_s = 0.2;
  BaselineParams p;
  p.cmd_source = CmdSource::kCycleCmd;
  BaselineSources src;
  src.cmd_v = [&](double t) { return t < t_s ? 6.0 : 7.0; };
  engine::SystemBuilder b("baseline delay");
  b.add(std::make_unique<PressureSource>([](double) { return 9e5; }, [](double) { return 2e5; }));
  const BaselineSignals sig = add_baseline_block(b, p, shipped(), plant_signals(), src);
  auto sys = b.build();
  const int i_pc = sys->signal(sig.p_c), i_cd = sys->signal(sig.cmd_delayed);
  const int i_cmd = sys->signal(sig.cmd);
  std::vector<double> y(sys->size());
  sys->initial_state(y.data());
  ASSERT_TRUE(sys->observe(0.0, y.data()));
  const double p_c0 = sys->value(i_pc);
  EXPECT_NEAR(p_c0, 10.0 - 6.0, 1e-3);

  solvers::OdeOptions o;
  o.rtol = 1e-10;
  o.atol = sys->abs_tolerances();
  solvers::CvodeIntegrator ode(*sys, o);
  ode.reset(0.0, y.data());
  ode.set_stop_time(t_s + p.delay_s);
  ASSERT_DOUBLE_EQ(ode.step_to(t_s + p.delay_s), t_s + p.delay_s);
  // The command stepped 30 ms ago; nothing downstream of the delay has moved.
  ASSERT_TRUE(sys->observe(t_s + p.delay_s - 1e-9, ode.state()));
  EXPECT_DOUBLE_EQ(sys->value(i_cmd), 7.0);
  EXPECT_DOUBLE_EQ(sys->value(i_cd), 6.0);
  EXPECT_NEAR(sys->value(i_pc), p_c0, 1e-12);
  ASSERT_TRUE(sys->observe(t_s + p.delay_s, ode.state()));
  EXPECT_DOUBLE_EQ(sys->value(i_cd), 7.0);
  // Restart at the discontinuity, as a cycle driver does at a known step.
  std::vector<double> x(ode.state(), ode.state() + sys->size());
  ode.reinit(t_s + p.delay_s, x.data());
  ode.set_stop_time(1e9);
  ode.step_to(t_s + p.delay_s + 0.005);
  ASSERT_TRUE(sys->observe(ode.time(), ode.state()));
  EXPECT_LT(sys->value(i_pc), p_c0 - 1e-5);  // a higher command lowers p_C (7.4 subtracts)
  ode.step_to(3.0);
  ASSERT_TRUE(sys->observe(ode.time(), ode.state()));
  EXPECT_NEAR(sys->value(i_pc), 10.0 - 7.0, 2e-3);
}

// The block on a small plant regulates p_A to the pressure of the map, and follows a step of
// p_ref after the delay.
TEST(BaselineBlock, ClosedLoopRegulatesTowardTheMapPressure) {
  const double v_swept = 80e-6;  // 80 cc per unit displacement: loop crossover about 5 Hz
  engine::SystemBuilder b("baseline loop");
  b.add(std::make_unique<IntegratorPlant>((8.0 - 4.0) / 16.0 + 0.02, v_swept));
  BaselineSources src;
  src.p_ref_gauge_pa = [](double t) { return t < 1.0 ? 8e5 : 12e5; };
  const BaselineSignals sig =
      add_baseline_block(b, BaselineParams{}, shipped(), plant_signals(), src);
  EXPECT_NEAR(sig.p_a0_bar, 9.0, 1e-9);
  auto sys = b.build();
  engine::TransientOptions o;
  o.t_end = 4.0;
  o.dt_out = 0.01;
  o.outputs = {"plant.p_a_gauge", sig.sigma, sig.q_d, "plant.q_leak", sig.p_c};
  o.ode.rtol = 1e-8;
  o.ode.max_step = 0.005;  // sees the steps of p_ref and of the delayed command
  const engine::TransientResult r = engine::run_transient(*sys, o);
  const auto at = [&](double t) {
    size_t k = 0;
    while (k + 1 < r.t.size() && r.t[k] < t - 1e-9) ++k;
    return k;
  };
  const auto p_a_bar = [&](double t) { return units::pa_to_bar(r.values[0][at(t)]); };
  // From 0.32 bar off, the loop pulls p_A to 8 bar gauge.
  EXPECT_NEAR(p_a_bar(0.0), 8.32, 1e-9);
  EXPECT_NEAR(p_a_bar(0.95), 8.0, 0.02);
  // After the p_ref step at 1 s nothing moves for 30 ms...
  EXPECT_NEAR(p_a_bar(1.03), p_a_bar(1.0), 2e-3);
  // ... then p_A rises to the new setting and holds it.
  EXPECT_GT(p_a_bar(1.5), p_a_bar(1.0) + 1.0);
  EXPECT_NEAR(p_a_bar(3.5), 12.0, 0.02);
  EXPECT_NEAR(p_a_bar(4.0), 12.0, 0.02);
  // At rest the valve is half open and its flow balances the pivot leakage (the K_O balance).
  EXPECT_NEAR(r.values[1].back(), 0.5, 0.02);
  EXPECT_NEAR(r.values[2].back(), r.values[3].back(), 0.02 * r.values[3].back());
  EXPECT_NEAR(bar_g(2.819 * r.values[4].back()), 12.0, 0.02);
}

TEST(BaselineBlock, MissingSourceIsAnInputError) {
  engine::SystemBuilder b("x");
  b.add(std::make_unique<PressureSource>([](double) { return 9e5; }, [](double) { return 2e5; }));
  const std::string m = test_support::error_of(
      [&] { add_baseline_block(b, BaselineParams{}, shipped(), plant_signals(), {}); });
  EXPECT_NE(m.find("p_ref"), std::string::npos) << m;
  BaselineParams p;
  p.cmd_source = CmdSource::kCycleCmd;
  EXPECT_THROW(add_baseline_block(b, p, shipped(), plant_signals(), {}), InputError);
  BaselineSources volts;
  volts.cmd_v = [](double) { return 40.0; };  // no pressure of the map answers 40 V
  const std::string m2 =
      test_support::error_of([&] { add_baseline_block(b, p, shipped(), plant_signals(), volts); });
  EXPECT_NE(m2.find("t = -0.03"), std::string::npos) << m2;
  p.k_a = -1;
  EXPECT_THROW(add_baseline_block(b, p, shipped(), plant_signals(), volts), InputError);
}

}  // namespace
}  // namespace vdvp::control

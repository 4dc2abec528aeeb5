// The linearised PI loop (control/pi_loop): the analytic linearisation against central
// differences of the composed time-domain system, a small closed-loop step simulated by the duty
// runner against the linear prediction, and the margins of the shipped PI systems.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/duty_run.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/io/system_io.hpp"
#include "control/pi_loop.hpp"
#include "control/scenario.hpp"
#include "solvers/lti.hpp"

namespace vdvp::control {
namespace {

const std::string kDir = std::string(VDVP_SOURCE_DIR) + "/studies/control/";

// A PI system with an open metering edge at rest: the grooved pivot's leakage is supplied
// through the filling edge and no deadband hides it, so the composed system has a derivative.
DutySystem open_edge_system(double line_volume_m3) {
  DutySystem s = load_duty_system(kDir + "pi-20hz.json");
  s.plant.pivot = PivotLeakage::kGrooved;
  s.plant.m1 = M1Mode::kMeanOnly;
  s.plant.line_volume = line_volume_m3;
  s.valve.deadband = 0.0;
  return s;
}

TEST(PiLoop, StateSpaceTransferFunctionMatchesTheResponse) {
  solvers::StateSpace ss;
  ss.A = Eigen::MatrixXd(3, 3);
  ss.A << 0, 1, 0, -4e4, -80, 2e-3, 0, -3e9, -50;
  ss.B = Eigen::VectorXd(3);
  ss.B << 0, 0, 7e8;
  ss.C = Eigen::RowVectorXd(3);
  ss.C << 1e7, 0, 0;
  ss.D = 0;
  const solvers::TransferFunction tf = state_space_tf(ss);
  for (double w : {0.3, 3.0, 30.0, 300.0, 3000.0}) {
    const std::complex<double> h = -loop_response(ss, w), g = tf({0.0, w});
    EXPECT_LT(std::abs(h - g), 1e-9 * std::abs(h)) << w;
  }
}

void expect_analytic_matches_fd(const DutySystem& s, double rpm, double bar) {
  const PiLoopPoint pt = pi_loop_point(s, rpm, bar);
  ASSERT_LT(pt.x_v0, 0.0) << "the leakage is supplied through the filling edge";
  const PiLoopModel m = pi_loop_model(s, rpm, bar, MeteringEdge::kOpen);
  const FdLinearisation fd = pi_loop_finite_difference(s, rpm, bar);
  // The point is a steady state of the composed system.
  for (std::size_t i = 0; i < fd.residual.size(); ++i)
    EXPECT_LT(std::abs(fd.residual[i]), 1e-6 * (1 + std::abs(fd.ss.A.row(i).maxCoeff())))
        << "state " << i;
  EXPECT_EQ(fd.ss.order(), m.loop.order()) << "the same states, none hidden or extra";
  const solvers::FrequencyResponse h(m.loop);
  double worst = 0;
  for (double f = 0.05; f < 2000; f *= 1.5) {
    const double w = 2 * units::kPi * f;
    const std::complex<double> a = h.at(w), b = loop_response(fd.ss, w);
    worst = std::max(worst, std::abs(a - b) / std::abs(b));
  }
  std::printf("%g rpm %g bar, line %g cc: x_v0 %.4g, analytic vs FD loop, max rel. diff %.2e\n",
              rpm, bar, s.plant.line_volume * 1e6, pt.x_v0, worst);
  EXPECT_LT(worst, 1e-4);
  // And the margins from the two agree.
  const solvers::Margins ma = solvers::margins(h);
  const solvers::TransferFunction tfd = state_space_tf(fd.ss) * -1.0;
  const solvers::Margins mf = solvers::margins(solvers::FrequencyResponse(tfd));
  ASSERT_TRUE(ma.min_phase_margin() && mf.min_phase_margin());
  EXPECT_NEAR(ma.min_phase_margin()->phase_margin_deg, mf.min_phase_margin()->phase_margin_deg,
              0.05);
  EXPECT_NEAR(ma.min_phase_margin()->omega, mf.min_phase_margin()->omega,
              1e-4 * ma.min_phase_margin()->omega);
}

TEST(PiLoop, AnalyticLinearisationMatchesFiniteDifferences) {
  expect_analytic_matches_fd(open_edge_system(0.0), 1500, 5);
  expect_analytic_matches_fd(open_edge_system(0.0), 4000, 18);
  expect_analytic_matches_fd(open_edge_system(0.2e-3), 2500, 10);  // p_A a state
}

// A 0.2 bar reference step on the duty runner's composed system (nonlinear, 8.10-8.12 with the
// tanh blend) against the step of L / (1 + L). The gains are 8.20's ratio at 1/100 of its size:
// 8.20 itself is linearly unstable on this loop (ShippedSystemsMargins), 0.05 + 0.1/s has
// about 60 deg of phase margin.
TEST(PiLoop, SmallClosedLoopStepMatchesTheLinearPrediction) {
  DutySystem s0 = open_edge_system(0.0);
  s0.pi.kp = 0.05;
  s0.pi.ki = 0.1;
  const double rpm = 2000, bar = 6, step = 0.05;
  const PiLoopPoint pt = pi_loop_point(s0, rpm, bar);
  DutySystem s = s0;
  s.pi.integral_initial = pt.x_spool0;  // the run starts at rest at the point
  DutyCycle c;
  c.meta.temperature_C = 50;
  c.meta.air_fraction = 0.03;
  // The run starts with the spool at 0 (the duty runner's start): settle first.
  const double t_step = 3.0, t_end = 3.5;
  c.t = {0.0, t_step, t_end};
  auto col = [&](Column k, std::vector<double> v) {
    c.values[static_cast<int>(k)] = std::move(v);
    c.interpolation[static_cast<int>(k)] = Interpolation::kHold;
  };
  const double w = units::rpm_to_rad_per_s(rpm);
  col(Column::kSpeed, {w, w, w});
  col(Column::kPRef, {bar * 1e5, (bar + step) * 1e5, (bar + step) * 1e5});
  col(Column::kLoadA, {pt.load_a, pt.load_a, pt.load_a});
  col(Column::kLoadB, {pt.load_b, pt.load_b, pt.load_b});
  DutyRunOptions o;
  o.dt_out = 1e-3;
  o.rtol = 1e-8;
  const DutyRunResult r = run_duty(s, c, o);
  const auto& names = r.trace.names;
  const auto it = std::find(names.begin(), names.end(), "p_a_bar");
  ASSERT_NE(it, names.end());
  const std::vector<double>& t = r.trace.columns[0];
  const std::vector<double>& pa = r.trace.columns[static_cast<std::size_t>(it - names.begin())];
  const PiLoopModel m = pi_loop_model(s0, rpm, bar, MeteringEdge::kOpen);
  const solvers::StepResponse lin(m.closed_loop);
  double worst = 0, before = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < t_step) {
      if (t[i] > t_step - 0.1) before = std::max(before, std::abs(pa[i] - bar));
      continue;
    }
    const double predicted = step * lin.at(t[i] - t_step);
    worst = std::max(worst, std::abs(pa[i] - bar - predicted));
    if (i % 50 == 0)
      std::printf("  t %.3f s: sim %.5f bar, linear %.5f bar\n", t[i], pa[i] - bar, predicted);
  }
  const solvers::Margins mg = solvers::margins(solvers::FrequencyResponse(m.loop));
  ASSERT_TRUE(mg.min_phase_margin());
  std::printf("  its loop: PM %.1f deg at %.2f Hz\n", mg.min_phase_margin()->phase_margin_deg,
              mg.min_phase_margin()->omega / (2 * units::kPi));
  std::printf(
      "closed-loop %.2f bar step at %g rpm %g bar: at rest before %.2e bar, max |sim - "
      "linear| %.4f bar (%.1f %% of the step)\n",
      step, rpm, bar, before, worst, 100 * worst / step);
  EXPECT_LT(before, 0.02 * step) << "settled before the step";
  EXPECT_LT(worst, 0.05 * step);
}

// At the null (solid pivot, the shipped systems) both edges are reported; the figures of the
// shipped PI systems at low/high speed and 5/18 bar on the 8.23 load.
TEST(PiLoop, ShippedSystemsMargins) {
  struct Point {
    double rpm, bar, a_bar_per_lpm2, b_bar_per_lpm;  // a, b NaN: 8.23
  };
  const double nan = std::nan("");
  // 8.23 where it reaches (1000 rpm cannot deliver its 37 L/min at 18 bar; at 2000 rpm the
  // stator would be held there below tank pressure), and two of the shipped transmission
  // cycle's segments (idle 700 rpm 6 bar, cruise 4000 rpm 5 bar; its 4500 rpm 18 bar event is
  // not a steady point: p_D = -0.42 bar gauge would hold it).
  const Point points[] = {{1000, 5, nan, nan},
                          {2000, 6, nan, nan},
                          {2000, 12, nan, nan},
                          {4000, 5, nan, nan},
                          {4000, 18, nan, nan},
                          {700, 6, 0.0277778, 0.183333},
                          {4000, 5, 0.00189036, 0.0478261}};
  const double ka = units::kPaPerBar / (units::kM3sPerLpm * units::kM3sPerLpm),
               kb = units::kPaPerBar / units::kM3sPerLpm;
  for (const char* f : {"pi-20hz.json", "pi-60hz.json", "pi-moog.json"}) {
    const DutySystem s = load_duty_system(kDir + f);
    for (const Point& p : points) {
      PiLoopOptions o;
      o.load_a = p.a_bar_per_lpm2 * ka;
      o.load_b = p.b_bar_per_lpm * kb;
      const PiLoopMargins m = pi_loop_margins(s, p.rpm, p.bar, o);
      ASSERT_EQ(m.edges.size(), 2u);
      std::printf(
          "%-13s %5.0f rpm %4.0f bar (Q %.1f L/min, beta %.2f deg, p_D %.2f bar): GM %.1f dB "
          "at %.1f Hz, PM %.1f deg at %.2f Hz (%s edge; fill PM %.1f, drain PM %.1f), %s\n",
          f, p.rpm, p.bar, m.q_lpm, m.beta_deg, m.p_d_bar, m.gain_margin_db, m.phase_crossover_hz,
          m.phase_margin_deg, m.crossover_hz, metering_edge_name(m.governing),
          m.edges[0].phase_margin_deg, m.edges[1].phase_margin_deg,
          m.closed_loop_stable ? "stable" : "UNSTABLE");
      EXPECT_TRUE(std::isfinite(m.phase_margin_deg));
      EXPECT_GT(m.crossover_hz, 0.0);
      // A negative gain margin and an unstable closed loop go together (one phase crossover).
      EXPECT_EQ(m.closed_loop_stable, m.gain_margin_db > 0 && m.phase_margin_deg > 0);
      // Each edge's margins are those of its own loop.
      for (const PiLoopEdge& e : m.edges) {
        const PiLoopModel pm = pi_loop_model(s, p.rpm, p.bar, e.edge, o);
        const solvers::FrequencyResponse h(pm.loop);
        if (std::isfinite(e.crossover_hz)) {
          EXPECT_NEAR(std::abs(h.at(2 * units::kPi * e.crossover_hz)), 1.0, 1e-6);
        }
        if (std::isfinite(e.phase_crossover_hz)) {
          EXPECT_NEAR(20 * std::log10(std::abs(h.at(2 * units::kPi * e.phase_crossover_hz))),
                      -e.gain_margin_db, 1e-6);
        }
      }
    }
  }
}

// The loop gain scales with the valve's flow gain: doubling the metering area shifts |L| by
// 6 dB at every frequency (8.22 is linear in K_v), so the gain margin falls by 6 dB.
TEST(PiLoop, GainMarginFallsWithTheFlowGain) {
  DutySystem s = load_duty_system(kDir + "pi-20hz.json");
  const PiLoopMargins a = pi_loop_margins(s, 2000, 10);
  s.valve.area *= 2;
  const PiLoopMargins b = pi_loop_margins(s, 2000, 10);
  ASSERT_TRUE(std::isfinite(a.gain_margin_db) && std::isfinite(b.gain_margin_db));
  EXPECT_NEAR(a.gain_margin_db - b.gain_margin_db, 20 * std::log10(2.0), 1e-6);
}

// The options of a cycle segment after a scenario: its load and the scenario's oil state. The
// cold, aerated corner softens the chamber (K_mix) and moves the margins.
TEST(PiLoop, OptionsFromACycleAndAScenario) {
  const DutySystem s = load_duty_system(kDir + "pi-moog.json");
  CycleReadOptions ro;
  ro.range = range_from_surrogates(*s.surrogates, s.surrogate_source);
  DutyCycle c =
      read_duty_cycle(std::string(VDVP_SOURCE_DIR) + "/studies/cycles/transmission.csv", ro);
  const PiLoopOptions o = pi_loop_options(c, 24.5);  // cruise, 4000 rpm 5 bar
  EXPECT_DOUBLE_EQ(o.load_a, c.value(Column::kLoadA, 24.5));
  EXPECT_DOUBLE_EQ(o.temperature_C, 50);
  Scenario sc;
  sc.name = "cold-aerated";
  sc.temperature_C = -40;
  sc.air_fraction = 0.09;
  const DutySystem cold = apply_scenario(s, sc, &c);
  const PiLoopOptions oc = pi_loop_options(c, 24.5);
  EXPECT_DOUBLE_EQ(oc.temperature_C, -40);
  EXPECT_DOUBLE_EQ(oc.air_fraction, 0.09);
  const PiLoopMargins a = pi_loop_margins(s, 4000, 5, o);
  const PiLoopMargins b = pi_loop_margins(cold, 4000, 5, oc);
  std::printf(
      "pi-moog 4000 rpm 5 bar cruise load: nominal GM %.1f dB PM %.1f deg; -40 degC 9 %% "
      "air GM %.1f dB PM %.1f deg\n",
      a.gain_margin_db, a.phase_margin_deg, b.gain_margin_db, b.phase_margin_deg);
  EXPECT_NE(a.phase_margin_deg, b.phase_margin_deg);
}

TEST(PiLoop, Refusals) {
  const DutySystem s = load_duty_system(kDir + "pi-20hz.json");
  // 400 bar on 8.23 asks for a flow no displacement of the box delivers.
  EXPECT_THROW(pi_loop_margins(s, 1000, 400), InputError);
  DutySystem b = load_duty_system(kDir + "baseline.json");
  EXPECT_THROW(pi_loop_margins(b, 1000, 5), InputError);
  // At the null there is no open edge to difference.
  EXPECT_THROW(pi_loop_finite_difference(s, 1000, 5), InputError);
  EXPECT_THROW(pi_loop_model(s, 1000, 5, MeteringEdge::kOpen), InputError);
  // Bad input is not a missing operating point (the sizing reports only the latter as a result).
  try {
    pi_loop_margins(b, 1000, 5);
  } catch (const NoSteadyPoint&) {
    ADD_FAILURE() << "a baseline system is bad input, not a point without a steady state";
  } catch (const InputError&) {
  }
}

// The shipped cycle's 18 bar event (4500 rpm): 8.2 holds the stator there with p_D below tank,
// so the loop has no steady point for any valve; the sizing names it as a violated requirement.
TEST(PiLoop, NoSteadyPointAtThe18BarEvent) {
  const DutySystem s = load_duty_system(kDir + "pi-20hz.json");
  CycleReadOptions ro;
  ro.range = range_from_surrogates(*s.surrogates, s.surrogate_source);
  const DutyCycle c =
      read_duty_cycle(std::string(VDVP_SOURCE_DIR) + "/studies/cycles/transmission.csv", ro);
  const double t = 39.0;
  const double rpm = c.value(Column::kSpeed, t) * 30 / std::numbers::pi;
  const double bar = c.value(Column::kPRef, t) / 1e5;
  EXPECT_THROW(pi_loop_margins(s, rpm, bar, pi_loop_options(c, t)), NoSteadyPoint);
}

}  // namespace
}  // namespace vdvp::control

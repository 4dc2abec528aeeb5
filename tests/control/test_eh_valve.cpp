// The electrohydraulic valve of Ch. 8: G_v (8.7), the small-signal and amplitude-dependent
// bandwidths from simulated sine tests, the deadband and stop events of 8.9, the 3/2 metering
// (8.10-8.12) against the orifice law, the rating conversions and the analytic Jacobian.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/eh_valve.hpp"
#include "control/io/valve_io.hpp"
#include "engine/transient.hpp"

namespace vdvp::control {
namespace {

constexpr double kPi = std::numbers::pi;

// Outputs given as functions of time (command, pressures).
class Source final : public engine::Component {
 public:
  using Fn = std::function<double(double)>;
  Source(std::string name, std::vector<std::pair<std::string, Fn>> outs)
      : Component(std::move(name)) {
    for (auto& [n, f] : outs) {
      add_output({n, "-"});
      fns_.push_back(std::move(f));
    }
  }
  bool evaluate_outputs(const engine::Context& c, engine::Scratch*, double* y) const override {
    for (size_t k = 0; k < fns_.size(); ++k) y[k] = fns_[k](c.t);
    return true;
  }

 private:
  std::vector<Fn> fns_;
};

std::string valve_file(const std::string& name) {
  return std::string(VDVP_SOURCE_DIR) + "/studies/control/valves/" + name;
}

EhValveParams design20() { return load_valve(valve_file("design-20hz.json")).params; }
EhValveParams moog() { return load_valve(valve_file("moog-d633.json")).params; }

// A valve driven by u(t) at constant pressures, run over [0, t_end].
engine::TransientResult drive(const EhValveParams& p, Source::Fn u, double t_end, double dt,
                              double p_a = 10e5, double p_d = 5e5) {
  engine::SystemBuilder b("valve test");
  b.add(std::make_unique<Source>("src", std::vector<std::pair<std::string, Source::Fn>>{
                                            {"u", std::move(u)},
                                            {"p_a", [p_a](double) { return p_a; }},
                                            {"p_d", [p_d](double) { return p_d; }}}));
  const EhValveSignals s = add_eh_valve(b, "valve", p, 850.0, "src.u", "src.p_a", "src.p_d");
  auto sys = b.build();
  engine::TransientOptions o;
  o.t_end = t_end;
  o.dt_out = dt;
  o.outputs = {s.x_spool, s.v_spool, s.x_v, s.q_d};
  o.ode.rtol = 1e-9;
  o.ode.max_step = 1e-3;
  return engine::run_transient(*sys, o);
}

TEST(EhValve, GvCoefficientsOf87) {
  // 100 Hz amplifier x 20 Hz valve, both zeta 0.7 (L1719): the printed 8.7.
  const auto g = small_signal_tf(design20()).normalised();
  const std::vector<double> den = {1.0, 1055.6, 5.6533e5, 8.3345e7, 6.2342e9};
  ASSERT_EQ(g.den().size(), den.size());
  for (size_t k = 0; k < den.size(); ++k)
    EXPECT_NEAR(g.den()[k], den[k], 5e-5 * den[k]) << "s^" << den.size() - 1 - k;
  ASSERT_EQ(g.num().size(), 1u);
  EXPECT_NEAR(g.num()[0], 6.2342e9, 5e-5 * 6.2342e9);
  EXPECT_DOUBLE_EQ(g.dc_gain(), 1.0);
}

TEST(EhValve, SmallSignalSineMatchesGvAndBandwidthIs20Point2Hz) {
  const EhValveParams p = design20();
  const auto g = small_signal_tf(p);
  // The -3 dB point of |G_v(j w)| itself, by bisection.
  double lo = 5, hi = 50;
  for (int k = 0; k < 60; ++k) {
    const double m = 0.5 * (lo + hi);
    (std::abs(g({0.0, 2 * kPi * m})) < 1 / std::sqrt(2.0) ? hi : lo) = m;
  }
  EXPECT_NEAR(lo, 20.2, 0.05);
  // A simulated stepped sine at 5 % stroke: gain and phase of G_v at 15 Hz, bandwidth 20.2 Hz.
  const SineResponse r = spool_sine_response(p, 0.05, 15.0);
  const auto h = g({0.0, 2 * kPi * 15.0});
  EXPECT_NEAR(r.gain, std::abs(h), 1e-4);
  EXPECT_NEAR(r.phase_rad, std::arg(h), 1e-3);
  const double f = spool_bandwidth_hz(p, 0.05);
  EXPECT_NEAR(f, lo, 0.03 * lo);
  EXPECT_NEAR(f, 20.2, 0.3);
}

TEST(EhValve, SineTestBuiltByHandAgreesWithTheLibrarysOne) {
  // The same 15 Hz point from a system built here (the deadband shapes x_v, not x_spool).
  const EhValveParams p = design20();
  const double f = 15.0, a = 0.05;
  const int per = 200, settle = 8, meas = 4;
  const auto r = drive(
      p, [&](double t) { return a * std::sin(2 * kPi * f * t); }, (settle + meas) / f,
      1.0 / (f * per));
  double s = 0, c = 0;
  for (int k = 0; k < meas * per; ++k) {
    const double ph = 2 * kPi * k / per, x = r.values[0][settle * per + k];
    s += x * std::sin(ph);
    c += x * std::cos(ph);
  }
  const double gain = std::hypot(s, c) * 2.0 / (meas * per) / a;
  EXPECT_NEAR(gain, spool_sine_response(p, a, f).gain, 2e-4);
}

TEST(EhValve, SlewLimitMakesFullStrokeSlowerThanHalfStroke) {
  // A design valve with a slew limit: the small signal keeps 8.7, large strokes are rate bound.
  EhValveParams p = design20();
  p.slew_rate = 2 * kPi * 20.0 * 0.5;  // f(A) ~ V / (2 pi A): about 20 Hz at +-50 %
  const double f10 = spool_bandwidth_hz(p, 0.1, 1, 200, 3e-3);
  const double f50 = spool_bandwidth_hz(p, 0.5, 1, 200, 3e-3);
  const double f100 = spool_bandwidth_hz(p, 1.0, 1, 200, 3e-3);
  EXPECT_GT(f10, f50);
  EXPECT_GT(f50, 1.3 * f100);
  EXPECT_NEAR(f10, 20.2, 1.0);  // barely touched by the limit at 10 % stroke
}

TEST(EhValve, MoogSetHasSixtyHzUpToHalfStrokeAndStepsWithinFiveMs) {
  const ValveSet v = load_valve(valve_file("moog-d633.json"));
  const EhValveParams& p = v.params;
  const double f10 = spool_bandwidth_hz(p, 0.1, 5, 500, 3e-3);
  const double f50 = spool_bandwidth_hz(p, 0.5, 5, 500, 3e-3);
  const double f100 = spool_bandwidth_hz(p, 1.0, 5, 500, 3e-3);
  // Data sheet (L2313): 60 Hz at up to 50 % stroke.
  EXPECT_NEAR(f50, v.datasheet.at("frequency_response_hz"), 1.0);
  EXPECT_NEAR(f10, 62.7, 0.5);  // about as fast below 50 % stroke
  EXPECT_LT(f100, 0.85 * f50);  // and slower beyond it
  EXPECT_GT(f100, 0.7 * f50);
  // Data sheet (L2311): step response < 5 ms for a 100 % step. Not reachable once 60 Hz at
  // +-50 % bounds the slew rate near 2 pi 60 0.5 = 190 strokes/s: 0 -> 90 % then needs at least
  // 0.9 / V, plus the lag of a 60 Hz position loop. The identified set takes 7.9 ms (README).
  const auto r = drive(
      p, [](double t) { return t > 0 ? 1.0 : 0.0; }, 0.02, 1e-5);
  double t90 = -1;
  for (size_t k = 0; k < r.t.size(); ++k)
    if (r.values[0][k] >= 0.9) {
      t90 = r.t[k];
      break;
    }
  EXPECT_GT(t90, 0.9 / p.slew_rate);
  EXPECT_NEAR(t90, 7.9e-3, 0.2e-3);
  EXPECT_GT(t90, 1e-3 * v.datasheet.at("step_response_100pct_ms"));
  // The spool never outruns the slew limit.
  for (double vs : r.values[1]) EXPECT_LE(std::abs(vs), p.slew_rate * (1 + 1e-9));
}

TEST(EhValve, MeteringDirectionAndMagnitudeFollowTheOrificeLaw) {
  EhValveParams p = design20();
  const double rho = 850, pa = 12e5, pd = 4e5, a = p.area;
  EhValveSpool v("valve", p, rho);
  auto at = [&](double x) {
    double xs[2] = {x, 0.0}, u[3] = {0.0, pa, pd}, y[2];
    EXPECT_TRUE(v.evaluate_outputs({0.0, xs, u}, nullptr, y));
    return std::pair{y[0], y[1]};
  };
  // x_v < 0 connects A -> D: flow into D, |x_v| A_v sqrt(2 (p_A - p_D) / rho).
  auto [q_in, xv_in] = at(-0.4);
  EXPECT_DOUBLE_EQ(xv_in, -0.4);
  EXPECT_NEAR(q_in, 0.4 * a * std::sqrt(2 * (pa - pd) / rho), 1e-12 * std::abs(q_in));
  EXPECT_GT(q_in, 0.0);
  // x_v > 0 connects D -> T: flow out of D, |x_v| A_v sqrt(2 (p_D - p_T) / rho).
  auto [q_out, xv_out] = at(0.7);
  EXPECT_NEAR(q_out, -0.7 * a * std::sqrt(2 * pd / rho), 1e-12 * std::abs(q_out));
  // Inside the deadband and beyond the stop.
  EXPECT_EQ(at(0.01).first, 0.0);
  EXPECT_DOUBLE_EQ(at(-1.7).first, at(-1.0).first);
  // Full stroke at the rated drop passes the rated 25 L/min (L1700).
  p.p_tank_gauge = 0;
  const MeteringFlow m = metering_flow_into_d(p, rho, 1.0, 0.0, units::bar_to_pa(5));
  EXPECT_NEAR(units::m3_per_s_to_lpm(-m.q), 25.0, 1e-9);
}

TEST(EhValve, RatingConversionsRoundTripAndGiveTheTextsArea) {
  const double rho = 850, q = units::lpm_to_m3_per_s(25), dp = units::bar_to_pa(5);
  const double a = metering_area(q, dp, rho);
  EXPECT_NEAR(units::m2_to_mm2(a), 12.15, 0.005);  // control-notes 1D
  EXPECT_NEAR(metering_flow(a, dp, rho), q, 1e-15);
  // 5 (L/min)/bar at 5 bar is the same edge (L1700).
  const double k = metering_linear_gain(a, dp, rho);
  EXPECT_NEAR(k * units::kPaPerBar / units::kM3sPerLpm, 5.0, 1e-12);
  EXPECT_NEAR(metering_area_from_linear_gain(k, dp, rho), a, 1e-18);
  // The secant gain depends on the drop it is stated at: sqrt scaling.
  EXPECT_NEAR(metering_linear_gain(a, 4 * dp, rho), 0.5 * k, 1e-15);
  // Moog D633: 10 L/min at 35 bar is 1.84 mm^2 and 3.78 L/min at 5 bar (control-notes 1D).
  const double am = metering_area(units::lpm_to_m3_per_s(10), units::bar_to_pa(35), rho);
  EXPECT_NEAR(units::m2_to_mm2(am), 1.84, 0.005);
  EXPECT_NEAR(units::m3_per_s_to_lpm(metering_flow(am, dp, rho)), 3.78, 0.005);
}

TEST(EhValve, DeadbandEventsAreLocatedAtTheEdgesOfARamp) {
  // A slow ramp through the deadband: x_spool = r (t - T) once the start transient has died,
  // T = 2 zeta/w_amp + 2 zeta/w_cv (the lag of G_v to a ramp).
  const EhValveParams p = design20();
  const double T = 2 * 0.7 / (2 * kPi * 100) + 2 * 0.7 / (2 * kPi * 20);
  for (double r : {0.1, -0.1}) {
    const auto res = drive(
        p, [r](double t) { return r * t; }, 0.3, 1e-3);
    const std::string name = r > 0 ? "valve.deadband_upper" : "valve.deadband_lower";
    int found = 0;
    for (const auto& e : res.events) {
      if (e.name != name) continue;
      ++found;
      EXPECT_NEAR(e.t, p.deadband / std::abs(r) + T, 1e-6) << name;
      EXPECT_EQ(e.direction, r > 0 ? 1 : -1);
      EXPECT_TRUE(e.reset);  // the jump form restarts the integrator
    }
    EXPECT_EQ(found, 1) << name;
    // x_v is 0 before the edge and jumps to +-0.015 after it (8.9 as printed).
    const double te = p.deadband / std::abs(r) + T;
    for (size_t k = 0; k < res.t.size(); ++k) {
      const double t = res.t[k], xv = res.values[2][k];
      if (t < te - 2e-3) {
        EXPECT_EQ(xv, 0.0) << t;
      } else if (t > te + 1e-3 && t < te + 2e-3) {
        EXPECT_NEAR(std::abs(xv), p.deadband, 1e-3) << t;
      }
    }
  }
}

TEST(EhValve, HeldExactlyAtTheStopTheRunCarriesOn) {
  // Command exactly 1 (a clamped controller, "fully open A to T"): the spool settles on the
  // stop, where a root function at exactly zero would stall CVODE's event location.
  for (const EhValveParams& p : {design20(), moog()}) {
    const auto r = drive(
        p, [](double t) { return t > 0 ? 1.0 : 0.0; }, 0.5, 1e-3);
    EXPECT_NEAR(r.values[0].back(), 1.0, 1e-6);
    EXPECT_EQ(r.values[2].back(), 1.0);
    // Full opening D -> T at p_D = 5 bar gauge.
    EXPECT_NEAR(r.values[3].back(), -metering_flow(p.area, 5e5, 850.0), 1e-12);
  }
}

// A control chamber of fixed volume on a fixed supply: p_D' = K / V q_d.
class Chamber final : public engine::Component {
 public:
  Chamber() : Component("plant") {
    add_state({.name = "p_d", .unit = "Pa", .atol = 1e-2, .typical = 1e5});
    add_input({.name = "q_d", .unit = "m^3/s", .feedthrough = false});
    add_output({"p_a_gauge", "Pa"});
    add_output({"p_d_gauge", "Pa"});
  }
  void initial_state(double* x) const override { x[0] = 5e5; }
  bool evaluate_outputs(const engine::Context& c, engine::Scratch*, double* y) const override {
    y[0] = 10e5;
    y[1] = c.x[0];
    return true;
  }
  bool derivatives(const engine::Context& c, engine::Scratch*, double* xdot) const override {
    xdot[0] = 1e9 / 1e-4 * c.u[0];
    return true;
  }
};

TEST(EhValve, WiredToAPlantItsFlowFillsOrDrainsTheControlChamber) {
  for (double u : {-0.5, 0.5}) {
    engine::SystemBuilder b("plant");
    b.add(std::make_unique<Chamber>());
    b.add(std::make_unique<Source>(
        "src", std::vector<std::pair<std::string, Source::Fn>>{{"u", [u](double) { return u; }}}));
    PlantSignals plant;
    plant.p_a_gauge = "plant.p_a_gauge";
    plant.p_d_gauge = "plant.p_d_gauge";
    plant.q_d_input = "plant.q_d";
    add_eh_valve(b, "valve", design20(), 850.0, "src.u", plant);
    auto sys = b.build();
    engine::TransientOptions o;
    o.t_end = 0.2;
    o.dt_out = 0.01;
    o.outputs = {"plant.p_d_gauge"};
    const auto r = engine::run_transient(*sys, o);
    // x_v < 0: A -> D fills D towards p_A; x_v > 0: D -> T drains it towards tank.
    EXPECT_NEAR(r.values[0].back(), u < 0 ? 10e5 : 0.0, 1e3) << u;
  }
}

TEST(EhValve, ShiftedOverlapIsContinuousAndReachesFullOpening) {
  EhValveParams p = design20();
  p.deadband = 0.03;
  p.deadband_form = DeadbandForm::kShiftedOverlap;
  double s;
  EXPECT_EQ(deadband_saturation(p, 0.03), 0.0);
  EXPECT_NEAR(deadband_saturation(p, 0.03 + 1e-9), 0.0, 1e-8);
  EXPECT_DOUBLE_EQ(deadband_saturation(p, 1.0, &s), 1.0);
  EXPECT_DOUBLE_EQ(deadband_saturation(p, -0.515, &s), -0.5);
  EXPECT_DOUBLE_EQ(s, 1 / 0.97);
  EXPECT_DOUBLE_EQ(deadband_saturation(p, 1.3, &s), 1.0);
  EXPECT_EQ(s, 0.0);
  // No restart at its (kink) edges.
  EhValveSpool v("valve", p, 850);
  double x[2] = {0.03, 0};
  EXPECT_FALSE(v.on_event(0.0, 1, 1, x));
  p.deadband_form = DeadbandForm::kJump;
  EhValveSpool vj("valve", p, 850);
  EXPECT_TRUE(vj.on_event(0.0, 1, 1, x));
  EXPECT_FALSE(vj.on_event(0.0, 3, 1, x));  // the stop is a kink in either form
  // Without a deadband x_v = x through zero, in either form.
  p.deadband = 0;
  for (DeadbandForm f : {DeadbandForm::kJump, DeadbandForm::kShiftedOverlap}) {
    p.deadband_form = f;
    EXPECT_EQ(deadband_saturation(p, 0.0, &s), 0.0);
    EXPECT_EQ(s, 1.0);
    EXPECT_EQ(deadband_saturation(p, -0.25), -0.25);
  }
}

// Central differences of one component's derivatives and outputs against its analytic blocks.
void check_component_jacobian(const engine::Component& c, std::vector<double> x,
                              std::vector<double> u) {
  const int nx = c.num_states(), nu = c.num_inputs(), ny = c.num_outputs();
  engine::JacobianBlocks J;
  J.fx = Eigen::MatrixXd::Zero(nx, nx);
  J.fu = Eigen::MatrixXd::Zero(nx, nu);
  J.gx = Eigen::MatrixXd::Zero(ny, nx);
  J.gu = Eigen::MatrixXd::Zero(ny, nu);
  J.u_known.assign(nu, 0);
  J.u_own.assign(nu, 0);
  ASSERT_TRUE(c.jacobian({0.0, x.data(), u.data()}, nullptr, J));
  auto eval = [&](const std::vector<double>& xx, const std::vector<double>& uu,
                  std::vector<double>& f, std::vector<double>& g) {
    f.assign(nx, 0);
    g.assign(ny, 0);
    ASSERT_TRUE(c.evaluate_outputs({0.0, xx.data(), uu.data()}, nullptr, g.data()));
    ASSERT_TRUE(c.derivatives({0.0, xx.data(), uu.data()}, nullptr, f.data()));
  };
  std::vector<double> fp, fm, gp, gm;
  for (int j = 0; j < nx + nu; ++j) {
    auto xp = x, xm = x;
    auto up = u, um = u;
    const bool is_x = j < nx;
    double& vp = is_x ? xp[j] : up[j - nx];
    double& vm = is_x ? xm[j] : um[j - nx];
    const double h = 1e-6 * std::max(1.0, std::abs(vp));
    vp += h;
    vm -= h;
    eval(xp, up, fp, gp);
    eval(xm, um, fm, gm);
    if (!is_x) {
      EXPECT_TRUE(J.u_known[j - nx]);
    }
    for (int i = 0; i < nx; ++i) {
      const double fd = (fp[i] - fm[i]) / (2 * h), an = is_x ? J.fx(i, j) : J.fu(i, j - nx);
      EXPECT_NEAR(an, fd, 1e-6 * (std::abs(fd) + 1e-3)) << "df" << i << "/d" << j;
    }
    for (int i = 0; i < ny; ++i) {
      const double fd = (gp[i] - gm[i]) / (2 * h), an = is_x ? J.gx(i, j) : J.gu(i, j - nx);
      EXPECT_NEAR(an, fd, 1e-5 * std::abs(fd) + 1e-14) << "dg" << i << "/d" << j;
    }
  }
}

TEST(EhValve, AnalyticJacobianMatchesFiniteDifferences) {
  EhValveParams p = moog();  // slew limited, shifted overlap
  EhValveSpool v("valve", p, 860.0);
  // Open to A, open to T, and a large velocity demand (slew limit active), with both the
  // switching tanh(100 x_v) and the pressure terms live.
  check_component_jacobian(v, {-0.3, 12.0}, {0.5, 11e5, 4e5});
  check_component_jacobian(v, {0.45, -30.0}, {-0.8, 9e5, 6e5});
  check_component_jacobian(v, {0.05, 3.0}, {0.9, 9e5, 6e5});
  p.slew_rate = 0;
  p.deadband_form = DeadbandForm::kJump;
  EhValveSpool lin("valve", p, 850.0);
  check_component_jacobian(lin, {0.2, 1.0}, {-0.1, 3e5, 8e5});  // p_D > p_A: reverse flow
}

TEST(EhValve, ComposedSystemJacobianMatchesDifferencesOfItsRhs) {
  engine::SystemBuilder b("jac");
  b.add(std::make_unique<Source>("src", std::vector<std::pair<std::string, Source::Fn>>{
                                            {"u", [](double t) { return 0.6 * std::sin(40 * t); }},
                                            {"p_a", [](double) { return 10e5; }},
                                            {"p_d", [](double) { return 5e5; }}}));
  add_eh_valve(b, "valve", moog(), 850.0, "src.u", "src.p_a", "src.p_d");
  auto sys = b.build();
  const int n = sys->size();
  ASSERT_EQ(n, 4);  // two amplifier states, x_spool, v_spool
  std::vector<double> y = {0.1, -0.2, 0.3, 25.0}, f(n), fp(n), fm(n);
  ASSERT_TRUE(sys->rhs(0.01, y.data(), f.data()));
  Eigen::MatrixXd J(n, n);
  ASSERT_TRUE(sys->jacobian(0.01, y.data(), f.data(), J));
  for (int j = 0; j < n; ++j) {
    auto a = y, c = y;
    const double h = 1e-6 * std::max(1.0, std::abs(y[j]));
    a[j] += h;
    c[j] -= h;
    sys->rhs(0.01, a.data(), fp.data());
    sys->rhs(0.01, c.data(), fm.data());
    for (int i = 0; i < n; ++i)
      EXPECT_NEAR(J(i, j), (fp[i] - fm[i]) / (2 * h),
                  1e-6 * (1 + std::abs(J(i, j))) + 1e-14 * (std::abs(fp[i]) + std::abs(fm[i])) / h)
          << "J(" << i << ", " << j << ")";  // the last term: rounding of f in the difference
  }
}

TEST(EhValve, BadParametersAreRefusedWithTheField) {
  EhValveParams p = design20();
  p.area = 0;
  try {
    EhValveSpool v("valve", p, 850);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("area"), std::string::npos) << e.what();
  }
  p = design20();
  p.deadband = 0.6;
  EXPECT_NE(p.IsValid().find("deadband"), std::string::npos);
}

}  // namespace
}  // namespace vdvp::control

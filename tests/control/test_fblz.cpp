// The cascaded feedback-linearising control of Ch. 9: the valve model's gain h1 and the Lie
// derivatives against finite differences, the spring's k' against 9.20 as printed, the closed
// loops on a plant that is the controller's own model (9.1-9.3, 9.17-9.19) with their decay
// rates measured, the cascade with the printed (inverted) pole placement, and the supervisory
// feedforward against 8.23 and the constants of 9.28.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <iostream>
#include <memory>
#include <numbers>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/fblz.hpp"
#include "engine/spring.hpp"
#include "engine/stator.hpp"
#include "engine/transient.hpp"
#include "solvers/transfer_function.hpp"

namespace vdvp::control {
namespace {

using engine::Context;
using engine::Scratch;
constexpr double kPi = std::numbers::pi;

FblzValveModel valve_model() {
  FblzValveModel m;
  m.omega = 2 * kPi * 20;
  m.zeta = 0.7;
  m.area = 12.15e-6;
  m.rho = 850;
  m.dp_min = 0.1e5;
  return m;
}

// --- the plant that is the controller's model, written here from the printed equations ---------

// (9.1)-(9.3), the damped sign of 9.2: states x1 = x_v, x2 = x_v'; input u; output q_d.
class ValvePlant final : public engine::Component {
 public:
  ValvePlant(const FblzValveModel& m, double x1, double x2)
      : Component("valve"), m_(m), x10_(x1), x20_(x2) {
    add_state({"x1", "-", 1e-10, -10, 10, 1.0});
    add_state({"x2", "1/s", 1e-8, -1e5, 1e5, 100.0});
    add_input({"u", "-", false, 1.0});
    add_input({"p_a", "Pa", true, 1e6});
    add_input({"p_d", "Pa", true, 1e6});
    add_output({"q_d", "m^3/s"});
  }
  void initial_state(double* x) const override {
    x[0] = x10_;
    x[1] = x20_;
  }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    const double x1 = c.x[0], pa = c.u[1], pd = c.u[2];
    const double sgn = x1 > 0 ? 1.0 : -1.0;
    auto S = [&](double dp) { return std::tanh(dp) * std::sqrt(2 * std::abs(dp) / m_.rho); };
    y[0] = m_.area * std::abs(x1) * ((1 - sgn) / 2 * S(pa - pd) - (1 + sgn) / 2 * S(pd));  // (9.3)
    return true;
  }
  bool derivatives(const Context& c, Scratch*, double* xdot) const override {
    const double w = m_.omega;
    xdot[0] = c.x[1];
    xdot[1] = -w * w * c.x[0] - 2 * m_.zeta * w * c.x[1] + w * w * c.u[0];  // (9.2), damped
    return true;
  }

 private:
  FblzValveModel m_;
  double x10_, x20_;
};

// (9.17)-(9.18): states beta, beta', p_D; inputs q_d and m1 (exogenous); outputs k_mix (held
// constant), v_d. The spring moment is the engine's (6.1, 6.7).
class DisplacementPlant final : public engine::Component {
 public:
  DisplacementPlant(const engine::AdjustmentSystem& a, double k_mix, double beta0, double pd0)
      : Component("plant"), a_(a), k_(k_mix), b0_(beta0), p0_(pd0) {
    add_state({"beta", "rad", 1e-12, -1, 1, 0.1});
    add_state({"beta_dot", "rad/s", 1e-9, -1e4, 1e4, 1.0});
    add_state({"p_d", "Pa", 1e-3, -1e8, 1e8, 1e5});
    add_input({"q_d", "m^3/s", false, 1e-4});
    add_input({"m1", "N m", false, 1.0});
    add_output({"k_mix", "Pa"});
    add_output({"v_d", "m^3"});
  }
  void initial_state(double* x) const override {
    x[0] = b0_;
    x[1] = 0;
    x[2] = p0_;
  }
  double v_d(double beta) const { return a_.dVD_dbeta * beta + a_.V_D0; }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    y[0] = k_;
    y[1] = v_d(c.x[0]);
    return true;
  }
  bool derivatives(const Context& c, Scratch*, double* xdot) const override {
    const double beta = c.x[0], bd = c.x[1], pd = c.x[2];
    xdot[0] = bd;
    xdot[1] = (engine::spring_moment(a_, beta) - a_.C_S * bd + a_.tau_rc * pd + c.u[1]) / a_.I_S;
    xdot[2] = k_ / v_d(beta) * (c.u[0] - a_.dVD_dbeta * bd);  // (9.18) third row, 8.13
    return true;
  }

 private:
  engine::AdjustmentSystem a_;
  double k_, b0_, p0_;
};

// Outputs given as functions of time.
class Source final : public engine::Component {
 public:
  explicit Source(std::vector<std::pair<std::string, std::function<double(double)>>> f)
      : Component("src"), f_(std::move(f)) {
    for (const auto& [n, g] : f_) add_output({n, "-"});
  }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    for (size_t k = 0; k < f_.size(); ++k) y[k] = f_[k].second(c.t);
    return true;
  }

 private:
  std::vector<std::pair<std::string, std::function<double(double)>>> f_;
};

std::function<double(double)> constant(double v) {
  return [v](double) { return v; };
}

engine::TransientResult run(engine::System& sys, double t_end, double dt,
                            std::vector<std::string> outputs) {
  engine::TransientOptions o;
  o.t_end = t_end;
  o.dt_out = dt;
  o.outputs = std::move(outputs);
  o.ode.rtol = 1e-9;
  o.ode.max_step = dt;
  return engine::run_transient(sys, o);
}

// The decay rate lambda of e(t) ~ (c0 + c1 t + ... + c_m t^m) exp(-lambda t) (a pole of
// multiplicity m + 1), by least squares in c and a golden-section search in log lambda.
struct DecayFit {
  double lambda = 0, rel_residual = 0;
  Eigen::VectorXd c;
};
DecayFit fit_decay(const std::vector<double>& t, const std::vector<double>& e, int m, double lo,
                   double hi) {
  const int n = static_cast<int>(t.size());
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) y[i] = e[i];
  auto solve = [&](double lam, Eigen::VectorXd* c) {
    Eigen::MatrixXd A(n, m + 1);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k <= m; ++k) A(i, k) = std::pow(t[i], k) * std::exp(-lam * t[i]);
    const Eigen::VectorXd s = A.colPivHouseholderQr().solve(y);
    if (c) *c = s;
    return (A * s - y).norm() / y.norm();
  };
  // A coarse scan brackets the global minimum, golden sections refine it.
  const int n_scan = 400;
  int best = 0;
  double best_r = 1e300;
  for (int k = 0; k <= n_scan; ++k) {
    const double r = solve(lo * std::pow(hi / lo, double(k) / n_scan), nullptr);
    if (r < best_r) best_r = r, best = k;
  }
  double a = std::log(lo) + std::log(hi / lo) * std::max(best - 1, 0) / n_scan;
  double b = std::log(lo) + std::log(hi / lo) * std::min(best + 1, n_scan) / n_scan;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 200; ++it) {
    const double x1 = b - g * (b - a), x2 = a + g * (b - a);
    if (solve(std::exp(x1), nullptr) < solve(std::exp(x2), nullptr))
      b = x2;
    else
      a = x1;
  }
  DecayFit f;
  f.lambda = std::exp((a + b) / 2);
  f.rel_residual = solve(f.lambda, &f.c);
  return f;
}

// --- valve model -------------------------------------------------------------------------------

TEST(FblzValve, GainMatchesDifferencesOfTheFlowOnBothSpoolSides) {
  const FblzValveModel m = valve_model();
  const double pa = 12e5, pd = 4e5;
  for (double x1 : {-0.8, -0.3, -0.02, 0.02, 0.3, 0.8}) {
    const double d = 1e-6;
    const double fd =
        (fblz_valve_flow(m, x1 + d, pa, pd) - fblz_valve_flow(m, x1 - d, pa, pd)) / (2 * d);
    EXPECT_NEAR(fblz_valve_gain(m, x1, pa, pd), fd, 1e-8 * std::abs(fd)) << x1;
    EXPECT_LT(fblz_valve_gain(m, x1, pa, pd), 0) << "both edges: opening x1 lowers Q_D";
  }
  // sgn(0) := -1: at x1 = 0 the gain is the A -> D edge's, the derivative from the left.
  const double d = 1e-7;
  EXPECT_NEAR(fblz_valve_gain(m, 0.0, pa, pd),
              (fblz_valve_flow(m, 0.0, pa, pd) - fblz_valve_flow(m, -d, pa, pd)) / d,
              1e-8 * std::abs(fblz_valve_gain(m, 0.0, pa, pd)));
  EXPECT_NEAR(fblz_valve_gain(m, 0.0, pa, pd), -m.area * std::sqrt(2 * (pa - pd) / m.rho), 1e-15);
}

TEST(FblzValve, FloorHoldsTheGainWhereTheTankEdgeVanishes) {
  const FblzValveModel m = valve_model();
  const double floor = m.area * std::sqrt(2 * m.dp_min / m.rho);
  // Draining D to tank (x1 > 0) at p_D -> 0: 9.7 goes to zero, the floor holds it.
  for (double pd : {0.0, 50.0, 2e3}) {
    EXPECT_LT(std::abs(fblz_valve_gain(m, 0.4, 10e5, pd)), floor) << pd;
    EXPECT_DOUBLE_EQ(fblz_valve_gain_floored(m, 0.4, 10e5, pd), -floor) << pd;
  }
  // Above dp_min the floor does not act.
  EXPECT_DOUBLE_EQ(fblz_valve_gain_floored(m, 0.4, 10e5, 3e5), fblz_valve_gain(m, 0.4, 10e5, 3e5));
  EXPECT_DOUBLE_EQ(fblz_valve_gain_floored(m, -0.4, 10e5, 3e5),
                   fblz_valve_gain(m, -0.4, 10e5, 3e5));
  // The floored flow difference still matches the model where the floor acts only marginally.
  EXPECT_NEAR(fblz_valve_gain_floored(m, 0.4, 10e5, 0.1e5), -floor, 1e-12 * floor);
}

TEST(FblzValve, LieDerivativesMatchDifferencesAlongTheVectorField) {
  const FblzValveModel m = valve_model();
  const double pa = 12e5, pd = 4e5;
  for (auto [x1, x2] : {std::pair{-0.4, 30.0}, std::pair{0.25, -12.0}, std::pair{0.6, 55.0}}) {
    // f(x) = [x2, drift]; along x + s f(x), dh/ds = L_f h and d(L_f h)/ds = L_f^2 h.
    const double f1 = x2, f2 = fblz_valve_drift(m, x1, x2);
    const double s = 1e-7;
    auto h = [&](double sgn) { return fblz_valve_flow(m, x1 + sgn * s * f1, pa, pd); };
    auto lfh = [&](double sgn) {
      const double a = x1 + sgn * s * f1, b = x2 + sgn * s * f2;
      return fblz_valve_gain(m, a, pa, pd) * b;
    };
    const double h1 = fblz_valve_gain(m, x1, pa, pd);
    EXPECT_NEAR(h1 * x2, (h(1) - h(-1)) / (2 * s), 1e-7 * std::abs(h1 * x2));
    EXPECT_NEAR(h1 * f2, (lfh(1) - lfh(-1)) / (2 * s), 1e-7 * std::abs(h1 * f2));
  }
  // The printed +2 zeta omega of 9.2 is unstable, the damped form is not.
  const double w = m.omega;
  Eigen::Matrix2d printed, damped;
  printed << 0, 1, -w * w, 2 * m.zeta * w;
  damped << 0, 1, -w * w, -2 * m.zeta * w;
  EXPECT_GT(printed.eigenvalues().real().maxCoeff(), 0);
  EXPECT_LT(damped.eigenvalues().real().maxCoeff(), 0);
  EXPECT_DOUBLE_EQ(fblz_valve_drift(m, 0.3, 10.0), damped(1, 0) * 0.3 + damped(1, 1) * 10.0);
}

// --- displacement model -------------------------------------------------------------------------

TEST(FblzDisplacement, TermsAreTheModelOf918AndTheirPartials) {
  const engine::AdjustmentSystem a;
  const double K = 8e8, m1 = -2.5;
  for (auto [beta, bd, pd] :
       {std::tuple{0.03, 0.4, 3e5}, std::tuple{0.075, -1.2, 8e5}, std::tuple{0.095, 2.0, 1.5e5}}) {
    const double vd = a.dVD_dbeta * beta + a.V_D0;
    const FblzDisplacementTerms t = fblz_displacement_terms(a, beta, bd, pd, m1, K, vd);
    // (9.18) spelled out with the printed spring law (6.7) and +M_1*.
    const double k = a.spring.a - a.spring.b * std::tanh(a.spring.c * beta - a.spring.d);
    const double f2 =
        (a.b_L * k * (a.l_f - (a.b_L * std::sin(beta) + a.l_0)) - a.C_S * bd + a.tau_rc * pd + m1) /
        a.I_S;
    EXPECT_NEAR(t.f2, f2, 1e-10 * std::abs(f2) + 1e-9);
    EXPECT_DOUBLE_EQ(t.g3, K / vd);
    EXPECT_DOUBLE_EQ(t.f3, -K / vd * a.dVD_dbeta * bd);
    // The partials (9.20-9.22) against differences of f2.
    auto F2 = [&](double b, double v, double p) {
      return fblz_displacement_terms(a, b, v, p, m1, K, vd).f2;
    };
    const double db = 1e-7, dv = 1e-5, dp = 1.0;
    EXPECT_NEAR(t.a1, (F2(beta + db, bd, pd) - F2(beta - db, bd, pd)) / (2 * db),
                1e-6 * std::abs(t.a1));
    EXPECT_NEAR(t.a2, (F2(beta, bd + dv, pd) - F2(beta, bd - dv, pd)) / (2 * dv),
                1e-6 * std::abs(t.a2));
    EXPECT_NEAR(t.a3, (F2(beta, bd, pd + dp) - F2(beta, bd, pd - dp)) / (2 * dp),
                1e-6 * std::abs(t.a3));
    EXPECT_DOUBLE_EQ(t.a2, -a.C_S / a.I_S);
    EXPECT_DOUBLE_EQ(t.a3, a.tau_rc / a.I_S);
    // L_f^3 h (9.23) = d f2 / ds along [x2, f2, f3] (M_1* exogenous, held).
    const double s = 1e-8;
    const double fd = (F2(beta + s * bd, bd + s * t.f2, pd + s * t.f3) -
                       F2(beta - s * bd, bd - s * t.f2, pd - s * t.f3)) /
                      (2 * s);
    const double lf3 = t.a1 * bd + t.a2 * t.f2 + t.a3 * t.f3;
    EXPECT_NEAR(lf3, fd, 1e-5 * std::abs(lf3));
  }
}

TEST(FblzDisplacement, SpringSlopeIsThePrinted920InSIUnits) {
  // 9.20 prints k' = -210 sech^2(60 x1 - 4.08), i.e. N/(mm rad); the engine's spring law (6.7)
  // gives -b c sech^2(c beta - d) = -3.5e3 * 60 = -2.1e5 N/(m rad). They agree to round-off once
  // the printed value is scaled by 1e3 (mm -> m).
  const engine::AdjustmentSystem a;
  double worst = 0;
  for (double beta = 0.0; beta <= 0.1; beta += 0.0025) {
    const double sech = 1 / std::cosh(60 * beta - 4.08);
    const double printed_si = -210 * units::n_per_mm_to_n_per_m(1.0) * sech * sech;
    const double engine_kp = a.spring.rate_dbeta(beta);
    worst = std::max(worst, std::abs(engine_kp - printed_si) / std::abs(printed_si));
    // a1 (9.20) with the printed slope in SI equals the engine's spring_moment_dbeta / I_S.
    const double comp = engine::spring_compression(a, beta);
    const double a1_printed =
        (a.b_L * printed_si * comp - a.b_L * a.b_L * a.spring.rate(beta) * std::cos(beta)) / a.I_S;
    const double a1 = fblz_displacement_terms(a, beta, 0, 0, 0, 1e9, 1e-5).a1;
    EXPECT_NEAR(a1, a1_printed, 1e-12 * std::abs(a1_printed)) << beta;
    // Read as printed (N/(mm rad) taken for SI) the slope term would be 1000 times too small.
    const double a1_unscaled = (a.b_L * (-210 * sech * sech) * comp -
                                a.b_L * a.b_L * a.spring.rate(beta) * std::cos(beta)) /
                               a.I_S;
    if (beta > 0.06 && beta < 0.08) {
      EXPECT_GT(std::abs(a1 - a1_unscaled), 1e-3 * std::abs(a1));
    }
  }
  EXPECT_LT(worst, 1e-13) << "engine k' vs 9.20 printed x 1e3";
  std::cout << "[fblz] k' engine vs 9.20 printed (x1e3, SI): worst relative difference " << worst
            << "\n";
}

// --- closed loops on the model plant -------------------------------------------------------------

TEST(FblzClosedLoop, FlowErrorDecaysWithTheDoublePoleAt40Hz) {
  const FblzValveModel m = valve_model();
  const double pa = 12e5, pd = 4e5;
  const double q_ref = fblz_valve_flow(m, -0.3, pa, pd);  // A -> D, the spool stays at x1 < 0
  engine::SystemBuilder b("flow loop");
  b.add(std::make_unique<Source>(
      std::vector<std::pair<std::string, std::function<double(double)>>>{{"p_a", constant(pa)},
                                                                         {"p_d", constant(pd)},
                                                                         {"q_r", constant(q_ref)},
                                                                         {"q_r1", constant(0)},
                                                                         {"q_r2", constant(0)}}));
  b.add(std::make_unique<ValvePlant>(m, -0.05, 0.0));
  b.add(std::make_unique<FblzFlowController>("flow", m, 40.0, -0.01));
  b.connect("src.p_a", "valve.p_a");
  b.connect("src.p_d", "valve.p_d");
  b.connect("valve.x1", "flow.x_v");
  b.connect("valve.x2", "flow.x_v_dot");
  b.connect("src.p_a", "flow.p_a");
  b.connect("src.p_d", "flow.p_d");
  b.connect("src.q_r", "flow.q_r");
  b.connect("src.q_r1", "flow.q_r1");
  b.connect("src.q_r2", "flow.q_r2");
  b.connect("flow.u", "valve.u");
  auto sys = b.build();
  const auto r = run(*sys, 0.04, 1e-4, {"flow.eps", "valve.q_d"});
  // The controller's model flow is the plant's (same model).
  for (size_t i = 0; i < r.t.size(); ++i)
    EXPECT_NEAR(r.values[0][i] + q_ref, r.values[1][i], 1e-12);
  const DecayFit f = fit_decay(r.t, r.values[0], 1, 10, 1e4);
  const double design = 2 * kPi * 40;
  std::cout << "[fblz] flow loop: fitted double pole " << f.lambda / (2 * kPi)
            << " Hz (design 40), residual " << f.rel_residual << "\n";
  EXPECT_NEAR(f.lambda, design, 2e-3 * design);
  EXPECT_LT(f.rel_residual, 1e-4);
  // Started at rest (eps' = 0): eps = eps0 (1 + a t) e^{-a t}, so c1 = a c0.
  EXPECT_NEAR(f.c[1] / f.c[0], design, 5e-3 * design);
  // A simple pole would not fit: with the linear term dropped the residual is large.
  EXPECT_GT(fit_decay(r.t, r.values[0], 0, 10, 1e4).rel_residual, 1e-2);
}

struct DispSetup {
  engine::AdjustmentSystem a;
  double K = 2e8;  // a few % air at a few bar: keeps the hydraulic mode near 2 kHz
  double beta0 = 0.08, beta_ref = 0.07;
  double m1_mean = -3.0, m1_amp = 1.0, m1_hz = 350.0;  // 7/rev at 3000 rpm
  double m1(double t) const { return m1_mean + m1_amp * std::sin(2 * kPi * m1_hz * t); }
  double hold_pd() const {
    return engine::holding_pressure(a, engine::spring_moment(a, beta0), m1_mean);
  }
};

// The displacement law with an ideal valve (Q_D = Q_ref) on 9.17-9.18.
std::unique_ptr<engine::System> displacement_loop(const DispSetup& s, bool keep, double pole_hz) {
  engine::SystemBuilder b("displacement loop");
  b.add(std::make_unique<Source>(std::vector<std::pair<std::string, std::function<double(double)>>>{
      {"m1", [s](double t) { return s.m1(t); }},
      {"b_r", constant(s.beta_ref)},
      {"zero", constant(0)}}));
  b.add(std::make_unique<DisplacementPlant>(s.a, s.K, s.beta0, s.hold_pd()));
  b.add(std::make_unique<FblzDisplacementController>("disp", s.a, pole_hz, -0.001, keep));
  b.connect("src.m1", "plant.m1");
  b.connect("disp.q_ref", "plant.q_d");
  b.connect("plant.beta", "disp.beta");
  b.connect("plant.beta_dot", "disp.beta_dot");
  b.connect("plant.p_d", "disp.p_d");
  b.connect("src.m1", "disp.m1");
  b.connect("plant.k_mix", "disp.k_mix");
  b.connect("plant.v_d", "disp.v_d");
  b.connect("src.b_r", "disp.b_r");
  b.connect("src.zero", "disp.b_r1");
  b.connect("src.zero", "disp.b_r2");
  b.connect("src.zero", "disp.b_r3");
  return b.build();
}

TEST(FblzClosedLoop, DisplacementErrorDecaysWithTheTriplePoleAt160HzWhenTheChamberTermIsKept) {
  DispSetup s;
  s.m1_amp = 0;  // the ripple's derivative is not cancelled (next test)
  auto sys = displacement_loop(s, true, 160.0);
  const auto r = run(*sys, 0.015, 2e-5, {"disp.eps"});
  const DecayFit f = fit_decay(r.t, r.values[0], 2, 10, 1e5);
  const double g = 2 * kPi * 160;
  std::cout << "[fblz] displacement loop (f3 kept): fitted triple pole " << f.lambda / (2 * kPi)
            << " Hz (design 160), residual " << f.rel_residual << "\n";
  EXPECT_NEAR(f.lambda, g, 2e-3 * g);
  EXPECT_LT(f.rel_residual, 1e-4);
  // At rest in its holding state: eps0' = eps0'' = 0 gives c = eps0 (1, g, g^2 / 2).
  EXPECT_NEAR(f.c[0], s.beta0 - s.beta_ref, 1e-6);
  EXPECT_NEAR(f.c[1] / f.c[0], g, 5e-3 * g);
  EXPECT_NEAR(f.c[2] / f.c[0], g * g / 2, 1e-2 * g * g / 2);
  EXPECT_GT(fit_decay(r.t, r.values[0], 1, 10, 1e5).rel_residual, 1e-2) << "not a double pole";
}

TEST(FblzClosedLoop, TheRipplesDerivativeIsNotCancelled) {
  // M_1* is exogenous in 9.18 (L1969), so L_f^3 h has no dM_1*/dt: beta''' = v + M_1*'/I_S and
  // the 7/rev ripple drives eps through 1/(s + g)^3 (the oscillations of Fig. 89, L1999).
  DispSetup s;
  s.beta0 = s.beta_ref;
  auto sys = displacement_loop(s, true, 160.0);
  const auto r = run(*sys, 0.03, 1e-5, {"disp.eps"});
  double amp = 0;
  for (size_t i = r.t.size() / 2; i < r.t.size(); ++i)
    amp = std::max(amp, std::abs(r.values[0][i]));
  const double g = 2 * kPi * 160, w = 2 * kPi * s.m1_hz;
  const double predicted = s.m1_amp * w / s.a.I_S / std::pow(std::hypot(w, g), 3);
  std::cout << "[fblz] displacement loop (f3 kept): 350 Hz, 1 N m ripple leaves |eps| = " << amp
            << " rad (predicted " << predicted << ", " << 100 * amp / s.beta_ref
            << " % of beta_ref)\n";
  EXPECT_NEAR(amp, predicted, 0.02 * predicted);
}

TEST(FblzClosedLoop, DroppingTheChamberTermAsPrintedLeavesASlowPole) {
  // 9.25 without (tau_RC/I_S) f3: beta''' = v - c beta' with c = tau_RC V_beta K/(I_S V_D) > 0,
  // so eps''' + 3g eps'' + (3g^2 + c) eps' + g^3 eps = 0. With c >> g^2 one root is near
  // -g^3 / c: the error creeps in ("does eventually converge", L1999). A small step keeps V_D,
  // hence c, nearly constant.
  DispSetup s;
  s.m1_amp = 0;
  s.beta0 = s.beta_ref + 0.001;
  const double g = 2 * kPi * 160;
  const double vd = s.a.dVD_dbeta * s.beta_ref + s.a.V_D0;
  const double c = s.a.tau_rc * s.a.dVD_dbeta * s.K / (s.a.I_S * vd);
  Eigen::Matrix3d comp;
  comp << 0, 1, 0, 0, 0, 1, -g * g * g, -(3 * g * g + c), -3 * g;
  const Eigen::Vector3cd ev = comp.eigenvalues();
  double slow = -1e300;
  for (int k = 0; k < 3; ++k) slow = std::max(slow, ev[k].real());
  auto sys = displacement_loop(s, false, 160.0);
  const auto r = run(*sys, 0.3, 1e-3, {"disp.eps"});
  // Late-time decay rate from the log slope over the last 0.2 s (the fast pair is gone).
  const auto& e = r.values[0];
  const size_t i0 = r.t.size() - 201, i1 = r.t.size() - 1;
  const double rate = -std::log(std::abs(e[i1] / e[i0])) / (r.t[i1] - r.t[i0]);
  std::cout << "[fblz] displacement loop (f3 dropped, as printed): c = " << c
            << " 1/s^2 vs 3g^2 = " << 3 * g * g << "; slow pole predicted " << -slow
            << " 1/s, measured " << rate
            << " 1/s (design 1005 1/s); eps(0.3 s)/eps(0) = " << e[i1] / e[0] << "\n";
  EXPECT_GT(c, 3 * g * g);
  EXPECT_NEAR(rate, -slow, 0.03 * -slow);  // V_D moves with beta: a few % from frozen V_D
  EXPECT_LT(rate, 0.1 * g);
}

// The full cascade on the model plant: beta_d -> 3rd-order filter -> displacement law -> 2nd-order
// filter -> flow law -> valve (9.1-9.3) -> displacement plant (9.17-9.18).
struct CascadeResult {
  bool ok = true;
  std::string what;
  double eps_end = 0, eps_max = 0, eps0 = 0;
  std::vector<double> t, e;  // eps / eps0
  double at(double ts) const { return e[static_cast<size_t>(std::lround(ts / 1e-4))]; }
  // Decay rate from the log ratio over [t0, t1] [1/s].
  double rate(double t0, double t1) const {
    return -std::log(std::abs(at(t1) / at(t0))) / (t1 - t0);
  }
  double max_abs(double t0, double t1) const {
    double m = 0;
    for (size_t i = 0; i < t.size(); ++i)
      if (t[i] >= t0 && t[i] <= t1) m = std::max(m, std::abs(e[i]));
    return m;
  }
  int sign_changes() const {
    int n = 0;
    for (size_t i = 1; i < e.size(); ++i) n += (e[i] > 0) != (e[i - 1] > 0);
    return n;
  }
};
CascadeResult cascade(double flow_hz, double disp_hz, bool keep, double t_end) {
  const DispSetup s;
  const FblzValveModel m = valve_model();
  const double pa = 12e5;
  engine::SystemBuilder b("cascade");
  b.add(std::make_unique<Source>(std::vector<std::pair<std::string, std::function<double(double)>>>{
      {"m1", [s](double t) { return s.m1(t); }},
      {"p_a", constant(pa)},
      {"b_d", constant(s.beta_ref)}}));
  b.add(std::make_unique<DisplacementPlant>(s.a, s.K, s.beta0, s.hold_pd()));
  b.add(std::make_unique<ValvePlant>(m, 0.0, 0.0));
  b.add(std::make_unique<StateVariableFilter>("bref", 3, 5 * disp_hz, s.beta0, "rad"));
  b.add(std::make_unique<FblzDisplacementController>("disp", s.a, disp_hz, -0.001, keep));
  b.add(std::make_unique<StateVariableFilter>("qref", 2, 5 * flow_hz, 0.0, "m^3/s"));
  b.add(std::make_unique<FblzFlowController>("flow", m, flow_hz, -0.01));
  b.connect("src.m1", "plant.m1");
  b.connect("valve.q_d", "plant.q_d");
  b.connect("src.p_a", "valve.p_a");
  b.connect("plant.p_d", "valve.p_d");
  b.connect("src.b_d", "bref.u");
  b.connect("plant.beta", "disp.beta");
  b.connect("plant.beta_dot", "disp.beta_dot");
  b.connect("plant.p_d", "disp.p_d");
  b.connect("src.m1", "disp.m1");
  b.connect("plant.k_mix", "disp.k_mix");
  b.connect("plant.v_d", "disp.v_d");
  b.connect("bref.y", "disp.b_r");
  b.connect("bref.d1", "disp.b_r1");
  b.connect("bref.d2", "disp.b_r2");
  b.connect("bref.d3", "disp.b_r3");
  b.connect("disp.q_ref", "qref.u");
  b.connect("valve.x1", "flow.x_v");
  b.connect("valve.x2", "flow.x_v_dot");
  b.connect("src.p_a", "flow.p_a");
  b.connect("plant.p_d", "flow.p_d");
  b.connect("qref.y", "flow.q_r");
  b.connect("qref.d1", "flow.q_r1");
  b.connect("qref.d2", "flow.q_r2");
  b.connect("flow.u", "valve.u");
  auto sys = b.build();
  CascadeResult cr;
  cr.eps0 = s.beta0 - s.beta_ref;
  try {
    engine::TransientOptions o;
    o.t_end = t_end;
    o.dt_out = 1e-4;
    o.outputs = {"plant.beta"};
    o.ode.rtol = 1e-7;
    o.max_steps = 2000000;
    const auto r = engine::run_transient(*sys, o);
    for (double v : r.values[0]) cr.eps_max = std::max(cr.eps_max, std::abs(v - s.beta_ref));
    cr.eps_end = r.values[0].back() - s.beta_ref;
    cr.t = r.t;
    for (double v : r.values[0]) cr.e.push_back((v - s.beta_ref) / cr.eps0);
    if (!std::isfinite(cr.eps_end)) cr.ok = false;
  } catch (const std::exception& e) {
    cr.ok = false;
    cr.what = e.what();
  }
  return cr;
}

TEST(FblzClosedLoop, CascadeWithThePrintedInvertedPolesAndWithTheOuterLoopSlower) {
  // The notes' warning: the printed outer loop (160 Hz) is faster than the inner flow loop
  // (40 Hz) and the valve (20 Hz). On the model plant (K_mix 2e8 Pa, a 0.01 rad step):
  // (a) chamber term kept: the designed triple pole needs Q_D = Q_ref exactly; the inner loop's
  //     lag times the chamber stiffness c ~ 2.4e8 1/s^2 turns the cascade into a slowly growing
  //     oscillation near 7.7 Hz.
  const CascadeResult kept = cascade(40, 160, true, 0.3);
  ASSERT_TRUE(kept.ok) << kept.what;
  std::cout << "[fblz] cascade 40 Hz inner / 160 Hz outer, f3 kept: " << kept.sign_changes()
            << " sign changes in 0.3 s, |eps|max/eps0 " << kept.max_abs(0.15, 0.3)
            << " over 0.15-0.3 s (no convergence)\n";
  EXPECT_GT(kept.sign_changes(), 3);
  EXPECT_GT(kept.max_abs(0.15, 0.3), 1.0);
  // (b) as printed (f3 dropped): the chamber's own stiffness stays in the loop and the error
  //     creeps down monotonically at about the slow pole of the ideal-valve loop (4.1 1/s).
  const CascadeResult printed = cascade(40, 160, false, 0.3);
  ASSERT_TRUE(printed.ok) << printed.what;
  std::cout << "[fblz] cascade 40 Hz inner / 160 Hz outer, f3 dropped (as printed): monotone, "
            << "decay rate " << printed.rate(0.2, 0.3) << " 1/s, eps(0.3 s)/eps0 "
            << printed.at(0.3) << "\n";
  EXPECT_EQ(printed.sign_changes(), 0);
  EXPECT_NEAR(printed.rate(0.2, 0.3), 4.1, 0.4);
  // (c) outer loop 5x slower than the inner (8 Hz), f3 kept: it converges, monotonically, but
  //     far below its design rate (50 1/s): the inner loop's lag still meets the stiffness.
  const CascadeResult slow = cascade(40, 8, true, 0.3);
  ASSERT_TRUE(slow.ok) << slow.what;
  std::cout << "[fblz] cascade 40 Hz inner / 8 Hz outer, f3 kept: decay rate "
            << slow.rate(0.2, 0.3) << " 1/s (design triple pole 50 1/s), eps(0.3 s)/eps0 "
            << slow.at(0.3) << "\n";
  EXPECT_EQ(slow.sign_changes(), 0);
  EXPECT_GT(slow.rate(0.2, 0.3), 0);
  EXPECT_LT(slow.rate(0.2, 0.3), 0.1 * 2 * kPi * 8);
}

// --- supervisory law ----------------------------------------------------------------------------

TEST(FblzSupervisory, DerivedFeedforwardIsThe823Inverse) {
  // 8.23: p[bar] = 0.01 Q^2 + 0.11 Q, Q in L/min, in SI.
  const double q1 = units::lpm_to_m3_per_s(1.0);
  const double a = units::bar_to_pa(0.01) / (q1 * q1), b = units::bar_to_pa(0.11) / q1;
  for (double p : {1.0, 5.0, 10.0, 18.0})
    for (double n : {800.0, 3000.0, 5500.0}) {
      const double inv = (10 * std::sqrt(p + 0.3025) - 5.5) / (0.025 * n);
      const double ff = fblz_feedforward_derived(units::bar_to_pa(p), units::rpm_to_rad_per_s(n), a,
                                                 b, 0.0, 25e-6);
      EXPECT_NEAR(ff, inv, 1e-12 * inv) << p << " bar " << n << " rpm";
    }
  // a = b = 0: the cycle's flow demand.
  EXPECT_NEAR(fblz_feedforward_derived(5e5, units::rpm_to_rad_per_s(2000), 0, 0,
                                       units::lpm_to_m3_per_s(25), 25e-6),
              0.5, 1e-12);
}

TEST(FblzSupervisory, Printed928ConstantsImplyADifferentLoad) {
  // The flow term of 9.28 is Q = sqrt(227.75 p + 675.34) - 25.99 (L/min, bar), i.e.
  // p = (Q^2 + 51.98 Q + 25.99^2 - 675.34)/227.75 = 0.0043908 Q^2 + 0.22823 Q + 6e-4.
  double lo = 1e9, hi = -1e9;
  for (double p = 1.0; p <= 18.0; p += 0.25) {
    const double n = 2000;
    const double q =
        fblz_feedforward_printed(units::bar_to_pa(p), units::rpm_to_rad_per_s(n)) * 0.025 * n;
    EXPECT_NEAR(0.00439 * q * q + 0.228 * q, p, 0.015) << p;  // the notes' rounded claim
    EXPECT_NEAR((q * q + 51.98 * q + 25.99 * 25.99 - 675.34) / 227.75, p, 1e-9) << p;
    const double q823 = 10 * std::sqrt(p + 0.3025) - 5.5;
    lo = std::min(lo, q / q823 - 1);
    hi = std::max(hi, q / q823 - 1);
  }
  std::cout << "[fblz] 9.28 printed vs 8.23 inverse over 1-18 bar: flow " << 100 * lo << " % to +"
            << 100 * hi << " %\n";
  EXPECT_NEAR(lo, -0.31, 0.01);
  EXPECT_NEAR(hi, 0.16, 0.01);
}

TEST(FblzSupervisory, FeedbackIsThe820PiScaledBehindA2HzLowPass) {
  const auto tf =
      (solvers::TransferFunction::pi(0.05, 0.1) * solvers::TransferFunction::first_order(2.0))
          .normalised();
  // 9.29: (62.83 s + 125.7) / (100 (s^2 + 12.57 s)).
  const solvers::TransferFunction printed({0.6283, 1.257}, {1.0, 12.57, 0.0});
  for (double f : {0.1, 1.0, 2.0, 10.0, 100.0}) {
    const std::complex<double> s(0, 2 * kPi * f);
    EXPECT_NEAR(std::abs(tf(s) / printed(s) - 1.0), 0, 1e-3) << f;  // the 4 printed digits
  }
}

TEST(FblzSupervisory, ReferenceIsTheClampedSumInRadians) {
  FblzParams p;
  FblzSupervisor sup("sup", p);
  double u[8] = {8e5, 7e5, 300, 0, 0, 0, 0.4, 0.05};
  double y[3];
  Context c;
  c.u = u;
  ASSERT_TRUE(sup.evaluate_outputs(c, nullptr, y));
  EXPECT_DOUBLE_EQ(y[FblzSupervisor::kEpBar], 1.0);
  EXPECT_NEAR(y[FblzSupervisor::kBetaD], 5.6 * kPi / 180 * 0.45, 1e-15);
  EXPECT_NEAR(y[FblzSupervisor::kFfRaw], fblz_feedforward_printed(8e5, 300), 1e-15);
  u[6] = 1.7;
  ASSERT_TRUE(sup.evaluate_outputs(c, nullptr, y));
  EXPECT_NEAR(y[FblzSupervisor::kBetaD], 5.6 * kPi / 180, 1e-15);
  u[6] = -0.3;
  ASSERT_TRUE(sup.evaluate_outputs(c, nullptr, y));
  EXPECT_NEAR(y[FblzSupervisor::kBetaD], 5.6 * kPi / 180 * 0.1, 1e-15);
}

// --- state-variable filters ---------------------------------------------------------------------

TEST(FblzFilters, StepResponsesAndDerivativesFollowTheClosedForms) {
  const double f = 50, w = 2 * kPi * f;
  for (int order : {2, 3}) {
    engine::SystemBuilder b("svf");
    b.add(std::make_unique<Source>(
        std::vector<std::pair<std::string, std::function<double(double)>>>{{"one", constant(1)}}));
    b.add(std::make_unique<StateVariableFilter>("svf", order, f, 0.0, "-"));
    b.connect("src.one", "svf.u");
    auto sys = b.build();
    std::vector<std::string> outs = {"svf.y", "svf.d1", "svf.d2"};
    if (order == 3) outs.push_back("svf.d3");
    const auto r = run(*sys, 0.05, 1e-4, outs);
    double worst = 0;
    for (size_t i = 0; i < r.t.size(); ++i) {
      const double x = w * r.t[i], e = std::exp(-x);
      std::vector<double> ref;
      if (order == 2)
        ref = {1 - (1 + x) * e, w * x * e, w * w * (1 - x) * e};
      else
        ref = {1 - (1 + x + x * x / 2) * e, w * x * x / 2 * e, w * w * (x - x * x / 2) * e,
               w * w * w * (1 - 2 * x + x * x / 2) * e};
      for (size_t k = 0; k < ref.size(); ++k)
        worst = std::max(worst, std::abs(r.values[k][i] - ref[k]) / std::pow(w, double(k)));
    }
    EXPECT_LT(worst, 1e-6) << "order " << order;
  }
}

TEST(FblzFilters, ComposedJacobianMatchesDifferencesOfTheRightHandSide) {
  // The filters' analytic blocks and the composer's differences of the laws and the test plant
  // (forward differences: 2e-4 relative), together.
  DispSetup s;
  FblzParams p;
  p.valve = valve_model();
  p.adjustment = s.a;
  engine::SystemBuilder bld("jacobian");
  bld.add(std::make_unique<Source>(
      std::vector<std::pair<std::string, std::function<double(double)>>>{{"m1", constant(-3)},
                                                                         {"omega", constant(300)},
                                                                         {"p_ref", constant(8e5)},
                                                                         {"p_a", constant(9e5)},
                                                                         {"zero", constant(0)}}));
  bld.add(std::make_unique<DisplacementPlant>(s.a, s.K, s.beta0, s.hold_pd()));
  bld.add(std::make_unique<ValvePlant>(p.valve, -0.1, 3.0));
  bld.connect("src.m1", "plant.m1");
  bld.connect("valve.q_d", "plant.q_d");
  bld.connect("src.p_a", "valve.p_a");
  bld.connect("plant.p_d", "valve.p_d");
  PlantSignals ps{"plant.beta", "plant.beta_dot", "src.p_a",   "plant.p_d", "",
                  "src.m1",     "plant.k_mix",    "plant.v_d", "plant.q_d"};
  add_fblz_controller(bld, p, ps, "src.p_ref", {"src.omega", "src.zero", "src.zero", "src.zero"},
                      {"valve.x1", "valve.x2", "valve.u"});
  auto sys = bld.build();
  const int n = sys->size();
  std::vector<double> y(n), f(n), fp(n), fm(n);
  sys->initial_state(y.data());
  // Move every state off its initial value so no term is trivially zero.
  for (int j = 0; j < n; ++j) y[j] += 1e-3 * (j + 1) * (std::abs(y[j]) + 1e-3);
  ASSERT_TRUE(sys->rhs(0.01, y.data(), f.data()));
  Eigen::MatrixXd J(n, n);
  ASSERT_TRUE(sys->jacobian(0.01, y.data(), f.data(), J));
  const auto tol = sys->abs_tolerances();
  for (int j = 0; j < n; ++j) {
    std::vector<double> a = y, c = y;
    const double h = 1e-6 * std::max(std::abs(y[j]), 1e3 * tol[j]);
    a[j] += h;
    c[j] -= h;
    ASSERT_TRUE(sys->rhs(0.01, a.data(), fp.data()));
    ASSERT_TRUE(sys->rhs(0.01, c.data(), fm.data()));
    for (int i = 0; i < n; ++i) {
      const double fd = (fp[i] - fm[i]) / (2 * h);
      EXPECT_NEAR(J(i, j), fd, 2e-4 * std::abs(fd) + 1e-9 * J.row(i).cwiseAbs().maxCoeff())
          << "d f" << i << " / d y" << j;
    }
  }
}

// --- the whole controller wired by add_fblz_controller ------------------------------------------

// A load that takes the theoretical flow: p_A = a Q^2 + b Q, Q = n V_max beta/beta_max.
class TheoreticalLoad final : public engine::Component {
 public:
  TheoreticalLoad(double a, double b, double vmax, double beta_max)
      : Component("load"), a_(a), b_(b), v_(vmax), bm_(beta_max) {
    add_input({"beta", "rad", true, 0.1});
    add_input({"omega", "rad/s", true, 300});
    add_output({"p_a", "Pa"});
  }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    const double q = c.u[1] / (2 * kPi) * v_ * c.u[0] / bm_;
    y[0] = a_ * q * q + b_ * q;
    return true;
  }

 private:
  double a_, b_, v_, bm_;
};

TEST(FblzController, WiredControllerHoldsTheReferenceOnTheModelPlant) {
  DispSetup s;
  FblzParams p;
  p.valve = valve_model();
  p.adjustment = s.a;
  p.feedforward_derived = true;  // otherwise the printed constants of 9.28 and gains as printed
  p.initial_fraction = s.beta0 / p.beta_max;
  const double q1 = units::lpm_to_m3_per_s(1.0);
  const double a = units::bar_to_pa(0.01) / (q1 * q1), b = units::bar_to_pa(0.11) / q1;
  const double omega = units::rpm_to_rad_per_s(2000);
  engine::SystemBuilder bld("fblz on the model plant");
  bld.add(
      std::make_unique<Source>(std::vector<std::pair<std::string, std::function<double(double)>>>{
          {"m1", [s](double t) { return s.m1(t); }},
          {"omega", constant(omega)},
          {"p_ref", constant(8e5)},
          {"load_a", constant(a)},
          {"load_b", constant(b)},
          {"q_demand", constant(0)}}));
  bld.add(std::make_unique<DisplacementPlant>(s.a, s.K, s.beta0, s.hold_pd()));
  bld.add(std::make_unique<ValvePlant>(p.valve, 0.0, 0.0));
  bld.add(std::make_unique<TheoreticalLoad>(a, b, p.displacement_m3_per_rev, p.beta_max));
  bld.connect("plant.beta", "load.beta");
  bld.connect("src.omega", "load.omega");
  bld.connect("src.m1", "plant.m1");
  bld.connect("valve.q_d", "plant.q_d");
  bld.connect("load.p_a", "valve.p_a");
  bld.connect("plant.p_d", "valve.p_d");
  PlantSignals ps;
  ps.beta = "plant.beta";
  ps.beta_dot = "plant.beta_dot";
  ps.p_a_gauge = "load.p_a";
  ps.p_d_gauge = "plant.p_d";
  ps.m1_star = "src.m1";
  ps.k_mix_d = "plant.k_mix";
  ps.v_d = "plant.v_d";
  ps.q_d_input = "plant.q_d";
  PlantInputs pin{"src.omega", "src.load_a", "src.load_b", "src.q_demand"};
  const FblzOutputs out =
      add_fblz_controller(bld, p, ps, "src.p_ref", pin, {"valve.x1", "valve.x2", "valve.u"});
  auto sys = bld.build();
  engine::TransientOptions o;
  o.t_end = 3.0;
  o.dt_out = 1e-3;
  o.outputs = {"load.p_a", out.beta_d, "plant.beta"};
  o.ode.rtol = 1e-7;
  const auto r = engine::run_transient(*sys, o);
  const double p_end = r.values[0].back();
  std::cout << "[fblz] wired controller (as printed, derived feedforward), model plant, 8.23 load, "
               "2000 rpm: p_A(3 s) = "
            << p_end / 1e5 << " bar (p_ref 8), beta_d = " << r.values[1].back() << " rad\n";
  EXPECT_NEAR(p_end, 8e5, 0.05e5);
  // The derived feedforward alone is exact for this load, so the PI's share is small.
  const double ff = fblz_feedforward_derived(8e5, omega, a, b, 0, p.displacement_m3_per_rev);
  EXPECT_NEAR(r.values[1].back(), ff * p.beta_max, 0.02 * ff * p.beta_max);
}

TEST(FblzController, InvalidParametersAndAMissingMeanSignalAreInputErrors) {
  engine::SystemBuilder b("x");
  FblzParams p;
  p.flow_pole_hz = -1;
  PlantSignals ps;
  EXPECT_THROW(add_fblz_controller(b, p, ps, "src.p_ref", {}, {}), InputError);
  FblzParams q;
  q.m1_mean_only = true;
  EXPECT_THROW(add_fblz_controller(b, q, ps, "src.p_ref", {}, {}), InputError);
}

}  // namespace
}  // namespace vdvp::control

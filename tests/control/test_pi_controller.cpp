// The PI law (8.20) on a normalised command: its integral against the closed form, the analytic
// Jacobian, and anti-windup none vs back-calculation on a saturated first-order plant.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/pi_controller.hpp"
#include "engine/transient.hpp"

namespace vdvp::control {
namespace {

using units::bar_to_pa;

// p_ref(t) and, when `plant` is false, p_a_gauge(t) as sources.
class Source final : public engine::Component {
 public:
  using Fn = std::function<double(double)>;
  Source(Fn p_ref, Fn p_a) : Component("src"), p_ref_(std::move(p_ref)), p_a_(std::move(p_a)) {
    add_output({"p_ref", "Pa"});
    add_output({"p_a", "Pa"});
  }
  bool evaluate_outputs(const engine::Context& c, engine::Scratch*, double* y) const override {
    y[0] = p_ref_(c.t);
    y[1] = p_a_ ? p_a_(c.t) : 0.0;
    return true;
  }

 private:
  Fn p_ref_, p_a_;
};

// A first-order pressure plant with a saturating actuator: tau p' = G sat(u) - p, |sat| <= 1.
class SaturatedPlant final : public engine::Component {
 public:
  SaturatedPlant(double gain_pa, double tau) : Component("plant"), g_(gain_pa), tau_(tau) {
    add_state({.name = "p", .unit = "Pa", .atol = 1e-3, .typical = 1e5});
    add_input({.name = "u", .unit = "-", .feedthrough = false});
    add_output({"p_a_gauge", "Pa"});
  }
  bool evaluate_outputs(const engine::Context& c, engine::Scratch*, double* y) const override {
    y[0] = c.x[0];
    return true;
  }
  bool derivatives(const engine::Context& c, engine::Scratch*, double* xdot) const override {
    xdot[0] = (g_ * std::clamp(c.u[0], -1.0, 1.0) - c.x[0]) / tau_;
    return true;
  }

 private:
  double g_, tau_;
};

TEST(PiController, IntegratesTheErrorInBarAsEq820) {
  // e_p = 0.1 bar held: u_v = 5 e + 10 e t (normalised), no clamp under "none".
  engine::SystemBuilder b("pi");
  b.add(std::make_unique<Source>([](double) { return bar_to_pa(6.1); },
                                 [](double) { return bar_to_pa(6.0); }));
  const PiSignals s = add_pi_controller(b, "pi", PiParams{}, "src.p_ref", "src.p_a");
  auto sys = b.build();
  engine::TransientOptions o;
  o.t_end = 2.0;
  o.dt_out = 0.5;
  o.outputs = {s.u_v, s.e_p};
  const auto r = engine::run_transient(*sys, o);
  for (size_t k = 0; k < r.t.size(); ++k) {
    EXPECT_NEAR(r.values[0][k], 0.5 + 1.0 * r.t[k], 1e-6) << r.t[k];
    EXPECT_NEAR(r.values[1][k], bar_to_pa(0.1), 1e-9);
  }
  EXPECT_GT(r.values[0].back(), 2.0);  // "none" as the text: unclamped
  EXPECT_TRUE(r.events.empty());
}

// Central differences of the controller's outputs and derivative against its analytic blocks.
void check_jacobian(const PiController& c, double integral, double p_ref, double p_a) {
  engine::JacobianBlocks J;
  J.fx = Eigen::MatrixXd::Zero(1, 1);
  J.fu = Eigen::MatrixXd::Zero(1, 2);
  J.gx = Eigen::MatrixXd::Zero(2, 1);
  J.gu = Eigen::MatrixXd::Zero(2, 2);
  J.u_known.assign(2, 0);
  J.u_own.assign(2, 0);
  double x[1] = {integral}, u[2] = {p_ref, p_a};
  ASSERT_TRUE(c.jacobian({0, x, u}, nullptr, J));
  auto eval = [&](double xi, double ur, double ua, double* f, double* g) {
    double xx[1] = {xi}, uu[2] = {ur, ua};
    c.evaluate_outputs({0, xx, uu}, nullptr, g);
    c.derivatives({0, xx, uu}, nullptr, f);
  };
  for (int j = 0; j < 3; ++j) {
    const double h = j == 0 ? 1e-6 : 1.0;  // 1 Pa on the pressures
    double fp, fm, gp[2], gm[2];
    double a[3] = {integral, p_ref, p_a}, m[3] = {integral, p_ref, p_a};
    a[j] += h;
    m[j] -= h;
    eval(a[0], a[1], a[2], &fp, gp);
    eval(m[0], m[1], m[2], &fm, gm);
    const double df = (fp - fm) / (2 * h);
    EXPECT_NEAR(j == 0 ? J.fx(0, 0) : J.fu(0, j - 1), df, 1e-7 * (1 + std::abs(df))) << j;
    for (int i = 0; i < 2; ++i) {
      const double dg = (gp[i] - gm[i]) / (2 * h);
      EXPECT_NEAR(j == 0 ? J.gx(i, 0) : J.gu(i, j - 1), dg, 1e-7 * (1 + std::abs(dg)))
          << i << " " << j;
    }
  }
}

TEST(PiController, AnalyticJacobianMatchesFiniteDifferences) {
  PiParams p;
  check_jacobian(PiController("pi", p), 0.3, bar_to_pa(8), bar_to_pa(7.9));
  p.anti_windup = AntiWindup::kBackCalculation;
  p.tracking_time = 0.05;
  const PiController bc("pi", p);
  check_jacobian(bc, 0.3, bar_to_pa(8), bar_to_pa(7.9));   // inside the clamp
  check_jacobian(bc, 0.9, bar_to_pa(8), bar_to_pa(7.5));   // on the upper clamp
  check_jacobian(bc, -0.4, bar_to_pa(6), bar_to_pa(7.0));  // on the lower clamp
}

struct WindupRun {
  double recovery_s = -1;  // after the reference drops, first time within 0.2 bar for good
  double u_max = 0;
};

// The reference asks for 12 bar from a plant that gives at most 10 bar for 1 s (the controller
// saturates and, without anti-windup, winds up), then drops to 5 bar.
WindupRun windup_run(AntiWindup aw) {
  engine::SystemBuilder b("windup");
  b.add(
      std::make_unique<Source>([](double t) { return bar_to_pa(t < 1.0 ? 12.0 : 5.0); }, nullptr));
  b.add(std::make_unique<SaturatedPlant>(bar_to_pa(10.0), 0.02));
  PiParams p;
  p.anti_windup = aw;
  const PiSignals s = add_pi_controller(b, "pi", p, "src.p_ref", "plant.p_a_gauge");
  b.connect(s.u_v, "plant.u");
  auto sys = b.build();
  engine::TransientOptions o;
  o.t_end = 4.0;
  o.dt_out = 1e-3;
  o.outputs = {"plant.p_a_gauge", s.u_v};
  o.ode.max_step = 1e-3;  // the reference step is a source discontinuity
  const auto r = engine::run_transient(*sys, o);
  WindupRun w;
  for (size_t k = 0; k < r.t.size(); ++k) {
    w.u_max = std::max(w.u_max, r.values[1][k]);
    const bool in = std::abs(r.values[0][k] - bar_to_pa(5.0)) < bar_to_pa(0.2);
    if (r.t[k] > 1.0 && !in) w.recovery_s = -1;
    if (r.t[k] > 1.0 && in && w.recovery_s < 0) w.recovery_s = r.t[k] - 1.0;
  }
  return w;
}

TEST(PiController, BackCalculationRecoversFasterThanNoAntiWindup) {
  const WindupRun none = windup_run(AntiWindup::kNone);
  const WindupRun bc = windup_run(AntiWindup::kBackCalculation);
  ASSERT_GT(none.recovery_s, 0.0);
  ASSERT_GT(bc.recovery_s, 0.0);
  // Wound up over 1 s at e = 2 bar (about 20 strokes of integral), "none" needs the plant to
  // undershoot for a long time to unwind; back-calculation holds the integral at the clamp.
  EXPECT_LT(bc.recovery_s, 0.5 * none.recovery_s) << bc.recovery_s << " vs " << none.recovery_s;
  EXPECT_GT(none.u_max, 10.0);
  EXPECT_LE(bc.u_max, 1.0 + 1e-12);
}

TEST(PiController, BackCalculationLocatesItsClampEdges) {
  engine::SystemBuilder b("edges");
  // The error ramps 0 -> 0.2 bar over 1 s: u = 5 e + 10 int e reaches 1 at a known time.
  b.add(std::make_unique<Source>([](double t) { return bar_to_pa(0.2 * t); },
                                 [](double) { return 0.0; }));
  PiParams p;
  p.anti_windup = AntiWindup::kBackCalculation;
  add_pi_controller(b, "pi", p, "src.p_ref", "src.p_a");
  auto sys = b.build();
  engine::TransientOptions o;
  o.t_end = 1.0;
  o.dt_out = 0.01;
  const auto r = engine::run_transient(*sys, o);
  // 5 (0.2 t) + 10 (0.1 t^2) = 1  =>  t^2 + t - 1 = 0.
  const double t1 = 0.5 * (std::sqrt(5.0) - 1.0);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].name, "pi.clamp_upper");
  EXPECT_NEAR(r.events[0].t, t1, 1e-6);
}

TEST(PiController, BadParametersNameTheField) {
  PiParams p;
  p.ki = 0;
  const std::string m = [&] {
    try {
      PiController c("pi", p);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  }();
  EXPECT_NE(m.find("ki_per_s"), std::string::npos) << m;
  p = PiParams{};
  p.tracking_time = -1;
  EXPECT_NE(p.IsValid().find("tracking_time_s"), std::string::npos);
  EXPECT_DOUBLE_EQ(PiParams{}.tracking_time_s(), 0.5);  // T_i = K_p / K_i
}

}  // namespace
}  // namespace vdvp::control

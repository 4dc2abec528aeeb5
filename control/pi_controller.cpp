#include "control/pi_controller.hpp"

#include <algorithm>
#include <cmath>

#include "common/error.hpp"
#include "common/units.hpp"

namespace vdvp::control {

std::string PiParams::IsValid() const {
  if (!(std::isfinite(kp) && kp >= 0.0)) return "kp: expected >= 0 [1/bar]";
  if (!(std::isfinite(ki) && ki > 0.0)) return "ki_per_s: expected > 0 [1/(bar s)]";
  if (!(std::isfinite(u_limit) && u_limit > 0.0)) return "u_limit: expected > 0";
  if (!(std::isfinite(tracking_time) && tracking_time >= 0.0))
    return "tracking_time_s: expected >= 0 (0: K_p / K_i)";
  if (!std::isfinite(integral_initial)) return "integral_initial: expected a finite value";
  return "";
}

PiController::PiController(std::string name, const PiParams& p)
    : Component(std::move(name)), p_(p) {
  if (const std::string e = p.IsValid(); !e.empty()) throw InputError(this->name(), e);
  add_state({.name = "integral", .unit = "-", .atol = 1e-8, .typical = 1.0});
  add_input({.name = "p_ref", .unit = "Pa", .feedthrough = true, .typical = 1e5});
  add_input({.name = "p_a_gauge", .unit = "Pa", .feedthrough = true, .typical = 1e5});
  add_output({"u_v", "-"});
  add_output({"e_p", "Pa"});
  if (p.anti_windup == AntiWindup::kBackCalculation) {
    add_event({"clamp_lower", 0, false});
    add_event({"clamp_upper", 0, false});
  }
}

void PiController::initial_state(double* x) const { x[0] = p_.integral_initial; }

namespace {
// e_p in bar (8.20) and the unclamped law.
double error_bar(const engine::Context& c) {
  return units::pa_to_bar(c.u[PiController::kPref] - c.u[PiController::kPa]);
}
}  // namespace

bool PiController::evaluate_outputs(const engine::Context& c, engine::Scratch*, double* y) const {
  const double e = error_bar(c), u = p_.kp * e + c.x[0];
  y[kU] = p_.anti_windup == AntiWindup::kNone ? u : std::clamp(u, -p_.u_limit, p_.u_limit);
  y[kE] = c.u[kPref] - c.u[kPa];
  return std::isfinite(u);
}

bool PiController::derivatives(const engine::Context& c, engine::Scratch*, double* xdot) const {
  const double e = error_bar(c);
  xdot[0] = p_.ki * e;
  if (p_.anti_windup == AntiWindup::kBackCalculation) {
    const double u = p_.kp * e + c.x[0];
    xdot[0] += (std::clamp(u, -p_.u_limit, p_.u_limit) - u) / p_.tracking_time_s();
  }
  return std::isfinite(xdot[0]);
}

bool PiController::jacobian(const engine::Context& c, engine::Scratch*,
                            engine::JacobianBlocks& J) const {
  const double e = error_bar(c), u = p_.kp * e + c.x[0];
  const double de = 1.0 / units::kPaPerBar;  // d e_bar / d p_ref = -d e_bar / d p_a
  // Slope of the output in u: 1 unclamped (or "none"), 0 on the clamp.
  const bool free = p_.anti_windup == AntiWindup::kNone || std::abs(u) < p_.u_limit;
  const double ds = free ? 1.0 : 0.0;
  J.gx(kU, 0) = ds;
  J.gu(kU, kPref) = ds * p_.kp * de;
  J.gu(kU, kPa) = -ds * p_.kp * de;
  J.gu(kE, kPref) = 1.0;
  J.gu(kE, kPa) = -1.0;
  // I' = ki e + (sat(u) - u)/Tt: d/du of the tracking term is (ds - 1)/Tt.
  const double dt =
      p_.anti_windup == AntiWindup::kBackCalculation ? (ds - 1.0) / p_.tracking_time_s() : 0.0;
  J.fx(0, 0) = dt;
  J.fu(0, kPref) = (p_.ki + dt * p_.kp) * de;
  J.fu(0, kPa) = -(p_.ki + dt * p_.kp) * de;
  J.u_known[kPref] = J.u_known[kPa] = 1;
  return true;
}

bool PiController::event_functions(const engine::Context& c, engine::Scratch*, double* g) const {
  const double u = p_.kp * error_bar(c) + c.x[0];
  g[0] = u + p_.u_limit;
  g[1] = u - p_.u_limit;
  return true;
}

PiSignals add_pi_controller(engine::SystemBuilder& b, const std::string& name, const PiParams& p,
                            const std::string& p_ref, const std::string& p_a_gauge) {
  b.add(std::make_unique<PiController>(name, p));
  b.connect(p_ref, name + ".p_ref");
  b.connect(p_a_gauge, name + ".p_a_gauge");
  return {name + ".u_v", name + ".e_p", name + ".integral"};
}

}  // namespace vdvp::control

#include "engine/line_load.hpp"

#include <algorithm>
#include <cmath>

namespace vdvp::engine {

const std::vector<ParameterDecl>& relief_parameters() {
  static const std::vector<ParameterDecl> d = {
      {"crack_bar", "bar", "cracking pressure, gauge", 0, 0.1, 1000, true},
      {"full_flow_bar", "bar", "pressure at which the valve is fully open, gauge", 0, 0.1, 1000,
       true},
      {"full_flow_lpm", "L/min", "flow when fully open at full_flow_bar", 0, 1e-3, 1e4, true},
      {"lag_s", "s", "first-order time constant of the poppet (0: none)", 0, 0, 10, false},
  };
  return d;
}

double relief_opening(const ReliefValve& v, double p_abs) {
  return std::clamp((p_abs - kAtmosphere - v.p_crack) / (v.p_full - v.p_crack), 0.0, 1.0);
}

double relief_flow(const ReliefValve& v, double x, double p_abs, double p_tank) {
  const double ref = v.p_full + kAtmosphere - p_tank;
  return v.q_full * x * std::sqrt(std::max(p_abs - p_tank, 0.0) / ref);
}

LineLoad::LineLoad(std::string name, const Case& c, const CaseFluid& f,
                   LoadCoefficients coefficients)
    : Component(std::move(name)), m_(c.outlet), f_(f) {
  a_load_ = c.pump->lines.A_load;
  p_out_ = c.op.p_out + kAtmosphere;
  p_tank_ = c.pump->lines.p_tank;
  p_init_ = std::max(p_out_, p_tank_);
  inputs_ = coefficients == LoadCoefficients::kInputs;
  if (inputs_) m_.load_kind = OutletModel::Kind::kImpedance;
  pinned_ = m_.load_kind == OutletModel::Kind::kFixedPressure;
  add_input({"p_hp", "Pa", true, 1e5});
  if (inputs_) {
    add_input({"load_a", "Pa/(m^3/s)^2", true, 1e12});
    add_input({"load_b", "Pa/(m^3/s)", true, 1e9});
  }
  if (!pinned_) i_p_ = add_state({"p_line", "Pa", 0.01 * c.solver.atol_pressure, 0.0, 2000e5, 1e5});
  if (m_.line.has_relief && m_.line.relief.tau > 0)
    i_x_ = add_state({"x_relief", "-", 1e-6, 0.0, 1.0, 1.0});
  add_output({"q_a", "m^3/s"});
  add_output({"p_a", "Pa"});
  add_output({"q_relief", "m^3/s"});
  add_output({"q_load", "m^3/s"});
  add_output({"g_a", "m^3/(s Pa)"});
  add_output({"p_a_gauge", "Pa"});
  if (m_.line.has_relief) {
    add_event({"relief_cracks", 0, false});
    add_event({"relief_full_open", 0, false});
  }
}

void LineLoad::initial_state(double* x) const {
  if (i_p_ >= 0) x[i_p_] = p_init_;
  if (i_x_ >= 0) x[i_x_] = relief_opening(m_.line.relief, p_init_);
}

double LineLoad::line_pressure(const Context& c) const { return pinned_ ? p_out_ : c.x[i_p_]; }

double LineLoad::opening(const Context& c, double p) const {
  if (!m_.line.has_relief) return 0.0;
  return i_x_ >= 0 ? std::clamp(c.x[i_x_], 0.0, 1.0) : relief_opening(m_.line.relief, p);
}

// Q_load at the line pressure: (3.25) Q = p / R, or (8.23) a Q|Q| + b Q = p solved for Q.
double LineLoad::load_flow(double p_abs, double a, double b) const {
  const double pg = p_abs - kAtmosphere, s = pg >= 0 ? 1.0 : -1.0, P = std::abs(pg);
  if (a <= 0) return pg / b;
  return s * (std::sqrt(b * b + 4 * a * P) - b) / (2 * a);
}

bool LineLoad::evaluate_outputs(const Context& c, Scratch*, double* y) const {
  const double p = line_pressure(c);
  f_.orifice(a_load_, c.u[0] - p, y[kQa], y[kGa]);  // (3.24) into the line
  y[kPa] = p;
  y[kQrelief] = m_.line.has_relief ? relief_flow(m_.line.relief, opening(c, p), p, p_tank_) : 0.0;
  // A pressure-holding load takes whatever the relief valve leaves.
  y[kQload] = pinned_ ? y[kQa] - y[kQrelief]
                      : (inputs_ ? load_flow(p, c.u[1], c.u[2]) : load_flow(p, m_.a, m_.b));
  y[kPaGauge] = p - kAtmosphere;
  return std::isfinite(y[kQa]) && std::isfinite(y[kQload]);
}

bool LineLoad::derivatives(const Context& c, Scratch*, double* xdot) const {
  double y[kOutCount];
  if (!evaluate_outputs(c, nullptr, y)) return false;
  const double p = line_pressure(c);
  if (i_p_ >= 0) xdot[i_p_] = f_.k_mix(p) / m_.line.volume * (y[kQa] - y[kQrelief] - y[kQload]);
  if (i_x_ >= 0) xdot[i_x_] = (relief_opening(m_.line.relief, p) - c.x[i_x_]) / m_.line.relief.tau;
  return true;
}

// The valve's characteristic has corners where it cracks and where it is fully open: stop the
// integrator there rather than force small steps across them.
bool LineLoad::event_functions(const Context& c, Scratch*, double* g) const {
  const double pg = line_pressure(c) - kAtmosphere;
  g[0] = pg - m_.line.relief.p_crack;
  g[1] = pg - m_.line.relief.p_full;
  return true;
}

}  // namespace vdvp::engine

#include "control/eh_valve.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "engine/linear_block.hpp"
#include "engine/transient.hpp"

namespace vdvp::control {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// S(dp) = tanh(dp/ps) sqrt(2|dp|/rho) of 8.10-8.11 and dS/d(dp).
void signed_root(double dp, double ps, double rho, double& s, double& ds) {
  const double a = std::abs(dp), th = std::tanh(dp / ps), r = std::sqrt(2.0 * a / rho);
  s = th * r;
  // d/d(dp) sqrt(2|dp|/rho) = sgn(dp) / (rho r); tanh(dp/ps) sgn(dp) / (rho r) -> 0 at dp = 0.
  ds = (1.0 - th * th) / ps * r + (a > 0.0 ? std::abs(th) / (rho * r) : 0.0);
}
}  // namespace

// --- ratings -----------------------------------------------------------------------------

double metering_area(double q_rated, double dp_rated, double rho) {
  return q_rated / std::sqrt(2.0 * dp_rated / rho);
}

double metering_flow(double area, double dp, double rho) {
  return area * std::sqrt(2.0 * dp / rho);
}

double metering_linear_gain(double area, double dp, double rho) {
  return metering_flow(area, dp, rho) / dp;
}

double metering_area_from_linear_gain(double k_lin, double dp, double rho) {
  return metering_area(k_lin * dp, dp, rho);
}

// --- parameters --------------------------------------------------------------------------

std::string EhValveParams::IsValid() const {
  if (!(amp_f_hz >= 0.0 && std::isfinite(amp_f_hz))) return "amp_f_hz: expected >= 0 (0: unity)";
  if (amp_f_hz > 0.0 && !(amp_zeta > 0.0 && amp_zeta < 10.0))
    return "amp_zeta: expected in (0, 10)";
  if (!(spool_f_hz > 0.0 && std::isfinite(spool_f_hz))) return "spool_f_hz: expected > 0";
  if (!(spool_zeta > 0.0 && spool_zeta < 10.0)) return "spool_zeta: expected in (0, 10)";
  if (!(slew_rate >= 0.0 && std::isfinite(slew_rate))) return "slew_rate: expected >= 0 (0: none)";
  if (!(deadband >= 0.0 && deadband < 0.5)) return "deadband: expected in [0, 0.5) of the stroke";
  if (!(area > 0.0 && std::isfinite(area))) return "area: expected > 0 m^2";
  if (!(switch_gain > 0.0 && std::isfinite(switch_gain))) return "switch_gain: expected > 0";
  if (!std::isfinite(p_tank_gauge)) return "p_tank_gauge: expected a finite pressure";
  if (!(dp_transition > 0.0 && std::isfinite(dp_transition))) return "dp_transition: expected > 0";
  return "";
}

solvers::TransferFunction small_signal_tf(const EhValveParams& p) {
  const auto cv = solvers::TransferFunction::second_order(p.spool_f_hz, p.spool_zeta);  // 8.6
  if (p.amp_f_hz <= 0.0) return cv;
  return solvers::TransferFunction::second_order(p.amp_f_hz, p.amp_zeta) * cv;  // 8.5 x 8.6 = 8.7
}

// --- 8.9 ---------------------------------------------------------------------------------

double deadband_saturation(const EhValveParams& p, double x, double* dxv_dx) {
  const double a = std::abs(x), s = x < 0.0 ? -1.0 : 1.0, d = p.deadband;
  double xv = 0.0, slope = 0.0;
  const bool open = a > d || d == 0.0;  // no deadband: x_v = x through 0
  if (p.deadband_form == DeadbandForm::kJump) {
    if (open) {
      xv = s * std::min(a, 1.0);
      slope = a < 1.0 ? 1.0 : 0.0;
    }
  } else if (open) {
    xv = s * (std::min(a, 1.0) - d) / (1.0 - d);
    slope = a < 1.0 ? 1.0 / (1.0 - d) : 0.0;
  }
  if (dxv_dx) *dxv_dx = slope;
  return xv;
}

// --- 8.10-8.12 ---------------------------------------------------------------------------

MeteringFlow metering_flow_into_d(const EhValveParams& p, double rho, double x_v, double p_a_gauge,
                                  double p_d_gauge) {
  double sa, dsa, st, dst;
  signed_root(p_a_gauge - p_d_gauge, p.dp_transition, rho, sa, dsa);       // A -> D edge
  signed_root(p.p_tank_gauge - p_d_gauge, p.dp_transition, rho, st, dst);  // T <- D edge
  const double th = std::tanh(p.switch_gain * x_v);
  const double wa = 0.5 * (1.0 - th), wt = 0.5 * (1.0 + th);  // x_v < 0: A->D; x_v > 0: D->T
  const double ax = std::abs(x_v), sg = x_v > 0.0 ? 1.0 : (x_v < 0.0 ? -1.0 : 0.0);
  MeteringFlow m;
  m.q = p.area * ax * (wa * sa + wt * st);
  m.dq_dxv =
      p.area * (sg * (wa * sa + wt * st) + ax * 0.5 * p.switch_gain * (1.0 - th * th) * (st - sa));
  m.dq_dpa = p.area * ax * wa * dsa;
  m.dq_dpd = -p.area * ax * (wa * dsa + wt * dst);
  return m;
}

// --- the spool component -----------------------------------------------------------------

EhValveSpool::EhValveSpool(std::string name, const EhValveParams& p, double rho)
    : Component(std::move(name)), p_(p), rho_(rho), w_(kTwoPi * p.spool_f_hz) {
  if (const std::string e = p.IsValid(); !e.empty()) throw InputError(this->name(), e);
  if (!(rho > 0.0 && std::isfinite(rho)))
    throw InputError(this->name(), "density: expected > 0 kg/m^3");
  add_state({.name = "x_spool", .unit = "-", .atol = 1e-7, .lo = -10, .hi = 10, .typical = 1.0});
  add_state({.name = "v_spool", .unit = "1/s", .atol = 1e-5, .typical = 10.0});
  add_input({.name = "i", .unit = "-", .feedthrough = false, .typical = 1.0});
  add_input({.name = "p_a_gauge", .unit = "Pa", .feedthrough = true, .typical = 1e5});
  add_input({.name = "p_d_gauge", .unit = "Pa", .feedthrough = true, .typical = 1e5});
  add_output({"q_d", "m^3/s"});
  add_output({"x_v", "-"});
  if (p.deadband > 0.0) {
    add_event({"deadband_lower", 0, false});
    add_event({"deadband_upper", 0, false});
    n_deadband_events_ = 2;
  }
  add_event({"stop_lower", 0, false});
  add_event({"stop_upper", 0, false});
}

void EhValveSpool::initial_state(double* x) const {
  x[0] = x0_;
  x[1] = 0.0;
}

// 8.6 as a velocity loop: v_lin = (w / 2 zeta)(i - x), limited smoothly to |v| < V.
double EhValveSpool::velocity_demand(double i, double x, double* dv_dlin) const {
  const double v_lin = w_ / (2.0 * p_.spool_zeta) * (i - x);
  if (p_.slew_rate <= 0.0) {
    *dv_dlin = 1.0;
    return v_lin;
  }
  const double s = v_lin / p_.slew_rate, q = 1.0 + s * s * s * s;
  *dv_dlin = std::pow(q, -1.25);  // d/ds s (1 + s^4)^(-1/4) = (1 + s^4)^(-5/4)
  return p_.slew_rate * s * std::pow(q, -0.25);
}

bool EhValveSpool::evaluate_outputs(const engine::Context& c, engine::Scratch*, double* y) const {
  const double xv = deadband_saturation(p_, c.x[0]);
  y[kQd] = metering_flow_into_d(p_, rho_, xv, c.u[kPa], c.u[kPd]).q;
  y[kXv] = xv;
  return std::isfinite(y[kQd]);
}

bool EhValveSpool::derivatives(const engine::Context& c, engine::Scratch*, double* xdot) const {
  double dv;
  const double v_cmd = velocity_demand(c.u[kI], c.x[0], &dv);
  xdot[0] = c.x[1];
  xdot[1] = 2.0 * p_.spool_zeta * w_ * (v_cmd - c.x[1]);
  return std::isfinite(xdot[1]);
}

bool EhValveSpool::jacobian(const engine::Context& c, engine::Scratch*,
                            engine::JacobianBlocks& J) const {
  double dv;
  velocity_demand(c.u[kI], c.x[0], &dv);
  const double k = 2.0 * p_.spool_zeta * w_, dlin = w_ / (2.0 * p_.spool_zeta);
  J.fx(0, 1) = 1.0;
  J.fx(1, 0) = -k * dv * dlin;  // = -w^2 at small signals
  J.fx(1, 1) = -k;
  J.fu(1, kI) = k * dv * dlin;
  double dxv;
  const double xv = deadband_saturation(p_, c.x[0], &dxv);
  const MeteringFlow m = metering_flow_into_d(p_, rho_, xv, c.u[kPa], c.u[kPd]);
  J.gx(kQd, 0) = m.dq_dxv * dxv;
  J.gx(kXv, 0) = dxv;
  J.gu(kQd, kPa) = m.dq_dpa;
  J.gu(kQd, kPd) = m.dq_dpd;
  for (auto& k_known : J.u_known) k_known = 1;
  return true;
}

// The stop surfaces lie a hair beyond the stops: a command of exactly +-1 (a clamped PI, a valve
// commanded fully open) holds the spool at the stop, and a root function that stays at zero is
// one CVODE cannot locate ("root found at and very near t"). The kink is still bracketed.
constexpr double kStopEventMargin = 1e-6;

bool EhValveSpool::event_functions(const engine::Context& c, engine::Scratch*, double* g) const {
  const double x = c.x[0];
  int k = 0;
  if (n_deadband_events_ > 0) {
    g[k++] = x + p_.deadband;
    g[k++] = x - p_.deadband;
  }
  g[k++] = x + 1.0 + kStopEventMargin;
  g[k] = x - 1.0 - kStopEventMargin;
  return true;
}

// The printed 8.9 jumps at the deadband edges: the right-hand side of whatever reads q_d is
// discontinuous there, so the integrator restarts. The other edges are kinks (no restart).
bool EhValveSpool::on_event(double, int k, int, double*) const {
  return p_.deadband_form == DeadbandForm::kJump && k < n_deadband_events_;
}

EhValveSignals add_eh_valve(engine::SystemBuilder& b, const std::string& name,
                            const EhValveParams& p, double rho, const std::string& command,
                            const std::string& p_a_gauge, const std::string& p_d_gauge, double x0) {
  auto& spool = b.add(std::make_unique<EhValveSpool>(name, p, rho));
  spool.set_initial_position(x0);
  EhValveSignals s;
  if (p.amp_f_hz > 0.0) {
    const std::string amp = name + "_amp";
    b.add(std::make_unique<engine::LinearBlock>(
        amp, solvers::TransferFunction::second_order(p.amp_f_hz, p.amp_zeta), "-", "-", 1e-7, x0));
    b.connect(amp + ".y", name + ".i");
    s.command = amp + ".u";
  } else {
    s.command = name + ".i";
  }
  if (!command.empty()) b.connect(command, s.command);
  b.connect(p_a_gauge, name + ".p_a_gauge");
  b.connect(p_d_gauge, name + ".p_d_gauge");
  s.q_d = name + ".q_d";
  s.x_v = name + ".x_v";
  s.x_spool = name + ".x_spool";
  s.v_spool = name + ".v_spool";
  return s;
}

EhValveSignals add_eh_valve(engine::SystemBuilder& b, const std::string& name,
                            const EhValveParams& p, double rho, const std::string& command,
                            const PlantSignals& plant, double x0) {
  EhValveSignals s = add_eh_valve(b, name, p, rho, command, plant.p_a_gauge, plant.p_d_gauge, x0);
  b.connect(s.q_d, plant.q_d_input);
  return s;
}

// --- sine tests --------------------------------------------------------------------------

namespace {
// u = A sin(2 pi f t), and constant pressures (the metering is not under test).
class SineSource final : public engine::Component {
 public:
  SineSource(double a, double f) : Component("sine"), a_(a), w_(kTwoPi * f) {
    add_output({"u", "-"});
    add_output({"p_a_gauge", "Pa"});
    add_output({"p_d_gauge", "Pa"});
  }
  bool evaluate_outputs(const engine::Context& c, engine::Scratch*, double* y) const override {
    y[0] = a_ * std::sin(w_ * c.t);
    y[1] = 10e5;
    y[2] = 5e5;
    return true;
  }

 private:
  double a_, w_;
};
}  // namespace

SineResponse spool_sine_response(const EhValveParams& p, double amplitude, double f_hz,
                                 int settle_periods, int measure_periods) {
  engine::SystemBuilder b("sine test");
  b.add(std::make_unique<SineSource>(amplitude, f_hz));
  const EhValveSignals s =
      add_eh_valve(b, "valve", p, 850.0, "sine.u", "sine.p_a_gauge", "sine.p_d_gauge");
  auto sys = b.build();
  // Settle for whole periods and at least ten of the slowest time constants.
  const double tau = 1.0 / (std::min(p.spool_zeta, 1.0) * kTwoPi *
                            (p.amp_f_hz > 0.0 ? std::min(p.spool_f_hz, p.amp_f_hz) : p.spool_f_hz));
  const int settle = std::max(settle_periods, static_cast<int>(std::ceil(10.0 * tau * f_hz)));
  const int per = 256;  // samples per period: the rectangle rule is exact for the low harmonics
  const double period = 1.0 / f_hz;
  engine::TransientOptions o;
  o.t_end = (settle + measure_periods) * period;
  o.dt_out = period / per;
  o.outputs = {s.x_spool};
  o.ode.rtol = 1e-8;
  o.ode.max_step = period / 16;
  const auto r = engine::run_transient(*sys, o);
  double a = 0.0, c = 0.0;
  const size_t first = static_cast<size_t>(settle) * per;
  const size_t n = static_cast<size_t>(measure_periods) * per;
  if (r.values.at(0).size() < first + n) throw SolverError("sine test: run ended early");
  for (size_t k = 0; k < n; ++k) {
    const double ph = kTwoPi * static_cast<double>(k) / per, x = r.values[0][first + k];
    a += x * std::sin(ph);
    c += x * std::cos(ph);
  }
  a *= 2.0 / n;
  c *= 2.0 / n;
  return {std::hypot(a, c) / amplitude, std::atan2(c, a)};
}

double spool_bandwidth_hz(const EhValveParams& p, double amplitude, double lo_hz, double hi_hz,
                          double rel_tol) {
  const double target = 1.0 / std::sqrt(2.0);
  auto below = [&](double f) { return spool_sine_response(p, amplitude, f).gain < target; };
  if (below(lo_hz) || !below(hi_hz))
    throw InputError("spool bandwidth", "the -3 dB point is not between " + std::to_string(lo_hz) +
                                            " and " + std::to_string(hi_hz) + " Hz");
  while (hi_hz / lo_hz > 1.0 + rel_tol) {
    const double mid = std::sqrt(lo_hz * hi_hz);
    (below(mid) ? hi_hz : lo_hz) = mid;
  }
  return std::sqrt(lo_hz * hi_hz);
}

}  // namespace vdvp::control

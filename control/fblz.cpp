#include "control/fblz.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "common/error.hpp"
#include "common/units.hpp"
#include "engine/linear_block.hpp"
#include "engine/stator.hpp"
#include "solvers/transfer_function.hpp"

namespace vdvp::control {

using units::kPi;
using units::pa_to_bar;
using units::rad_per_s_to_rpm;

namespace {

// S(dp) = tanh(dp) sqrt(2 |dp| / rho) of 9.3 (dp in Pa, as in 3.19: the tanh only smooths the
// sign over ~1 Pa).
double metering(double dp, double rho) { return std::tanh(dp) * std::sqrt(2 * std::abs(dp) / rho); }

// sgn with sgn(0) := -1 (Sec. 9.2).
bool drains_to_tank(double x1) { return x1 > 0; }

}  // namespace

// --- valve model ------------------------------------------------------------------------------

double fblz_valve_flow(const FblzValveModel& m, double x1, double p_a, double p_d) {
  // (9.3): (1 - sgn)/2 selects A -> D, (1 + sgn)/2 selects D -> T (tank at 0 gauge).
  if (drains_to_tank(x1)) return -m.area * std::abs(x1) * metering(p_d, m.rho);
  return m.area * std::abs(x1) * metering(p_a - p_d, m.rho);
}

double fblz_valve_gain(const FblzValveModel& m, double x1, double p_a, double p_d) {
  // (9.7): sgn(x1) times the bracket of 9.3.
  if (drains_to_tank(x1)) return -m.area * metering(p_d, m.rho);
  return -m.area * metering(p_a - p_d, m.rho);
}

double fblz_valve_gain_floored(const FblzValveModel& m, double x1, double p_a, double p_d) {
  const double h1 = fblz_valve_gain(m, x1, p_a, p_d);
  const double floor = m.area * std::sqrt(2 * m.dp_min / m.rho);
  if (std::abs(h1) >= floor) return h1;
  return h1 > 0 ? floor : -floor;
}

double fblz_valve_drift(const FblzValveModel& m, double x1, double x2) {
  return -m.omega * m.omega * x1 - 2 * m.zeta * m.omega * x2;  // (9.2), damped sign
}

// --- displacement model -----------------------------------------------------------------------

FblzDisplacementTerms fblz_displacement_terms(const engine::AdjustmentSystem& a, double beta,
                                              double beta_dot, double p_d, double m1_star,
                                              double k_mix, double v_d) {
  // (9.18) is (6.1) without the stops and the spring chamber: the engine's stator moment in its
  // free zone with p_SC = 0, whose partials are 9.20-9.22 (k' from the spring law, SI).
  const engine::StatorLoad load{m1_star, p_d, 0.0};
  const engine::StatorMoment m = engine::stator_moment(
      a, engine::StatorRange{}, engine::StopZone::kFree, beta, beta_dot, load);
  FblzDisplacementTerms t;
  t.f2 = m.M / a.I_S;
  t.a1 = m.dM_dbeta / a.I_S;
  t.a2 = m.dM_dbeta_dot / a.I_S;
  t.a3 = m.dM_dp_d / a.I_S;
  t.g3 = k_mix / v_d;
  t.f3 = -t.g3 * a.dVD_dbeta * beta_dot;
  return t;
}

// --- options ------------------------------------------------------------------------------------

std::string FblzParams::IsValid() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (!pos(flow_pole_hz)) return "flow_pole_hz must be > 0";
  if (!pos(displacement_pole_hz)) return "displacement_pole_hz must be > 0";
  if (!std::isfinite(flow_feedforward)) return "flow feedforward must be finite";
  if (!std::isfinite(displacement_feedforward)) return "displacement feedforward must be finite";
  if (!pos(beta_filter())) return "beta_filter_hz must be > 0";
  if (!pos(flow_filter())) return "flow_filter_hz must be > 0";
  if (!pos(ff_filter_hz)) return "ff_filter_hz must be > 0";
  if (!pos(fb_filter_hz)) return "fb_filter_hz must be > 0";
  if (!std::isfinite(fb_kp_per_bar) || !std::isfinite(fb_ki_per_bar_s))
    return "fb gains must be finite";
  if (!pos(beta_max)) return "beta_max_deg must be > 0";
  if (!(clamp_lo < clamp_hi) || !std::isfinite(clamp_lo) || !std::isfinite(clamp_hi))
    return "clamp_lo must be < clamp_hi";
  if (!pos(displacement_m3_per_rev)) return "displacement_cc_per_rev must be > 0";
  if (!std::isfinite(initial_fraction)) return "initial_fraction must be finite";
  if (!pos(valve.omega) || !pos(valve.zeta) || !pos(valve.area) || !pos(valve.rho) ||
      !pos(valve.dp_min))
    return "valve model: omega, zeta, area, rho and dp_min must be > 0";
  if (!pos(adjustment.I_S) || adjustment.tau_rc == 0 || !std::isfinite(adjustment.tau_rc))
    return "pump model: I_S must be > 0 and tau_RC != 0 (9.24 divides by it)";
  return "";
}

// --- state-variable filter ---------------------------------------------------------------------

StateVariableFilter::StateVariableFilter(std::string name, int order, double f_hz, double initial,
                                         std::string unit)
    : Component(std::move(name)), n_(order), w_(2 * kPi * f_hz), y0_(initial) {
  if (order < 2 || order > 3) throw InputError(this->name(), "filter order must be 2 or 3");
  if (!(f_hz > 0)) throw InputError(this->name(), "filter bandwidth must be > 0");
  const double binom[4][4] = {{1, 0, 0, 0}, {1, 1, 0, 0}, {1, 2, 1, 0}, {1, 3, 3, 1}};
  for (int k = 0; k < n_; ++k) coef_[k] = binom[n_][k] * std::pow(w_, n_ - k);
  const double scale = std::max(std::abs(initial), 1.0);
  auto per_s = [&unit](int k) {
    std::string u = unit;
    if (k > 0) u.append("/s^").append(std::to_string(k));
    return u;
  };
  for (int k = 0; k < n_; ++k) {
    std::string nm = "x";  // as LinearBlock's; the outputs y, d1.. read them
    nm.append(std::to_string(k));
    add_state({.name = nm,
               .unit = per_s(k),
               .atol = 1e-8 * scale * std::pow(w_, k),
               .typical = scale * std::pow(w_, k)});
  }
  add_input({.name = "u", .unit = unit, .feedthrough = true, .typical = scale});
  add_output({"y", unit});
  for (int k = 1; k <= n_; ++k) {
    std::string nm = "d";
    nm.append(std::to_string(k));
    add_output({nm, per_s(k)});
  }
}

void StateVariableFilter::initial_state(double* x) const {
  x[0] = y0_;
  for (int k = 1; k < n_; ++k) x[k] = 0;
}

double StateVariableFilter::highest(const engine::Context& c) const {
  double d = std::pow(w_, n_) * c.u[0];
  for (int k = 0; k < n_; ++k) d -= coef_[k] * c.x[k];
  return d;
}

bool StateVariableFilter::evaluate_outputs(const engine::Context& c, engine::Scratch*,
                                           double* y) const {
  for (int k = 0; k < n_; ++k) y[k] = c.x[k];
  y[n_] = highest(c);
  return std::isfinite(y[n_]);
}

bool StateVariableFilter::derivatives(const engine::Context& c, engine::Scratch*,
                                      double* xdot) const {
  for (int k = 0; k + 1 < n_; ++k) xdot[k] = c.x[k + 1];
  xdot[n_ - 1] = highest(c);
  return std::isfinite(xdot[n_ - 1]);
}

bool StateVariableFilter::jacobian(const engine::Context&, engine::Scratch*,
                                   engine::JacobianBlocks& J) const {
  const double wn = std::pow(w_, n_);
  for (int k = 0; k + 1 < n_; ++k) J.fx(k, k + 1) = 1;
  for (int k = 0; k < n_; ++k) {
    J.fx(n_ - 1, k) = -coef_[k];
    J.gx(k, k) = 1;
    J.gx(n_, k) = -coef_[k];
  }
  J.fu(n_ - 1, 0) = wn;
  J.gu(n_, 0) = wn;
  J.u_known[0] = 1;
  return true;
}

// --- valve-flow law ------------------------------------------------------------------------------

FblzFlowController::FblzFlowController(std::string name, const FblzValveModel& m, double pole_hz,
                                       double ff)
    : Component(std::move(name)), m_(m), a_(2 * kPi * pole_hz), ff_(ff) {
  const double q = m.area * std::sqrt(2 * 10e5 / m.rho);  // flow at full stroke, 10 bar
  add_input({"x_v", "-", true, 1.0});
  add_input({"x_v_dot", "1/s", true, m.omega});
  add_input({"p_a", "Pa", true, 1e6});
  add_input({"p_d", "Pa", true, 1e6});
  add_input({"q_r", "m^3/s", true, q});
  add_input({"q_r1", "m^3/s^2", true, q * a_});
  add_input({"q_r2", "m^3/s^3", true, q * a_ * a_});
  add_output({"u", "-"});
  add_output({"q_model", "m^3/s"});
  add_output({"h1", "m^3/s"});
  add_output({"eps", "m^3/s"});
}

bool FblzFlowController::evaluate_outputs(const engine::Context& c, engine::Scratch*,
                                          double* y) const {
  const double x1 = c.u[kXv], x2 = c.u[kXvDot], pa = c.u[kPa], pd = c.u[kPd];
  const double h = fblz_valve_flow(m_, x1, pa, pd);
  const double h1 = fblz_valve_gain(m_, x1, pa, pd);
  const double h1f = fblz_valve_gain_floored(m_, x1, pa, pd);
  const double eps = h - c.u[kQr];                                   // (9.15)
  const double eps1 = h1 * x2 - c.u[kQr1];                           // L_f h = h1 x2 (9.5, 9.8)
  const double v = ff_ * c.u[kQr2] - 2 * a_ * eps1 - a_ * a_ * eps;  // (9.16)
  // (9.14) with L_f^2 h = h1 (-w^2 x1 - 2 zeta w x2) and L_g L_f h = h1 w^2 (9.12-9.13): the
  // h1 in L_f^2 h cancels exactly; the floored h1 divides v only.
  const double w = m_.omega;
  y[kU] = x1 + (2 * m_.zeta / w) * x2 + v / (w * w * h1f);
  y[kQModel] = h;
  y[kH1] = h1;
  y[kEps] = eps;
  return std::isfinite(y[kU]);
}

// --- displacement law ----------------------------------------------------------------------------

FblzDisplacementController::FblzDisplacementController(std::string name,
                                                       const engine::AdjustmentSystem& a,
                                                       double pole_hz, double ff,
                                                       bool keep_chamber_term)
    : Component(std::move(name)), a_(a), g_(2 * kPi * pole_hz), ff_(ff), keep_(keep_chamber_term) {
  add_input({"beta", "rad", true, 0.1});
  add_input({"beta_dot", "rad/s", true, 1.0});
  add_input({"p_d", "Pa", true, 1e6});
  add_input({"m1", "N m", true, 1.0});
  add_input({"k_mix", "Pa", true, 1e9});
  add_input({"v_d", "m^3", true, 1e-5});
  add_input({"b_r", "rad", true, 0.1});
  add_input({"b_r1", "rad/s", true, 0.1 * g_});
  add_input({"b_r2", "rad/s^2", true, 0.1 * g_ * g_});
  add_input({"b_r3", "rad/s^3", true, 0.1 * g_ * g_ * g_});
  add_output({"q_ref", "m^3/s"});
  add_output({"eps", "rad"});
  add_output({"v", "rad/s^3"});
}

bool FblzDisplacementController::evaluate_outputs(const engine::Context& c, engine::Scratch*,
                                                  double* y) const {
  const double beta = c.u[kBeta], beta_dot = c.u[kBetaDot];
  const FblzDisplacementTerms t =
      fblz_displacement_terms(a_, beta, beta_dot, c.u[kPd], c.u[kM1], c.u[kKmix], c.u[kVd]);
  const double e = beta - c.u[kBr];  // (9.26)
  const double e1 = beta_dot - c.u[kBr1];
  const double e2 = t.f2 - c.u[kBr2];  // beta'' from the model (9.18)
  const double g = g_;
  const double v = ff_ * c.u[kBr3] - 3 * g * e2 - 3 * g * g * e1 - g * g * g * e;  // (9.27)
  // (9.25): u = (v - a1 x2 - a2 f2 [- a3 f3]) / (a3 g3), L_g L_f^2 h = a3 g3 (9.24).
  double num = v - t.a1 * beta_dot - t.a2 * t.f2;
  if (keep_) num -= t.a3 * t.f3;
  y[kQref] = num / (t.a3 * t.g3);
  y[kEps] = e;
  y[kV] = v;
  return std::isfinite(y[kQref]);
}

// --- supervisory law -----------------------------------------------------------------------------

double fblz_feedforward_printed(double p_ref, double omega) {
  const double p = pa_to_bar(p_ref);
  const double n = rad_per_s_to_rpm(std::max(omega, 1.0));
  // (9.28) as printed: the flow term implies p = 0.00439 Q^2 + 0.228 Q (bar, L/min), not 8.23.
  return (std::sqrt(std::max(227.75 * p + 675.34, 0.0)) - 25.99) / (0.025 * n);
}

double fblz_feedforward_derived(double p_ref, double omega, double load_a, double load_b,
                                double q_demand, double displacement_m3_per_rev) {
  double q = 0;
  if (load_a == 0 && load_b == 0) {
    q = q_demand;
  } else if (p_ref > 0) {
    // p = a Q^2 + b Q solved for Q >= 0 in the form without cancellation.
    q = 2 * p_ref / (load_b + std::sqrt(load_b * load_b + 4 * load_a * p_ref));
  }
  const double rev_per_s = std::max(omega, 1.0) / (2 * kPi);
  return q / (rev_per_s * displacement_m3_per_rev);
}

FblzSupervisor::FblzSupervisor(std::string name, const FblzParams& p)
    : Component(std::move(name)), p_(p) {
  add_input({"p_ref", "Pa", true, 1e6});
  add_input({"p_a", "Pa", true, 1e6});
  add_input({"omega", "rad/s", true, 300.0});
  add_input({"load_a", "Pa/(m^3/s)^2", true, 1e12});
  add_input({"load_b", "Pa/(m^3/s)", true, 1e9});
  add_input({"q_demand", "m^3/s", true, 1e-4});
  add_input({"ff", "-", true, 1.0});
  add_input({"fb", "-", true, 1.0});
  add_output({"e_p_bar", "bar"});
  add_output({"ff_raw", "-"});
  add_output({"beta_d", "rad"});
}

bool FblzSupervisor::evaluate_outputs(const engine::Context& c, engine::Scratch*, double* y) const {
  y[kEpBar] = pa_to_bar(c.u[kPref] - c.u[kPa]);
  y[kFfRaw] = p_.feedforward_derived
                  ? fblz_feedforward_derived(c.u[kPref], c.u[kOmega], c.u[kLoadA], c.u[kLoadB],
                                             c.u[kQdemand], p_.displacement_m3_per_rev)
                  : fblz_feedforward_printed(c.u[kPref], c.u[kOmega]);
  // (9.30): the sum of the filtered feedforward and feedback, bounded, in rad.
  y[kBetaD] = p_.beta_max * std::clamp(c.u[kFf] + c.u[kFb], p_.clamp_lo, p_.clamp_hi);
  return std::isfinite(y[kFfRaw]) && std::isfinite(y[kBetaD]);
}

// --- wiring ------------------------------------------------------------------------------------

FblzOutputs add_fblz_controller(engine::SystemBuilder& b, const FblzParams& p,
                                const PlantSignals& plant, const std::string& p_ref,
                                const PlantInputs& cycle, const FblzValveSignals& valve,
                                const std::string& m1_mean) {
  if (const std::string why = p.IsValid(); !why.empty()) throw InputError("controller (fblz)", why);
  if (p.m1_mean_only && m1_mean.empty())
    throw InputError("controller (fblz)",
                     "m1_star \"mean\" needs the plant's M_1M signal, which this plant does not "
                     "provide");
  using solvers::TransferFunction;
  b.add(std::make_unique<FblzSupervisor>("fblz_supervisor", p));
  // 9.28's rate limiter; it starts where the displacement reference starts.
  b.add(std::make_unique<engine::LinearBlock>("fblz_ff_filter",
                                              TransferFunction::first_order(p.ff_filter_hz), "-",
                                              "-", 1e-6, p.initial_fraction));
  // 9.29 = (1/100)(5 + 10/s) 4 pi/(s + 4 pi): the 8.20 PI scaled, behind a 2 Hz low-pass.
  b.add(std::make_unique<engine::LinearBlock>(
      "fblz_fb",
      TransferFunction::pi(p.fb_kp_per_bar, p.fb_ki_per_bar_s) *
          TransferFunction::first_order(p.fb_filter_hz),
      "bar", "-", 1e-6));
  b.add(std::make_unique<StateVariableFilter>("fblz_beta_ref", 3, p.beta_filter(),
                                              p.initial_fraction * p.beta_max, "rad"));
  b.add(std::make_unique<FblzDisplacementController>(
      "fblz_displacement", p.adjustment, p.displacement_pole_hz, p.displacement_feedforward,
      p.keep_chamber_term));
  b.add(std::make_unique<StateVariableFilter>("fblz_q_ref", 2, p.flow_filter(), 0.0, "m^3/s"));
  b.add(std::make_unique<FblzFlowController>("fblz_flow", p.valve, p.flow_pole_hz,
                                             p.flow_feedforward));

  b.connect(p_ref, "fblz_supervisor.p_ref");
  b.connect(plant.p_a_gauge, "fblz_supervisor.p_a");
  b.connect(cycle.omega, "fblz_supervisor.omega");
  b.connect(cycle.load_a, "fblz_supervisor.load_a");
  b.connect(cycle.load_b, "fblz_supervisor.load_b");
  b.connect(cycle.q_demand, "fblz_supervisor.q_demand");
  b.connect("fblz_ff_filter.y", "fblz_supervisor.ff");
  b.connect("fblz_fb.y", "fblz_supervisor.fb");
  b.connect("fblz_supervisor.ff_raw", "fblz_ff_filter.u");
  b.connect("fblz_supervisor.e_p_bar", "fblz_fb.u");
  b.connect("fblz_supervisor.beta_d", "fblz_beta_ref.u");

  b.connect(plant.beta, "fblz_displacement.beta");
  b.connect(plant.beta_dot, "fblz_displacement.beta_dot");
  b.connect(plant.p_d_gauge, "fblz_displacement.p_d");
  b.connect(p.m1_mean_only ? m1_mean : plant.m1_star, "fblz_displacement.m1");
  b.connect(plant.k_mix_d, "fblz_displacement.k_mix");
  b.connect(plant.v_d, "fblz_displacement.v_d");
  b.connect("fblz_beta_ref.y", "fblz_displacement.b_r");
  for (int k = 1; k <= 3; ++k)
    b.connect("fblz_beta_ref.d" + std::to_string(k), "fblz_displacement.b_r" + std::to_string(k));
  b.connect("fblz_displacement.q_ref", "fblz_q_ref.u");

  b.connect(valve.x_v, "fblz_flow.x_v");
  b.connect(valve.x_v_dot, "fblz_flow.x_v_dot");
  b.connect(plant.p_a_gauge, "fblz_flow.p_a");
  b.connect(plant.p_d_gauge, "fblz_flow.p_d");
  b.connect("fblz_q_ref.y", "fblz_flow.q_r");
  b.connect("fblz_q_ref.d1", "fblz_flow.q_r1");
  b.connect("fblz_q_ref.d2", "fblz_flow.q_r2");
  b.connect("fblz_flow.u", valve.command);

  FblzOutputs o;
  o.command = "fblz_flow.u";
  o.beta_d = "fblz_supervisor.beta_d";
  o.beta_ref = "fblz_beta_ref.y";
  o.q_ref = "fblz_displacement.q_ref";
  o.q_model = "fblz_flow.q_model";
  o.eps_beta = "fblz_displacement.eps";
  o.eps_q = "fblz_flow.eps";
  return o;
}

}  // namespace vdvp::control

#include "control/baseline_block.hpp"

#include <cmath>

#include "common/error.hpp"
#include "common/units.hpp"
#include "engine/linear_block.hpp"

namespace vdvp::control {

namespace {

double gauge_pa_to_abs_bar(double p_gauge_pa, double p_tank_bar) {
  return units::pa_to_bar(p_gauge_pa) + p_tank_bar;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
BaselineSteadyMap::BaselineSteadyMap(const BaselineParams& p, const BaselineSchedules& s)
    : k_a_(p.k_a), s_(p.pump_off ? s.pump_off() : s) {}

double BaselineSteadyMap::p_c(double p_a_bar, double cmd_v) const {
  const double p_b = s_.p_b_static(p_a_bar);
  return s_.p_c0_static(p_b) - s_.k3b.value(p_b) * cmd_v;
}

double BaselineSteadyMap::cmd_for(double p_a_bar) const {
  // p_A = K_A p_C (7.9 at rest: y = 0 when G_f{p_A} = p_A) solved for CMD.
  const double p_b = s_.p_b_static(p_a_bar);
  return (s_.p_c0_static(p_b) - p_a_bar / k_a_) / s_.k3b.value(p_b);
}

double BaselineSteadyMap::cmd_for_dpa(double p_a_bar) const {
  const double p_b = s_.p_b_static(p_a_bar), dpb = s_.p_b_static_dpa(p_a_bar);
  const double num = s_.p_c0_static(p_b) - p_a_bar / k_a_;
  const double dnum = s_.p_c0_static_dpb(p_b) * dpb - 1.0 / k_a_;
  const double k3b = s_.k3b.value(p_b), dk3b = s_.k3b.derivative(p_b) * dpb;
  return (dnum * k3b - num * dk3b) / (k3b * k3b);
}

double BaselineSteadyMap::p_a_for(double cmd_v, double lo_bar, double hi_bar) const {
  double lo = lo_bar, hi = hi_bar;
  double f_lo = cmd_for(lo) - cmd_v, f_hi = cmd_for(hi) - cmd_v;
  if (f_lo == 0) return lo;
  if (f_hi == 0) return hi;
  if (f_lo * f_hi > 0)
    throw SolverError("baseline steady map: CMD " + std::to_string(cmd_v) + " V is outside " +
                      std::to_string(cmd_for(hi_bar)) + ".." + std::to_string(cmd_for(lo_bar)) +
                      " V, the map's range over " + std::to_string(lo_bar) + ".." +
                      std::to_string(hi_bar) + " bar");
  double x = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    const double f = cmd_for(x) - cmd_v;
    if ((f < 0) == (f_lo < 0))
      lo = x, f_lo = f;
    else
      hi = x;
    const double d = cmd_for_dpa(x);
    double next = d != 0 ? x - f / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // safeguard: stay in the bracket
    if (std::abs(next - x) <= 1e-14 * std::max(1.0, std::abs(x)) || hi - lo < 1e-14) return next;
    x = next;
  }
  return x;
}

// ---------------------------------------------------------------------------------------------
BaselineInputs::BaselineInputs(std::string name, const BaselineSchedules& s, double p_tank_bar)
    : Component(std::move(name)), k2_(s.k2), p_tank_bar_(p_tank_bar) {
  add_input({"p_a_gauge", "Pa", true, 1e5});
  add_input({"p_d_gauge", "Pa", true, 1e5});
  add_output({"p_a", "bar"});
  add_output({"p_d", "bar"});
  add_output({"v2_in", "bar"});
}

bool BaselineInputs::evaluate_outputs(const engine::Context& c, engine::Scratch*, double* y) const {
  const double p_a = gauge_pa_to_abs_bar(c.u[kPaGauge], p_tank_bar_);
  y[kPa] = p_a;
  y[kPd] = gauge_pa_to_abs_bar(c.u[kPdGauge], p_tank_bar_);
  y[kV2In] = k2_.value(p_a) * p_a;  // static part of 7.2
  return std::isfinite(y[kPa]) && std::isfinite(y[kPd]);
}

bool BaselineInputs::jacobian(const engine::Context& c, engine::Scratch*,
                              engine::JacobianBlocks& J) const {
  const double p_a = gauge_pa_to_abs_bar(c.u[kPaGauge], p_tank_bar_);
  const double bar_per_pa = 1.0 / units::kPaPerBar;
  J.gu(kPa, kPaGauge) = bar_per_pa;
  J.gu(kPd, kPdGauge) = bar_per_pa;
  J.gu(kV2In, kPaGauge) = (k2_.value(p_a) + k2_.derivative(p_a) * p_a) * bar_per_pa;
  J.u_known[kPaGauge] = J.u_known[kPdGauge] = 1;
  return true;
}

// ---------------------------------------------------------------------------------------------
BaselineV3Gains::BaselineV3Gains(std::string name, const BaselineSchedules& s)
    : Component(std::move(name)), k3a_(s.k3a), k3b_(s.k3b) {
  add_input({"p_b", "bar", true, 1.0});
  add_input({"cmd_delayed", "V", true, 1.0});
  add_output({"g3a_in", "bar"});
  add_output({"g3b_in", "bar"});
}

bool BaselineV3Gains::evaluate_outputs(const engine::Context& c, engine::Scratch*,
                                       double* y) const {
  const double p_b = c.u[kPb];
  y[kG3aIn] = k3a_.value(p_b) * p_b;               // static part of 7.3
  y[kG3bIn] = k3b_.value(p_b) * c.u[kCmdDelayed];  // static part of 7.4
  return std::isfinite(y[kG3aIn]) && std::isfinite(y[kG3bIn]);
}

bool BaselineV3Gains::jacobian(const engine::Context& c, engine::Scratch*,
                               engine::JacobianBlocks& J) const {
  const double p_b = c.u[kPb];
  J.gu(kG3aIn, kPb) = k3a_.value(p_b) + k3a_.derivative(p_b) * p_b;
  J.gu(kG3bIn, kPb) = k3b_.derivative(p_b) * c.u[kCmdDelayed];
  J.gu(kG3bIn, kCmdDelayed) = k3b_.value(p_b);
  J.u_known[kPb] = J.u_known[kCmdDelayed] = 1;
  return true;
}

// ---------------------------------------------------------------------------------------------
WeightedDifference::WeightedDifference(std::string name, double k, const std::string& unit)
    : Component(std::move(name)), k_(k) {
  add_input({"a", unit, true, 1.0});
  add_input({"b", unit, true, 1.0});
  add_output({"y", unit});
}

bool WeightedDifference::evaluate_outputs(const engine::Context& c, engine::Scratch*,
                                          double* y) const {
  y[0] = c.u[0] - k_ * c.u[1];
  return std::isfinite(y[0]);
}

bool WeightedDifference::jacobian(const engine::Context&, engine::Scratch*,
                                  engine::JacobianBlocks& J) const {
  J.gu(0, 0) = 1.0;
  J.gu(0, 1) = -k_;
  J.u_known[0] = J.u_known[1] = 1;
  return true;
}

// ---------------------------------------------------------------------------------------------
BaselineV1::BaselineV1(std::string name, const BaselineParams& p, const BaselineSchedules& s)
    : Component(std::move(name)),
      k1_(p.k1_lpm_per_bar),
      p_tank_(p.p_tank_bar),
      gain_(p.switch_gain_per_bar),
      k_o_(s.k_o) {
  add_input({"y", "bar", true, 1.0});
  add_input({"gf_pa", "bar", true, 1.0});
  add_input({"p_a", "bar", true, 1.0});
  add_input({"p_d", "bar", true, 1.0});
  add_output({"q_d", "m^3/s"});
  add_output({"sigma", "-"});
  add_output({"q_d_lpm", "L/min"});
}

bool BaselineV1::evaluate_outputs(const engine::Context& c, engine::Scratch*, double* y) const {
  const double sigma = 0.5 * (1.0 + std::tanh(gain_ * c.u[kY]));
  const double supply = c.u[kGfPa] - c.u[kPd] - k_o_.value(c.u[kPa]);   // line A -> D
  const double drain = p_tank_ - c.u[kPd];                              // D -> tank
  const double q_lpm = k1_ * (sigma * supply + (1.0 - sigma) * drain);  // 7.9, sign corrected
  y[kQd] = units::lpm_to_m3_per_s(q_lpm);
  y[kSigma] = sigma;
  y[kQdLpm] = q_lpm;
  return std::isfinite(q_lpm);
}

bool BaselineV1::jacobian(const engine::Context& c, engine::Scratch*,
                          engine::JacobianBlocks& J) const {
  const double th = std::tanh(gain_ * c.u[kY]);
  const double sigma = 0.5 * (1.0 + th), dsigma = 0.5 * gain_ * (1.0 - th * th);
  const double supply = c.u[kGfPa] - c.u[kPd] - k_o_.value(c.u[kPa]);
  const double drain = p_tank_ - c.u[kPd];
  const double dq[4] = {k1_ * dsigma * (supply - drain), k1_ * sigma,
                        -k1_ * sigma * k_o_.derivative(c.u[kPa]), -k1_};
  for (int i = 0; i < 4; ++i) {
    J.gu(kQdLpm, i) = dq[i];
    J.gu(kQd, i) = units::lpm_to_m3_per_s(dq[i]);
    J.u_known[i] = 1;
  }
  J.gu(kSigma, kY) = dsigma;
  return true;
}

// ---------------------------------------------------------------------------------------------
BaselineCommand::BaselineCommand(std::string name, double delay_s, bool from_p_ref)
    : Component(std::move(name)), delay_(delay_s), from_p_ref_(from_p_ref) {
  add_output({"cmd", "V"});
  add_output({"cmd_delayed", "V"});
  if (from_p_ref_) add_output({"p_ref", "bar"});
}

std::unique_ptr<BaselineCommand> BaselineCommand::from_cmd(std::string name,
                                                           std::function<double(double)> cmd_v,
                                                           double delay_s) {
  std::unique_ptr<BaselineCommand> c(new BaselineCommand(std::move(name), delay_s, false));
  c->cmd_ = std::move(cmd_v);
  return c;
}

std::unique_ptr<BaselineCommand> BaselineCommand::transmission_controller(
    std::string name, const BaselineSteadyMap& map, std::function<double(double)> p_ref_gauge_pa,
    double p_tank_bar, double delay_s) {
  std::unique_ptr<BaselineCommand> c(new BaselineCommand(std::move(name), delay_s, true));
  c->p_ref_ = std::move(p_ref_gauge_pa);
  c->map_ = std::make_unique<BaselineSteadyMap>(map);
  c->p_tank_bar_ = p_tank_bar;
  return c;
}

double BaselineCommand::cmd_at(double t) const {
  if (!from_p_ref_) return cmd_(t);
  return map_->cmd_for(gauge_pa_to_abs_bar(p_ref_(t), p_tank_bar_));
}

bool BaselineCommand::evaluate_outputs(const engine::Context& c, engine::Scratch*,
                                       double* y) const {
  y[kCmd] = cmd_at(c.t);
  y[kCmdDelayed] = cmd_at(c.t - delay_);  // 7.4's e^(-0.03 s), exact: the source is its history
  if (from_p_ref_) y[kPRef] = gauge_pa_to_abs_bar(p_ref_(c.t), p_tank_bar_);
  return std::isfinite(y[kCmd]) && std::isfinite(y[kCmdDelayed]);
}

bool BaselineCommand::jacobian(const engine::Context&, engine::Scratch*,
                               engine::JacobianBlocks&) const {
  return true;  // no states, no inputs: a function of time only
}

// ---------------------------------------------------------------------------------------------
BaselineTransferFunctions baseline_transfer_functions(const BaselineParams& p) {
  using solvers::TransferFunction;
  BaselineTransferFunctions g;
  g.g2 = TransferFunction::second_order(p.g2_hz, p.g2_zeta, 1.0);     // 7.2
  g.g3a = TransferFunction::second_order(p.g3a_hz, p.g3a_zeta, 1.0);  // 7.3
  g.g3b = TransferFunction::second_order(p.g3b_hz, p.g3b_zeta, 1.0);  // 7.4 (delay in the source)
  g.g3f = TransferFunction::first_order(p.g3f_hz);                    // 7.5
  g.gf = TransferFunction::first_order(p.gf_hz);                      // 7.7
  g.g1 = TransferFunction::second_order(p.g1_hz, p.g1_zeta, 1.0) *
         TransferFunction::first_order(p.g1_pole_hz);  // 7.8
  return g;
}

BaselineSignals add_baseline_block(engine::SystemBuilder& b, const BaselineParams& p,
                                   const BaselineSchedules& schedules, const PlantSignals& plant,
                                   const BaselineSources& src, const BaselineStart& start,
                                   const std::string& prefix) {
  if (const std::string bad = p.IsValid(); !bad.empty())
    throw InputError("baseline controller", bad);
  const BaselineSchedules s = p.pump_off ? schedules.pump_off() : schedules;
  const BaselineTransferFunctions g = baseline_transfer_functions(p);
  const auto n = [&](const char* part) { return prefix + "_" + part; };
  BaselineSignals out;
  auto add = [&](auto c) {
    out.components.push_back(c->name());
    b.add(std::move(c));
  };

  const BaselineSteadyMap map(p, schedules);
  std::unique_ptr<BaselineCommand> cmd;
  if (p.cmd_source == CmdSource::kPRef) {
    if (!src.p_ref_gauge_pa)
      throw InputError("baseline controller", "cmd_source \"p_ref\" needs a p_ref source");
    cmd = BaselineCommand::transmission_controller(n("cmd"), map, src.p_ref_gauge_pa, p.p_tank_bar,
                                                   p.delay_s);
  } else {
    if (!src.cmd_v)
      throw InputError("baseline controller", "cmd_source \"cycle_cmd\" needs a cmd source");
    cmd = BaselineCommand::from_cmd(n("cmd"), src.cmd_v, p.delay_s);
  }
  // The start: every transfer function at rest for its input there.
  const double cmd0 = cmd->cmd_at(start.t0 - p.delay_s);
  double p_a0 = 0;
  if (start.p_a_gauge_pa) {
    p_a0 = gauge_pa_to_abs_bar(*start.p_a_gauge_pa, p.p_tank_bar);
  } else {
    try {
      p_a0 = map.p_a_for(cmd0);
    } catch (const SolverError& e) {  // a command no pressure of the map answers: bad input
      throw InputError("baseline controller",
                       "the command at the start (t = " + std::to_string(start.t0 - p.delay_s) +
                           " s) has no steady state: " + e.what());
    }
  }
  const double p_b0 = s.p_b_static(p_a0), p_c0 = map.p_c(p_a0, cmd0);
  out.p_a0_bar = p_a0;
  auto linear = [&](const char* part, const solvers::TransferFunction& tf, double u0) {
    b.add(std::make_unique<engine::LinearBlock>(n(part), tf, "bar", "bar", 1e-6, u0));
    out.components.push_back(n(part));
  };

  add(std::make_unique<BaselineInputs>(n("in"), s, p.p_tank_bar));
  linear("g2", g.g2, p_b0);
  add(std::make_unique<BaselineV3Gains>(n("v3_gains"), s));
  linear("g3a", g.g3a, s.p_c0_static(p_b0));
  linear("g3b", g.g3b, s.k3b.value(p_b0) * cmd0);
  add(std::make_unique<WeightedDifference>(n("v3_sum"), 1.0, "bar"));
  linear("g3f", g.g3f, p_c0);
  linear("gf", g.gf, p_a0);
  add(std::make_unique<WeightedDifference>(n("v1_pilot"), p.k_a, "bar"));
  linear("g1", g.g1, p_a0 - p.k_a * p_c0);
  add(std::make_unique<BaselineV1>(n("v1"), p, s));
  add(std::move(cmd));
  const auto sig = [&](const char* part, const char* what) { return n(part) + "." + what; };
  b.connect(plant.p_a_gauge, sig("in", "p_a_gauge"));
  b.connect(plant.p_d_gauge, sig("in", "p_d_gauge"));
  // V2 (7.2)
  b.connect(sig("in", "v2_in"), sig("g2", "u"));
  // V3 (7.3-7.5): p_C = G3f{G3A{K3A p_B} - G3B{K3B CMD(t - 0.03)}}
  b.connect(sig("g2", "y"), sig("v3_gains", "p_b"));
  b.connect(sig("cmd", "cmd_delayed"), sig("v3_gains", "cmd_delayed"));
  b.connect(sig("v3_gains", "g3a_in"), sig("g3a", "u"));
  b.connect(sig("v3_gains", "g3b_in"), sig("g3b", "u"));
  b.connect(sig("g3a", "y"), sig("v3_sum", "a"));
  b.connect(sig("g3b", "y"), sig("v3_sum", "b"));
  b.connect(sig("v3_sum", "y"), sig("g3f", "u"));
  // V1 (7.7-7.9): y = G1{G_f{p_A} - K_A p_C}
  b.connect(sig("in", "p_a"), sig("gf", "u"));
  b.connect(sig("gf", "y"), sig("v1_pilot", "a"));
  b.connect(sig("g3f", "y"), sig("v1_pilot", "b"));
  b.connect(sig("v1_pilot", "y"), sig("g1", "u"));
  b.connect(sig("g1", "y"), sig("v1", "y"));
  b.connect(sig("gf", "y"), sig("v1", "gf_pa"));
  b.connect(sig("in", "p_a"), sig("v1", "p_a"));
  b.connect(sig("in", "p_d"), sig("v1", "p_d"));
  b.connect(sig("v1", "q_d"), plant.q_d_input);

  out.q_d = sig("v1", "q_d");
  out.q_d_lpm = sig("v1", "q_d_lpm");
  out.sigma = sig("v1", "sigma");
  out.p_a = sig("in", "p_a");
  out.p_d = sig("in", "p_d");
  out.p_b = sig("g2", "y");
  out.p_c = sig("g3f", "y");
  out.y = sig("g1", "y");
  out.cmd = sig("cmd", "cmd");
  out.cmd_delayed = sig("cmd", "cmd_delayed");
  return out;
}

}  // namespace vdvp::control

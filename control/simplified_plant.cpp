#include "control/simplified_plant.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>

#include "common/error.hpp"
#include "common/units.hpp"
#include "engine/geometry.hpp"
#include "engine/pump_components.hpp"
#include "engine/stator.hpp"
#include "engine/surrogate_maps.hpp"

namespace vdvp::control {

using engine::Component;
using engine::Context;
using engine::JacobianBlocks;
using engine::kAtmosphere;
using engine::Scratch;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string fmt(double v, int digits = 4) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

// --- components ---------------------------------------------------------------------------

// phi' = omega: the integrated shaft angle the ripple of (8.16) is a function of (erratum 5).
class ShaftAngle final : public Component {
 public:
  ShaftAngle(std::string name, double phi0, double atol) : Component(std::move(name)), phi0_(phi0) {
    // The angle grows without bound; BDF integrates phi' = omega(t) exactly for the piecewise
    // polynomial speeds of a cycle, so its tolerance only keeps it out of the step control.
    add_state({"phi", "rad", atol, -kInf, kInf, 1.0});
    add_input({"omega", "rad/s", false, 100.0});
  }
  void initial_state(double* x) const override { x[0] = phi0_; }
  bool evaluate_outputs(const Context&, Scratch*, double*) const override { return true; }
  bool derivatives(const Context& c, Scratch*, double* xdot) const override {
    xdot[0] = c.u[0];
    return std::isfinite(xdot[0]);
  }
  bool jacobian(const Context&, Scratch*, JacobianBlocks& J) const override {
    J.fu(0, 0) = 1.0;
    J.u_known[0] = 1;
    return true;
  }

 private:
  double phi0_;
};

// Constant zero: p_SC (8.2), the stator's M_vo part and added inertia, and the mean-only phase.
class Zero final : public Component {
 public:
  explicit Zero(std::string name) : Component(std::move(name)) { add_output({"zero", ""}); }
  bool constant() const override { return true; }
  bool evaluate_outputs(const Context&, Scratch*, double* y) const override {
    y[0] = 0.0;
    return true;
  }
};

// The control chamber (8.13, i.e. 6.8-6.9 with the spring chamber at p_SC = 0). State p_d
// [Pa abs]; inputs q_d (the valve's flow into D), beta, beta_dot; outputs p_d_gauge, k_mix_d
// (3.21 at p_D abs), v_d (6.9) and q_se_d (6.14, zero for the solid pivot).
class ControlChamber final : public Component {
 public:
  enum In { kQd, kBeta, kBetaDot };
  enum Out { kPd, kKmix, kVd, kQse };
  ControlChamber(std::string name, const engine::AdjustmentSystem& a, engine::CaseFluid f,
                 bool grooved, double p_floor, double p_d0_abs, double atol)
      : Component(std::move(name)),
        a_(a),
        f_(std::move(f)),
        grooved_(grooved),
        p_floor_(p_floor),
        p_d0_(p_d0_abs) {
    add_state({"p_d", "Pa", atol, 0.0, 2000e5, 1e5});
    add_input({"q_d", "m^3/s", false, 1e-5});
    add_input({"beta", "rad", true, 1e-2});
    add_input({"beta_dot", "rad/s", false, 1.0});
    add_output({"p_d_gauge", "Pa"});
    add_output({"k_mix_d", "Pa"});
    add_output({"v_d", "m^3"});
    add_output({"q_se_d", "m^3/s"});
  }
  void initial_state(double* x) const override { x[0] = p_d0_; }

  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    const double p = c.x[0];
    y[kPd] = p - kAtmosphere;
    y[kKmix] = f_.k_mix(p);
    y[kVd] = volume(c.u[kBeta]);
    y[kQse] = leak(p);
    return std::isfinite(y[kKmix]) && std::isfinite(y[kQse]);
  }

  bool derivatives(const Context& c, Scratch*, double* xdot) const override {
    const double p = c.x[0];
    bool floored = false;
    const double net = net_flow(c, floored);
    xdot[0] = f_.k_mix(p) / volume(c.u[kBeta]) * net;  // (8.13) / (6.8)
    return std::isfinite(xdot[0]);
  }

  bool jacobian(const Context& c, Scratch*, JacobianBlocks& J) const override {
    const double p = c.x[0], beta = c.u[kBeta];
    bool floored = false;
    const double net = net_flow(c, floored);
    const double K = f_.k_mix(p), Kp = f_.k_mix_dp(p), V = volume(beta), dV = volume_dbeta(beta);
    const double dq_dp = leak_dp(p);
    J.fx(0, 0) = Kp / V * net - (floored ? 0.0 : K / V * dq_dp);
    J.fu(0, kQd) = floored ? 0.0 : K / V;
    J.fu(0, kBeta) = -K * net / (V * V) * dV;
    J.fu(0, kBetaDot) = floored ? 0.0 : -K / V * a_.dVD_dbeta;
    J.gx(kPd, 0) = 1.0;
    J.gx(kKmix, 0) = Kp;
    J.gx(kQse, 0) = dq_dp;
    J.gu(kVd, kBeta) = dV;
    for (int k = 0; k < 3; ++k) J.u_known[k] = 1;
    return true;
  }

 private:
  // V_D of (6.9), kept positive beyond the stops as engine::AdjustmentChambers keeps it.
  double volume(double beta) const {
    return std::max(a_.V_D0 + a_.dVD_dbeta * beta, 0.05 * a_.V_D0);
  }
  double volume_dbeta(double beta) const {
    return a_.V_D0 + a_.dVD_dbeta * beta > 0.05 * a_.V_D0 ? a_.dVD_dbeta : 0.0;
  }
  // Q_SE,D across the pivot groove to the spring chamber at p_SC = 0 gauge (6.14).
  double leak(double p) const {
    return grooved_ ? a_.leakage.pivot_flow(p - kAtmosphere, f_.mu) : 0.0;
  }
  double leak_dp(double p) const {
    return grooved_ ? a_.leakage.pivot_flow_ddp(p - kAtmosphere, f_.mu) : 0.0;
  }
  // Q_D - Q_SE,D - dV_D/dbeta beta', with the full model's make-up floor: a drained chamber
  // below p_floor does not fall further (engine::AdjustmentChambers does the same).
  double net_flow(const Context& c, bool& floored) const {
    double net = c.u[kQd] - leak(c.x[0]) - a_.dVD_dbeta * c.u[kBetaDot];
    floored = c.x[0] < p_floor_ && net < 0;
    return floored ? 0.0 : net;
  }

  engine::AdjustmentSystem a_;
  engine::CaseFluid f_;
  bool grooved_;
  double p_floor_, p_d0_;
};

// The load's a, b: fixed (8.15, 8.23) or the cycle's inputs.
struct LoadLaw {
  PlantLoad kind = PlantLoad::kCycle;
  double a = 0, b = 0;
};

LoadLaw load_law(const PlantOptions& o) {
  switch (o.load) {
    case PlantLoad::kResistance:
      return {o.load, 0.0, o.r_line};
    case PlantLoad::kImpedance823:
      return {o.load, impedance_823_a(), impedance_823_b()};
    case PlantLoad::kCycle:
      break;
  }
  return {PlantLoad::kCycle, 0.0, 0.0};
}

// p_A solved from 8.15 at every evaluation. Inputs omega, beta (and load_a, load_b for the
// cycle's load); outputs p_a_gauge and q_load (= Q_A* at the solution).
class DeliveryLine final : public Component {
 public:
  enum In { kOmega, kBeta, kA, kB };
  enum Out { kP, kQ };
  DeliveryLine(std::string name, const engine::PlantSurrogates& s, LoadLaw law, double p_guess)
      : Component(std::move(name)), s_(s), law_(law), p_guess_(p_guess) {
    add_input({"omega", "rad/s", true, 100.0});
    add_input({"beta", "rad", true, 1e-2});
    if (law_.kind == PlantLoad::kCycle) {
      add_input({"load_a", "Pa/(m^3/s)^2", true, 1e12});
      add_input({"load_b", "Pa/(m^3/s)", true, 1e8});
    }
    add_output({"p_a_gauge", "Pa"});
    add_output({"q_load", "m^3/s"});
  }
  // The last solution warms the next solve (converged below round-off: the start does not show).
  // The last solution and its implicit-function derivatives: the next solve starts from the
  // first-order prediction at the new (omega, beta, a, b), which the Newton test then accepts
  // after one evaluation of Q_A* where the inputs moved little (converged below round-off: the
  // start does not show in the result).
  struct Work final : Scratch {
    double p = std::numeric_limits<double>::quiet_NaN();
    double omega = 0, beta = 0, a = 0, b = 0;
    double dp_domega = 0, dp_dbeta = 0, dp_da = 0, dp_db = 0;
  };
  std::unique_ptr<Scratch> make_scratch() const override { return std::make_unique<Work>(); }

  bool evaluate_outputs(const Context& c, Scratch* s, double* y) const override {
    const DeliverySolution r = solve(c, s);
    y[kP] = r.p;
    y[kQ] = r.q;
    return r.ok;
  }

  bool jacobian(const Context& c, Scratch* s, JacobianBlocks& J) const override {
    const DeliverySolution r = solve(c, s);
    if (!r.ok) return false;
    const auto g = s_.q_a_grad(c.u[kOmega], r.p, c.u[kBeta]);
    J.gu(kP, kOmega) = r.dp_domega;
    J.gu(kP, kBeta) = r.dp_dbeta;
    J.gu(kQ, kOmega) = g.d_omega + g.d_p * r.dp_domega;
    J.gu(kQ, kBeta) = g.d_beta + g.d_p * r.dp_dbeta;
    if (law_.kind == PlantLoad::kCycle) {
      J.gu(kP, kA) = r.dp_da;
      J.gu(kP, kB) = r.dp_db;
      J.gu(kQ, kA) = g.d_p * r.dp_da;
      J.gu(kQ, kB) = g.d_p * r.dp_db;
    }
    for (int k = 0; k < num_inputs(); ++k) J.u_known[k] = 1;
    return true;
  }

 private:
  DeliverySolution solve(const Context& c, Scratch* s) const {
    auto& w = *static_cast<Work*>(s);
    const bool cycle = law_.kind == PlantLoad::kCycle;
    const double a = cycle ? c.u[kA] : law_.a, b = cycle ? c.u[kB] : law_.b;
    const double omega = c.u[kOmega], beta = c.u[kBeta];
    double guess = p_guess_;
    if (std::isfinite(w.p)) {
      guess = w.p + w.dp_domega * (omega - w.omega) + w.dp_dbeta * (beta - w.beta) +
              w.dp_da * (a - w.a) + w.dp_db * (b - w.b);
      if (!std::isfinite(guess)) guess = w.p;
    }
    DeliverySolution r = solve_delivery_pressure(s_, omega, beta, a, b, guess);
    if (r.ok) {
      w.p = r.p;
      w.omega = omega;
      w.beta = beta;
      w.a = a;
      w.b = b;
      w.dp_domega = r.dp_domega;
      w.dp_dbeta = r.dp_dbeta;
      w.dp_da = r.dp_da;
      w.dp_db = r.dp_db;
    }
    return r;
  }

  engine::PlantSurrogates s_;
  LoadLaw law_;
  double p_guess_;
};

// Q_load(p) of p = a Q|Q| + b Q, in the cancellation-free form 2p / (b + sqrt(b^2 + 4a|p|)),
// with its derivatives by p, a and b. False where it is unbounded (a = b = 0) or a, b < 0.
bool load_flow(double p, double a, double b, double& q, double& dq_dp, double& dq_da,
               double& dq_db) {
  if (!(a >= 0 && b >= 0) || (a == 0 && b == 0)) return false;
  const double ap = std::abs(p), S = std::sqrt(b * b + 4 * a * ap), D = b + S;
  q = 2 * p / D;
  dq_dp = 1.0 / S;
  dq_da = -2 * p / (D * D) * (S > 0 ? 2 * ap / S : 0.0);
  dq_db = -2 * p / (D * D) * (S > 0 ? 1 + b / S : 0.0);
  return std::isfinite(q) && std::isfinite(dq_dp);
}

// p_A as a state behind a small line volume: V_line / K_mix(p_A) p_A' = Q_A* - Q_load(p_A).
// Inputs q_a (the surrogate's Q_A* at this p_A), and for the cycle's load load_a, load_b and
// q_demand (> 0: a flow sink taking q_demand at any pressure); output q_load.
class LineCompliance final : public Component {
 public:
  enum In { kQa, kA, kB, kQdem };
  LineCompliance(std::string name, engine::CaseFluid f, LoadLaw law, double volume, double p0,
                 double atol)
      : Component(std::move(name)), f_(std::move(f)), law_(law), v_(volume), p0_(p0) {
    add_state({"p_a_gauge", "Pa", atol, -1e5, 2000e5, 1e5});
    add_input({"q_a", "m^3/s", false, 1e-4});
    if (law_.kind == PlantLoad::kCycle) {
      add_input({"load_a", "Pa/(m^3/s)^2", true, 1e12});
      add_input({"load_b", "Pa/(m^3/s)", true, 1e8});
      add_input({"q_demand", "m^3/s", true, 1e-4});
    }
    add_output({"q_load", "m^3/s"});
  }
  void initial_state(double* x) const override { x[0] = p0_; }

  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    Flow q;
    if (!load(c, q)) return false;
    y[0] = q.q;
    return true;
  }
  bool derivatives(const Context& c, Scratch*, double* xdot) const override {
    Flow q;
    if (!load(c, q)) return false;
    xdot[0] = f_.k_mix(c.x[0] + kAtmosphere) / v_ * (c.u[kQa] - q.q);
    return std::isfinite(xdot[0]);
  }
  bool jacobian(const Context& c, Scratch*, JacobianBlocks& J) const override {
    Flow q;
    if (!load(c, q)) return false;
    const double p = c.x[0] + kAtmosphere;
    const double K = f_.k_mix(p), Kp = f_.k_mix_dp(p);
    J.fx(0, 0) = Kp / v_ * (c.u[kQa] - q.q) - K / v_ * q.dp;
    J.fu(0, kQa) = K / v_;
    J.gx(0, 0) = q.dp;
    if (law_.kind == PlantLoad::kCycle) {
      const double d[3] = {q.da, q.db, q.dqd};
      for (int k = 0; k < 3; ++k) {
        J.fu(0, kA + k) = -K / v_ * d[k];
        J.gu(0, kA + k) = d[k];
      }
    }
    for (int k = 0; k < num_inputs(); ++k) J.u_known[k] = 1;
    return true;
  }

 private:
  struct Flow {
    double q = 0, dp = 0, da = 0, db = 0, dqd = 0;
  };
  bool load(const Context& c, Flow& f) const {
    const bool cycle = law_.kind == PlantLoad::kCycle;
    if (cycle && c.u[kQdem] > 0) {  // the cycle's flow demand: a sink, whatever p_A is
      f.q = c.u[kQdem];
      f.dqd = 1.0;
      return true;
    }
    return load_flow(c.x[0], cycle ? c.u[kA] : law_.a, cycle ? c.u[kB] : law_.b, f.q, f.dp, f.da,
                     f.db);
  }

  engine::CaseFluid f_;
  LoadLaw law_;
  double v_, p0_;
};

// --- the harmonic ripple (RippleMode::kHarmonic) ---------------------------------------------

// The plant linearised at a mean state and driven by M_1A sin(7 phi): complex amplitudes at
// s = j Omega, Omega = n_dc omega (see ripple_response in the header for what it neglects).
struct RippleModel {
  engine::PlantSurrogates s;
  engine::AdjustmentSystem a;
  engine::StatorRange range;
  engine::CaseFluid f;
  LoadLaw law;
  double line_volume = 0;
  bool grooved = false;
  int n_dc = 7;

  using C = std::complex<double>;
  // Complex amplitudes of beta, beta', p_D, p_A: x(t) = mean + Im(X e^(j 7 phi)).
  struct Complex {
    C beta, beta_dot, p_d, p_a;
  };

  RippleAmplitudes operator()(double omega, double p_a, double beta, double p_d_abs, double la,
                              double lb, double q_demand) const {
    const Complex x = complex(omega, p_a, beta, p_d_abs, la, lb, q_demand);
    RippleAmplitudes r;
    r.beta = std::abs(x.beta);
    r.beta_dot = std::abs(x.beta_dot);
    r.p_d = std::abs(x.p_d);
    r.p_a = std::abs(x.p_a);
    r.phase_beta = std::arg(x.beta);
    r.phase_beta_dot = std::arg(x.beta_dot);
    r.phase_p_d = std::arg(x.p_d);
    r.phase_p_a = std::arg(x.p_a);
    return r;
  }

  Complex complex(double omega, double p_a, double beta, double p_d_abs, double la, double lb,
                  double q_demand) const {
    const double Om = n_dc * omega;
    const C jw(0.0, Om);
    const double m1a = s.m1_amplitude(omega, p_a, beta);
    const auto gm = s.m1_mean_grad(omega, p_a, beta);
    const auto gq = s.q_a_grad(omega, p_a, beta);
    const bool cycle = law.kind == PlantLoad::kCycle;
    const double la_ = cycle ? la : law.a, lb_ = cycle ? lb : law.b;
    // P_A / B: 8.15 algebraic (implicit function), or the line volume's balance.
    C r_pa;
    if (line_volume > 0) {
      double q = 0, dq_dp = 0, dq_da = 0, dq_db = 0;
      if (cycle && q_demand > 0)
        dq_dp = 0.0;  // a flow sink: the load flow ignores p_A
      else if (!load_flow(p_a, la_, lb_, q, dq_dp, dq_da, dq_db))
        dq_dp = 0.0;
      const double K = f.k_mix(p_a + kAtmosphere);
      r_pa = gq.d_beta / (jw * (line_volume / K) - gq.d_p + dq_dp);
    } else {
      const double q = gq.value, dl_dq = 2 * la_ * std::abs(q) + lb_;
      r_pa = dl_dq * gq.d_beta / (1.0 - dl_dq * gq.d_p);
    }
    // P_D / B: (8.13) with the valve's flow fixed, the pivot leakage's conductance if grooved.
    const double V = std::max(a.V_D0 + a.dVD_dbeta * beta, 0.05 * a.V_D0);
    const double K_d = f.k_mix(p_d_abs);
    const double G = grooved ? a.leakage.pivot_flow_ddp(p_d_abs - kAtmosphere, f.mu) : 0.0;
    const C r_pd = -(K_d / V) * a.dVD_dbeta * jw / (jw + K_d / V * G);
    // (6.1) linearised: spring, stops and damping of the mean's zone, M_1M's stiffness.
    const engine::StatorMoment m =
        engine::stator_moment(a, range, beta, 0.0, {gm.value, p_d_abs - kAtmosphere, 0.0});
    const C D = a.I_S * jw * jw - m.dM_dbeta_dot * jw - m.dM_dbeta - gm.d_beta - gm.d_p * r_pa -
                m.dM_dp_d * r_pd;
    const C B = m1a / D;
    return {B, jw * B, r_pd * B, r_pa * B};
  }
};

// Inputs omega, phi, beta, p_d_gauge, p_a_gauge (and load_a, load_b, q_demand for the cycle's
// load); outputs the ripple amplitudes and mean + Im(X e^(j n_dc phi)) of beta, p_D, p_A. Nothing
// in the plant reads them: they are what the stepped ripple would add on top of the mean.
class RippleResponse final : public Component {
 public:
  enum In { kOmega, kPhi, kBeta, kPd, kPa, kA, kB, kQdem };
  enum Out { kAmpBeta, kAmpBetaDot, kAmpPd, kAmpPa, kBetaT, kPdT, kPaT };
  RippleResponse(std::string name, RippleModel m) : Component(std::move(name)), m_(std::move(m)) {
    for (const char* n : {"omega", "phi", "beta", "p_d_gauge", "p_a_gauge"})
      add_input({n, "", true, 1.0});
    if (m_.law.kind == PlantLoad::kCycle)
      for (const char* n : {"load_a", "load_b", "q_demand"}) add_input({n, "", true, 1.0});
    for (const char* n : {"beta_amplitude", "beta_dot_amplitude", "p_d_amplitude", "p_a_amplitude",
                          "beta", "p_d_gauge", "p_a_gauge"})
      add_output({n, ""});
  }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    const bool cycle = m_.law.kind == PlantLoad::kCycle;
    const RippleModel::Complex x =
        m_.complex(c.u[kOmega], c.u[kPa], c.u[kBeta], c.u[kPd] + kAtmosphere, cycle ? c.u[kA] : 0.0,
                   cycle ? c.u[kB] : 0.0, cycle ? c.u[kQdem] : 0.0);
    // Im(X e^(j th)) = Re X sin th + Im X cos th: no phase angles needed.
    const double th = m_.n_dc * c.u[kPhi], sn = std::sin(th), cs = std::cos(th);
    auto im = [&](const RippleModel::C& v) { return v.real() * sn + v.imag() * cs; };
    y[kAmpBeta] = std::abs(x.beta);
    y[kAmpBetaDot] = std::abs(x.beta_dot);
    y[kAmpPd] = std::abs(x.p_d);
    y[kAmpPa] = std::abs(x.p_a);
    y[kBetaT] = c.u[kBeta] + im(x.beta);
    y[kPdT] = c.u[kPd] + im(x.p_d);
    y[kPaT] = c.u[kPa] + im(x.p_a);
    for (int k = 0; k < 7; ++k)
      if (!std::isfinite(y[k])) return false;
    return true;
  }

 private:
  RippleModel m_;
};

// The plant's variables in argument order (omega, p_A, beta), for messages.
constexpr const char* kVars[3] = {"speed_rpm", "p_out_bar", "beta_deg"};

// A model of the file against the plant's spec (engine::plant_surrogate_specs, 8.17-8.19): the
// order per variable and the total-order rule must be the same.
void check_spec(const engine::PolynomialModel& m, const engine::PolynomialSpec& e,
                const std::string& src) {
  const auto& s = m.spec();
  const std::string what = "surrogate '" + e.name + "' (Eq. " + e.equation + ")";
  for (const auto& ev : e.variables) {
    int order = -1;
    for (const auto& v : s.variables)
      if (v.name == ev.name) order = v.max_order;
    if (order != ev.max_order)
      throw InputError(src, what + ": " + ev.name + " has order " + std::to_string(order) +
                                ", the simplified plant is written for " +
                                std::to_string(ev.max_order) +
                                "; this coefficient file is for another polynomial spec");
  }
  bool rule_ok = !s.total_order && !e.total_order;
  std::string rule;
  if (e.total_order) {
    auto ve = e.total_order->variables;
    std::sort(ve.begin(), ve.end());
    for (const auto& n : ve) rule += (rule.empty() ? "" : " + ") + n;
    rule = ": expected the total-order rule (orders of " + rule +
           " <= " + std::to_string(e.total_order->max_total) + ")";
    if (s.total_order) {
      auto vs = s.total_order->variables;
      std::sort(vs.begin(), vs.end());
      rule_ok = vs == ve && s.total_order->max_total == e.total_order->max_total;
    }
  } else {
    rule = ": expected no total-order rule";
  }
  if (!rule_ok)
    throw InputError(src, what + rule + "; this coefficient file is for another polynomial spec");
}

}  // namespace

// --- options ------------------------------------------------------------------------------

std::string PlantOptions::IsValid() const {
  if (!(line_volume >= 0 && std::isfinite(line_volume)))
    return "line_volume: expected a finite volume >= 0";
  if (load == PlantLoad::kResistance && !(r_line > 0 && std::isfinite(r_line)))
    return "r_line: the resistance load (8.15) needs R_Line > 0";
  if (ripple == RippleMode::kHarmonic && m1 != M1Mode::kRipple)
    return "ripple: the harmonic ripple needs m1 = ripple (mean_only has no ripple)";
  if (!(atol_scale > 0 && std::isfinite(atol_scale)))
    return "atol_scale: expected a finite factor > 0";
  return "";
}

// 8.23: p [bar] = 0.01 Q^2 + 0.11 Q with Q in L/min.
double impedance_823_a() {
  return 0.01 * units::kPaPerBar / (units::kM3sPerLpm * units::kM3sPerLpm);
}
double impedance_823_b() { return 0.11 * units::kPaPerBar / units::kM3sPerLpm; }

// --- checks of the coefficient file -------------------------------------------------------

void check_surrogates_for_pump(const engine::PlantSurrogates& s, const engine::Pump& pump,
                               const std::string& source) {
  for (const engine::PolynomialSpec& e : engine::plant_surrogate_specs()) {
    const engine::PolynomialModel& m = e.name == "m1_mean"        ? s.m1_mean_model()
                                       : e.name == "m1_amplitude" ? s.m1_amplitude_model()
                                                                  : s.q_a_model();
    check_spec(m, e, source);
  }
  const double* lo = s.box_min_si();
  const double* hi = s.box_max_si();
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(lo[k]) || !std::isfinite(hi[k]))
      throw InputError(source, std::string("no training range (train_min/train_max) for ") +
                                   kVars[k] + ": the plant cannot tell which pump it is for");
  const engine::PumpGeometry& g = pump.geometry;
  const double tol = 1e-6;
  if (lo[2] < g.beta_min - tol || hi[2] > g.beta_max + tol)
    throw InputError(source, "fitted over beta " + fmt(units::rad_to_deg(lo[2])) + " to " +
                                 fmt(units::rad_to_deg(hi[2])) + " deg, outside pump '" +
                                 pump.name + "' travel " + fmt(units::rad_to_deg(g.beta_min)) +
                                 " to " + fmt(units::rad_to_deg(g.beta_max)) +
                                 " deg: a coefficient file for another pump");
  // Q_A* against the geometric flow at the largest fitted beta, at the box's corners.
  const double disp = engine::displacement(g, hi[2]);
  for (double w : {lo[0], hi[0]})
    for (double p : {lo[1], hi[1]}) {
      const double q_th = disp * w / (2 * units::kPi), ratio = s.q_a(w, p, hi[2]) / q_th;
      if (!(ratio >= 0.80 && ratio <= 1.02))
        throw InputError(
            source, "Q_A* is " + fmt(100 * ratio, 3) + " % of pump '" + pump.name +
                        "' geometric flow (" + fmt(units::m3_to_cc(disp)) + " cc/rev at beta " +
                        fmt(units::rad_to_deg(hi[2])) + " deg) at " +
                        fmt(units::rad_per_s_to_rpm(w)) + " rpm, " + fmt(units::pa_to_bar(p)) +
                        " bar; expected 80-102 %: a coefficient file for another pump");
    }
}

// --- the p_A solve (8.15) -----------------------------------------------------------------

DeliverySolution solve_delivery_pressure(const engine::PlantSurrogates& s, double omega,
                                         double beta, double a, double b, double p_guess) {
  DeliverySolution r;
  constexpr double kPmax = 2000e5;
  double lo = -kInf, hi = kInf;
  double p = std::isfinite(p_guess) ? std::clamp(p_guess, -kPmax, kPmax) : 0.0;
  double search = 1e5;  // doubling step while the bracket is open on one side
  for (int it = 1; it <= 100; ++it) {
    r.iterations = it;
    const auto g = s.q_a_grad(omega, p, beta);
    const double q = g.value;
    const double dl_dq = 2 * a * std::abs(q) + b;        // d P_load / d Q
    const double F = p - (a * q * std::abs(q) + b * q);  // 8.15 residual
    const double Fp = 1.0 - dl_dq * g.d_p;
    if (!std::isfinite(F) || !std::isfinite(Fp)) return r;
    const double scale = std::max(std::abs(p), 1e5);
    double pn = p;
    bool newton = true;
    if (F != 0.0) {
      if (F < 0)
        lo = std::max(lo, p);
      else
        hi = std::min(hi, p);
      pn = Fp > 0 ? p - F / Fp : std::numeric_limits<double>::quiet_NaN();
      newton = pn > lo && pn < hi;
      if (!newton) {
        if (std::isfinite(lo) && std::isfinite(hi)) {
          pn = 0.5 * (lo + hi);
        } else {
          pn = F < 0 ? p + search : p - search;
          search *= 2;
        }
      }
      if (std::abs(pn) > kPmax) return r;
    }
    // Converged at this evaluation when the Newton step is below 1e-7 of the pressure: the
    // residual after it, about |F''| dp^2 / 2 with F'' of order 1e-9 /Pa here (the load's 2a Q_p^2
    // and Q_A*'s curvature in p), is then far below 1e-13 of p. The step is applied to p and, to
    // first order, to Q_A*; one evaluation of the polynomial per iteration, none extra.
    const double dp = pn - p;
    const bool converged = newton ? std::abs(dp) <= 1e-7 * scale : (hi - lo) <= 1e-13 * scale;
    if (!converged) {
      p = pn;
      continue;
    }
    if (Fp == 0.0) return r;
    // Implicit function theorem on F(p; omega, beta, a, b) = 0, at this evaluation.
    r.p = pn;
    r.q = q + g.d_p * dp;
    r.dp_domega = dl_dq * g.d_omega / Fp;
    r.dp_dbeta = dl_dq * g.d_beta / Fp;
    r.dp_da = q * std::abs(q) / Fp;
    r.dp_db = q / Fp;
    r.ok = true;
    return r;
  }
  return r;
}

PlantSteadyState plant_steady_state(const SimplifiedPlantParams& p, double omega, double beta,
                                    double load_a, double load_b) {
  const LoadLaw law = load_law(p.options);
  const bool cycle = law.kind == PlantLoad::kCycle;
  const DeliverySolution d = solve_delivery_pressure(
      p.surrogates, omega, beta, cycle ? load_a : law.a, cycle ? load_b : law.b, 5e5);
  if (!d.ok)
    throw SolverError("simplified plant: no delivery pressure solves 8.15 at " +
                      fmt(units::rad_per_s_to_rpm(omega)) + " rpm, beta " +
                      fmt(units::rad_to_deg(beta)) + " deg (" + p.surrogate_source + ")");
  PlantSteadyState s;
  s.p_a_gauge = d.p;
  s.q_a = d.q;
  s.m1_mean = p.surrogates.m1_mean(omega, d.p, beta);
  const engine::AdjustmentSystem& a = p.pump->adjustment;
  s.p_d_gauge = engine::holding_pressure(a, engine::spring_moment(a, beta), s.m1_mean);
  return s;
}

// --- tolerances and the harmonic ripple ---------------------------------------------------

PlantTolerances plant_tolerances(const SimplifiedPlantParams& p) {
  PlantTolerances t;
  if (p.options.m1 == M1Mode::kRipple && p.options.ripple == RippleMode::kStepped && p.pump) {
    // The smallest ripple over the box: M_1A at its smallest (a 5-point grid per variable),
    // Omega at the box's top speed.
    const double* lo = p.surrogates.box_min_si();
    const double* hi = p.surrogates.box_max_si();
    bool finite = true;
    for (int k = 0; k < 3; ++k) finite = finite && std::isfinite(lo[k]) && std::isfinite(hi[k]);
    if (finite) {
      double m1a = kInf;
      for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 5; ++j)
          for (int k = 0; k < 5; ++k) {
            const double w = lo[0] + (hi[0] - lo[0]) * i / 4, pa = lo[1] + (hi[1] - lo[1]) * j / 4,
                         b = lo[2] + (hi[2] - lo[2]) * k / 4;
            m1a = std::min(m1a, std::abs(p.surrogates.m1_amplitude(w, pa, b)));
          }
      const engine::AdjustmentSystem& a = p.pump->adjustment;
      const double Om = p.pump->geometry.n_dc() * hi[0];
      const double bd = m1a / std::hypot(a.C_S, a.I_S * Om);
      if (m1a > 0 && std::isfinite(bd) && a.tau_rc != 0) {
        t.beta_dot = std::max(t.beta_dot, kRippleShare * bd);
        t.beta = std::max(t.beta, kRippleShare * bd / Om);
        t.p_d = std::max(t.p_d, kRippleShare * m1a / std::abs(a.tau_rc));
      }
    }
  }
  const double f = p.options.atol_scale;
  t.beta *= f;
  t.beta_dot *= f;
  t.p_d *= f;
  t.p_a *= f;
  t.phi *= f;
  return t;
}

namespace {
RippleModel ripple_model(const SimplifiedPlantParams& p, const engine::CaseFluid& fluid) {
  RippleModel m;
  m.s = p.surrogates;
  m.a = p.pump->adjustment;
  m.range = {p.pump->geometry.beta_min, p.pump->geometry.beta_max};
  m.f = fluid;
  m.law = load_law(p.options);
  m.line_volume = p.options.line_volume;
  m.grooved = p.options.pivot == PivotLeakage::kGrooved;
  m.n_dc = p.pump->geometry.n_dc();
  return m;
}
engine::CaseFluid plant_fluid(const SimplifiedPlantParams& p) {
  engine::Case fluid_case;  // the fluid of (3.19-3.21) at the plant's temperature and air
  fluid_case.pump = p.pump;
  fluid_case.op.temperature_C = p.temperature_C;
  fluid_case.op.air_fraction = p.air_fraction;
  return engine::case_fluid(fluid_case);
}
}  // namespace

RippleAmplitudes ripple_response(const SimplifiedPlantParams& p, double omega, double p_a_gauge,
                                 double beta, double p_d_abs, double load_a, double load_b) {
  if (!p.pump) throw InputError("plant", "no pump given");
  return ripple_model(p, plant_fluid(p))(omega, p_a_gauge, beta, p_d_abs, load_a, load_b, 0.0);
}

RippleSignals ripple_signals(const SimplifiedPlantParams& p) {
  RippleSignals r;
  if (p.options.m1 != M1Mode::kRipple || p.options.ripple != RippleMode::kHarmonic) return r;
  const std::string n = p.prefix + "_ripple.";
  r.beta_amplitude = n + "beta_amplitude";
  r.beta_dot_amplitude = n + "beta_dot_amplitude";
  r.p_d_amplitude = n + "p_d_amplitude";
  r.p_a_amplitude = n + "p_a_amplitude";
  r.beta = n + "beta";
  r.p_d_gauge = n + "p_d_gauge";
  r.p_a_gauge = n + "p_a_gauge";
  return r;
}

// --- assembly -----------------------------------------------------------------------------

PlantSignals add_simplified_plant(engine::SystemBuilder& b, const SimplifiedPlantParams& p,
                                  const PlantInputs& in) {
  if (!p.pump) throw InputError("plant", "no pump given");
  if (const std::string e = p.options.IsValid(); !e.empty()) throw InputError("plant", e);
  check_surrogates_for_pump(p.surrogates, *p.pump, p.surrogate_source);
  const engine::Pump& pump = *p.pump;
  const engine::AdjustmentSystem& adj = pump.adjustment;
  if (const std::string e = adj.IsValid(); !e.empty()) throw InputError(pump.name, e);
  if (!(p.air_fraction >= 0 && p.air_fraction < 0.5))
    throw InputError("plant", "air fraction must lie in [0, 0.5), got " + fmt(p.air_fraction));
  const engine::StatorRange range{pump.geometry.beta_min, pump.geometry.beta_max};
  if (!(p.beta0 >= range.beta_min && p.beta0 <= range.beta_max))
    throw InputError("plant", "initial beta " + fmt(units::rad_to_deg(p.beta0)) +
                                  " deg outside the stator travel");
  const PlantLoad kind = p.options.load;
  if (kind == PlantLoad::kCycle && (in.load_a.empty() || in.load_b.empty()))
    throw InputError("plant", "the cycle's load needs the load_a and load_b signals");
  pump.oil->check_range(p.p_d0_gauge + kAtmosphere, p.temperature_C, "plant: initial p_D");

  const engine::CaseFluid fluid = plant_fluid(p);
  const LoadLaw law = load_law(p.options);
  const bool ripple = p.options.m1 == M1Mode::kRipple;
  const bool harmonic = ripple && p.options.ripple == RippleMode::kHarmonic;
  const bool compliant = p.options.line_volume > 0;
  const PlantTolerances tol = plant_tolerances(p);

  const std::string n_zero = p.prefix + "_zero", n_shaft = p.prefix + "_shaft",
                    n_maps = p.prefix + "_surrogates", n_stator = p.prefix + "_stator",
                    n_chamber = p.prefix + "_chamber", n_line = p.prefix + "_line";
  const std::string zero = n_zero + ".zero";
  b.add(std::make_unique<Zero>(n_zero));
  if (ripple) {
    b.add(std::make_unique<ShaftAngle>(n_shaft, p.phi0, tol.phi));
    b.connect(in.omega, n_shaft + ".omega");
  }
  // The stator sees the ripple only when it is stepped; else M_1^* = M_1M and 8.18 is not
  // evaluated in the right-hand side (the harmonic response evaluates it where it is observed).
  b.add(std::make_unique<engine::SurrogateMaps>(n_maps, p.surrogates, pump.geometry.n_dc(),
                                                ripple && !harmonic));
  b.add(std::make_unique<engine::Stator>(n_stator, adj, range, p.beta0,
                                         engine::StatorTolerances{tol.beta, tol.beta_dot}));
  b.add(std::make_unique<ControlChamber>(n_chamber, adj, fluid,
                                         p.options.pivot == PivotLeakage::kGrooved,
                                         pump.flow.p_floor, p.p_d0_gauge + kAtmosphere, tol.p_d));
  PlantSignals s;
  s.beta = n_stator + ".beta";
  s.beta_dot = n_stator + ".beta_dot";
  s.p_d_gauge = n_chamber + ".p_d_gauge";
  s.k_mix_d = n_chamber + ".k_mix_d";
  s.v_d = n_chamber + ".v_d";
  s.q_d_input = n_chamber + ".q_d";
  s.q_a = n_maps + ".q_a";
  s.m1_star = n_maps + ".m1_star";
  s.p_a_gauge = n_line + ".p_a_gauge";  // an output, or the line's state with a volume

  if (compliant) {
    b.add(std::make_unique<LineCompliance>(n_line, fluid, law, p.options.line_volume, p.p_a0_gauge,
                                           tol.p_a));
    b.connect(s.q_a, n_line + ".q_a");
    if (kind == PlantLoad::kCycle) {
      if (in.q_demand.empty())
        throw InputError("plant", "the cycle's load with a line volume needs the q_demand signal");
      b.connect(in.q_demand, n_line + ".q_demand");
    }
  } else {
    b.add(std::make_unique<DeliveryLine>(n_line, p.surrogates, law, p.p_a0_gauge));
    b.connect(in.omega, n_line + ".omega");
    b.connect(s.beta, n_line + ".beta");
  }
  if (kind == PlantLoad::kCycle) {
    b.connect(in.load_a, n_line + ".load_a");
    b.connect(in.load_b, n_line + ".load_b");
  }

  b.connect(in.omega, n_maps + ".omega");
  b.connect(s.p_a_gauge, n_maps + ".p_out_gauge");
  b.connect(s.beta, n_maps + ".beta");
  // Harmonic: the stator sees M_1M only; the ripple is superposed.
  if (ripple && !harmonic) b.connect(n_shaft + ".phi", n_maps + ".phi");
  if (harmonic) {
    const std::string n_rip = p.prefix + "_ripple";
    b.add(std::make_unique<RippleResponse>(n_rip, ripple_model(p, fluid)));
    b.connect(in.omega, n_rip + ".omega");
    b.connect(n_shaft + ".phi", n_rip + ".phi");
    b.connect(s.beta, n_rip + ".beta");
    b.connect(s.p_d_gauge, n_rip + ".p_d_gauge");
    b.connect(s.p_a_gauge, n_rip + ".p_a_gauge");
    if (kind == PlantLoad::kCycle) {
      b.connect(in.load_a, n_rip + ".load_a");
      b.connect(in.load_b, n_rip + ".load_b");
      if (compliant)
        b.connect(in.q_demand, n_rip + ".q_demand");
      else
        b.connect(zero, n_rip + ".q_demand");
    }
  }
  // (6.1) with M_1 = M_1^* (engine sign), p_SC = 0 and no vane/oil inertia coupling.
  b.connect(s.m1_star, n_stator + ".m_dc");
  b.connect(zero, n_stator + ".mvo0");
  b.connect(zero, n_stator + ".c_add");
  b.connect(s.p_d_gauge, n_stator + ".p_d_gauge");
  b.connect(zero, n_stator + ".p_sc_gauge");
  b.connect(s.beta, n_chamber + ".beta");
  b.connect(s.beta_dot, n_chamber + ".beta_dot");
  return s;
}

// --- run-time checks ----------------------------------------------------------------------

SurrogateBox::SurrogateBox(const engine::PlantSurrogates& s, std::string source, double margin)
    : source_(std::move(source)) {
  for (int k = 0; k < 3; ++k) {
    const double l = s.box_min_si()[k], h = s.box_max_si()[k];
    const double w = std::isfinite(l) && std::isfinite(h) ? margin * (h - l) : 0.0;
    lo_[k] = l - w;
    hi_[k] = h + w;
  }
}

std::string SurrogateBox::violation(double omega, double p_a_gauge, double beta) const {
  const double x[3] = {omega, p_a_gauge, beta};
  // Engineering units for the message: rpm, bar, deg.
  const double f[3] = {60.0 / (2 * units::kPi), 1.0 / units::kPaPerBar, units::kDegPerRad};
  const char* unit[3] = {" rpm", " bar", " deg"};
  const char* name[3] = {"speed", "p_A", "beta"};
  std::string out;
  for (int k = 0; k < 3; ++k)
    if (!(x[k] >= lo_[k] && x[k] <= hi_[k]))
      out += (out.empty() ? "" : "; ") + std::string(name[k]) + " = " + fmt(x[k] * f[k]) + unit[k] +
             " is outside the surrogates' fitted range " + fmt(lo_[k] * f[k]) + " to " +
             fmt(hi_[k] * f[k]) + unit[k];
  return out;
}

void SurrogateBox::require_inside(double t, double omega, double p_a_gauge, double beta) const {
  if (inside(omega, p_a_gauge, beta)) return;
  const std::string v = violation(omega, p_a_gauge, beta);
  if (v.empty()) return;
  throw InputError(source_, "at t = " + fmt(t, 6) + " s the plant left the box: " + v +
                                " (state: " + fmt(units::rad_per_s_to_rpm(omega)) + " rpm, p_A " +
                                fmt(units::pa_to_bar(p_a_gauge)) + " bar, beta " +
                                fmt(units::rad_to_deg(beta)) + " deg)");
}

PlantStateCheck::PlantStateCheck(const engine::System& sys, const PlantSignals& s,
                                 const PlantInputs& in, const SimplifiedPlantParams& p,
                                 const SurrogateBox& box)
    : sys_(sys),
      box_(box),
      i_w_(sys.signal(in.omega)),
      i_p_(sys.signal(s.p_a_gauge)),
      i_b_(sys.signal(s.beta)) {
  if (p.options.load == PlantLoad::kCycle && p.options.line_volume == 0 && !in.q_demand.empty() &&
      sys.has_signal(in.q_demand))
    i_q_ = sys.signal(in.q_demand);
}

void PlantStateCheck::operator()(double t) const {
  if (i_q_ >= 0) {
    const double q = sys_.value(i_q_);
    if (q > 0)
      throw InputError("plant: line_volume_cc",
                       "at t = " + fmt(t, 6) + " s the cycle asks for a flow demand of " +
                           fmt(units::m3_per_s_to_lpm(q)) +
                           " L/min; a flow sink fixes no pressure by 8.15, give the line a "
                           "volume (line_volume_cc > 0)");
  }
  box_.require_inside(t, omega(), p_a_gauge(), beta());
}

void check_plant_state(const engine::System& sys, const PlantSignals& s, const PlantInputs& in,
                       const SimplifiedPlantParams& p, const SurrogateBox& box, double t) {
  PlantStateCheck(sys, s, in, p, box)(t);
}

}  // namespace vdvp::control

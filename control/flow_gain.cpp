#include "control/flow_gain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/duty_run.hpp"
#include "control/eh_valve.hpp"
#include "control/simplified_plant.hpp"
#include "engine/pump_components.hpp"
#include "engine/stator.hpp"

namespace vdvp::control {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string fmt(double v, int digits = 4) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

std::string cycle_where(const DutyCycle& c) { return "cycle " + c.meta.name; }

// The grid of an event window: t_start, t_start + dt, ..., t_end (last step may be shorter).
std::vector<double> event_grid(const CycleEvent& e, double dt) {
  std::vector<double> t;
  const int n = std::max(1, static_cast<int>(std::ceil((e.t_end_s - e.t_start_s) / dt - 1e-9)));
  for (int i = 0; i <= n; ++i) t.push_back(std::min(e.t_start_s + i * dt, e.t_end_s));
  return t;
}

// Central differences on a grid (one-sided at the ends).
std::vector<double> derivative(const std::vector<double>& t, const std::vector<double>& v) {
  const std::size_t n = v.size();
  std::vector<double> d(n, 0.0);
  if (n < 2) return d;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 == n ? n - 1 : i + 1;
    d[i] = (v[b] - v[a]) / (t[b] - t[a]);
  }
  return d;
}

const std::vector<double>& trace_column(const DutyTrace& tr, const std::string& name) {
  const auto it = std::find(tr.names.begin(), tr.names.end(), name);
  if (it == tr.names.end()) throw SolverError("flow gain: the duty trace has no " + name);
  return tr.columns[static_cast<std::size_t>(it - tr.names.begin())];
}

// Linear interpolation of a sampled column at t (held outside).
double interp(const std::vector<double>& t, const std::vector<double>& v, double x) {
  if (x <= t.front()) return v.front();
  if (x >= t.back()) return v.back();
  const auto it = std::upper_bound(t.begin(), t.end(), x);
  const std::size_t i = static_cast<std::size_t>(it - t.begin());
  const double w = (x - t[i - 1]) / (t[i] - t[i - 1]);
  return v[i - 1] + w * (v[i] - v[i - 1]);
}

}  // namespace

const char* desired_beta_name(DesiredBeta d) {
  return d == DesiredBeta::kModel ? "model" : "steady";
}

std::string FlowGainOptions::IsValid() const {
  if (!(margin >= 1.0 && std::isfinite(margin)))
    return "margin must be a finite factor >= 1, got " + fmt(margin);
  if (!(rated_dp_Pa > 0 && std::isfinite(rated_dp_Pa)))
    return "rated_dp must be > 0, got " + fmt(rated_dp_Pa) + " Pa";
  if (!(dt_s > 0 && dt_s <= 0.05)) return "dt must lie in (0, 0.05] s, got " + fmt(dt_s);
  if (!(default_rise_time_s > 0 && std::isfinite(default_rise_time_s)))
    return "default_rise_time must be > 0 s";
  if (!(dp_min_Pa > 0) || !(q_min_m3_s > 0)) return "dp_min and q_min must be > 0";
  if (!(model_smooth_s >= 0 && model_smooth_s < 1)) return "model_smooth must lie in [0, 1) s";
  return "";
}

// --- SizingPhysics ------------------------------------------------------------------------

SizingPhysics::SizingPhysics(const DutySystem& sys, const DutyCycle& cycle)
    : sys_(sys), cycle_(cycle) {
  if (!sys.pump) throw InputError(sys.where, "no pump");
  if (!sys.surrogates)
    throw InputError(sys.where,
                     "the flow-gain requirement needs \"surrogates\" (8.17-8.19: M_1M and Q_A*)");
  const engine::AdjustmentSystem& a = sys.pump->adjustment;
  if (!(a.tau_rc != 0)) throw InputError(sys.where, "tau_RC is zero: 8.2 has no solution");
  dvd_ = a.dVD_dbeta;
  p_tank_ = sys.valve.p_tank_gauge;
  // The valve's density, as run_duty gives it to the metering (8.10-8.11).
  rho_ = sys.pump->oil->density(cycle.meta.p_tank_abs_Pa, cycle.meta.temperature_C);
  engine::Case c;
  c.pump = sys.pump;
  c.op.temperature_C = cycle.meta.temperature_C;
  c.op.air_fraction = cycle.meta.air_fraction;
  mu_ = engine::case_fluid(c).mu;
  grooved_ = sys.plant.pivot == PivotLeakage::kGrooved;
}

double SizingPhysics::p_a(double t, double beta, double* dpa_dbeta) const {
  if (dpa_dbeta) *dpa_dbeta = 0.0;
  if (cycle_.flow_demand()) return cycle_.value(Column::kPRef, t);
  const double omega = cycle_.value(Column::kSpeed, t);
  const DeliverySolution d =
      solve_delivery_pressure(*sys_.surrogates, omega, beta, cycle_.value(Column::kLoadA, t),
                              cycle_.value(Column::kLoadB, t), cycle_.value(Column::kPRef, t));
  if (!d.ok)
    throw SolverError("flow gain: no delivery pressure solves 8.15 at t = " + fmt(t) + " s, beta " +
                      fmt(units::rad_to_deg(beta)) + " deg (" + sys_.surrogate_source + ")");
  if (dpa_dbeta) *dpa_dbeta = d.dp_dbeta;
  return d.p;
}

double SizingPhysics::p_d_star(double t, double beta, double beta_dot, double beta_ddot, double p_a,
                               double dpa_dbeta, double* dpd_dbeta, double* dpd_dbeta_dot) const {
  const engine::AdjustmentSystem& a = sys_.pump->adjustment;
  const double omega = cycle_.value(Column::kSpeed, t);
  const engine::PlantSurrogates::Eval m1 = sys_.surrogates->m1_mean_grad(omega, p_a, beta);
  const double ms = engine::spring_moment(a, beta);
  // (8.2): 6.1 solved for p_D with the end stops dropped, p_SC = 0, the engine's sign of M_1.
  const double num = a.I_S * beta_ddot - ms + a.C_S * beta_dot - m1.value;
  if (dpd_dbeta)
    *dpd_dbeta =
        (-engine::spring_moment_dbeta(a, beta) - m1.d_beta - m1.d_p * dpa_dbeta) / a.tau_rc;
  if (dpd_dbeta_dot) *dpd_dbeta_dot = a.C_S / a.tau_rc;
  return num / a.tau_rc;
}

double SizingPhysics::leakage(double p_d, double* dq_dpd) const {
  if (dq_dpd) *dq_dpd = 0.0;
  if (!grooved_) return 0.0;
  const engine::LeakageModel& l = sys_.pump->adjustment.leakage;
  if (dq_dpd) *dq_dpd = l.pivot_flow_ddp(p_d, mu_);
  return l.pivot_flow(p_d, mu_);  // to the spring chamber at p_SC = 0 (6.14)
}

// --- desired beta -------------------------------------------------------------------------

DesiredTrajectory steady_desired_beta(const DutySystem& sys, const DutyCycle& cycle,
                                      std::size_t event, const FlowGainOptions& o) {
  if (!sys.surrogates)
    throw InputError(sys.where, "the steady inverse needs \"surrogates\" (8.19: Q_A*)");
  const CycleEvent& e = cycle.events.at(event);
  DesiredTrajectory d;
  d.t_s = event_grid(e, o.dt_s);
  d.rise_time_s = e.targets.rise_time_s.value_or(o.default_rise_time_s);
  // The cycle resampled on [just before the window, grid]: one bisection per sample by the
  // same 8.19 inverse (and box check) the duty runner starts from.
  DutyCycle g;
  g.meta = cycle.meta;
  g.limits = cycle.limits;
  g.interpolation = cycle.interpolation;
  const double t_pre = e.t_start_s - std::min(o.dt_s, 1e-6);
  g.t.push_back(t_pre);
  for (double t : d.t_s) g.t.push_back(t);
  for (int c = 0; c < kColumnCount; ++c) {
    if (!cycle.has(static_cast<Column>(c))) continue;
    for (double t : g.t) g.values[c].push_back(cycle.value(static_cast<Column>(c), t));
  }
  const SteadyDisplacement ss = steady_displacement(g, *sys.surrogates, sys.surrogate_source);
  d.beta0_rad = ss.beta_rad.front();
  double furthest = 0;
  d.beta1_rad = d.beta0_rad;
  for (std::size_t i = 1; i < ss.beta_rad.size(); ++i)
    if (std::abs(ss.beta_rad[i] - d.beta0_rad) > furthest) {
      furthest = std::abs(ss.beta_rad[i] - d.beta0_rad);
      d.beta1_rad = ss.beta_rad[i];
    }
  d.rate_rad_s = furthest / d.rise_time_s;
  // The slew limiter: a step becomes the constant-rate ramp that arrives in exactly T_k.
  d.beta_rad.resize(d.t_s.size());
  double b = d.beta0_rad;
  for (std::size_t i = 0; i < d.t_s.size(); ++i) {
    if (i > 0) {
      const double lim = d.rate_rad_s * (d.t_s[i] - d.t_s[i - 1]);
      b += std::clamp(ss.beta_rad[i + 1] - b, -lim, lim);
    }
    d.beta_rad[i] = b;
  }
  return d;
}

// --- the requirement ------------------------------------------------------------------------

FlowGainReport flow_gain_requirement(const DutySystem& sys, const DutyCycle& cycle,
                                     const FlowGainOptions& o) {
  if (const std::string e = o.IsValid(); !e.empty()) throw InputError("flow gain options", e);
  if (cycle.events.empty())
    throw InputError(cycle_where(cycle), "the cycle has no \"events\": nothing to size against");
  const SizingPhysics ph(sys, cycle);
  FlowGainReport rep;
  rep.margin = o.margin;
  rep.desired = o.desired;
  rep.rated_dp_Pa = o.rated_dp_Pa;
  rep.rho = ph.rho();

  // kModel: one run over the whole cycle, sliced per event.
  DutyRunResult run;
  std::vector<double> run_t, run_beta, run_pa;
  if (o.desired == DesiredBeta::kModel) {
    DutyRunOptions ro;
    ro.dt_out = o.dt_s;
    run = run_duty(sys, cycle, ro);
    run_t = trace_column(run.trace, "t_s");
    const std::vector<double>& bd = trace_column(run.trace, "beta_deg");
    const std::vector<double>& pb = trace_column(run.trace, "p_a_bar");
    // Centred moving average of model_smooth_s on beta (and p_A), on the uniform trace.
    const int half = std::max(0, static_cast<int>(std::lround(0.5 * o.model_smooth_s / o.dt_s)));
    const int n = static_cast<int>(bd.size());
    run_beta.resize(bd.size());
    run_pa.resize(bd.size());
    for (int i = 0; i < n; ++i) {
      const int a = std::max(0, i - half), b = std::min(n - 1, i + half);
      double sb = 0, sp = 0;
      for (int k = a; k <= b; ++k) sb += bd[k], sp += pb[k];
      run_beta[i] = units::deg_to_rad(sb / (b - a + 1));
      run_pa[i] = units::bar_to_pa(sp / (b - a + 1));
    }
  }

  for (std::size_t k = 0; k < cycle.events.size(); ++k) {
    const CycleEvent& e = cycle.events[k];
    EventFlowGain r;
    r.event = k;
    r.t_s = e.t_start_s;
    r.kind = event_kind_name(e.kind);
    r.label = e.label;
    FlowGainTrace& tr = r.trace;
    std::vector<double> beta_ddot;
    bool with_inertia = false;
    const DesiredTrajectory st = steady_desired_beta(sys, cycle, k, o);
    r.rise_time_s = st.rise_time_s;
    r.beta0_rad = st.beta0_rad;
    r.beta1_rad = st.beta1_rad;
    if (o.desired == DesiredBeta::kSteadyInverse) {
      tr.t_s = st.t_s;
      tr.beta_rad = st.beta_rad;
      tr.beta_dot_rad_s = derivative(tr.t_s, tr.beta_rad);
      for (std::size_t i = 0; i < tr.t_s.size(); ++i)
        tr.p_a_Pa.push_back(ph.p_a(tr.t_s[i], tr.beta_rad[i]));
    } else {
      tr.t_s = event_grid(e, o.dt_s);
      for (double t : tr.t_s) {
        tr.beta_rad.push_back(interp(run_t, run_beta, t));
        tr.p_a_Pa.push_back(interp(run_t, run_pa, t));
      }
      tr.beta_dot_rad_s = derivative(tr.t_s, tr.beta_rad);
      beta_ddot = derivative(tr.t_s, tr.beta_dot_rad_s);
      with_inertia = true;
    }
    double kv_max = -1, rated_max = -1;
    bool infeasible = false;
    for (std::size_t i = 0; i < tr.t_s.size(); ++i) {
      const double t = tr.t_s[i], b = tr.beta_rad[i], bd = tr.beta_dot_rad_s[i];
      const double pa = tr.p_a_Pa[i];
      const double pd = ph.p_d_star(t, b, bd, with_inertia ? beta_ddot[i] : 0.0, pa);
      // (8.3) plus the grooved pivot's leakage: the flow the valve must pass into D.
      const double q = ph.dvd_dbeta() * bd + ph.leakage(pd);
      int dir = 0;
      double dp = kNaN, kv = 0, rated = 0;
      if (q > o.q_min_m3_s) {
        dir = +1;
        dp = pa - pd;  // (8.1), filling from A
      } else if (q < -o.q_min_m3_s) {
        dir = -1;
        dp = pd - ph.p_tank();  // (8.1), draining to tank
      }
      if (dir != 0) {
        if (dp <= o.dp_min_Pa) {
          kv = rated = kNaN;
          if (!infeasible) r.infeasible_at_s = t;
          infeasible = true;
        } else {
          kv = std::abs(q) / dp;  // (8.4)
          // Orifice law: the edge area that passes |q| at dp, rated at rated_dp.
          rated = metering_flow(metering_area(std::abs(q), dp, ph.rho()), o.rated_dp_Pa, ph.rho());
        }
      }
      tr.p_d_Pa.push_back(pd);
      tr.q_m3_s.push_back(q);
      tr.dp_Pa.push_back(dp);
      tr.direction.push_back(dir);
      tr.k_v_m3_per_s_Pa.push_back(kv);
      tr.rated_flow_m3_s.push_back(rated);
      if (std::isfinite(kv) && kv > kv_max) {
        kv_max = kv;
        r.t_at_max_s = t;
        r.direction = dir;
        r.q_at_max_m3_s = q;
        r.dp_at_max_Pa = dp;
      }
      if (std::isfinite(rated) && rated > rated_max) {
        rated_max = rated;
        r.t_at_max_rated_s = t;
        r.direction_rated = dir;
      }
    }
    r.rate_feasible = !infeasible;
    r.k_v_lin_m3_per_s_Pa = std::max(kv_max, 0.0);
    r.flow_gain_lpm_per_bar = units::m3_per_s_to_lpm(r.k_v_lin_m3_per_s_Pa) * units::kPaPerBar;
    r.rated_flow_lpm_at_5bar = units::m3_per_s_to_lpm(std::max(rated_max, 0.0));
    rep.events.push_back(std::move(r));
  }

  // Governing: the largest requirement over the rate-feasible events; an infeasible event (no
  // valve meets it) governs instead, the first one.
  double rated = -1, lin = -1;
  for (std::size_t k = 0; k < rep.events.size(); ++k) {
    const EventFlowGain& r = rep.events[k];
    if (!r.rate_feasible) continue;
    if (r.rated_flow_lpm_at_5bar > rated) rated = r.rated_flow_lpm_at_5bar, rep.governing = k;
    if (r.flow_gain_lpm_per_bar > lin) lin = r.flow_gain_lpm_per_bar, rep.governing_linear = k;
  }
  for (std::size_t k = rep.events.size(); k-- > 0;)
    if (!rep.events[k].rate_feasible) {
      rep.rate_feasible = false;
      rep.governing = rep.governing_linear = k;
    }
  rated = std::max(rated, 0.0);
  lin = std::max(lin, 0.0);
  rep.rated_flow_lpm_at_5bar = o.margin * rated;
  rep.flow_gain_lpm_per_bar = o.margin * lin;
  return rep;
}

}  // namespace vdvp::control

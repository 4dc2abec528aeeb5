#include "control/nlp_bound.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/flow_gain.hpp"
#include "solvers/ipopt_nlp.hpp"

namespace vdvp::control {

namespace {

constexpr double kBar = units::kPaPerBar;
constexpr double kVMax = 50.0;  // largest rate, in units of the mean rate

std::string fmt(double v, int digits = 4) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

// Node quantities at (s, v, P) for the metering rows.
struct NodeEval {
  double beta = 0, beta_dot = 0, p_a = 0, dpa_dbeta = 0, p_d_star = 0, dpd_dbeta = 0, dpd_dbdot = 0,
         q = 0, dq_dpd = 0, dp = 0;
};

}  // namespace

NlpBound nlp_bound(const DutySystem& sys, const DutyCycle& cycle, std::size_t event,
                   const NlpBoundOptions& o) {
  if (event >= cycle.events.size())
    throw InputError("cycle " + cycle.meta.name, "no event " + std::to_string(event) + " (it has " +
                                                     std::to_string(cycle.events.size()) + ")");
  if (o.nodes < 2) throw InputError("nlp bound", "nodes must be >= 2");
  if (!(o.rated_dp_Pa > 0) || !(o.dp_min_Pa > 0))
    throw InputError("nlp bound", "rated_dp and dp_min must be > 0");
  const SizingPhysics ph(sys, cycle);
  FlowGainOptions fo;
  fo.default_rise_time_s = o.default_rise_time_s;
  const DesiredTrajectory d = steady_desired_beta(sys, cycle, event, fo);
  const int N = o.nodes;
  const double T = d.rise_time_s, t0 = cycle.events[event].t_start_s;
  const double b0 = d.beta0_rad, db = d.beta1_rad - d.beta0_rad;
  NlpBound r;
  r.nodes = N;
  r.rise_time_s = T;
  r.beta0_rad = b0;
  r.beta1_rad = d.beta1_rad;
  const double vd = ph.dvd_dbeta();
  const int dir = vd * db > 0 ? +1 : -1;
  r.direction = dir;
  const double rated = o.rated_dp_Pa;

  auto eval = [&](int k, double s, double v, double P) {
    NodeEval e;
    const double t = t0 + T * k / N;
    e.beta = b0 + db * s;
    e.beta_dot = db / T * v;
    e.p_a = ph.p_a(t, e.beta, &e.dpa_dbeta);
    e.p_d_star =
        ph.p_d_star(t, e.beta, e.beta_dot, 0.0, e.p_a, e.dpa_dbeta, &e.dpd_dbeta, &e.dpd_dbdot);
    const double pd = P * kBar;
    e.q = vd * e.beta_dot + ph.leakage(pd, &e.dq_dpd);
    e.dp = dir > 0 ? e.p_a - pd : pd - ph.p_tank();  // (8.1)
    return e;
  };
  auto fill_trajectory = [&](const std::vector<double>& x) {
    r.t_s.clear(), r.beta_rad.clear(), r.p_d_Pa.clear(), r.beta_dot_rad_s.clear();
    double kv = 0;
    for (int k = 0; k <= N; ++k) {
      const NodeEval e = eval(k, x[3 * k], x[3 * k + 1], x[3 * k + 2]);
      r.t_s.push_back(t0 + T * k / N);
      r.beta_rad.push_back(e.beta);
      r.beta_dot_rad_s.push_back(e.beta_dot);
      r.p_d_Pa.push_back(x[3 * k + 2] * kBar);
      if (e.dp > 0) kv = std::max(kv, std::abs(e.q) / e.dp);  // (8.4)
    }
    r.flow_gain_lpm_per_bar = units::m3_per_s_to_lpm(kv) * kBar;
  };

  // No displacement change: only a grooved pivot's leakage needs capacity, held at beta_0.
  if (std::abs(db) < 1e-9) {
    std::vector<double> x;
    double need = 0;
    bool ok = true;
    for (int k = 0; k <= N; ++k) {
      const double t = t0 + T * k / N, pa = ph.p_a(t, b0);
      const double pd = ph.p_d_star(t, b0, 0, 0, pa);
      x.insert(x.end(), {0.0, 0.0, pd / kBar});
      const double q = ph.leakage(pd), dp = q > 0 ? pa - pd : pd - ph.p_tank();
      if (q == 0) continue;
      if (dp <= o.dp_min_Pa)
        ok = false;
      else
        need = std::max(need, std::abs(q) * std::sqrt(rated / dp));
    }
    fill_trajectory(x);
    r.feasible = ok;
    r.rated_flow_lpm_at_5bar = units::m3_per_s_to_lpm(need);
    r.message = ok ? "no displacement change over the event" : "dp vanishes while holding";
    return r;
  }

  // Variables x = [s_0 v_0 P_0, ..., s_N v_N P_N, Q_N]; rows: N collocation, N+1 stator balance,
  // N+1 metering, N+1 drop.
  const int n = 3 * (N + 1) + 1, iq = n - 1;
  const int rc = 0, rb = N, rm = rb + N + 1, rd = rm + N + 1, m = rd + N + 1;
  solvers::NlpProblem p;
  p.n = n;
  p.m = m;
  p.x0.assign(n, 0.0);
  p.x_lo.assign(n, -1e3);
  p.x_hi.assign(n, 1e3);
  double q0 = 0;
  for (int k = 0; k <= N; ++k) {
    const double s = static_cast<double>(k) / N;
    p.x0[3 * k] = s;
    p.x0[3 * k + 1] = 1.0;
    const NodeEval e = eval(k, s, 1.0, 0.0);
    p.x0[3 * k + 2] = e.p_d_star / kBar;
    const NodeEval f = eval(k, s, 1.0, e.p_d_star / kBar);
    const double need = dir * f.q > 0 ? units::m3_per_s_to_lpm(dir * f.q) *
                                            std::sqrt(rated / std::max(f.dp, o.dp_min_Pa))
                                      : 0.0;
    q0 = std::max(q0, need);
    p.x_lo[3 * k] = -0.5, p.x_hi[3 * k] = 1.5;
    p.x_lo[3 * k + 1] = 0.0, p.x_hi[3 * k + 1] = kVMax;
  }
  p.x_lo[0] = p.x_hi[0] = 0.0;
  p.x_lo[3 * N] = p.x_hi[3 * N] = 1.0;
  p.x0[iq] = std::max(1.2 * q0, 1e-3);
  p.x_lo[iq] = 0.0;
  p.x_hi[iq] = 1e5;
  p.g_lo.assign(m, 0.0);
  p.g_hi.assign(m, 0.0);
  for (int k = 0; k <= N; ++k) {
    p.g_hi[rm + k] = INFINITY;  // capacity - need >= 0
    p.g_lo[rd + k] = o.dp_min_Pa / kBar;
    p.g_hi[rd + k] = INFINITY;
  }
  p.objective = [iq](const double* x, double* f) {
    *f = x[iq];
    return true;
  };
  p.gradient = [n, iq](const double*, double* g) {
    std::fill(g, g + n, 0.0);
    g[iq] = 1.0;
    return true;
  };
  p.constraints = [&, N, dir](const double* x, double* g) {
    for (int k = 0; k < N; ++k)
      g[rc + k] = x[3 * (k + 1)] - x[3 * k] - (x[3 * k + 1] + x[3 * (k + 1) + 1]) / (2.0 * N);
    for (int k = 0; k <= N; ++k) {
      const NodeEval e = eval(k, x[3 * k], x[3 * k + 1], x[3 * k + 2]);
      g[rb + k] = x[3 * k + 2] - e.p_d_star / kBar;
      g[rm + k] =
          x[iq] * std::sqrt(std::max(e.dp, 1.0) / rated) - dir * units::m3_per_s_to_lpm(e.q);
      g[rd + k] = e.dp / kBar;
    }
    return true;
  };
  // Jacobian pattern, in the order the values are written below.
  for (int k = 0; k < N; ++k)
    for (int c : {3 * (k + 1), 3 * k, 3 * k + 1, 3 * (k + 1) + 1})
      p.jac_rows.push_back(rc + k), p.jac_cols.push_back(c);
  for (int k = 0; k <= N; ++k) {
    for (int c : {3 * k + 2, 3 * k, 3 * k + 1})
      p.jac_rows.push_back(rb + k), p.jac_cols.push_back(c);
    for (int c : {iq, 3 * k + 2, 3 * k, 3 * k + 1})
      p.jac_rows.push_back(rm + k), p.jac_cols.push_back(c);
    for (int c : {3 * k + 2, 3 * k}) p.jac_rows.push_back(rd + k), p.jac_cols.push_back(c);
  }
  p.jacobian = [&, N, dir](const double* x, double* v) {
    int j = 0;
    for (int k = 0; k < N; ++k) {
      v[j++] = 1.0;
      v[j++] = -1.0;
      v[j++] = -1.0 / (2.0 * N);
      v[j++] = -1.0 / (2.0 * N);
    }
    const double lpm = 1.0 / units::kM3sPerLpm;
    for (int k = 0; k <= N; ++k) {
      const NodeEval e = eval(k, x[3 * k], x[3 * k + 1], x[3 * k + 2]);
      // 8.2 row.
      v[j++] = 1.0;
      v[j++] = -e.dpd_dbeta * db / kBar;
      v[j++] = -e.dpd_dbdot * db / T / kBar;
      // Metering row: Q sqrt(dp / rated) - d Q_D.
      const double dpc = std::max(e.dp, 1.0), sq = std::sqrt(dpc / rated);
      const double dsq_ddp = e.dp > 1.0 ? 0.5 / std::sqrt(dpc * rated) : 0.0;
      const double ddp_dP = dir > 0 ? -kBar : kBar;
      const double ddp_ds = dir > 0 ? e.dpa_dbeta * db : 0.0;
      v[j++] = sq;
      v[j++] = x[iq] * dsq_ddp * ddp_dP - dir * lpm * e.dq_dpd * kBar;
      v[j++] = x[iq] * dsq_ddp * ddp_ds;
      v[j++] = -dir * lpm * vd * db / T;
      // Drop row.
      v[j++] = ddp_dP / kBar;
      v[j++] = ddp_ds / kBar;
    }
    return true;
  };

  solvers::NlpOptions so;
  so.tol = 1e-9;
  so.max_iter = 1000;
  const solvers::NlpResult res = solvers::solve_nlp(p, so);
  r.iterations = res.iterations;
  r.feasible = res.ok();
  r.message = res.message;
  fill_trajectory(res.x);
  if (r.feasible) {
    r.rated_flow_lpm_at_5bar = res.x[iq];
  } else {
    r.rated_flow_lpm_at_5bar = 0;
    r.message += ": no trajectory from " + fmt(units::rad_to_deg(b0)) + " to " +
                 fmt(units::rad_to_deg(d.beta1_rad)) + " deg within " + fmt(T * 1e3) +
                 " ms keeps the drop (8.1) above " + fmt(o.dp_min_Pa / kBar) + " bar";
  }
  return r;
}

}  // namespace vdvp::control

#include "fits/stator_step.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iomanip>
#include <limits>
#include <numbers>

#include "common/error.hpp"
#include "engine/adjustment.hpp"

namespace vdvp::fits {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Piecewise-linear inputs between the record's samples.
struct Inputs {
  const StepRecord& r;
  double p(size_t k, double t) const { return lerp(r.p_D, k, t); }
  double m1(size_t k, double t) const { return r.m1.empty() ? r.m1_const : lerp(r.m1, k, t); }
  double lerp(const std::vector<double>& v, size_t k, double t) const {
    if (k + 1 >= r.t.size()) return v[k];
    const double w = (t - r.t[k]) / (r.t[k + 1] - r.t[k]);
    return v[k] + w * (v[k + 1] - v[k]);
  }
};

// Static balance M(beta, omega = 0) = 0 by bisection (M decreases with beta: the spring
// relaxes and the stops push back), polished by Newton.
double equilibrium(const engine::AdjustmentSystem& a, const engine::StatorRange& r, double p_D,
                   double m1, double* dM_dbeta) {
  auto g = [&](double b) { return engine::stator_moment(a, r, b, 0.0, {m1, p_D, 0.0}); };
  const double span = std::max(r.beta_max - r.beta_min, 1e-3);
  double lo = r.beta_min - 0.5 * span, hi = r.beta_max + 0.5 * span;
  if (!(g(lo).M > 0.0 && g(hi).M < 0.0))
    throw InputError("stator", "no static equilibrium of (6.1) for the first sample (p_D = " +
                                   std::to_string(p_D * 1e-5) + " bar)");
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    (g(mid).M > 0.0 ? lo : hi) = mid;
  }
  double b = 0.5 * (lo + hi);
  const auto m = g(b);
  *dM_dbeta = m.dM_dbeta;
  return b;
}

}  // namespace

std::string StatorParams::IsValid() const {
  const engine::AdjustmentSystem& a = adjustment;
  if (!(a.I_S > 0)) return "I_S must be > 0";
  if (!(a.C_S > 0)) return "C_S must be > 0";
  if (!(a.b_L > 0)) return "b_L must be > 0";
  if (!(a.l_f - a.l_0 > 0)) return "spring preload l_f - l_0 must be > 0";
  if (!(a.tau_rc != 0)) return "tau_RC must not be 0 (the control pressure moves the stator)";
  if (!(a.k_stop > 0)) return "k_stop must be > 0";
  if (!(beta_max > beta_min)) return "beta_max must exceed beta_min";
  return "";
}

StatorParams stator_params_from(const engine::AdjustmentSystem& a, double beta_min,
                                double beta_max) {
  StatorParams s;
  s.adjustment = a;
  s.beta_min = beta_min;
  s.beta_max = beta_max;
  return s;
}

engine::AdjustmentSystem with_spring(const StatorParams& s, SpringKind kind, const double* theta) {
  engine::AdjustmentSystem a = s.adjustment;
  a.spring = engine::SpringModel::from_params(engine_kind(kind), theta);
  return a;
}

StatorMoment stator_moment(const StatorParams& s, SpringKind kind, const double* theta, double beta,
                           double omega, double p_D_Pa, double m1_Nm, double* dM_dtheta) {
  return engine::stator_moment(with_spring(s, kind, theta), s, beta, omega, {m1_Nm, p_D_Pa, 0.0},
                               dM_dtheta);
}

StepRecord step_record_from(const Dataset& d, double m1_const_Nm) {
  std::vector<std::string> cols = {"t_s", "p_D_bar", "beta_deg"};
  const bool has_m1 = d.find("m1_nm") >= 0;
  if (has_m1) cols.push_back("m1_nm");
  for (const auto& c : cols) d.column(c);
  require_finite(d, cols);
  for (const auto& rule : default_range_rules(cols)) check_range(d, rule);
  if (d.rows() < 10)
    throw InputError(d.source, std::to_string(d.rows()) + " samples; a step record needs >= 10");
  StepRecord r;
  r.source = d.source;
  r.m1_const = m1_const_Nm;
  const auto& t = d.column("t_s");
  for (int i = 0; i < d.rows(); ++i) {
    if (i > 0 && !(t[i] > t[i - 1]))
      throw InputError(d.where(i, "t_s"), "time must increase strictly (previous sample " +
                                              std::to_string(t[i - 1]) + " s)");
    r.t.push_back(t[i]);
    r.p_D.push_back(d.column("p_D_bar")[i] * 1e5);
    r.beta.push_back(d.column("beta_deg")[i] * kDeg);
    if (has_m1) r.m1.push_back(d.column("m1_nm")[i]);
  }
  return r;
}

StatorSimulation simulate_stator(const StatorParams& s0, SpringKind kind, const double* theta,
                                 const StepRecord& rec, const StatorSimOptions& o,
                                 bool sensitivities, bool fit_damping) {
  const int ns = spring_num_params(kind);
  const int np = ns + (fit_damping ? 1 : 0);
  // The stator equation is engine::stator_moment's, with the candidate spring (and damping).
  engine::AdjustmentSystem a = with_spring(s0, kind, theta);
  if (fit_damping) a.C_S = theta[ns];
  const engine::StatorRange& range = s0;
  const Inputs in{rec};
  const size_t N = rec.t.size();
  StatorSimulation out;
  out.beta.resize(N);
  out.omega.resize(N);
  if (sensitivities) out.dbeta_dtheta.assign(N * np, 0.0);

  // State, sensitivities (2 x np, row 0 beta, row 1 omega) and one step of history.
  double y[2], yp[2] = {0, 0};
  std::vector<double> S(2 * np, 0.0), Sp(2 * np, 0.0), Sn(2 * np), dth(np);
  double h_prev = 0.0;
  bool have_prev = false;

  if (o.start_at_equilibrium) {
    double gb = 0.0;
    y[0] = equilibrium(a, range, rec.p_D[0], in.m1(0, rec.t[0]), &gb);
    if (sensitivities) {
      engine::stator_moment(a, range, y[0], 0.0, {in.m1(0, rec.t[0]), rec.p_D[0], 0.0}, dth.data());
      for (int j = 0; j < ns; ++j) S[j] = -dth[j] / gb;  // dbeta0/dtheta = -g_theta / g_beta
    }
  } else {
    y[0] = rec.beta[0];
  }
  y[1] = 0.0;
  out.beta[0] = y[0];
  out.omega[0] = y[1];
  for (int j = 0; j < np && sensitivities; ++j) out.dbeta_dtheta[j] = S[j];

  // One BDF2 step of length h ending at t_new (inside sample interval k). Returns false when
  // Newton does not converge; the state is then untouched.
  auto step = [&](double h, double t_new, size_t k) -> bool {
    double a0 = 1.0, a1 = -1.0, a2 = 0.0;  // backward Euler to start
    if (have_prev) {
      const double rho = h / h_prev;
      a0 = (1.0 + 2.0 * rho) / (1.0 + rho);
      a1 = -(1.0 + rho);
      a2 = rho * rho / (1.0 + rho);
    }
    const double p = in.p(k, t_new), m1 = in.m1(k, t_new);
    double g[2] = {y[0], y[1]};
    if (have_prev) {
      const double rho = h / h_prev;
      g[0] += rho * (y[0] - yp[0]);
      g[1] += rho * (y[1] - yp[1]);
    }
    // The stop moment (6.2) switches with beta; Newton runs on one branch and the branch is
    // re-chosen from the converged state, so f is smooth inside each Newton solve.
    engine::StopZone z = engine::stop_zone(range, g[0]);
    const engine::StatorLoad load{m1, p, 0.0};
    StatorMoment m{};
    double A[2][2] = {};
    for (int attempt = 0; attempt < 4; ++attempt) {
      bool converged = false;
      for (int it = 0; it < 30 && !converged; ++it) {
        ++out.newton_iterations;
        m = engine::stator_moment(a, range, z, g[0], g[1], load);
        const double f0 = g[1], f1 = m.M / a.I_S;
        const double G0 = a0 * g[0] + a1 * y[0] + a2 * yp[0] - h * f0;
        const double G1 = a0 * g[1] + a1 * y[1] + a2 * yp[1] - h * f1;
        A[0][0] = a0;
        A[0][1] = -h;
        A[1][0] = -h * m.dM_dbeta / a.I_S;
        A[1][1] = a0 - h * m.dM_dbeta_dot / a.I_S;
        const double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
        if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return false;
        const double d0 = (A[1][1] * G0 - A[0][1] * G1) / det;
        const double d1 = (A[0][0] * G1 - A[1][0] * G0) / det;
        g[0] -= d0;
        g[1] -= d1;
        if (!std::isfinite(g[0]) || !std::isfinite(g[1])) return false;
        converged = std::abs(d0) <= 1e-14 + 1e-11 * std::abs(g[0]) &&
                    std::abs(d1) <= 1e-11 + 1e-11 * std::abs(g[1]);
      }
      if (!converged) return false;
      const engine::StopZone z2 = engine::stop_zone(range, g[0]);
      if (z2 == z) break;
      z = z2;  // crossed a switching surface: solve again on the new branch
    }
    m = engine::stator_moment(a, range, z, g[0], g[1], load, sensitivities ? dth.data() : nullptr);
    A[1][0] = -h * m.dM_dbeta / a.I_S;
    A[1][1] = a0 - h * m.dM_dbeta_dot / a.I_S;
    if (sensitivities) {
      // (a0 I - h J) S_new = -a1 S - a2 S_prev + h df/dtheta: the derivative of the discrete
      // scheme itself, so Ipopt sees the exact Jacobian of what is simulated.
      if (fit_damping) dth[ns] = m.dM_dC_S;
      const double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
      for (int j = 0; j < np; ++j) {
        const double r0 = -a1 * S[j] - a2 * Sp[j];
        const double r1 = -a1 * S[np + j] - a2 * Sp[np + j] + h * dth[j] / a.I_S;
        Sn[j] = (A[1][1] * r0 - A[0][1] * r1) / det;
        Sn[np + j] = (A[0][0] * r1 - A[1][0] * r0) / det;
      }
      Sp = S;
      S = Sn;
    }
    yp[0] = y[0];
    yp[1] = y[1];
    y[0] = g[0];
    y[1] = g[1];
    h_prev = h;
    have_prev = true;
    ++out.steps;
    return true;
  };

  // Halves a step that Newton could not take.
  std::function<void(double, double, size_t, int)> advance = [&](double h, double t_new, size_t k,
                                                                 int depth) {
    if (step(h, t_new, k)) return;
    if (depth > 12)
      throw SolverError("stator BDF2: Newton failed at t = " + std::to_string(t_new) +
                        " s, beta = " + std::to_string(y[0] / kDeg) +
                        " deg, omega = " + std::to_string(y[1]) + " rad/s (" + rec.source + ")");
    advance(0.5 * h, t_new - 0.5 * h, k, depth + 1);
    advance(0.5 * h, t_new, k, depth + 1);
  };

  const int sub = std::max(1, o.substeps);
  for (size_t k = 0; k + 1 < N; ++k) {
    const double H = rec.t[k + 1] - rec.t[k];
    for (int j = 1; j <= sub; ++j) {
      const double t_new = j == sub ? rec.t[k + 1] : rec.t[k] + H * j / sub;
      advance(H / sub, t_new, k, 0);
    }
    out.beta[k + 1] = y[0];
    out.omega[k + 1] = y[1];
    for (int j = 0; j < np && sensitivities; ++j) out.dbeta_dtheta[(k + 1) * np + j] = S[j];
  }
  return out;
}

void quasi_static_points(const std::vector<StepRecord>& records, const StatorParams& s,
                         std::vector<double>* beta, std::vector<double>* k) {
  beta->clear();
  k->clear();
  const double span = s.beta_max - s.beta_min;
  for (const auto& r : records) {
    const auto [pmin, pmax] = std::minmax_element(r.p_D.begin(), r.p_D.end());
    const double tol = std::max(0.02 * (*pmax - *pmin), 2e3);
    size_t start = 0;
    for (size_t i = 1; i <= r.t.size(); ++i) {
      if (i < r.t.size() && std::abs(r.p_D[i] - r.p_D[start]) <= tol) continue;
      // Plateau [start, i): use its last fifth when it lasted long enough to settle.
      const double dur = r.t[i - 1] - r.t[start];
      if (dur >= 0.05) {
        const size_t from = start + (i - start) * 4 / 5;
        double b = 0, p = 0, m = 0;
        const double cnt = static_cast<double>(i - from);
        for (size_t q = from; q < i; ++q) {
          b += r.beta[q] / cnt;
          p += r.p_D[q] / cnt;
          m += (r.m1.empty() ? r.m1_const : r.m1[q]) / cnt;
        }
        // Where the stops do not act, (6.1) at rest: k b_L comp = -(M_1 + tau_RC p_D).
        const engine::AdjustmentSystem& a = s.adjustment;
        const double comp = engine::spring_compression(a, b);
        if (engine::stop_zone(s, b) == engine::StopZone::kFree && b > s.beta_min + 0.01 * span &&
            comp > 0) {
          beta->push_back(b);
          k->push_back(-(m + a.tau_rc * p) / (a.b_L * comp));
        }
      }
      start = i;
    }
  }
}

SpringComparison fit_spring_steps(const std::vector<StepRecord>& records, const StatorParams& s,
                                  const StepFitOptions& o) {
  if (const auto e = s.IsValid(); !e.empty()) throw InputError("stator parameters", e);
  if (records.empty()) throw InputError("spring steps", "no step-response records");
  size_t m = 0;
  for (const auto& r : records) {
    if (r.t.size() < 10 || r.p_D.size() != r.t.size() || r.beta.size() != r.t.size() ||
        (!r.m1.empty() && r.m1.size() != r.t.size()))
      throw InputError(r.source, "a step record needs >= 10 samples of t, p_D and beta");
    m += r.t.size();
  }

  std::vector<double> qb, qk;
  quasi_static_points(records, s, &qb, &qk);
  double k_lin = 28.59e3;  // data-sheet rate (Sec. 6.3) when no plateau settles
  if (!qk.empty()) {
    k_lin = 0.0;
    for (double v : qk) k_lin += v / qk.size();
  }
  const double span = s.beta_max - s.beta_min;
  std::vector<double> prog0 = o.initial;
  if (prog0.empty()) {
    prog0 = {k_lin, 0.1 * k_lin, 3.0 / span, 1.5};
    if (qk.size() >= 5 &&
        *std::max_element(qb.begin(), qb.end()) - *std::min_element(qb.begin(), qb.end()) >
            0.1 * span) {
      const auto c = fit_spring_points(qb, qk, "quasi-static points");
      if (c.progressive.ok) prog0 = c.progressive.params;
    }
  }
  if (prog0.size() != 4) throw InputError("spring steps", "initial needs a, b, c, d");
  if (prog0[2] < 0)
    for (int j = 1; j < 4; ++j) prog0[j] = -prog0[j];  // c > 0 inside the optimiser

  auto run = [&](SpringKind kind, std::vector<double> x0) {
    const int ns = spring_num_params(kind);
    const int np = ns + (o.fit_damping ? 1 : 0);
    if (o.fit_damping) x0.push_back(s.adjustment.C_S);
    solvers::NlsProblem p;
    p.num_params = np;
    p.num_residuals = static_cast<int>(m);
    p.names = kind == SpringKind::linear ? std::vector<std::string>{"k"}
                                         : std::vector<std::string>{"a", "b", "c", "d"};
    if (o.fit_damping) p.names.push_back("C_S");
    // One simulation with sensitivities serves both residuals and Jacobian at the same x.
    std::vector<double> cache_x, cache_r, cache_J;
    auto evaluate = [&](const double* x) -> bool {
      if (!cache_x.empty() && std::equal(x, x + np, cache_x.begin())) return true;
      cache_r.assign(m, 0.0);
      cache_J.assign(m * np, 0.0);
      size_t row = 0;
      try {
        for (const auto& r : records) {
          const auto sim = simulate_stator(s, kind, x, r, o.sim, true, o.fit_damping);
          for (size_t i = 0; i < r.t.size(); ++i, ++row) {
            cache_r[row] = sim.beta[i] - r.beta[i];
            for (int j = 0; j < np; ++j) cache_J[row * np + j] = sim.dbeta_dtheta[i * np + j];
          }
        }
      } catch (const SolverError&) {
        cache_x.clear();
        return false;  // Ipopt backtracks from parameters the stator cannot be simulated with
      } catch (const InputError&) {
        cache_x.clear();
        return false;
      }
      cache_x.assign(x, x + np);
      return true;
    };
    p.residuals = [&](const double* x, double* r) {
      if (!evaluate(x)) return false;
      std::copy(cache_r.begin(), cache_r.end(), r);
      return true;
    };
    p.jacobian = [&](const double* x, double* J) {
      if (!evaluate(x)) return false;
      std::copy(cache_J.begin(), cache_J.end(), J);
      return true;
    };
    const double kref = std::max(x0[0], 1.0);
    if (kind == SpringKind::linear) {
      p.lower = {1e-3 * kref};
      p.upper = {100.0 * kref};
      p.typical = {kref};
    } else {
      p.lower = {0.0, -10 * kref, 0.01 / span, -100.0};
      p.upper = {10 * kref, 10 * kref, 1000.0 / span, 100.0};
      p.typical = {kref, std::max(std::abs(x0[1]), 0.01 * kref), std::max(x0[2], 1.0 / span),
                   std::max(std::abs(x0[3]), 1.0)};
    }
    if (o.fit_damping) {
      p.lower.push_back(1e-3 * s.adjustment.C_S);
      p.upper.push_back(1e3 * s.adjustment.C_S);
      p.typical.push_back(s.adjustment.C_S);
    }
    for (int j = 0; j < np; ++j) x0[j] = std::clamp(x0[j], p.lower[j], p.upper[j]);
    p.x0 = x0;
    solvers::NlsOptions nls = o.nls;
    const auto res = solvers::solve_nls(p, nls);

    return spring_fit_from_nls(kind, "step responses", p.names, res);
  };

  SpringComparison c;
  c.linear = run(SpringKind::linear, {k_lin});
  c.progressive = run(SpringKind::progressive, prog0);
  choose_spring_model(&c);
  return c;
}

void write_steps_parity_csv(const std::vector<StepRecord>& records, const StatorParams& s,
                            const SpringComparison& c, const StepFitOptions& o,
                            const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot write parity CSV");
  // The header is the first line (no comment): pandas.read_csv reads it with its defaults.
  out << "record,t_s,p_D_bar,beta_deg,beta_progressive_deg,beta_linear_deg\n";
  out << std::setprecision(10);
  auto sim = [&](const SpringFit& f, const StepRecord& r) {
    return simulate_stator(s, f.kind, f.params.data(), r, o.sim, false, o.fit_damping).beta;
  };
  for (size_t q = 0; q < records.size(); ++q) {
    const auto& r = records[q];
    const auto bp = sim(c.progressive, r), bl = sim(c.linear, r);
    for (size_t i = 0; i < r.t.size(); ++i)
      out << q + 1 << "," << r.t[i] << "," << r.p_D[i] * 1e-5 << "," << r.beta[i] / kDeg << ","
          << bp[i] / kDeg << "," << bl[i] / kDeg << "\n";
  }
  if (!out) throw InputError(path, "write failed");
}

}  // namespace vdvp::fits

#include "fits/spring.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <numbers>

#include "common/error.hpp"
#include "engine/spring.hpp"
#include "solvers/ipopt_nls.hpp"

namespace vdvp::fits {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr auto kProgressive = engine::SpringModel::Kind::kProgressive;

void finish_stats(SpringFit* f) {
  f->n = static_cast<int>(f->residuals.size());
  f->k = static_cast<int>(f->params.size());
  f->rss = 0.0;
  for (double r : f->residuals) f->rss += r * r;
  f->rmse = f->n > 0 ? std::sqrt(f->rss / f->n) : 0.0;
  // Floor keeps exact (noise-free) data finite; the comparison is then meaningless anyway.
  const double l = std::log(std::max(f->rss / std::max(f->n, 1), 1e-300));
  f->aic = f->n * l + 2.0 * f->k;
  f->bic = f->n * l + f->k * std::log(static_cast<double>(std::max(f->n, 1)));
}

std::vector<double> to_vec(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

SpringFit fit_linear_points(const std::vector<double>& beta, const std::vector<double>& k) {
  SpringFit f;
  f.kind = SpringKind::linear;
  f.data = "points";
  f.names = {"k"};
  const int n = static_cast<int>(k.size());
  double mean = 0.0;
  for (double v : k) mean += v / n;
  f.params = {mean};
  Eigen::MatrixXd J = Eigen::MatrixXd::Constant(n, 1, 1.0);
  Eigen::VectorXd r(n);
  for (int i = 0; i < n; ++i) r(i) = k[i] - mean;
  f.residuals = to_vec(r);
  Eigen::MatrixXd cov;
  Eigen::VectorXd se;
  double s2 = 0.0;
  f.std_errors_valid = solvers::nls_covariance(J, r, &cov, &se, &s2);
  f.std_errors = to_vec(se);
  f.at_bound = {false};
  f.status = "closed form";
  f.ok = true;
  (void)beta;
  finish_stats(&f);
  return f;
}

// Variable projection for a start: for fixed (c, beta0) the law is linear in (a, b), so scan
// a grid of transition steepness and centre and keep the best linear solution.
std::vector<double> progressive_start(const std::vector<double>& beta,
                                      const std::vector<double>& k) {
  const double lo = *std::min_element(beta.begin(), beta.end());
  const double hi = *std::max_element(beta.begin(), beta.end());
  const double span = hi - lo;
  const int n = static_cast<int>(k.size());
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> out = {0, 0, 1.0 / span, 0};
  for (int ic = 0; ic < 40; ++ic) {
    const double c = 0.5 / span * std::pow(400.0, ic / 39.0);
    for (int ib = 0; ib <= 40; ++ib) {
      const double b0 = lo - 0.5 * span + 2.0 * span * ib / 40.0;
      // The law with a = 0, b = 1 is the basis function -tanh(c beta - d), d = c beta0.
      const double basis[4] = {0.0, 1.0, c, c * b0};
      const auto t_of = engine::SpringModel::from_params(kProgressive, basis);
      double s1 = 0, st = 0, stt = 0, sk = 0, stk = 0;
      for (int i = 0; i < n; ++i) {
        const double t = t_of.rate(beta[i]);
        s1 += 1;
        st += t;
        stt += t * t;
        sk += k[i];
        stk += t * k[i];
      }
      const double det = s1 * stt - st * st;
      if (!(std::abs(det) > 1e-12 * s1 * stt)) continue;
      const double a = (stt * sk - st * stk) / det, b = (s1 * stk - st * sk) / det;
      const double law[4] = {a, b, c, c * b0};
      const auto k_of = engine::SpringModel::from_params(kProgressive, law);
      double rss = 0.0;
      for (int i = 0; i < n; ++i) {
        const double e = k_of.rate(beta[i]) - k[i];
        rss += e * e;
      }
      if (rss < best) {
        best = rss;
        out = {a, b, c, c * b0};
      }
    }
  }
  return out;
}

SpringFit fit_progressive_points(const std::vector<double>& beta, const std::vector<double>& k) {
  const int n = static_cast<int>(k.size());
  const double lo = *std::min_element(beta.begin(), beta.end());
  const double hi = *std::max_element(beta.begin(), beta.end());
  const double span = hi - lo;
  double kmax = 0.0;
  for (double v : k) kmax = std::max(kmax, std::abs(v));
  // The optimiser keeps c > 0 (removes the (b, c, d) -> (-b, -c, -d) symmetry); b takes the sign.
  std::vector<double> x0 = progressive_start(beta, k);

  solvers::NlsProblem p;
  p.num_params = 4;
  p.num_residuals = n;
  p.names = {"a", "b", "c", "d"};
  p.residuals = [&](const double* x, double* r) {
    for (int i = 0; i < n; ++i) r[i] = spring_rate(SpringKind::progressive, x, beta[i]) - k[i];
    return true;
  };
  p.jacobian = [&](const double* x, double* J) {
    for (int i = 0; i < n; ++i) spring_rate_dtheta(SpringKind::progressive, x, beta[i], J + 4 * i);
    return true;
  };
  p.lower = {0.0, -10 * kmax, 0.01 / span, -100.0};
  p.upper = {10 * kmax, 10 * kmax, 1000.0 / span, 100.0};
  for (int j = 0; j < 4; ++j) x0[j] = std::clamp(x0[j], p.lower[j], p.upper[j]);
  p.x0 = x0;
  p.typical = {kmax, std::max(std::abs(x0[1]), 0.01 * kmax), x0[2], std::max(std::abs(x0[3]), 1.0)};
  solvers::NlsOptions o;
  o.tol = 1e-10;
  const auto res = solvers::solve_nls(p, o);

  return spring_fit_from_nls(SpringKind::progressive, "points", p.names, res);
}

nlohmann::json num_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace

SpringFit spring_fit_from_nls(SpringKind kind, const std::string& data,
                              const std::vector<std::string>& names,
                              const solvers::NlsResult& res) {
  SpringFit f;
  f.kind = kind;
  f.data = data;
  f.names = names;
  f.params = to_vec(res.x);
  f.std_errors = to_vec(res.std_errors);
  f.std_errors_valid = res.covariance_valid;
  f.at_bound = res.at_bound;
  f.residuals = to_vec(-res.residuals);  // data minus model
  f.status = solvers::to_string(res.status);
  f.iterations = res.iterations;
  f.ok = res.ok();
  if (kind == SpringKind::progressive && f.params[1] < 0)
    for (int j = 1; j < 4; ++j) f.params[j] = -f.params[j];
  finish_stats(&f);
  return f;
}

const char* to_string(SpringKind k) { return k == SpringKind::linear ? "linear" : "progressive"; }

// The law itself is engine::SpringModel's (6.7): written once, for the engine and the fits.
int spring_num_params(SpringKind k) { return engine::SpringModel::num_params(engine_kind(k)); }

double spring_rate(SpringKind k, const double* th, double beta) {
  return engine::SpringModel::from_params(engine_kind(k), th).rate(beta);
}

double spring_rate_dbeta(SpringKind k, const double* th, double beta) {
  return engine::SpringModel::from_params(engine_kind(k), th).rate_dbeta(beta);
}

void spring_rate_dtheta(SpringKind k, const double* th, double beta, double* out) {
  engine::SpringModel::from_params(engine_kind(k), th).rate_dparams(beta, out);
}

void choose_spring_model(SpringComparison* c) {
  const double d_bic = c->linear.bic - c->progressive.bic;
  const double d_aic = c->linear.aic - c->progressive.aic;
  if (c->progressive.ok && d_bic > 2.0) {
    c->preferred = "progressive";
    c->reason = "BIC favours the progressive law by " + std::to_string(d_bic) + " (AIC by " +
                std::to_string(d_aic) + ")";
  } else {
    c->preferred = "linear";
    c->reason = c->progressive.ok
                    ? "the progressive law does not lower BIC by more than 2 (dBIC = " +
                          std::to_string(d_bic) + "): the constant rate is enough"
                    : "the progressive fit did not converge (" + c->progressive.status + ")";
  }
}

SpringComparison fit_spring_points(const std::vector<double>& beta, const std::vector<double>& k,
                                   const std::string& where) {
  if (beta.size() != k.size()) throw InputError(where, "beta and k have different lengths");
  for (size_t i = 0; i < k.size(); ++i)
    if (!std::isfinite(beta[i]) || !std::isfinite(k[i]))
      throw InputError(where, "point " + std::to_string(i + 1) + " is not finite");
  if (k.size() < 5)
    throw InputError(where, std::to_string(k.size()) +
                                " points; the progressive law (6.7) has 4 parameters and needs "
                                "at least 5 points");
  const double lo = *std::min_element(beta.begin(), beta.end());
  const double hi = *std::max_element(beta.begin(), beta.end());
  if (!(hi - lo > 1e-6))
    throw InputError(where, "all points share one beta: the rate law cannot be identified");
  SpringComparison c;
  c.linear = fit_linear_points(beta, k);
  c.progressive = fit_progressive_points(beta, k);
  choose_spring_model(&c);
  return c;
}

SpringComparison fit_spring_points(const Dataset& d) {
  const std::vector<std::string> cols = {"beta_deg", "k_N_per_mm"};
  for (const auto& c : cols) d.column(c);
  require_finite(d, cols);
  for (const auto& rule : default_range_rules(cols)) check_range(d, rule);
  std::vector<double> beta, k;
  for (int r = 0; r < d.rows(); ++r) {
    beta.push_back(d.column("beta_deg")[r] * kDeg);
    k.push_back(d.column("k_N_per_mm")[r] * 1e3);
  }
  return fit_spring_points(beta, k, d.source);
}

nlohmann::json to_engine_json(const SpringFit& f, const std::string& note) {
  nlohmann::json j;
  if (f.kind == SpringKind::linear) {
    j = {{"model", "linear"}, {"k_N_per_mm", f.params[0] * 1e-3}};
  } else {
    j = {{"model", "progressive"},
         {"a_N_per_mm", f.params[0] * 1e-3},
         {"b_N_per_mm", f.params[1] * 1e-3},
         {"c_per_rad", f.params[2]},
         {"d", f.params[3]}};
  }
  if (!note.empty()) j["note"] = note;
  return j;
}

nlohmann::json to_json(const SpringFit& f) {
  nlohmann::json params = nlohmann::json::object(), se = nlohmann::json::object();
  const bool steps = f.data != "points";
  for (size_t j = 0; j < f.params.size(); ++j) {
    const std::string& n = f.names[j];
    std::string key = n;
    double scale = 1.0;
    if (n == "a" || n == "b" || n == "k") {
      key = n + "_N_per_mm";
      scale = 1e-3;
    } else if (n == "c") {
      key = "c_per_rad";
    } else if (n == "C_S") {
      key = "C_S_kg_m2_per_s";
    }
    params[key] = f.params[j] * scale;
    se[key] = f.std_errors_valid ? num_or_null(f.std_errors[j] * scale) : nlohmann::json(nullptr);
  }
  std::vector<std::string> at_bound;
  for (size_t j = 0; j < f.at_bound.size(); ++j)
    if (f.at_bound[j]) at_bound.push_back(f.names[j]);
  return {{"model", to_string(f.kind)},
          {"data", f.data},
          {"params", params},
          {"std_errors", se},
          {"at_bound", at_bound},
          {"n", f.n},
          {"k", f.k},
          {steps ? "rmse_deg" : "rmse_N_per_mm", steps ? f.rmse / kDeg : f.rmse * 1e-3},
          {"aic", f.aic},
          {"bic", f.bic},
          {"status", f.status},
          {"iterations", f.iterations}};
}

nlohmann::json to_json(const SpringComparison& c) {
  return {{"progressive", to_json(c.progressive)},
          {"linear", to_json(c.linear)},
          {"preferred", c.preferred},
          {"reason", c.reason},
          {"delta_aic_linear_minus_progressive", c.linear.aic - c.progressive.aic},
          {"delta_bic_linear_minus_progressive", c.linear.bic - c.progressive.bic}};
}

void write_points_parity_csv(const SpringComparison& c, const std::vector<double>& beta,
                             const std::vector<double>& k, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot write parity CSV");
  // The header is the first line (no comment): pandas.read_csv reads it with its defaults.
  out << "beta_deg,k_N_per_mm,k_progressive_N_per_mm,k_linear_N_per_mm,"
         "residual_progressive_N_per_mm,residual_linear_N_per_mm\n";
  out << std::setprecision(10);
  for (size_t i = 0; i < k.size(); ++i) {
    const double kp = spring_rate(SpringKind::progressive, c.progressive.params.data(), beta[i]);
    const double kl = c.linear.params[0];
    out << beta[i] / kDeg << "," << k[i] * 1e-3 << "," << kp * 1e-3 << "," << kl * 1e-3 << ","
        << (k[i] - kp) * 1e-3 << "," << (k[i] - kl) * 1e-3 << "\n";
  }
  if (!out) throw InputError(path, "write failed");
}

}  // namespace vdvp::fits

#include "fits/leakage.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

#include "common/error.hpp"
#include "solvers/ipopt_nls.hpp"
#include "solvers/least_squares.hpp"

namespace vdvp::fits {

namespace {

struct Points {
  std::vector<double> dp, q, mu;
  std::vector<int> rows;  // dataset rows, for messages
};

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

double flow(double c1, double c2, double dp) { return std::sqrt(c1 * std::abs(dp) + c2 * c2) - c2; }

double r_squared(const std::vector<double>& y, const std::vector<double>& f) {
  double mean = 0.0;
  for (double v : y) mean += v / y.size();
  double sse = 0.0, sst = 0.0;
  for (size_t i = 0; i < y.size(); ++i) {
    sse += (y[i] - f[i]) * (y[i] - f[i]);
    sst += (y[i] - mean) * (y[i] - mean);
  }
  return sst > 0.0 ? 1.0 - sse / sst : 0.0;
}

ImpedanceFit impedance(const Points& p, const std::vector<int>& idx, double mu, const Dataset& d,
                       const std::string& path) {
  const int n = static_cast<int>(idx.size());
  const std::string where = d.source + ", " + path + " at mu = " + fmt(mu) + " cP";
  if (n < 3)
    throw InputError(where, std::to_string(n) +
                                " point(s); the impedance fit (6.12) needs at least 3 per "
                                "viscosity");
  Eigen::MatrixXd A(n, 2);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const double q = p.q[idx[i]];
    A(i, 0) = q * q;
    A(i, 1) = q;
    b(i) = p.dp[idx[i]];
  }
  const auto s = solvers::solve_linear_lsq(A, b);
  if (!s.full_rank())
    throw InputError(where, "the flows do not vary enough to separate R_t from R_l (6.12)");
  ImpedanceFit f;
  f.mu_cP = mu;
  f.n = n;
  f.R_t = s.x(0);
  f.R_l = s.x(1);
  if (!(f.R_t > 0.0))
    throw InputError(where, "fitted turbulent resistance R_t = " + fmt(f.R_t) +
                                " <= 0: the points do not curve like dp = R_t Q^2 + R_l Q "
                                "(6.12); check the columns (dp_bar, q_lpm)");
  f.c1 = 1.0 / f.R_t;
  f.c2 = f.R_l / (2.0 * f.R_t);
  std::vector<double> y, m;
  for (int i : idx) {
    y.push_back(p.q[i]);
    m.push_back(flow(f.c1, f.c2, p.dp[i]));
  }
  f.r2_flow = r_squared(y, m);
  return f;
}

// Groups of equal viscosity (relative 1e-6), ascending.
std::map<double, std::vector<int>> by_viscosity(const Points& p) {
  std::map<double, std::vector<int>> g;
  for (size_t i = 0; i < p.mu.size(); ++i) {
    auto it = g.begin();
    for (; it != g.end(); ++it)
      if (std::abs(it->first - p.mu[i]) <= 1e-6 * it->first) break;
    if (it == g.end()) it = g.emplace(p.mu[i], std::vector<int>{}).first;
    it->second.push_back(static_cast<int>(i));
  }
  return g;
}

// Least-squares polynomial (highest power first) through (x_k, y_k) and its R^2.
std::vector<double> polyfit(const std::vector<double>& x, const std::vector<double>& y, int order,
                            double* r2) {
  const int n = static_cast<int>(x.size());
  Eigen::MatrixXd A(n, order + 1);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k <= order; ++k) A(i, k) = std::pow(x[i], order - k);
    b(i) = y[i];
  }
  const auto s = solvers::solve_linear_lsq(A, b);
  std::vector<double> c(s.x.data(), s.x.data() + order + 1), f(n);
  for (int i = 0; i < n; ++i) f[i] = (A.row(i) * s.x)(0);
  *r2 = r_squared(y, f);
  return c;
}

void model_quality(const Points& p, const LeakageCoefficients& c, PivotFit* out) {
  out->r2_model.clear();
  std::vector<double> all_y, all_f;
  for (const auto& [mu, idx] : by_viscosity(p)) {
    std::vector<double> y, f;
    for (int i : idx) {
      y.push_back(p.q[i]);
      f.push_back(c.pivot_flow_lpm(p.dp[i], p.mu[i]));
    }
    out->r2_model.push_back(r_squared(y, f));
    all_y.insert(all_y.end(), y.begin(), y.end());
    all_f.insert(all_f.end(), f.begin(), f.end());
  }
  double sum = 0.0, sse = 0.0;
  for (double r : out->r2_model) sum += r;
  out->r2_model_mean = sum / out->r2_model.size();
  out->r2_overall = r_squared(all_y, all_f);
  for (size_t i = 0; i < all_y.size(); ++i) sse += (all_y[i] - all_f[i]) * (all_y[i] - all_f[i]);
  out->rmse_lpm = std::sqrt(sse / all_y.size());
}

// Joint refinement of the 7 pivot coefficients on the flow residuals of (6.14).
bool refine_pivot(const Points& p, LeakageCoefficients* c) {
  const int n = static_cast<int>(p.q.size());
  // Nothing to refine when the two stages already interpolate (exact data): the scaled
  // objective would be rounding noise.
  double sse = 0.0, sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const double e = c->pivot_flow_lpm(p.dp[i], p.mu[i]) - p.q[i];
    sse += e * e;
    sq += p.q[i] * p.q[i];
  }
  if (sse <= 1e-24 * sq) return true;
  solvers::NlsProblem pr;
  pr.num_params = 7;
  pr.num_residuals = n;
  pr.names = {"c1_3", "c1_2", "c1_1", "c1_0", "c2_2", "c2_1", "c2_0"};
  auto unpack = [](const double* x, LeakageCoefficients* k) {
    for (int j = 0; j < 4; ++j) k->c1[j] = x[j];
    for (int j = 0; j < 3; ++j) k->c2[j] = x[4 + j];
  };
  pr.residuals = [&](const double* x, double* r) {
    LeakageCoefficients k = *c;
    unpack(x, &k);
    for (int i = 0; i < n; ++i) {
      const double c1 = k.c1_of(p.mu[i]);
      if (!(c1 > 0.0)) return false;
      r[i] = k.pivot_flow_lpm(p.dp[i], p.mu[i]) - p.q[i];
    }
    return true;
  };
  pr.jacobian = [&](const double* x, double* J) {
    LeakageCoefficients k = *c;
    unpack(x, &k);
    for (int i = 0; i < n; ++i) {
      const double L = std::log10(p.mu[i]), mu = p.mu[i];
      const double c1 = k.c1_of(mu), c2 = k.c2_of(mu);
      const double S = std::sqrt(c1 * std::abs(p.dp[i]) + c2 * c2);
      if (!(S > 0.0)) return false;
      const double dq_dc1 = std::abs(p.dp[i]) / (2.0 * S), dq_dc2 = c2 / S - 1.0;
      double* row = J + 7 * i;
      for (int j = 0; j < 4; ++j) row[j] = dq_dc1 * std::pow(L, 3 - j);
      for (int j = 0; j < 3; ++j) row[4 + j] = dq_dc2 * std::pow(mu, 2 - j);
    }
    return true;
  };
  for (int j = 0; j < 4; ++j) pr.x0.push_back(c->c1[j]);
  for (int j = 0; j < 3; ++j) pr.x0.push_back(c->c2[j]);
  // Scale each coefficient by the size of its term over the data: c2_2 mu^2 ~ c2_0.
  double mu_max = *std::max_element(p.mu.begin(), p.mu.end());
  double L_max = std::max(1.0, std::abs(std::log10(mu_max)));
  for (int j = 0; j < 4; ++j) pr.typical.push_back(1.0 / std::pow(L_max, 3 - j));
  for (int j = 0; j < 3; ++j) pr.typical.push_back(0.1 / std::pow(mu_max, 2 - j));
  const auto res = solvers::solve_nls(pr);
  if (!res.ok()) return false;
  unpack(res.x.data(), c);
  return true;
}

nlohmann::json to_json(const ImpedanceFit& f) {
  return {{"mu_cP", f.mu_cP}, {"n", f.n},   {"R_t_bar_per_lpm2", f.R_t}, {"R_l_bar_per_lpm", f.R_l},
          {"c1", f.c1},       {"c2", f.c2}, {"r2_flow", f.r2_flow}};
}

}  // namespace

double LeakageCoefficients::c1_of(double mu_cP) const {
  const double L = std::log10(mu_cP);
  return ((c1[0] * L + c1[1]) * L + c1[2]) * L + c1[3];
}

double LeakageCoefficients::c2_of(double mu_cP) const {
  return (c2[0] * mu_cP + c2[1]) * mu_cP + c2[2];
}

double LeakageCoefficients::pivot_flow_lpm(double dp_bar, double mu_cP) const {
  return flow(c1_of(mu_cP), c2_of(mu_cP), dp_bar);
}

double LeakageCoefficients::case_drain_flow_lpm(double dp_bar) const {
  return flow(c3, c4, dp_bar);
}

LeakageFit fit_leakage(const Dataset& d, const LeakageOptions& o) {
  const std::vector<std::string> cols = {"dp_bar", "q_lpm", "mu_cP"};
  for (const auto& c : cols) d.column(c);
  const auto& path = d.text("path");
  require_finite(d, cols);
  for (const auto& rule : default_range_rules(cols)) check_range(d, rule);

  Points pivot, drain;
  for (int r = 0; r < d.rows(); ++r) {
    Points* p = nullptr;
    if (path[r] == "pivot")
      p = &pivot;
    else if (path[r] == "case_drain")
      p = &drain;
    else
      throw InputError(d.row_where[r] + ", column 'path'",
                       "'" + path[r] + "' is not a leakage path (pivot | case_drain)");
    p->dp.push_back(d.column("dp_bar")[r]);
    p->q.push_back(d.column("q_lpm")[r]);
    p->mu.push_back(d.column("mu_cP")[r]);
    p->rows.push_back(r);
  }
  if (pivot.q.empty() && drain.q.empty()) throw InputError(d.source, "no leakage points");

  LeakageFit out;
  if (!pivot.q.empty()) {
    out.has_pivot = true;
    const auto groups = by_viscosity(pivot);
    if (groups.size() < 4)
      throw InputError(d.source, "pivot: " + std::to_string(groups.size()) +
                                     " viscosities; c1 as a cubic in log10(mu) (6.15) needs at "
                                     "least 4 (5 or more to judge the fit)");
    std::vector<double> L, mu, c1, c2;
    for (const auto& [m, idx] : groups) {
      out.pivot.per_viscosity.push_back(impedance(pivot, idx, m, d, "pivot"));
      L.push_back(std::log10(m));
      mu.push_back(m);
      c1.push_back(out.pivot.per_viscosity.back().c1);
      c2.push_back(out.pivot.per_viscosity.back().c2);
    }
    const auto p1 = polyfit(L, c1, 3, &out.pivot.r2_c1);
    const auto p2 = polyfit(mu, c2, 2, &out.pivot.r2_c2);
    std::copy(p1.begin(), p1.end(), out.coefficients.c1.begin());
    std::copy(p2.begin(), p2.end(), out.coefficients.c2.begin());
    if (groups.size() == 4)
      out.warnings.push_back(
          "pivot: 4 viscosities for the 4 coefficients of c1 (6.15): the "
          "cubic interpolates, R^2 of c1 says nothing");
    out.pivot.method =
        "per-viscosity impedance fits (6.12), then c1 cubic in log10 mu (6.15) "
        "and c2 quadratic in mu (6.16)";
    out.two_stage = out.coefficients;
    if (o.joint_refine) {
      LeakageCoefficients refined = out.coefficients;
      if (refine_pivot(pivot, &refined)) {
        out.coefficients = refined;
        out.pivot.refined = true;
        out.pivot.method += ", refined jointly on the flow residuals of (6.14)";
      } else {
        out.warnings.push_back("pivot: joint refinement did not converge; two-stage values kept");
      }
    }
    model_quality(pivot, out.coefficients, &out.pivot);
    for (double m : {mu.front(), mu.back()})
      if (!(out.coefficients.c1_of(m) > 0.0))
        out.warnings.push_back("pivot: c1(" + fmt(m) + " cP) <= 0");
  }
  if (!drain.q.empty()) {
    out.has_case_drain = true;
    std::vector<int> all(drain.q.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    const auto groups = by_viscosity(drain);
    // Pooled over viscosities: Fig. 55 shows the case drain insensitive to mu (6.18-6.19).
    const auto pooled =
        impedance(drain, all, groups.size() == 1 ? groups.begin()->first : 0.0, d, "case_drain");
    out.coefficients.c3 = pooled.c1;
    out.coefficients.c4 = pooled.c2;
    out.case_drain.n = pooled.n;
    out.case_drain.r2 = pooled.r2_flow;
    double sse = 0.0;
    for (size_t i = 0; i < drain.q.size(); ++i) {
      const double e = drain.q[i] - out.coefficients.case_drain_flow_lpm(drain.dp[i]);
      sse += e * e;
    }
    out.case_drain.rmse_lpm = std::sqrt(sse / drain.q.size());
    double lo = 1e300, hi = -1e300, mean = 0.0;
    for (const auto& [m, idx] : groups) {
      if (idx.size() < 3) continue;
      const auto f = impedance(drain, idx, m, d, "case_drain");
      out.case_drain.per_viscosity.push_back(f);
      lo = std::min(lo, f.c1);
      hi = std::max(hi, f.c1);
      mean += f.c1;
    }
    if (out.case_drain.per_viscosity.size() > 1) {
      mean /= out.case_drain.per_viscosity.size();
      out.case_drain.c3_spread = (hi - lo) / mean;
      if (out.case_drain.c3_spread > 0.1)
        out.warnings.push_back("case_drain: c3 varies by " + fmt(100 * out.case_drain.c3_spread) +
                               " % between viscosities; constant c3, c4 (6.18-6.19) may not hold");
    }
  }
  return out;
}

nlohmann::json to_engine_json(const LeakageFit& f, const std::string& note) {
  nlohmann::json j = nlohmann::json::object();
  const auto& c = f.coefficients;
  if (f.has_pivot)
    j["pivot"] = {{"c1_log10mu_cubic", {c.c1[0], c.c1[1], c.c1[2], c.c1[3]}},
                  {"c2_mu_quadratic", {c.c2[0], c.c2[1], c.c2[2]}}};
  if (f.has_case_drain) j["case_drain"] = {{"c3", c.c3}, {"c4", c.c4}};
  if (!note.empty()) j["note"] = note;
  return j;
}

nlohmann::json to_json(const LeakageFit& f) {
  nlohmann::json j = {{"units", "dp in bar, Q in L/min, mu in cP (Eq. 6.14-6.19)"},
                      {"engine", to_engine_json(f)},
                      {"warnings", f.warnings}};
  if (f.has_pivot) {
    nlohmann::json per = nlohmann::json::array();
    for (size_t k = 0; k < f.pivot.per_viscosity.size(); ++k) {
      auto e = to_json(f.pivot.per_viscosity[k]);
      e["r2_model"] = f.pivot.r2_model[k];
      per.push_back(e);
    }
    const auto& t = f.two_stage;
    j["pivot"] = {{"method", f.pivot.method},
                  {"two_stage",
                   {{"c1_log10mu_cubic", {t.c1[0], t.c1[1], t.c1[2], t.c1[3]}},
                    {"c2_mu_quadratic", {t.c2[0], t.c2[1], t.c2[2]}}}},
                  {"per_viscosity", per},
                  {"r2_c1_regression", f.pivot.r2_c1},
                  {"r2_c2_regression", f.pivot.r2_c2},
                  {"r2_mean_per_viscosity", f.pivot.r2_model_mean},
                  {"r2_overall", f.pivot.r2_overall},
                  {"rmse_lpm", f.pivot.rmse_lpm}};
  }
  if (f.has_case_drain) {
    nlohmann::json per = nlohmann::json::array();
    for (const auto& p : f.case_drain.per_viscosity) per.push_back(to_json(p));
    j["case_drain"] = {{"method", "one impedance fit (6.12) over all viscosities"},
                       {"n", f.case_drain.n},
                       {"r2", f.case_drain.r2},
                       {"rmse_lpm", f.case_drain.rmse_lpm},
                       {"per_viscosity", per},
                       {"c3_spread_rel", f.case_drain.c3_spread}};
  }
  return j;
}

void write_parity_csv(const LeakageFit& f, const Dataset& d, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot write parity CSV");
  // The header is the first line (no comment): pandas.read_csv reads it with its defaults.
  out << "path,mu_cP,dp_bar,q_lpm,q_model_lpm,residual_lpm\n";
  out << std::setprecision(10);
  const auto& path_col = d.text("path");
  for (int r = 0; r < d.rows(); ++r) {
    const double dp = d.column("dp_bar")[r], q = d.column("q_lpm")[r], mu = d.column("mu_cP")[r];
    const double m = path_col[r] == "pivot" ? f.coefficients.pivot_flow_lpm(dp, mu)
                                            : f.coefficients.case_drain_flow_lpm(dp);
    out << path_col[r] << "," << mu << "," << dp << "," << q << "," << m << "," << q - m << "\n";
  }
  if (!out) throw InputError(path, "write failed");
}

}  // namespace vdvp::fits

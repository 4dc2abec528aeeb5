#include "fits/polynomial.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "common/error.hpp"
#include "solvers/least_squares.hpp"

namespace vdvp::fits {

namespace {

// Highest order a variable can reach given the total-order rule.
int effective_order(const PolynomialSpec& s, int v) {
  int k = s.variables[v].max_order;
  if (s.total_order) {
    const auto& tv = s.total_order->variables;
    if (std::find(tv.begin(), tv.end(), s.variables[v].name) != tv.end())
      k = std::min(k, s.total_order->max_total);
  }
  return k;
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string monomial(const PolynomialSpec& s, const std::vector<int>& e) {
  std::string out;
  for (size_t v = 0; v < e.size(); ++v) {
    if (e[v] == 0) continue;
    if (!out.empty()) out += "*";
    out += s.variables[v].name;
    if (e[v] > 1) {
      out += '^';
      out += std::to_string(e[v]);
    }
  }
  return out.empty() ? "1" : out;
}

}  // namespace

PolynomialFit fit_polynomial(const PolynomialSpec& spec, const Dataset& train) {
  if (const auto e = spec.IsValid(); !e.empty())
    throw InputError("fit spec '" + spec.name + "'", e);
  std::vector<std::string> cols;
  for (const auto& v : spec.variables) cols.push_back(v.name);
  cols.push_back(spec.response);
  for (const auto& c : cols) train.column(c);  // presence, named
  require_finite(train, cols);
  for (const auto& rule : default_range_rules(cols)) check_range(train, rule);

  const auto terms = spec.terms();
  const int n = train.rows(), T = static_cast<int>(terms.size()),
            nv = static_cast<int>(spec.variables.size());
  const std::string what = spec.name + " (" + spec.describe() + ")";
  if (n < T)
    throw InputError(train.source, what + ": " + std::to_string(n) + " points for " +
                                       std::to_string(T) + " coefficients; need at least " +
                                       std::to_string(T) + " points or lower orders");

  std::vector<double> centre(nv), scale(nv), lo(nv), hi(nv);
  for (int v = 0; v < nv; ++v) {
    const auto& x = train.column(spec.variables[v].name);
    lo[v] = *std::min_element(x.begin(), x.end());
    hi[v] = *std::max_element(x.begin(), x.end());
    const double span = hi[v] - lo[v];
    // Distinct levels: a polynomial of order k in a variable needs k + 1 of them. Levels are
    // told apart against the variable's magnitude, not its span: scaling to [-1, 1] would
    // otherwise blow round-off noise on a constant (1500 rpm +- 1e-13) up to a full factor.
    std::vector<double> s = x;
    std::sort(s.begin(), s.end());
    const double tol = 1e-9 * std::max(std::abs(lo[v]), std::abs(hi[v]));
    int distinct = s.empty() ? 0 : 1;
    for (size_t i = 1; i < s.size(); ++i)
      if (s[i] - s[i - 1] > tol) ++distinct;
    const int k = effective_order(spec, v);
    if (distinct < k + 1)
      throw InputError(train.source, what + ": variable '" + spec.variables[v].name + "' takes " +
                                         std::to_string(distinct) + " distinct value(s)" +
                                         (distinct == 1 ? " (constant, " + fmt(lo[v]) + ")" : "") +
                                         "; order " + std::to_string(k) + " needs at least " +
                                         std::to_string(k + 1));
    centre[v] = 0.5 * (lo[v] + hi[v]);
    scale[v] = span > 0.0 ? 0.5 * span : 1.0;
  }

  Eigen::MatrixXd A(n, T);
  Eigen::VectorXd y(n);
  const auto& yc = train.column(spec.response);
  std::vector<const std::vector<double>*> xc;
  for (const auto& v : spec.variables) xc.push_back(&train.column(v.name));
  for (int r = 0; r < n; ++r) {
    y(r) = yc[r];
    for (int t = 0; t < T; ++t) {
      double m = 1.0;
      for (int v = 0; v < nv; ++v) m *= std::pow(((*xc[v])[r] - centre[v]) / scale[v], terms[t][v]);
      A(r, t) = m;
    }
  }

  // Duplicate points (same predictors): fine for replicated runs, fatal when they cost rank.
  std::vector<std::string> duplicates;
  {
    std::map<std::vector<double>, int> seen;
    for (int r = 0; r < n; ++r) {
      std::vector<double> key(nv);
      for (int v = 0; v < nv; ++v) key[v] = (*xc[v])[r];
      const auto [it, fresh] = seen.emplace(key, r);
      if (!fresh)
        duplicates.push_back(train.row_where[r] + " repeats the point of " +
                             train.row_where[it->second]);
    }
  }

  solvers::LinearLsqOptions lo_opt;
  lo_opt.rank_tolerance = 1e-10;  // on the [-1, 1]-scaled design: near-collinear counts as such
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
  if (spec.relative_weights) {
    const double floor = 1e-9 * y.cwiseAbs().maxCoeff();
    for (int r = 0; r < n; ++r) {
      if (!(std::abs(y(r)) > floor))
        throw InputError(
            train.where(r, spec.response),
            spec.name + ": relative weighting needs a nonzero response, got " + fmt(y(r)));
      w(r) = 1.0 / std::abs(y(r));
    }
  }
  // Weighted rows: the leverages of the weighted design still give the leave-one-out
  // residuals e_i / (1 - h_ii) in the original units.
  const auto sol = solvers::solve_linear_lsq(w.asDiagonal() * A, w.asDiagonal() * y, lo_opt);
  if (!sol.full_rank()) {
    // Name the culprits: the smallest set of variables whose own terms already lose rank
    // (a pair lying on a curve, e.g. beta tied to pressure), else all variables of the
    // dependent terms.
    std::string vs;
    for (int u = 0; u < nv && vs.empty(); ++u)
      for (int w = u + 1; w < nv; ++w) {
        std::vector<int> cols_uw;
        for (int t = 0; t < T; ++t) {
          bool only = true;
          for (int v = 0; v < nv; ++v) only = only && (v == u || v == w || terms[t][v] == 0);
          if (only) cols_uw.push_back(t);
        }
        Eigen::MatrixXd Auw(n, cols_uw.size());
        for (size_t c = 0; c < cols_uw.size(); ++c) Auw.col(c) = A.col(cols_uw[c]);
        solvers::LinearLsqOptions o = lo_opt;
        o.compute_leverage = false;
        if (!solvers::solve_linear_lsq(Auw, Eigen::VectorXd::Zero(n), o).full_rank()) {
          vs = spec.variables[u].name + " and " + spec.variables[w].name + " vary together";
          break;
        }
      }
    std::set<std::string> vars;
    std::string dep;
    int listed = 0;
    for (int c : sol.dependent_columns) {
      if (listed++ < 6) dep += (dep.empty() ? "" : ", ") + monomial(spec, terms[c]);
      for (int v = 0; v < nv; ++v)
        if (terms[c][v] > 0) vars.insert(spec.variables[v].name);
    }
    if (listed > 6) dep += " (+" + std::to_string(listed - 6) + " more)";
    if (vs.empty()) {
      for (const auto& v : vars) vs += (vs.empty() ? "" : ", ") + v;
      vs = "the points are collinear or duplicated in " +
           (vs.empty() ? std::string("the constant") : vs);
    } else {
      vs = "the points are collinear: " + vs;
    }
    std::string msg = what + ": the points do not determine every coefficient (rank " +
                      std::to_string(sol.rank) + " of " + std::to_string(T) + "); " + vs +
                      "; dependent terms: " + dep;
    if (!duplicates.empty())
      msg +=
          "; duplicate points: " + duplicates.front() +
          (duplicates.size() > 1 ? " (+" + std::to_string(duplicates.size() - 1) + " more)" : "");
    throw InputError(train.source, msg);
  }

  // Full rank by the pivot threshold yet this ill-conditioned: the coefficients would be
  // mostly round-off amplified (and wild off the points), so refuse rather than store them.
  if (!(sol.condition <= kMaxDesignCondition))
    throw InputError(train.source, what + ": the scaled design's condition number " +
                                       fmt(sol.condition) + " exceeds the threshold " +
                                       fmt(kMaxDesignCondition) +
                                       " (points nearly collinear or crowded; spread them or "
                                       "lower the orders)");

  PolynomialFit fit;
  std::vector<double> coef(sol.x.data(), sol.x.data() + T);
  fit.model = PolynomialModel(spec, terms, centre, scale, coef, spec.name);
  fit.model.box_min = lo;
  fit.model.box_max = hi;
  fit.rank = sol.rank;
  fit.condition = sol.condition;
  const Eigen::VectorXd yhat = A * sol.x;
  fit.fitted.assign(yhat.data(), yhat.data() + n);
  fit.residuals.resize(n);
  for (int r = 0; r < n; ++r) fit.residuals[r] = y(r) - yhat(r);
  fit.leverage.assign(sol.leverage.data(), sol.leverage.data() + n);
  fit.train = training_metrics(y, yhat, T, sol.leverage);
  if (fit.train.exactly_determined)
    fit.warnings.push_back(spec.name + ": exactly determined (" + std::to_string(n) + " points, " +
                           std::to_string(T) +
                           " coefficients): training metrics are trivially perfect and adjusted "
                           "R^2 / PRESS undefined; the validation set decides");
  for (const auto& d : duplicates) fit.warnings.push_back(spec.name + ": " + d);
  return fit;
}

std::vector<double> predict(const PolynomialModel& model, const Dataset& d,
                            std::vector<std::string>* warnings) {
  const auto& spec = model.spec();
  const int nv = model.num_variables();
  std::vector<std::string> cols;
  for (const auto& v : spec.variables) cols.push_back(v.name);
  for (const auto& c : cols) d.column(c);
  require_finite(d, cols);
  for (const auto& rule : default_range_rules(cols)) check_range(d, rule);
  std::vector<const std::vector<double>*> xc;
  for (const auto& c : cols) xc.push_back(&d.column(c));
  std::vector<double> out(d.rows());
  const bool box =
      static_cast<int>(model.box_min.size()) == nv && static_cast<int>(model.box_max.size()) == nv;
  for (int r = 0; r < d.rows(); ++r) {
    double x[PolynomialSpec::kMaxVariables];
    for (int v = 0; v < nv; ++v) x[v] = (*xc[v])[r];
    out[r] = model.evaluate(x);
    if (!box || warnings == nullptr) continue;
    for (int v = 0; v < nv; ++v) {
      const double tol = 1e-9 * std::max(model.box_max[v] - model.box_min[v], 1e-300);
      if (x[v] < model.box_min[v] - tol || x[v] > model.box_max[v] + tol)
        warnings->push_back(spec.name + ": " + d.where(r, cols[v]) + " = " + fmt(x[v]) +
                            " lies outside the training range [" + fmt(model.box_min[v]) + ", " +
                            fmt(model.box_max[v]) + "] (extrapolation)");
    }
  }
  return out;
}

}  // namespace vdvp::fits

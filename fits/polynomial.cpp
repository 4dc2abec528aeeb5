#include "fits/polynomial.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "common/units.hpp"
#include "common/error.hpp"
#include "solvers/least_squares.hpp"

namespace vdvp::fits {

namespace {

int index_of(const PolynomialSpec& s, const std::string& name) {
  for (size_t v = 0; v < s.variables.size(); ++v)
    if (s.variables[v].name == name) return static_cast<int>(v);
  return -1;
}

std::vector<int> nesting_index(const PolynomialSpec& s) {
  std::vector<int> out;
  if (s.nesting.empty()) {
    for (size_t v = 0; v < s.variables.size(); ++v) out.push_back(static_cast<int>(v));
  } else {
    for (const auto& n : s.nesting) out.push_back(index_of(s, n));
  }
  return out;
}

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

std::string PolynomialSpec::IsValid() const {
  if (name.empty()) return "name is empty";
  if (response.empty()) return "response is empty";
  if (variables.empty()) return "no variables";
  if (static_cast<int>(variables.size()) > kMaxVariables)
    return "at most " + std::to_string(kMaxVariables) + " variables";
  std::set<std::string> seen;
  for (const auto& v : variables) {
    if (v.name.empty()) return "a variable has no name";
    if (!seen.insert(v.name).second) return "variable '" + v.name + "' listed twice";
    if (v.max_order < 0 || v.max_order > kMaxOrder)
      return "variable '" + v.name + "': max_order must be 0.." + std::to_string(kMaxOrder);
    if (v.name == response) return "variable '" + v.name + "' is also the response";
  }
  if (!nesting.empty()) {
    if (nesting.size() != variables.size()) return "nesting must list every variable once";
    std::set<std::string> ns(nesting.begin(), nesting.end());
    if (ns != seen) return "nesting must be a permutation of the variables";
  }
  if (total_order) {
    if (total_order->variables.empty()) return "total_order.variables is empty";
    for (const auto& n : total_order->variables)
      if (!seen.count(n)) return "total_order names unknown variable '" + n + "'";
    if (total_order->max_total < 0) return "total_order.max_total must be >= 0";
  }
  return "";
}

std::vector<std::vector<int>> PolynomialSpec::terms() const {
  const std::vector<int> nest = nesting_index(*this);
  const size_t nv = variables.size();
  std::vector<int> tv;  // variable indices under the total-order rule
  if (total_order)
    for (const auto& n : total_order->variables) tv.push_back(index_of(*this, n));
  std::vector<std::vector<int>> out;
  std::vector<int> e(nv, 0);
  // Odometer over the nesting order, innermost (last) fastest: lexicographic in nesting order.
  std::function<void(size_t)> rec = [&](size_t level) {
    if (level == nv) {
      if (total_order) {
        int sum = 0;
        for (int v : tv) sum += e[v];
        if (sum > total_order->max_total) return;
      }
      out.push_back(e);
      return;
    }
    const int v = nest[level];
    for (int k = 0; k <= variables[v].max_order; ++k) {
      e[v] = k;
      rec(level + 1);
    }
    e[v] = 0;
  };
  rec(0);
  return out;
}

std::string PolynomialSpec::describe() const {
  std::string s;
  for (const auto& v : variables)
    s += (s.empty() ? "" : ", ") + v.name + " order " + std::to_string(v.max_order);
  if (total_order) {
    std::string t;
    for (const auto& n : total_order->variables) t += (t.empty() ? "" : " + ") + n;
    s += "; orders of " + t + " <= " + std::to_string(total_order->max_total);
  }
  return s + " (" + std::to_string(terms().size()) + " terms)";
}

PolynomialModel::PolynomialModel(PolynomialSpec spec, std::vector<std::vector<int>> terms,
                                 std::vector<double> centre, std::vector<double> scale,
                                 std::vector<double> coefficients, const std::string& where)
    : spec_(std::move(spec)),
      terms_(std::move(terms)),
      centre_(std::move(centre)),
      scale_(std::move(scale)),
      coef_(std::move(coefficients)) {
  if (const auto e = spec_.IsValid(); !e.empty()) throw InputError(where, e);
  const size_t nv = spec_.variables.size();
  if (centre_.size() != nv || scale_.size() != nv)
    throw InputError(where, "centre and scale need one entry per variable");
  if (coef_.size() != terms_.size())
    throw InputError(where, std::to_string(terms_.size()) + " terms but " +
                                std::to_string(coef_.size()) + " coefficients");
  for (size_t v = 0; v < nv; ++v)
    if (!(scale_[v] > 0.0 && std::isfinite(scale_[v]) && std::isfinite(centre_[v])))
      throw InputError(where, "variable '" + spec_.variables[v].name +
                                  "': scale must be positive and centre finite");
  for (double c : coef_)
    if (!std::isfinite(c)) throw InputError(where, "a coefficient is not finite");
  exps_.reserve(terms_.size() * nv);
  for (const auto& t : terms_) {
    if (t.size() != nv) throw InputError(where, "a term has the wrong number of exponents");
    for (int k : t) {
      if (k < 0 || k > PolynomialSpec::kMaxOrder)
        throw InputError(where,
                         "exponent out of range 0.." + std::to_string(PolynomialSpec::kMaxOrder));
      max_order_ = std::max(max_order_, k);
      exps_.push_back(static_cast<uint8_t>(k));
    }
  }
  has_si_ = true;
  for (size_t v = 0; v < nv; ++v) {
    inv_scale_.push_back(1.0 / scale_[v]);
    const auto f = units::si_per_unit(spec_.variables[v].unit);
    si_factor_.push_back(f ? *f : 1.0);
    has_si_ = has_si_ && f.has_value();
  }
  const auto fr = units::si_per_unit(spec_.response_unit);
  response_si_ = fr ? *fr : 1.0;
  has_si_ = has_si_ && fr.has_value();
}

void PolynomialModel::powers(const double* x, PowerTable& pw) const noexcept {
  for (int v = 0; v < num_variables(); ++v) {
    const double z = (x[v] - centre_[v]) * inv_scale_[v];
    pw[v][0] = 1.0;
    for (int k = 1; k <= max_order_; ++k) pw[v][k] = pw[v][k - 1] * z;
  }
}

double PolynomialModel::evaluate(const double* x) const noexcept {
  PowerTable pw;
  powers(x, pw);
  const int nv = num_variables();
  double sum = 0.0;
  const uint8_t* e = exps_.data();
  for (size_t t = 0; t < coef_.size(); ++t, e += nv) {
    double term = coef_[t];
    for (int v = 0; v < nv; ++v) term *= pw[v][e[v]];
    sum += term;
  }
  return sum;
}

double PolynomialModel::evaluate_with_gradient(const double* x, double* grad) const noexcept {
  PowerTable pw;
  powers(x, pw);
  const int nv = num_variables();
  for (int v = 0; v < nv; ++v) grad[v] = 0.0;
  double sum = 0.0;
  const uint8_t* e = exps_.data();
  for (size_t t = 0; t < coef_.size(); ++t, e += nv) {
    double term = coef_[t];
    for (int v = 0; v < nv; ++v) term *= pw[v][e[v]];
    sum += term;
    for (int v = 0; v < nv; ++v) {
      if (e[v] == 0) continue;
      double d = coef_[t] * e[v] * pw[v][e[v] - 1] * inv_scale_[v];
      for (int w = 0; w < nv; ++w)
        if (w != v) d *= pw[w][e[w]];
      grad[v] += d;
    }
  }
  return sum;
}

double PolynomialModel::evaluate_si(const double* x_si) const noexcept {
  double x[PolynomialSpec::kMaxVariables];
  for (int v = 0; v < num_variables(); ++v) x[v] = x_si[v] / si_factor_[v];
  return evaluate(x) * response_si_;
}

std::vector<double> PolynomialModel::unscaled_coefficients() const {
  std::map<std::vector<int>, int> where;
  for (size_t t = 0; t < terms_.size(); ++t) where[terms_[t]] = static_cast<int>(t);
  std::vector<double> out(terms_.size(), 0.0);
  const int nv = num_variables();
  auto binom = [](int n, int k) {
    double r = 1.0;
    for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
    return r;
  };
  // prod_v ((x_v - c_v) / s_v)^e_v = prod_v sum_q C(e_v, q) x_v^q (-c_v)^(e_v - q) / s_v^e_v.
  for (size_t t = 0; t < terms_.size(); ++t) {
    const auto& e = terms_[t];
    std::vector<int> q(nv, 0);
    std::function<bool(int, double)> rec = [&](int v, double factor) -> bool {
      if (v == nv) {
        const auto it = where.find(q);
        if (it == where.end()) return false;  // term set not closed under lowering an order
        out[it->second] += coef_[t] * factor;
        return true;
      }
      for (int k = 0; k <= e[v]; ++k) {
        q[v] = k;
        const double f =
            binom(e[v], k) * std::pow(-centre_[v], e[v] - k) / std::pow(scale_[v], e[v]);
        if (!rec(v + 1, factor * f)) return false;
      }
      q[v] = 0;
      return true;
    };
    if (!rec(0, 1.0)) return {};
  }
  return out;
}

std::string PolynomialModel::term_label(int t) const {
  const std::vector<int> nest = nesting_index(spec_);
  bool wide = false;
  for (int v : nest) wide = wide || terms_[t][v] > 9;
  std::string s = spec_.symbol + "_";
  for (size_t i = 0; i < nest.size(); ++i) {
    if (wide && i > 0) s += ",";
    s += std::to_string(terms_[t][nest[i]]);
  }
  return s;
}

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
    // Distinct levels: a polynomial of order k in a variable needs k + 1 of them.
    std::vector<double> s = x;
    std::sort(s.begin(), s.end());
    int distinct = s.empty() ? 0 : 1;
    for (size_t i = 1; i < s.size(); ++i)
      if (s[i] - s[i - 1] > 1e-12 * std::max(span, 1e-300)) ++distinct;
    const int k = effective_order(spec, v);
    if (distinct < k + 1)
      throw InputError(train.source, what + ": variable '" + spec.variables[v].name + "' takes " +
                                         std::to_string(distinct) + " distinct value(s); order " +
                                         std::to_string(k) + " needs at least " +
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
  if (sol.condition > 1e8)
    fit.warnings.push_back(spec.name + ": design condition number " + fmt(sol.condition) +
                           " (poorly spread points)");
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

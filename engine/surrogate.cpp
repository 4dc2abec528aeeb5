#include "engine/surrogate.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <set>

#include "common/error.hpp"
#include "common/json.hpp"
#include "common/units.hpp"

namespace vdvp::engine {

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
  // The dense tensor for Horner's scheme, when small (terms are distinct exponent tuples).
  dims_.assign(nv, 1);
  for (const auto& t : terms_)
    for (size_t v = 0; v < nv; ++v) dims_[v] = std::max(dims_[v], t[v] + 1);
  long size = 1;
  for (int d : dims_) size *= d;
  if (size <= kMaxDense && !terms_.empty()) {
    dense_.assign(static_cast<size_t>(size), 0.0);
    for (size_t t = 0; t < terms_.size(); ++t) {
      long idx = 0;
      for (size_t v = 0; v < nv; ++v) idx = idx * dims_[v] + terms_[t][v];
      dense_[static_cast<size_t>(idx)] += coef_[t];
    }
  }
}

// Horner's scheme over the last variable first: each run of dims_[v] consecutive entries is a
// polynomial in z_v, which reduces the tensor by one dimension, in place.
double PolynomialModel::horner(const double* z) const noexcept {
  double buf[kMaxDense];
  const double* src = dense_.data();
  int n = static_cast<int>(dense_.size());
  for (int v = num_variables() - 1; v >= 0; --v) {
    const int d = dims_[v], m = n / d;
    for (int i = 0; i < m; ++i) {
      const double* c = src + i * d;
      double s = c[d - 1];
      for (int k = d - 2; k >= 0; --k) s = s * z[v] + c[k];
      buf[i] = s;
    }
    src = buf;
    n = m;
  }
  return src[0];
}

namespace {

// horner_gradient for three variables (the plant's 8.17-8.19), the same recurrences in the same
// order with the partials in registers instead of a strided buffer.
double horner_gradient_3(const double* c, const int* dims, const double* z, double* dz) noexcept {
  const int d0 = dims[0], d1 = dims[1], d2 = dims[2];
  double s0 = 0, g0 = 0, p1 = 0, p2 = 0;  // over i: value, d/dz0, d/dz1, d/dz2
  for (int i = d0 - 1; i >= 0; --i) {
    double s1 = 0, g1 = 0, q2 = 0;  // over j: value, d/dz1, d/dz2
    for (int j = d1 - 1; j >= 0; --j) {
      const double* e = c + (i * d1 + j) * d2;
      double s = e[d2 - 1], ds = 0.0;
      for (int k = d2 - 2; k >= 0; --k) {
        ds = ds * z[2] + s;
        s = s * z[2] + e[k];
      }
      if (j == d1 - 1) {
        s1 = s;
        q2 = ds;
      } else {
        g1 = g1 * z[1] + s1;
        s1 = s1 * z[1] + s;
        q2 = q2 * z[1] + ds;
      }
    }
    if (i == d0 - 1) {
      s0 = s1;
      p1 = g1;
      p2 = q2;
    } else {
      g0 = g0 * z[0] + s0;
      s0 = s0 * z[0] + s1;
      p1 = p1 * z[0] + g1;
      p2 = p2 * z[0] + q2;
    }
  }
  dz[0] = g0;
  dz[1] = p1;
  dz[2] = p2;
  return s0;
}

}  // namespace

// The same carrying, per entry, the partial derivatives by the variables already reduced.
double PolynomialModel::horner_gradient(const double* z, double* dz) const noexcept {
  constexpr int W = PolynomialSpec::kMaxVariables + 1;  // value, then d/dz_w
  const int nv = num_variables();
  if (nv == 3) return horner_gradient_3(dense_.data(), dims_.data(), z, dz);
  double buf[kMaxDense * W];
  int n = static_cast<int>(dense_.size());
  {
    const int v = nv - 1, d = dims_[v], m = n / d;
    for (int i = 0; i < m; ++i) {
      const double* c = dense_.data() + i * d;
      double s = c[d - 1], ds = 0.0;
      for (int k = d - 2; k >= 0; --k) {
        ds = ds * z[v] + s;
        s = s * z[v] + c[k];
      }
      double* o = buf + i * W;
      o[0] = s;
      o[1 + v] = ds;
    }
    n = m;
  }
  for (int v = nv - 2; v >= 0; --v) {
    const int d = dims_[v], m = n / d;
    for (int i = 0; i < m; ++i) {
      const double* c = buf + i * d * W;  // d entries of W
      const double* top = c + (d - 1) * W;
      double s = top[0], ds = 0.0, p[PolynomialSpec::kMaxVariables];
      for (int w = v + 1; w < nv; ++w) p[w] = top[1 + w];
      for (int k = d - 2; k >= 0; --k) {
        const double* e = c + k * W;
        ds = ds * z[v] + s;
        s = s * z[v] + e[0];
        for (int w = v + 1; w < nv; ++w) p[w] = p[w] * z[v] + e[1 + w];
      }
      double* o = buf + i * W;  // never beyond block i, which is read already
      o[0] = s;
      o[1 + v] = ds;
      for (int w = v + 1; w < nv; ++w) o[1 + w] = p[w];
    }
    n = m;
  }
  for (int v = 0; v < nv; ++v) dz[v] = buf[1 + v];
  return buf[0];
}

void PolynomialModel::powers(const double* x, PowerTable& pw) const noexcept {
  for (int v = 0; v < num_variables(); ++v) {
    const double z = (x[v] - centre_[v]) * inv_scale_[v];
    pw[v][0] = 1.0;
    for (int k = 1; k <= max_order_; ++k) pw[v][k] = pw[v][k - 1] * z;
  }
}

double PolynomialModel::evaluate(const double* x) const noexcept {
  if (!dense_.empty()) {
    double z[PolynomialSpec::kMaxVariables];
    for (int v = 0; v < num_variables(); ++v) z[v] = (x[v] - centre_[v]) * inv_scale_[v];
    return horner(z);
  }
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
  if (!dense_.empty()) {
    double z[PolynomialSpec::kMaxVariables];
    for (int v = 0; v < num_variables(); ++v) z[v] = (x[v] - centre_[v]) * inv_scale_[v];
    const double y = horner_gradient(z, grad);
    for (int v = 0; v < num_variables(); ++v) grad[v] *= inv_scale_[v];
    return y;
  }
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

double PolynomialModel::evaluate_si_with_gradient(const double* x_si,
                                                  double* grad_si) const noexcept {
  double x[PolynomialSpec::kMaxVariables];
  for (int v = 0; v < num_variables(); ++v) x[v] = x_si[v] / si_factor_[v];
  const double y = evaluate_with_gradient(x, grad_si);
  // dy_SI/dx_SI = (response factor / variable factor) dy/dx.
  for (int v = 0; v < num_variables(); ++v) grad_si[v] *= response_si_ / si_factor_[v];
  return y * response_si_;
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

// --- spec files ------------------------------------------------------------------------------

std::string unit_of_column(const std::string& name) {
  // The boundary's unit-in-the-key convention (DESIGN.md "Units"), longest suffix first.
  static const std::pair<const char*, const char*> kSuffix[] = {{"_cc_per_rev", "cc"},
                                                                {"_N_per_mm", "N/mm"},
                                                                {"_m3_per_s", "m^3/s"},
                                                                {"_rad_per_s", "rad/s"},
                                                                {"_fraction", "-"},
                                                                {"_rpm", "rpm"},
                                                                {"_bar", "bar"},
                                                                {"_deg", "deg"},
                                                                {"_rad", "rad"},
                                                                {"_lpm", "L/min"},
                                                                {"_nm", "N m"},
                                                                {"_pa", "Pa"},
                                                                {"_hz", "Hz"},
                                                                {"_cP", "cP"},
                                                                {"_mm", "mm"},
                                                                {"_C", "degC"},
                                                                {"_s", "s"}};
  for (const auto& [suffix, unit] : kSuffix) {
    const std::string sfx = suffix;
    if (name.size() > sfx.size() && name.compare(name.size() - sfx.size(), sfx.size(), sfx) == 0)
      return unit;
  }
  if (name.rfind("eta_", 0) == 0) return "-";  // efficiencies
  return "";
}

namespace {

PolynomialSpec spec_from_json(const nlohmann::json& j, const nlohmann::ordered_json& oj,
                              const std::string& where) {
  if (!j.is_object())
    throw InputError(where, "expected a spec object {\"response\": ..., \"variables\": {...}}");
  const JsonReader r(j, where);
  r.only({"name", "description", "equation", "symbol", "response", "response_unit", "variables",
          "units", "nesting", "total_order", "weights"});
  PolynomialSpec s;
  s.response = r.string("response");
  s.name = r.string("name", s.response);
  s.response_unit = r.has("response_unit") ? r.string("response_unit") : unit_of_column(s.response);
  s.equation = r.string("equation", "");
  s.symbol = r.string("symbol", s.symbol);
  if (!r.has("variables")) r.object("variables");  // throws "missing required key"
  const auto& vj = oj.at("variables");             // in the order written: the argument order
  if (!vj.is_object() || vj.empty())
    throw InputError(r.path("variables"),
                     "expected a non-empty object {name: maximum degree}, e.g. "
                     "{\"speed_rpm\": 3, \"p_out_bar\": 2}");
  for (const auto& [name, deg] : vj.items()) {
    const std::string at = r.path("variables") + "." + name;
    if (!deg.is_number_integer() || deg.get<long long>() < 0 ||
        deg.get<long long>() > PolynomialSpec::kMaxOrder)
      throw InputError(at, "expected the variable's maximum degree, an integer 0.." +
                               std::to_string(PolynomialSpec::kMaxOrder) + ", got " + deg.dump());
    s.variables.push_back(PolyVariable{name, unit_of_column(name), deg.get<int>()});
  }
  if (r.has("units")) {
    const JsonReader u = r.object("units");
    for (const auto& [name, unit] : j.at("units").items()) {
      auto it = std::find_if(s.variables.begin(), s.variables.end(),
                             [&](const PolyVariable& v) { return v.name == name; });
      if (it == s.variables.end())
        throw InputError(u.path(name.c_str()), "not one of the spec's variables");
      it->unit = u.string(name.c_str());
    }
  }
  if (r.has("nesting")) {
    const auto& nj = j.at("nesting");
    if (!nj.is_array()) throw InputError(r.path("nesting"), "expected an array of variable names");
    for (size_t i = 0; i < nj.size(); ++i) {
      if (!nj[i].is_string())
        throw InputError(r.path("nesting") + "[" + std::to_string(i) + "]", "expected a string");
      s.nesting.push_back(nj[i].get<std::string>());
    }
  }
  if (r.has("total_order") && !j.at("total_order").is_null()) {
    const auto& tj = j.at("total_order");
    TotalOrderRule rule;
    if (tj.is_number_integer()) {  // over every variable
      for (const auto& v : s.variables) rule.variables.push_back(v.name);
      rule.max_total = static_cast<int>(std::clamp<long long>(tj.get<long long>(), -1, 1000));
    } else if (tj.is_object()) {
      const JsonReader t = r.object("total_order");
      t.only({"variables", "max_total"});
      const auto& tv = tj.contains("variables") ? tj.at("variables") : nlohmann::json();
      if (!tv.is_array()) throw InputError(t.path("variables"), "expected an array of names");
      for (const auto& n : tv) {
        if (!n.is_string()) throw InputError(t.path("variables"), "expected an array of names");
        rule.variables.push_back(n.get<std::string>());
      }
      rule.max_total = t.integer("max_total", 0, 1000, -1);
    } else {
      throw InputError(r.path("total_order"),
                       "expected an integer (over every variable) or {\"variables\": [...], "
                       "\"max_total\": N}");
    }
    if (rule.max_total < 0)
      throw InputError(r.path("total_order"), "expected a total order 0..1000");
    s.total_order = rule;
  }
  const std::string weights = r.string("weights", "none");
  if (weights != "none" && weights != "relative")
    throw InputError(r.path("weights"),
                     "expected \"none\" or \"relative\", got \"" + weights + "\"");
  s.relative_weights = weights == "relative";
  if (const auto e = s.IsValid(); !e.empty()) throw InputError(where, e);
  return s;
}

// The shipped studies/doe/surrogate-spec.json, embedded at build time (engine/CMakeLists.txt):
// the file is the one copy of the 8.17-8.19 specs.
constexpr const char* kPlantSpecText =
#include "engine/plant_surrogate_spec.inc"
    ;

}  // namespace

std::vector<PolynomialSpec> surrogate_specs_from_text(const std::string& text,
                                                      const std::string& where) {
  const nlohmann::json j = parse_json_text(text, where);  // strict: duplicates, line:col
  const auto oj = nlohmann::ordered_json::parse(text);    // the same text, keys in file order
  std::vector<PolynomialSpec> out;
  if (j.is_object()) {
    out.push_back(spec_from_json(j, oj, where));
  } else if (j.is_array() && !j.empty()) {
    for (size_t i = 0; i < j.size(); ++i)
      out.push_back(spec_from_json(j[i], oj[i], where + "[" + std::to_string(i) + "]"));
  } else {
    throw InputError(where, "expected a spec object or a non-empty list of them");
  }
  std::set<std::string> names;
  for (size_t i = 0; i < out.size(); ++i)
    if (!names.insert(out[i].name).second)
      throw InputError(where + "[" + std::to_string(i) + "]",
                       "a second spec named '" + out[i].name +
                           "' (the name defaults to the response; give each a distinct \"name\")");
  return out;
}

bool same_spec(const PolynomialSpec& a, const PolynomialSpec& b) {
  if (a.name != b.name || a.response != b.response || a.response_unit != b.response_unit ||
      a.equation != b.equation || a.symbol != b.symbol ||
      a.relative_weights != b.relative_weights || a.variables.size() != b.variables.size() ||
      nesting_index(a) != nesting_index(b))
    return false;
  for (size_t v = 0; v < a.variables.size(); ++v)
    if (a.variables[v].name != b.variables[v].name || a.variables[v].unit != b.variables[v].unit ||
        a.variables[v].max_order != b.variables[v].max_order)
      return false;
  if (a.total_order.has_value() != b.total_order.has_value()) return false;
  return !a.total_order || (a.total_order->variables == b.total_order->variables &&
                            a.total_order->max_total == b.total_order->max_total);
}

std::vector<PolynomialSpec> plant_surrogate_specs() {
  static const std::vector<PolynomialSpec> specs =
      surrogate_specs_from_text(kPlantSpecText, "built-in studies/doe/surrogate-spec.json");
  return specs;
}

// --- SurrogateModel ---------------------------------------------------------------------------

const PolynomialModel& SurrogateModel::model(const std::string& name) const {
  const auto it = models_.find(name);
  if (it == models_.end()) {
    std::string have;
    for (const auto& [n, m] : models_) have += (have.empty() ? "" : ", ") + n;
    throw InputError(source_, "no surrogate '" + name + "' (file has: " + have + ")");
  }
  return it->second;
}

std::vector<std::string> SurrogateModel::names() const {
  std::vector<std::string> out;
  for (const auto& [n, m] : models_) out.push_back(n);
  return out;
}

double SurrogateModel::evaluate(const std::string& name, std::span<const double> x) const {
  const auto& m = model(name);
  if (static_cast<int>(x.size()) != m.num_variables())
    throw InputError(source_, "surrogate '" + name + "' takes " +
                                  std::to_string(m.num_variables()) + " variables, got " +
                                  std::to_string(x.size()));
  return m.evaluate(x);
}

// --- PlantSurrogates --------------------------------------------------------------------------

namespace {

bool one_of(const std::string& u, std::initializer_list<const char*> allowed) {
  for (const char* a : allowed)
    if (u == a) return true;
  return false;
}

std::string list(std::initializer_list<const char*> allowed) {
  std::string s;
  for (const char* a : allowed) s += (s.empty() ? "" : ", ") + std::string(a);
  return s;
}

}  // namespace

PlantSurrogates::PlantSurrogates(const SurrogateModel& s) {
  const char* names[3] = {"m1_mean", "m1_amplitude", "q_a"};
  // Plant argument k is (omega, p_A,g, beta); its file variable and the units it may carry.
  const char* vars[3] = {"speed_rpm", "p_out_bar", "beta_deg"};
  const std::initializer_list<const char*> var_units[3] = {
      {"rpm", "rad/s"}, {"bar", "Pa"}, {"deg", "rad"}};
  const std::initializer_list<const char*> resp_units[3] = {{"N m"}, {"N m"}, {"L/min", "m^3/s"}};
  for (int k = 0; k < 3; ++k) {
    lo_[k] = -std::numeric_limits<double>::infinity();
    hi_[k] = std::numeric_limits<double>::infinity();
  }
  for (int w = 0; w < 3; ++w) {
    const std::string where = "surrogate '" + std::string(names[w]) + "'";
    if (!s.has(names[w]))
      throw InputError(s.source(),
                       "the simplified plant needs surrogates m1_mean, m1_amplitude "
                       "and q_a; " +
                           where + " is missing");
    const PolynomialModel& m = s.model(names[w]);
    const auto& sv = m.spec().variables;
    if (sv.size() != 3)
      throw InputError(s.source(), where + " takes " + std::to_string(sv.size()) +
                                       " variables; the plant passes speed_rpm, p_out_bar, "
                                       "beta_deg");
    for (int k = 0; k < 3; ++k) {
      const int v = index_of(m.spec(), vars[k]);
      if (v < 0)
        throw InputError(s.source(), where + " has no variable '" + std::string(vars[k]) +
                                         "' (the plant passes speed_rpm, p_out_bar, beta_deg)");
      if (!one_of(sv[v].unit, var_units[k]))
        throw InputError(s.source(), where + ": variable '" + std::string(vars[k]) +
                                         "' has unit '" + sv[v].unit + "', expected one of " +
                                         list(var_units[k]));
      slot_[w][k] = v;
    }
    if (!one_of(m.spec().response_unit, resp_units[w]))
      throw InputError(s.source(), where + ": response unit '" + m.spec().response_unit +
                                       "', expected one of " + list(resp_units[w]));
    models_[w] = m;
    // The common training box in SI: the intersection of the models' boxes.
    if (static_cast<int>(m.box_min.size()) == 3 && static_cast<int>(m.box_max.size()) == 3)
      for (int k = 0; k < 3; ++k) {
        const int v = slot_[w][k];
        const double tol = 1e-9 * std::max(m.box_max[v] - m.box_min[v], 1e-300);
        lo_[k] = std::max(lo_[k], (m.box_min[v] - tol) * m.si_factor(v));
        hi_[k] = std::min(hi_[k], (m.box_max[v] + tol) * m.si_factor(v));
      }
  }
}

double PlantSurrogates::value(Which w, double omega, double p, double beta) const noexcept {
  double x[3];
  x[slot_[w][0]] = omega;
  x[slot_[w][1]] = p;
  x[slot_[w][2]] = beta;
  return models_[w].evaluate_si(x);
}

PlantSurrogates::Eval PlantSurrogates::grad(Which w, double omega, double p,
                                            double beta) const noexcept {
  double x[3], g[3];
  x[slot_[w][0]] = omega;
  x[slot_[w][1]] = p;
  x[slot_[w][2]] = beta;
  Eval e;
  e.value = models_[w].evaluate_si_with_gradient(x, g);
  e.d_omega = g[slot_[w][0]];
  e.d_p = g[slot_[w][1]];
  e.d_beta = g[slot_[w][2]];
  return e;
}

double PlantSurrogates::m1_mean(double omega, double p, double beta) const noexcept {
  return value(kM1Mean, omega, p, beta);
}
double PlantSurrogates::m1_amplitude(double omega, double p, double beta) const noexcept {
  return value(kM1Amplitude, omega, p, beta);
}
double PlantSurrogates::q_a(double omega, double p, double beta) const noexcept {
  return value(kQa, omega, p, beta);
}
PlantSurrogates::Eval PlantSurrogates::m1_mean_grad(double omega, double p,
                                                    double beta) const noexcept {
  return grad(kM1Mean, omega, p, beta);
}
PlantSurrogates::Eval PlantSurrogates::m1_amplitude_grad(double omega, double p,
                                                         double beta) const noexcept {
  return grad(kM1Amplitude, omega, p, beta);
}
PlantSurrogates::Eval PlantSurrogates::q_a_grad(double omega, double p,
                                                double beta) const noexcept {
  return grad(kQa, omega, p, beta);
}

double PlantSurrogates::m1_star(double omega, double p, double beta, double t,
                                int n_dc) const noexcept {
  // (8.16): 7 pi n t / 30 = 7 (2 pi n / 60) t = n_dc omega t.
  return m1_mean(omega, p, beta) + m1_amplitude(omega, p, beta) * std::sin(n_dc * omega * t);
}

bool PlantSurrogates::inside_box(double omega, double p, double beta) const noexcept {
  const double x[3] = {omega, p, beta};
  for (int k = 0; k < 3; ++k)
    if (!(x[k] >= lo_[k] && x[k] <= hi_[k])) return false;
  return true;
}

}  // namespace vdvp::engine

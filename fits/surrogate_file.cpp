#include "fits/surrogate_file.hpp"

#include <fstream>

#include "common/error.hpp"

namespace vdvp::fits {

namespace {

const nlohmann::json& need(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw InputError(where, std::string("missing key '") + key + "'");
  return j.at(key);
}

double number(const nlohmann::json& j, const char* key, const std::string& where) {
  const auto& v = need(j, key, where);
  if (!v.is_number()) throw InputError(where + "." + key, "expected a number");
  return v.get<double>();
}

std::string text(const nlohmann::json& j, const char* key, const std::string& where) {
  const auto& v = need(j, key, where);
  if (!v.is_string()) throw InputError(where + "." + key, "expected a string");
  return v.get<std::string>();
}

const nlohmann::json& array(const nlohmann::json& j, const char* key, const std::string& where) {
  const auto& v = need(j, key, where);
  if (!v.is_array()) throw InputError(where + "." + key, "expected an array");
  return v;
}

}  // namespace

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

nlohmann::json to_json(const PolynomialModel& m) {
  const auto& s = m.spec();
  nlohmann::json vars = nlohmann::json::array();
  for (int v = 0; v < m.num_variables(); ++v) {
    nlohmann::json jv = {{"name", s.variables[v].name},
                         {"unit", s.variables[v].unit},
                         {"max_order", s.variables[v].max_order},
                         {"centre", m.centre()[v]},
                         {"scale", m.scale()[v]}};
    if (static_cast<int>(m.box_min.size()) == m.num_variables()) {
      jv["train_min"] = m.box_min[v];
      jv["train_max"] = m.box_max[v];
    }
    vars.push_back(jv);
  }
  nlohmann::json nesting = nlohmann::json::array();
  if (s.nesting.empty())
    for (const auto& v : s.variables) nesting.push_back(v.name);
  else
    for (const auto& n : s.nesting) nesting.push_back(n);
  nlohmann::json total = nullptr;
  if (s.total_order)
    total = {{"variables", s.total_order->variables}, {"max_total", s.total_order->max_total}};
  const auto raw = m.unscaled_coefficients();
  nlohmann::json terms = nlohmann::json::array();
  for (int t = 0; t < m.num_terms(); ++t) {
    nlohmann::json jt = {{"label", m.term_label(t)},
                         {"exponents", m.terms()[t]},
                         {"coefficient", m.coefficients()[t]}};
    if (!raw.empty()) jt["coefficient_unscaled"] = raw[t];
    terms.push_back(jt);
  }
  return {{"equation", s.equation},
          {"symbol", s.symbol},
          {"response", {{"name", s.response}, {"unit", s.response_unit}}},
          {"variables", vars},
          {"nesting", nesting},
          {"total_order", total},
          {"weighting", s.relative_weights ? "relative" : "none"},
          {"terms", terms}};
}

PolynomialModel polynomial_from_json(const nlohmann::json& j, const std::string& name,
                                     const std::string& where) {
  PolynomialSpec s;
  s.name = name;
  if (j.contains("equation") && j["equation"].is_string()) s.equation = j["equation"];
  if (j.contains("symbol") && j["symbol"].is_string()) s.symbol = j["symbol"];
  const auto& resp = need(j, "response", where);
  s.response = text(resp, "name", where + ".response");
  s.response_unit = text(resp, "unit", where + ".response");
  std::vector<double> centre, scale, lo, hi;
  const auto& vars = array(j, "variables", where);
  for (size_t v = 0; v < vars.size(); ++v) {
    const std::string w = where + ".variables[" + std::to_string(v) + "]";
    PolyVariable pv;
    pv.name = text(vars[v], "name", w);
    pv.unit = text(vars[v], "unit", w);
    pv.max_order = static_cast<int>(number(vars[v], "max_order", w));
    s.variables.push_back(pv);
    centre.push_back(number(vars[v], "centre", w));
    scale.push_back(number(vars[v], "scale", w));
    if (vars[v].contains("train_min") && vars[v].contains("train_max")) {
      lo.push_back(number(vars[v], "train_min", w));
      hi.push_back(number(vars[v], "train_max", w));
    }
  }
  if (j.contains("nesting"))
    for (const auto& n : array(j, "nesting", where)) s.nesting.push_back(n.get<std::string>());
  if (j.contains("total_order") && !j["total_order"].is_null()) {
    const auto& t = j["total_order"];
    TotalOrderRule r;
    for (const auto& n : array(t, "variables", where + ".total_order"))
      r.variables.push_back(n.get<std::string>());
    r.max_total = static_cast<int>(number(t, "max_total", where + ".total_order"));
    s.total_order = r;
  }
  if (j.contains("weighting")) s.relative_weights = text(j, "weighting", where) == "relative";
  std::vector<std::vector<int>> terms;
  std::vector<double> coef;
  const auto& jt = array(j, "terms", where);
  for (size_t t = 0; t < jt.size(); ++t) {
    const std::string w = where + ".terms[" + std::to_string(t) + "]";
    std::vector<int> e;
    for (const auto& k : array(jt[t], "exponents", w)) {
      if (!k.is_number_integer()) throw InputError(w + ".exponents", "expected integers");
      e.push_back(k.get<int>());
    }
    terms.push_back(e);
    coef.push_back(number(jt[t], "coefficient", w));
  }
  PolynomialModel m(s, terms, centre, scale, coef, where);
  if (lo.size() == s.variables.size()) {
    m.box_min = lo;
    m.box_max = hi;
  }
  return m;
}

SurrogateModel surrogates_from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected a JSON object");
  const std::string format = text(j, "format", where);
  if (format != kSurrogateFormat)
    throw InputError(where + ": format",
                     "expected \"" + std::string(kSurrogateFormat) + "\", got \"" + format + "\"");
  const int version = static_cast<int>(number(j, "version", where));
  if (version != kSurrogateFormatVersion)
    throw InputError(where + ": version", "this build reads version " +
                                              std::to_string(kSurrogateFormatVersion) + ", got " +
                                              std::to_string(version));
  const auto& models = need(j, "models", where);
  if (!models.is_object() || models.empty())
    throw InputError(where + ": models", "expected a non-empty object");
  SurrogateModel out;
  out.source_ = where;
  out.file_ = j;
  for (const auto& [name, mj] : models.items())
    out.add(polynomial_from_json(mj, name, where + ": models." + name));
  return out;
}

SurrogateModel load_surrogates(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "cannot open surrogate coefficient file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, std::string("not valid JSON: ") + e.what());
  }
  return surrogates_from_json(j, path);
}

}  // namespace vdvp::fits

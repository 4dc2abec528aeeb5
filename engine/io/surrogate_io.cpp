#include "engine/io/surrogate_io.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/error.hpp"
#include "common/json.hpp"

namespace vdvp::engine {

namespace {

// A required integer in [lo, hi] (JsonReader::integer has only the optional form).
int integer(const JsonReader& r, const char* key, int lo, int hi) {
  if (!r.has(key)) r.number(key);  // throws "missing required key"
  return r.integer(key, lo, hi, 0);
}

std::vector<std::string> strings(const JsonReader& r, const char* key) {
  const auto& v = r.raw().at(key);
  if (!v.is_array()) throw InputError(r.path(key), "expected an array of strings");
  std::vector<std::string> out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_string())
      throw InputError(r.path(key) + "[" + std::to_string(i) + "]", "expected a string");
    out.push_back(v[i].get<std::string>());
  }
  return out;
}

}  // namespace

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
  const JsonReader r(j, where);
  // The fit's extras (rank, condition, metrics, warnings) are read by people, not here.
  r.only({"equation", "symbol", "response", "variables", "nesting", "total_order", "weighting",
          "terms", "rank", "condition", "metrics", "warnings"});
  PolynomialSpec s;
  s.name = name;
  s.equation = r.string("equation", "");
  s.symbol = r.string("symbol", s.symbol);
  const JsonReader resp = r.object("response");
  resp.only({"name", "unit"});
  s.response = resp.string("name");
  s.response_unit = resp.string("unit");
  std::vector<double> centre, scale, lo, hi;
  for (const JsonReader& v : r.objects("variables")) {
    v.only({"name", "unit", "max_order", "centre", "scale", "train_min", "train_max"});
    PolyVariable pv;
    pv.name = v.string("name");
    pv.unit = v.string("unit");
    pv.max_order = integer(v, "max_order", 0, PolynomialSpec::kMaxOrder);
    s.variables.push_back(pv);
    centre.push_back(v.number("centre"));
    scale.push_back(v.number("scale"));
    if (v.has("train_min") || v.has("train_max")) {
      lo.push_back(v.number("train_min"));
      hi.push_back(v.number("train_max"));
    }
  }
  if (r.has("nesting")) s.nesting = strings(r, "nesting");
  if (r.has("total_order") && !j.at("total_order").is_null()) {
    const JsonReader t = r.object("total_order");
    t.only({"variables", "max_total"});
    TotalOrderRule rule;
    rule.variables = strings(t, "variables");
    rule.max_total = integer(t, "max_total", 0, 1000);
    s.total_order = rule;
  }
  const std::string weighting = r.string("weighting", "none");
  if (weighting != "none" && weighting != "relative")
    throw InputError(r.path("weighting"),
                     "expected \"none\" or \"relative\", got \"" + weighting + "\"");
  s.relative_weights = weighting == "relative";
  std::vector<std::vector<int>> terms;
  std::vector<double> coef;
  for (const JsonReader& t : r.objects("terms")) {
    t.only({"label", "exponents", "coefficient", "coefficient_unscaled"});
    const auto& ej = t.raw().contains("exponents") ? t.raw().at("exponents") : nlohmann::json();
    if (!ej.is_array()) throw InputError(t.path("exponents"), "expected an array of integers");
    std::vector<int> e;
    for (const auto& k : ej) {
      if (!k.is_number_integer()) throw InputError(t.path("exponents"), "expected integers");
      e.push_back(k.get<int>());
    }
    terms.push_back(e);
    coef.push_back(t.number("coefficient"));
  }
  PolynomialModel m(s, terms, centre, scale, coef, where);
  if (!lo.empty()) {
    if (lo.size() != s.variables.size())
      throw InputError(r.path("variables"),
                       "train_min/train_max given for some variables but not all");
    m.box_min = lo;
    m.box_max = hi;
  }
  return m;
}

SurrogateFile surrogates_from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected a JSON object");
  const JsonReader r(j, where);
  const std::string format = r.string("format");
  if (format != kSurrogateFormat)
    throw InputError(where + ": format",
                     "expected \"" + std::string(kSurrogateFormat) + "\", got \"" + format + "\"");
  const int version = integer(r, "version", 0, 1 << 30);
  if (version != kSurrogateFormatVersion)
    throw InputError(where + ": version", "this build reads version " +
                                              std::to_string(kSurrogateFormatVersion) + ", got " +
                                              std::to_string(version));
  r.only({"format", "version", "description", "created_by", "database", "train_study",
          "validate_study", "train_case_ids", "validate_case_ids", "models"});
  if (!r.has("models")) r.object("models");  // throws "missing required key"
  const auto& models = j.at("models");
  if (!models.is_object() || models.empty())
    throw InputError(where + ": models", "expected a non-empty object");
  SurrogateFile out;
  out.set_source(where);
  out.file_ = j;
  for (const auto& [name, mj] : models.items())
    out.add(polynomial_from_json(mj, name, where + ": models." + name));
  return out;
}

std::vector<PolynomialSpec> load_surrogate_specs(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path,
                     std::string("cannot open surrogate spec file (") + std::strerror(errno) + ")");
  std::ostringstream text;
  text << in.rdbuf();
  return surrogate_specs_from_text(text.str(), path);
}

SurrogateFile load_surrogates(const std::string& path) {
  return surrogates_from_json(read_json_file(path, "surrogate coefficient file"), path);
}

}  // namespace vdvp::engine

#pragma once
// The surrogate coefficient file (format "vdvp-surrogates", documented in fits/README.md): one
// polynomial per response with its variables, units, centre/scale, term exponents and
// coefficients. The simplified plant loads it once and evaluates the polynomials in its ODE
// right-hand side.
#include <map>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "fits/polynomial.hpp"

namespace vdvp::fits {

inline constexpr const char* kSurrogateFormat = "vdvp-surrogates";
inline constexpr int kSurrogateFormatVersion = 1;

class SurrogateModel;
// Parses a whole coefficient file (format, version, models); `where` names it in messages.
SurrogateModel surrogates_from_json(const nlohmann::json& j, const std::string& where);

class SurrogateModel {
 public:
  bool has(const std::string& name) const { return models_.count(name) > 0; }
  // Throws InputError naming the file and the models it has when `name` is absent.
  const PolynomialModel& model(const std::string& name) const;
  std::vector<std::string> names() const;
  // Model `name` at x (its variables' order and units; for the built-in surrogates
  // speed_rpm, p_out_bar, beta_deg). Looks the name up: hold model(name) in hot loops.
  double evaluate(const std::string& name, std::span<const double> x) const;
  const std::string& source() const { return source_; }
  const nlohmann::json& file() const { return file_; }  // as loaded (provenance, metrics)

  void add(const PolynomialModel& m) { models_[m.spec().name] = m; }

 private:
  friend SurrogateModel surrogates_from_json(const nlohmann::json& j, const std::string& where);
  std::map<std::string, PolynomialModel> models_;
  std::string source_;
  nlohmann::json file_;
};

// The file's "models" entry for one polynomial (metrics and case ids are added by the fit).
nlohmann::json to_json(const PolynomialModel& m);
// Parses one "models" entry; `where` is "file: models.m1_mean" for messages.
PolynomialModel polynomial_from_json(const nlohmann::json& j, const std::string& name,
                                     const std::string& where);

// Throws InputError naming the file (and JSON position or key) when unreadable or malformed.
SurrogateModel load_surrogates(const std::string& path);

}  // namespace vdvp::fits

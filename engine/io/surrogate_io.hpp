#pragma once
// The surrogate coefficient file (format "vdvp-surrogates", documented in fits/README.md): one
// polynomial per response with its variables, units, centre/scale, term exponents and
// coefficients. fits/ writes it (fits/surrogate.hpp surrogate_file_json); this reads it into
// engine::SurrogateModel for the simplified plant, which evaluates the polynomials in its ODE
// right-hand side (engine/surrogate.hpp PlantSurrogates).
#include <nlohmann/json.hpp>
#include <string>

#include "engine/surrogate.hpp"

namespace vdvp::engine {

inline constexpr const char* kSurrogateFormat = "vdvp-surrogates";
inline constexpr int kSurrogateFormatVersion = 1;

// The models of a file and the file as loaded (provenance, metrics, case ids).
class SurrogateFile : public SurrogateModel {
 public:
  const nlohmann::json& file() const { return file_; }

 private:
  friend SurrogateFile surrogates_from_json(const nlohmann::json& j, const std::string& where);
  nlohmann::json file_;
};

// Parses a whole coefficient file (format, version, models); `where` names it in messages.
// Unknown keys are refused (a misspelt key is never ignored).
SurrogateFile surrogates_from_json(const nlohmann::json& j, const std::string& where);
// Throws InputError naming the file (and JSON position or key) when unreadable or malformed.
SurrogateFile load_surrogates(const std::string& path);

// A spec file of `vdvp fit surrogate --spec` (format: engine/surrogate.hpp
// surrogate_specs_from_text; the shipped studies/doe/surrogate-spec.json holds 8.17-8.19).
// Throws InputError naming the file (line:col, spec index, key) when unreadable or malformed.
std::vector<PolynomialSpec> load_surrogate_specs(const std::string& path);

// The file's "models" entry for one polynomial (metrics and case ids are added by the fit).
nlohmann::json to_json(const PolynomialModel& m);
// Parses one "models" entry; `where` is "file: models.m1_mean" for messages.
PolynomialModel polynomial_from_json(const nlohmann::json& j, const std::string& name,
                                     const std::string& where);

}  // namespace vdvp::engine

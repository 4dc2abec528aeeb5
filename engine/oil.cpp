#include "engine/oil.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <nlohmann/json.hpp>

#include "common/error.hpp"

namespace vdvp::engine {
namespace {

// Maha HLP32 coefficients (mitgandhi/PRJ_FSTI, oil.cpp, HLP32_oil).
constexpr double kRhoS = 1047.03;        // kg/m^3
constexpr double kAlphaS = 5.761668e-4;  // 1/K
constexpr double kA1 = 0.0732965;        // Tait constant (-)
constexpr double kA2 = 1965.02;          // bar
constexpr double kA3 = -2.96813;         // bar/K
constexpr double kMu0 = 1.702e-2;        // Pa*s
constexpr double kB = 5.428;             // (-)
constexpr double kC = 94.72;             // degC
constexpr double kAp0 = 2.278e-8;        // 1/Pa
constexpr double kAp1 = -1.477e-10;      // 1/(Pa degC)
constexpr double kAp2 = 5.127e-13;       // 1/(Pa degC^2)
// The published code caps the viscosity exponent at 4 (mu <= 0.93 Pa*s); inside the stated
// range this only bites below about 15 degC near 1000 bar.
constexpr double kMaxViscosityExponent = 4.0;
constexpr double kPaPerBar = 1e5;

struct Tait {
  double rho_T;  // density at zero pressure, kg/m^3
  double B;      // a2 + a3*T_K, bar
  double x;      // ln((B + p_bar)/B)
};

inline Tait tait(double p_abs_Pa, double T_C) {
  const double T_K = T_C + 273.15;
  const double B = kA2 + kA3 * T_K;
  return {kRhoS * (1.0 - kAlphaS * T_K), B, std::log1p(p_abs_Pa / (kPaPerBar * B))};
}

double require_positive(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw InputError(where, std::string("missing key '") + key + "'");
  const auto& v = j.at(key);
  if (!v.is_number()) throw InputError(where, std::string("'") + key + "' must be a number");
  const double x = v.get<double>();
  if (!std::isfinite(x) || x <= 0.0)
    throw InputError(where, std::string("'") + key + "' must be > 0");
  return x;
}

void reject_unknown_keys(const nlohmann::json& j, std::initializer_list<const char*> known,
                         const std::string& where) {
  for (const auto& [key, value] : j.items()) {
    if (std::none_of(known.begin(), known.end(), [&](const char* k) { return key == k; }))
      throw InputError(where, "unknown key '" + key + "' in oil");
  }
}

}  // namespace

// Tait form: rho = rho_T / (1 - a1*ln((B + p)/B)), p in bar absolute.
double Hlp32Oil::density(double p_abs_Pa, double T_C) const {
  const Tait t = tait(p_abs_Pa, T_C);
  return t.rho_T / (1.0 - kA1 * t.x);
}

// K = rho/(drho/dp) = (rho_T/rho)*(B + p)/a1 = (1 - a1*x)*(B + p)/a1: the tangent modulus.
double Hlp32Oil::bulk_modulus(double p_abs_Pa, double T_C) const {
  const Tait t = tait(p_abs_Pa, T_C);
  return kPaPerBar * (1.0 - kA1 * t.x) * (t.B + p_abs_Pa / kPaPerBar) / kA1;
}

// d/dp of (1 - a1*x)*(B + p)/a1 with dx/dp = 1/(B + p): 1/a1 - x - 1 (dimensionless).
double Hlp32Oil::bulk_modulus_dp(double p_abs_Pa, double T_C) const {
  const Tait t = tait(p_abs_Pa, T_C);
  return 1.0 / kA1 - t.x - 1.0;
}

// mu = mu0*exp(B*(50 - T)/(C + T) + alpha(T)*p), T in degC, p in Pa.
double Hlp32Oil::viscosity(double p_abs_Pa, double T_C) const {
  const double alpha = kAp0 + kAp1 * T_C + kAp2 * T_C * T_C;
  const double e = kB * (50.0 - T_C) / (kC + T_C) + alpha * p_abs_Pa;
  return kMu0 * std::exp(std::min(e, kMaxViscosityExponent));
}

void Hlp32Oil::check_range(double p_abs_Pa, double T_C, const std::string& where) const {
  if (!(p_abs_Pa >= kPMinPa && p_abs_Pa <= kPMaxPa))
    throw InputError(where, "pressure " + std::to_string(p_abs_Pa / kPaPerBar) +
                                " bar (absolute) is outside the hlp32 oil range 0.9..1000 bar");
  if (!(T_C >= kTMinC && T_C <= kTMaxC))
    throw InputError(where, "temperature " + std::to_string(T_C) +
                                " degC is outside the hlp32 oil range 0..130 degC");
}

ConstantOil::ConstantOil(double density_kg_m3, double bulk_modulus_Pa, double viscosity_Pa_s)
    : rho_(density_kg_m3), k_(bulk_modulus_Pa), mu_(viscosity_Pa_s) {
  assert(rho_ > 0.0 && k_ > 0.0 && mu_ > 0.0);
}

void ConstantOil::check_range(double p_abs_Pa, double T_C, const std::string& where) const {
  if (!(std::isfinite(p_abs_Pa) && p_abs_Pa > 0.0))
    throw InputError(where, "absolute pressure must be finite and > 0");
  if (!std::isfinite(T_C)) throw InputError(where, "temperature must be finite");
}

std::shared_ptr<const OilModel> make_oil(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "oil must be an object");
  if (!j.contains("model")) throw InputError(where, "missing key 'model' in oil");
  if (!j.at("model").is_string()) throw InputError(where, "oil 'model' must be a string");
  const std::string model = j.at("model").get<std::string>();
  if (model == "hlp32") {
    reject_unknown_keys(j, {"model"}, where);
    return std::make_shared<const Hlp32Oil>();
  }
  if (model == "constant") {
    reject_unknown_keys(j, {"model", "density_kg_m3", "bulk_modulus_bar", "viscosity_cP"}, where);
    const double rho = require_positive(j, "density_kg_m3", where);
    const double K = require_positive(j, "bulk_modulus_bar", where) * kPaPerBar;
    const double mu = require_positive(j, "viscosity_cP", where) * 1e-3;
    return std::make_shared<const ConstantOil>(rho, K, mu);
  }
  throw InputError(where,
                   "unknown oil 'model' \"" + model + "\" (expected \"hlp32\" or \"constant\")");
}

nlohmann::json to_json(const OilModel& oil) {
  if (oil.name() != "constant") return {{"model", oil.name()}};
  // Constant properties do not depend on (p, T); any state reads them back.
  return {{"model", "constant"},
          {"density_kg_m3", oil.density(1e5, 20.0)},
          {"bulk_modulus_bar", oil.bulk_modulus(1e5, 20.0) / kPaPerBar},
          {"viscosity_cP", oil.viscosity(1e5, 20.0) * 1e3}};
}

}  // namespace vdvp::engine

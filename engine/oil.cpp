#include "engine/oil.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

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

// bulk_modulus() is the tangent modulus of density(), so int dp / K = ln rho.
double Hlp32Oil::log_density(double p_abs_Pa, double T_C) const {
  return std::log(density(p_abs_Pa, T_C));
}

OilModel::State OilModel::state(double p_abs_Pa, double T_C) const {
  return {bulk_modulus(p_abs_Pa, T_C), bulk_modulus_dp(p_abs_Pa, T_C),
          std::exp(log_density(p_abs_Pa, T_C))};
}

std::optional<TaitIsotherm> Hlp32Oil::tait_isotherm(double T_C) const {
  const double T_K = T_C + 273.15, B = kPaPerBar * (kA2 + kA3 * T_K);
  return TaitIsotherm{kRhoS * (1.0 - kAlphaS * T_K), B, 1.0 / B, kA1, 1.0 / kA1};
}

// The three functions above from one Tait evaluation; exp(log_density) is the density itself.
OilModel::State Hlp32Oil::state(double p_abs_Pa, double T_C) const {
  const TaitIsotherm::Point t = tait_isotherm(T_C)->at(p_abs_Pa);
  return {t.K, t.K_dp, t.rho};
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

}  // namespace vdvp::engine

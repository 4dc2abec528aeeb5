#pragma once
// Pure-oil property models and the entrained-air mixture of Sec. 3.7 (Eq. 3.21, 3.22).
// Every model is const and cheap: it is evaluated in the ODE right-hand side for each volume.
#include <cmath>
#include <memory>
#include <optional>
#include <string>

namespace vdvp::engine {

// The Tait form rho = rho_T / (1 - a1 ln(1 + p / B)) at one temperature (p absolute, Pa): K,
// dK/dp and rho from one logarithm, inlined into the chamber right-hand side.
struct TaitIsotherm {
  double rho_T = 0, B = 0, inv_B = 0, a1 = 0, inv_a1 = 0;
  struct Point {
    double K, K_dp, rho;
  };
  Point at(double p_abs_Pa) const {
    const double x = std::log1p(p_abs_Pa * inv_B), c = 1.0 - a1 * x;
    return {c * (B + p_abs_Pa) * inv_a1, inv_a1 - x - 1.0, rho_T / c};
  }
};

// A pure (air-free) oil. Pressures are absolute, in Pa; temperatures in degC.
// Evaluation never throws and extrapolates smoothly outside the validity range (so that
// derivatives stay consistent while an integrator probes a state); check_range() is where the
// range is enforced, at the boundary (operating point).
class OilModel {
 public:
  virtual ~OilModel() = default;
  virtual std::string name() const = 0;
  virtual double density(double p_abs_Pa, double T_C) const = 0;  // kg/m^3
  // Isothermal TANGENT bulk modulus K = rho * dp/drho (not the secant modulus), Pa.
  virtual double bulk_modulus(double p_abs_Pa, double T_C) const = 0;
  virtual double bulk_modulus_dp(double p_abs_Pa, double T_C) const = 0;  // dK/dp (-), analytic
  virtual double viscosity(double p_abs_Pa, double T_C) const = 0;        // Pa*s, dynamic
  // int dp / K from a model-fixed reference: ln(rho / rho_ref) of the density whose tangent
  // modulus is bulk_modulus(). The mass-conserving orifice form weighs flows with it.
  virtual double log_density(double p_abs_Pa, double T_C) const = 0;
  // K, dK/dp and exp(log_density) at one point: the chamber right-hand side needs all three for
  // every volume, and a model can share their work (one Tait logarithm for HLP32).
  struct State {
    double K, K_dp, rho_hat;
  };
  virtual State state(double p_abs_Pa, double T_C) const;
  // The model as a Tait isotherm at T_C, when it is one (state() is then exactly its at()).
  virtual std::optional<TaitIsotherm> tait_isotherm(double) const { return std::nullopt; }
  // Throws InputError(where, ...) when (p, T) lies outside the model's stated validity range.
  virtual void check_range(double p_abs_Pa, double T_C, const std::string& where) const = 0;
};

// HLP32 (ISO VG 32 mineral oil) correlation of the Maha Fluid Power Research Center, as
// published in the public repository mitgandhi/PRJ_FSTI (oil.cpp, class HLP32_oil). Stated range
// 0.9..1000 bar, 0..130 degC. The pressure is ABSOLUTE: the published code clamps p to
// [0.9e5, 1000e5] Pa, a lower bound that only makes sense for an absolute pressure (a gauge
// range would start at 0 or below). At 40 degC, 1 bar: 858.2 kg/m^3, 29.7 cSt, 1.414 GPa.
class Hlp32Oil final : public OilModel {
 public:
  static constexpr double kPMinPa = 0.9e5;
  static constexpr double kPMaxPa = 1000e5;
  static constexpr double kTMinC = 0.0;
  static constexpr double kTMaxC = 130.0;

  std::string name() const override { return "hlp32"; }
  double density(double p_abs_Pa, double T_C) const override;
  double bulk_modulus(double p_abs_Pa, double T_C) const override;
  double bulk_modulus_dp(double p_abs_Pa, double T_C) const override;
  double viscosity(double p_abs_Pa, double T_C) const override;
  double log_density(double p_abs_Pa, double T_C) const override;
  State state(double p_abs_Pa, double T_C) const override;
  std::optional<TaitIsotherm> tait_isotherm(double T_C) const override;
  void check_range(double p_abs_Pa, double T_C, const std::string& where) const override;
};

// Constant properties given by the user (an ATF, or tests). dK/dp = 0. No range of its own:
// check_range() only rejects non-finite or non-positive absolute pressure.
class ConstantOil final : public OilModel {
 public:
  ConstantOil(double density_kg_m3, double bulk_modulus_Pa, double viscosity_Pa_s);
  std::string name() const override { return "constant"; }
  double density(double, double) const override { return rho_; }
  double bulk_modulus(double, double) const override { return k_; }
  double bulk_modulus_dp(double, double) const override { return 0.0; }
  double viscosity(double, double) const override { return mu_; }
  // The constant density stays what the orifices use; a constant K compresses as exp(p / K).
  double log_density(double p_abs_Pa, double) const override { return p_abs_Pa / k_; }
  void check_range(double p_abs_Pa, double T_C, const std::string& where) const override;

 private:
  double rho_, k_, mu_;
};

// Density of dry air at STP (273.15 K, 101.325 kPa): p*M/(R*T) with M = 28.9647 g/mol,
// R = 8.314462 J/(mol K) -> 1.2922 kg/m^3. Eq. 3.22 assumes air at STP.
inline constexpr double kAirDensitySTP = 1.2922;

// Eq. 3.21: K_mix = K_oil*p / (p + r_air*K_oil), p ABSOLUTE (isothermal air, K_air = p).
// r_air is the entrained air volume fraction 0..1 (air_fraction). Needs p_abs_Pa > 0; the
// caller keeps chamber pressures above its floor.
inline double mixture_bulk_modulus(double K_oil, double p_abs_Pa, double r_air) {
  return K_oil * p_abs_Pa / (p_abs_Pa + r_air * K_oil);
}
// d/dp of Eq. 3.21 with K_oil = K_oil(p): (K' p^2 + r K^2) / (p + r K)^2.
inline double mixture_bulk_modulus_dp(double K_oil, double dK_oil_dp, double p_abs_Pa,
                                      double r_air) {
  const double den = p_abs_Pa + r_air * K_oil;
  return (dK_oil_dp * p_abs_Pa * p_abs_Pa + r_air * K_oil * K_oil) / (den * den);
}
// Eq. 3.22 (V_DC cancels): rho_mix = (1 - r_air)*rho_oil + r_air*rho_air(STP).
inline double mixture_density(double rho_oil, double r_air) {
  return (1.0 - r_air) * rho_oil + r_air * kAirDensitySTP;
}

}  // namespace vdvp::engine

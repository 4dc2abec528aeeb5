#pragma once
// Scenarios for robust valve sizing (issue 10 item 4): the oil temperature, the entrained air,
// the bias spring's rate spread (Table 4) and unit-to-unit tolerances of the control chamber,
// applied to a control system and its duty cycle.
//
// What a scenario changes in the simplified plant (8.13-8.16) and the valve:
//   temperature_C   the cycle header's oil temperature, hence through the pump's oil model the
//                   density (valve metering 8.10-8.11, rho of the duty runner), the oil bulk
//                   modulus inside K_mix (3.21: chamber 8.13 and line volume) and the viscosity
//                   (only the grooved pivot's Q_SE,D of 6.14-6.16 reads it).
//   air_fraction    the cycle header's r_air: K_mix (3.21) of the control chamber and the line,
//                   and the mixture density (3.22) of the plant's fluid.
//   spring_rate_factor  the rate k of (6.7) (or the linear rate) scaled: the spring moment and
//                   its slope, i.e. the holding pressure and the stator's stiffness (8.21).
//   tau_rc_factor   tau_RC and dV_D/dbeta together (equal by virtual work, pump.hpp): the
//                   control moment per pressure and the chamber's displacement flow.
//   v_d0_factor     V_D0 of (6.9) (chamber plus line volume): the chamber's compliance.
// What it cannot change: the surrogates M_1M, M_1A, Q_A* (8.17-8.19) were fitted from the full
// model at the DOE's one temperature and air fraction (50 degC, 3 %, control-notes Sec. 3); their
// interface is (n, p_A, beta) only, so a scenario leaves them as they are (a test checks the
// coefficients are untouched). The full model says what that leaves out (2000 rpm, 10 bar,
// beta 3.5 deg; studies/control/README.md, Scenarios): 0..130 degC moves Q_A and M_1M by under
// 0.2 % (its chamber flows are turbulent orifices), but 9 % air instead of 3 % costs 20 % of Q_A
// and raises |M_1M| by 43 %. An aerated corner is therefore only partly seen by the simplified
// plant (through K_mix); the full-model verification is where it counts.
//
// Temperature range: the engine's HLP32 model is stated for 0..130 degC (engine/oil.hpp). The
// issue's envelope is -40..150 degC (Sec. 2, L259), so ExtendedOil below carries it there.
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "control/duty_cycle.hpp"
#include "control/duty_system.hpp"
#include "engine/oil.hpp"

namespace vdvp::control {

// --- viscosity beyond the base oil's range ------------------------------------------------

// ASTM D341 (Walther): log10 log10(nu + 0.7) = A - B log10(T_K), nu in cSt (mm^2/s), through two
// anchor points. Valid for nu >= 2 cSt (the standard's simple form).
struct WaltherLine {
  double A = 0, B = 0;
  static WaltherLine through(double T1_C, double nu1_cSt, double T2_C, double nu2_cSt);
  double nu_cSt(double T_C) const;
  // The typical ATF of the dissertation's [6] (L1382): 180 cP at about 3 degC and 5 cP at about
  // 107 degC, with the densities of the engine's HLP32 at those temperatures (881 and 818 kg/m^3;
  // an ATF's are within a few % of that) -> 204 cSt and 6.1 cSt. B = 3.19; -40 degC 9300 cSt.
  static WaltherLine typical_atf();
};

// The engine's oil (HLP32, engine/oil.hpp) carried from its stated 0..130 degC to the issue's
// -40..150 degC. Inside 0..130 degC every property is the base model's (bit-identical). Outside:
//   viscosity  the Walther line (ASTM D341) with the typical ATF's slope B (WaltherLine::
//              typical_atf: the transmission fluid's temperature sensitivity) through the base
//              oil's kinematic viscosity at the nearer range end, so it is continuous there; the
//              base model's pressure factor at that end is kept. At -40 degC, 1 bar: 15700 cSt
//              (14.3 Pa s; the ATF line itself gives 9300 cSt); 150 degC: 2.4 cSt.
//   density, bulk modulus  the base model's Tait form evaluated beyond its range (linear in
//              T_K, smooth; -40 degC: 906 kg/m^3, 1.74 GPa; 150 degC: 792 kg/m^3, 0.97 GPa).
// Pressures keep the base range (0.9..1000 bar abs).
class ExtendedOil final : public engine::OilModel {
 public:
  static constexpr double kTMinC = -40.0;
  static constexpr double kTMaxC = 150.0;
  explicit ExtendedOil(std::shared_ptr<const engine::Hlp32Oil> base);
  std::string name() const override { return "hlp32+walther"; }
  double density(double p, double T) const override { return base_->density(p, T); }
  double bulk_modulus(double p, double T) const override { return base_->bulk_modulus(p, T); }
  double bulk_modulus_dp(double p, double T) const override { return base_->bulk_modulus_dp(p, T); }
  double log_density(double p, double T) const override { return base_->log_density(p, T); }
  State state(double p, double T) const override { return base_->state(p, T); }
  std::optional<engine::TaitIsotherm> tait_isotherm(double T) const override {
    return base_->tait_isotherm(T);
  }
  double viscosity(double p_abs_Pa, double T_C) const override;
  void check_range(double p_abs_Pa, double T_C, const std::string& where) const override;
  const WaltherLine& cold() const { return cold_; }
  const WaltherLine& hot() const { return hot_; }

 private:
  std::shared_ptr<const engine::Hlp32Oil> base_;
  WaltherLine cold_, hot_;  // through the base at 0 and at 130 degC, the ATF's slope
};

// --- scenarios ----------------------------------------------------------------------------

struct Scenario {
  std::string name;                 // "nominal", "cold", "air9", "spring-17", ...
  double temperature_C = NAN;       // NaN: the cycle's
  double air_fraction = NAN;        // NaN: the cycle's
  double spring_rate_factor = 1.0;  // Table 4 spread, e.g. 0.83..1.17
  double tau_rc_factor = 1.0, v_d0_factor = 1.0;
};

// The ranges apply_scenario accepts (closed). Temperature: ExtendedOil's. Air: 3.21 treats air
// as dispersed bubbles; the envelope is 3-9 %, 20 % is far beyond any measured aeration.
// Spring: Table 4's +-17 % with room for a stiffer-than-tolerance part. Chamber: +-50 % and
// 0.5..2 x V_D0 (V_D at beta_max must stay > 0, checked per pump).
struct ScenarioLimits {
  double t_lo = ExtendedOil::kTMinC, t_hi = ExtendedOil::kTMaxC;
  double air_lo = 0.0, air_hi = 0.20;
  double spring_lo = 0.5, spring_hi = 1.5;
  double tau_lo = 0.5, tau_hi = 1.5;
  double vd0_lo = 0.5, vd0_hi = 2.0;
};
// InputError(where + ": <key>", ...) naming the key (temperature_C, air_fraction,
// spring_rate_factor, tau_rc_factor, v_d0_factor) and its range for a value outside it.
void check_scenario(const Scenario& s, const std::string& where);

// The system (and cycle) as that scenario would run it; InputError outside the model's range.
// The pump is copied (the input is never modified); its oil becomes ExtendedOil when a
// temperature is given and the oil is the engine's HLP32 (another oil keeps its own range).
// Temperature and air live in the cycle's header (the plant reads them there): giving either
// without a cycle is an InputError naming the key.
DutySystem apply_scenario(const DutySystem&, const Scenario&, DutyCycle* cycle /*may be null*/);

// --- grids and Monte Carlo ----------------------------------------------------------------

// Values per axis; the grid is their Cartesian product (empty axis: the nominal value only, NaN
// for temperature and air = the cycle's).
struct ScenarioAxes {
  std::vector<double> temperature_C, air_fraction, spring_rate_factor, tau_rc_factor, v_d0_factor;
};
// The product in a fixed order (temperature outermost, v_d0 innermost), each named by its values
// ("T-40_air0.09_k0.83_tau1.05_vd0.9"; an axis with a single nominal value is left out of the
// name, "nominal" when all are).
std::vector<Scenario> scenario_grid(const ScenarioAxes& axes);
// The worst-case corners: temperature {-40, 150} degC x air {3, 9} % x spring
// {0.83, 1.17} x tau_RC {0.95, 1.05} x V_D0 {0.9, 1.1} (32 scenarios).
ScenarioAxes worst_case_axes();

// Monte Carlo distributions (documented choices, overridable from the study file):
//   temperature, air, tau_RC, V_D0: uniform over [lo, hi] (a vehicle sees the whole envelope;
//     nothing in the text weights it; the chamber tolerances are not given in the text, +-5 %
//     on tau_RC and +-10 % on V_D0 -- it includes the line -- are assumptions).
//   spring: normal, mean 1, sigma = spread / 3, truncated at 1 +- spread: Table 4's +-17 % is a
//     worst-case stack of the wire and coil diameter tolerances, which a production population
//     reaches rarely; taking the stack's extremes as 3 sigma is the usual statistical
//     tolerancing reading, and truncation keeps every sample within the stack.
struct MonteCarloRanges {
  double t_lo = -40, t_hi = 150;
  double air_lo = 0.03, air_hi = 0.09;
  double spring_spread = 0.17;  // Table 4
  double tau_lo = 0.95, tau_hi = 1.05;
  double vd0_lo = 0.9, vd0_hi = 1.1;
};
struct ScenarioSet {
  std::vector<Scenario> grid;
  int monte_carlo_samples = 0;
  std::uint64_t seed = 1;
  MonteCarloRanges ranges;
};
// Sample k is drawn from its own stream, Rng(splitmix64 of seed + k), so the samples do not
// depend on how many are drawn or by how many threads. Named "mc-0000", "mc-0001", ...
std::vector<Scenario> monte_carlo_scenarios(const ScenarioSet&);
Scenario monte_carlo_scenario(const MonteCarloRanges& r, std::uint64_t seed, int k);

}  // namespace vdvp::control

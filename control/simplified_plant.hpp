#pragma once
// The simplified plant of Sec. 8.2.2 (8.13-8.16) as components of a composed system: the pump's
// surrogates M_1M, M_1A, Q_A* (8.17-8.19) instead of the displacement chambers, the stator
// equation of motion, the control chamber and the delivery line with its load.
//
// What it is made of (component names start with the prefix, default "plant"):
//   <prefix>_shaft       phi' = omega: the shaft angle, so M_1^* = M_1M + M_1A sin(7 phi) keeps
//                        its phase when the speed varies (control-notes erratum 5: 8.16 prints
//                        sin(7 pi n t / 30), right only at constant n). Absent in mean-only mode.
//   <prefix>_surrogates  engine::SurrogateMaps (8.16-8.19), already in the engine's sign of M_1.
//   <prefix>_stator      engine::Stator: (6.1) with inertia, damping, spring (6.7) and end stops
//                        (6.2), p_SC = 0 (as 8.2 takes it) and no vane/oil inertia coupling. 8.14
//                        is (6.1) with -M_1^* printed; the engine's sign (+M_1) holds here, the
//                        sign change lives at the surrogate boundary (engine/surrogate_maps.hpp).
//   <prefix>_chamber     the control chamber (8.13 = 6.8-6.9): state p_D [Pa abs],
//                        p_D' = K_mix(p_D) / V_D(beta) (Q_D - Q_SE,D - dV_D/dbeta beta'), K_mix by
//                        (3.21) at the absolute pressure. Solid pivot (Q_SE,D = 0, 8.13 as
//                        printed) or grooved (Q_SE,D of 6.14 towards the spring chamber at p_SC =
//                        0).
//   <prefix>_line        the delivery pressure p_A: 8.15 p_A = P_load(Q_A*(n, p_A, beta)) is
//                        implicit in p_A (erratum 6). Without a line volume it is solved at every
//                        evaluation (safeguarded Newton, solve_delivery_pressure below); with one,
//                        p_A is a state: V_line / K_mix(p_A) p_A' = Q_A* - Q_load(p_A).
//   <prefix>_zero        constant zeros (p_SC, the stator's M_vo and added inertia, and the shaft
//                        angle in mean-only mode).
#include <memory>
#include <string>

#include "control/plant.hpp"
#include "engine/pump.hpp"
#include "engine/surrogate.hpp"
#include "engine/system.hpp"

namespace vdvp::control {

// The load the delivery line feeds, always of the form p = a Q|Q| + b Q (gauge) or a flow sink.
enum class PlantLoad {
  kResistance,    // 8.15 as printed: p_A = R_Line Q_A* (a = 0, b = R_Line)
  kImpedance823,  // the test rig of 8.23: p [bar] = 0.01 Q^2 + 0.11 Q, Q in L/min
  kCycle,         // the duty cycle's a, b (inputs load_a, load_b); where its q_demand > 0, the
                  // load takes that flow whatever the pressure (needs the line volume)
};
enum class PivotLeakage { kSolid, kGrooved };
enum class M1Mode { kRipple, kMeanOnly };  // mean only: M_1^* = M_1M (no 7/rev ripple)
// How the ripple of M_1^* (8.16) enters, with m1 = kRipple:
//   kStepped   M_1M + M_1A sin(7 phi) drives the stator and the integrator resolves the 7/rev
//              motion step by step (350-640 Hz over the shipped cycle: ~30 steps per period).
//   kHarmonic  the stator is driven by M_1M; the 7/rev forced response of the stator, control
//              chamber and line is superposed analytically (harmonic balance of the plant
//              linearised at its current mean state, RippleResponse below). Valid because
//              7 omega lies far above the closed-loop bandwidth (a few Hz) and the valve's
//              (20-60 Hz): the valve and controller see the mean p_A, and the ripple does not
//              feed back through them. Stops: the linearisation takes the stop stiffness of the
//              mean's zone, so on a stop the ripple is that of the stator pressed on its stop.
enum class RippleMode { kStepped, kHarmonic };

// The "plant" section of a system file (control/io/plant_io.hpp).
struct PlantOptions {
  double line_volume = 0;  // [m^3]; 0: 8.15 solved for p_A at every evaluation
  PlantLoad load = PlantLoad::kCycle;
  double r_line = 0;  // [Pa s/m^3], kResistance only
  PivotLeakage pivot = PivotLeakage::kSolid;
  M1Mode m1 = M1Mode::kRipple;
  RippleMode ripple = RippleMode::kStepped;
  // Scales every absolute tolerance of the plant's states (tests: 0.01 for a 100x tighter run).
  double atol_scale = 1.0;
  std::string IsValid() const;  // "" when valid
};

// (a, b) of the 8.23 load in SI: a [Pa/(m^3/s)^2], b [Pa/(m^3/s)].
double impedance_823_a();
double impedance_823_b();

struct SimplifiedPlantParams {
  std::shared_ptr<const engine::Pump> pump;  // stator, chamber, leakage and oil
  engine::PlantSurrogates surrogates;
  std::string surrogate_source;                    // the coefficient file, for messages
  double temperature_C = 50, air_fraction = 0.03;  // the DOE's (control-notes Sec. 3)
  PlantOptions options;
  // Initial state. p_a0_gauge only matters with a line volume (else p_A is solved).
  double beta0 = 0, p_d0_gauge = 0, p_a0_gauge = 0, phi0 = 0;
  std::string prefix = "plant";
};

// The absolute tolerances of the plant's states [SI]. Where the ripple is stepped they follow
// its smallest amplitude over the surrogates' box (kRippleShare of it: what matters is the
// ripple's amplitude and the mean, not 1e-4 of the ripple), else the engine's defaults.
//   beta_dot: beta'_r = M_1A / |C_S + j I_S Omega| with Omega = 7 omega (the stator is
//             damping-dominated at 7/rev: C_S / I_S = 7400 /s against Omega = 500-4000 /s),
//   beta:     beta'_r / Omega,
//   p_D:      the pressure whose moment tau_RC p_D is kRippleShare of M_1A.
// M_1A at its smallest and Omega at its largest over the box make these the tightest of the
// cycle. All times options.atol_scale.
struct PlantTolerances {
  double beta = 1e-7, beta_dot = 1e-4, p_d = 5.0, p_a = 5.0, phi = 1e-4;
};
constexpr double kRippleShare = 1e-3;
PlantTolerances plant_tolerances(const SimplifiedPlantParams& p);

// The analytic 7/rev response of the harmonic mode at one mean state (RippleResponse): complex
// amplitudes X with x(t) = mean + Im(X e^(j 7 phi)), so M_1A sin(7 phi) has amplitude M_1A.
// Linearised (6.1) with the spring, stop and M_1M stiffness (through p_A and beta), the
// chamber (8.13) at fixed valve flow (the valve's conductance, ~1e-11 m^3/(s Pa), is negligible
// against the chamber's compliance V_D / K_mix Omega, ~1e-9) and the line (8.15 algebraic, or
// its volume).
struct RippleAmplitudes {
  double beta = 0, beta_dot = 0, p_d = 0, p_a = 0;  // amplitudes [rad, rad/s, Pa, Pa]
  double phase_beta = 0, phase_beta_dot = 0, phase_p_d = 0, phase_p_a = 0;  // [rad] re M_1A
};
// State: omega, mean p_A (gauge), beta, p_D (abs); load a, b (ignored unless the cycle's load).
RippleAmplitudes ripple_response(const SimplifiedPlantParams& p, double omega, double p_a_gauge,
                                 double beta, double p_d_abs, double load_a, double load_b);

// The harmonic mode's signals (component <prefix>_ripple): the amplitudes and the mean plus
// the analytic ripple at the current shaft angle. Empty names unless the mode is harmonic.
struct RippleSignals {
  std::string beta_amplitude, beta_dot_amplitude, p_d_amplitude, p_a_amplitude;
  std::string beta, p_d_gauge, p_a_gauge;  // mean + ripple
};
RippleSignals ripple_signals(const SimplifiedPlantParams& p);

// Refuses (InputError naming the file) a coefficient file that is not for this pump or not the
// 8.17-8.19 polynomials. The file does not record the pump it was fitted for (engine/io/
// surrogate_io.hpp keeps database, studies and case ids only), so the pump is recognised by
// what its surrogates must agree with: the beta range fitted must lie in the pump's travel, and
// Q_A* at the fitted box's largest beta must be a plausible share (80-102 %; the reference pump's
// is 90-94 %) of the pump's geometric flow there at every fitted speed and pressure corner. The
// polynomial orders must be those of 8.17 (n^3 p^3 beta^3), 8.18 (2, 2, 2) and 8.19 (n^2 beta^2
// with i + j < 3, p^3).
void check_surrogates_for_pump(const engine::PlantSurrogates& s, const engine::Pump& pump,
                               const std::string& source);

// Adds the plant to `b` and connects its inputs to the signals named in `in` (only those its load
// needs: omega always; load_a, load_b for kCycle, and q_demand when it also has a line volume;
// without one, check_plant_state reports a flow demand). Checks the surrogates against the
// pump first (check_surrogates_for_pump) and the options (InputError naming the file or the
// "plant" section).
PlantSignals add_simplified_plant(engine::SystemBuilder& b, const SimplifiedPlantParams& p,
                                  const PlantInputs& in);

// 8.15 solved for p_A: p = a Q|Q| + b Q with Q = Q_A*(omega, p, beta). Newton on
// F(p) = p - P_load(Q_A*(p)), safeguarded: every iterate narrows a bracket F(lo) < 0 < F(hi),
// and a step that leaves it (or an F that does not increase with p, possible where the polynomial
// extrapolates) is replaced by bisection, or by a doubling search while one side is open.
// Converged when a Newton step is below 1e-7 of max(|p|, 1 bar) (the residual after it is then
// below round-off; the step is applied to p and Q_A*); p_guess warms the start.
struct DeliverySolution {
  double p = 0, q = 0;                                       // p_A [Pa gauge], Q_A* [m^3/s]
  double dp_domega = 0, dp_dbeta = 0, dp_da = 0, dp_db = 0;  // implicit-function derivatives
  int iterations = 0;
  bool ok = false;  // false: no root within +-2000 bar or 100 iterations
};
DeliverySolution solve_delivery_pressure(const engine::PlantSurrogates& s, double omega,
                                         double beta, double a, double b, double p_guess);

// A steady operating point of the plant at constant speed and load: p_A from 8.15, M_1M, and the
// control pressure that holds the stator at beta (8.2 with beta' = 0, p_SC = 0:
// engine::holding_pressure). For initial states.
struct PlantSteadyState {
  double p_a_gauge = 0, q_a = 0, m1_mean = 0, p_d_gauge = 0;
};
PlantSteadyState plant_steady_state(const SimplifiedPlantParams& p, double omega, double beta,
                                    double load_a, double load_b);

// The surrogates' training box and a run-time check of the plant's state against it, for the
// duty runner to call at its samples. margin widens every side by that fraction of its span:
// the stator rests on its stop slightly beyond beta_max, which is the box's edge.
class SurrogateBox {
 public:
  SurrogateBox(const engine::PlantSurrogates& s, std::string source, double margin = 0.01);
  bool inside(double omega, double p_a_gauge, double beta) const {
    return omega >= lo_[0] && omega <= hi_[0] && p_a_gauge >= lo_[1] && p_a_gauge <= hi_[1] &&
           beta >= lo_[2] && beta <= hi_[2];
  }
  // "" inside; else each variable outside, its value and the fitted range (engineering units).
  std::string violation(double omega, double p_a_gauge, double beta) const;
  // InputError (exit 2) naming the coefficient file, the time and the state when outside.
  void require_inside(double t, double omega, double p_a_gauge, double beta) const;
  double lo(int k) const { return lo_[k]; }  // order omega [rad/s], p_A [Pa gauge], beta [rad]
  double hi(int k) const { return hi_[k]; }

 private:
  std::string source_;
  double lo_[3], hi_[3];
};

// The run-time check after sys.observe(t, y): the state inside the surrogates' box, and no flow
// demand while p_A is solved algebraically (a flow sink needs the line volume). InputError naming
// the coefficient file, time and state otherwise.
void check_plant_state(const engine::System& sys, const PlantSignals& s, const PlantInputs& in,
                       const SimplifiedPlantParams& p, const SurrogateBox& box, double t);
// The same with the signals looked up once, for a check at every sample; sys and box must
// outlive it. omega(), p_a_gauge() and beta() read the last observation.
class PlantStateCheck {
 public:
  PlantStateCheck(const engine::System& sys, const PlantSignals& s, const PlantInputs& in,
                  const SimplifiedPlantParams& p, const SurrogateBox& box);
  void operator()(double t) const;
  double omega() const { return sys_.value(i_w_); }
  double p_a_gauge() const { return sys_.value(i_p_); }
  double beta() const { return sys_.value(i_b_); }

 private:
  const engine::System& sys_;
  const SurrogateBox& box_;
  int i_w_, i_p_, i_b_, i_q_ = -1;  // i_q_: the flow demand, when it must stay zero
};

}  // namespace vdvp::control

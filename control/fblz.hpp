#pragma once
// The cascaded feedback-linearising control of Ch. 9 (Fig. 87) as components: a supervisory
// pressure law (9.28-9.30) gives the displacement reference beta_d, a displacement law
// (9.17-9.27) turns it into a reference for the valve's flow into the control chamber, and a
// valve-flow law (9.1-9.16) turns that into the spool command. Errata of the printed equations
// (control-notes Sec. 1C) and how each is handled are listed in studies/control/README.md,
// "Feedback-linearising control".
//
// Measured states (what the controller is assumed to know, L1943 "full state feedback"):
//  - valve-flow loop: spool position x_v [-1..1] and its rate x_v' [1/s] (the valve's spool
//    states, i.e. a valve with electronic position feedback and a velocity estimate), the
//    delivery pressure p_A and the control chamber pressure p_D [Pa gauge];
//  - displacement loop: beta [rad], beta' [rad/s], p_D [Pa gauge], and from the plant model the
//    chamber's bulk modulus K_mix(p_D), its volume V_D and the internal moment M_1* (surrogate,
//    with its phase, or its mean only);
//  - supervisory loop: p_A [Pa gauge], the shaft speed and the reference p_ref (and, for the
//    derived feedforward, the load a, b or the flow demand of the cycle).
// Signs: SI, flow into D positive, M_1 in the engine's sign (positive increases beta, 6.1).
#include <string>

#include "common/units.hpp"
#include "control/plant.hpp"
#include "engine/adjustment.hpp"
#include "engine/component.hpp"
#include "engine/system.hpp"

namespace vdvp::control {

// --- the valve model of 9.1-9.3 ------------------------------------------------------------

// The controller's model of the valve: one second-order stage (the amplifier and the deadband
// and saturation of 8.9 are left out, as in Sec. 9.2) and the 3/2 metering of 9.3.
struct FblzValveModel {
  double omega = 2 * units::kPi * 20;  // omega_n,CV [rad/s]
  double zeta = 0.7;                   // zeta_CV
  double area = 12.15e-6;              // A_v, metering area at full stroke [m^2]
  double rho = 850.0;                  // rho_mix [kg/m^3]
  double dp_min = 0.1e5;               // |h1| floor = A_v sqrt(2 dp_min / rho) [Pa]
};

// h = Q_D of (9.3) with the sign function (not the tanh(100 x) of 8.10-8.11): x1 < 0 meters
// A -> D, x1 > 0 meters D -> T [m^3/s]. Pressures gauge [Pa].
double fblz_valve_flow(const FblzValveModel& m, double x1, double p_a, double p_d);
// h1 = dh/dx1 (9.7) with sgn(0) := -1 (Sec. 9.2: the A->D edge, which p_A > p_D keeps nonzero).
double fblz_valve_gain(const FblzValveModel& m, double x1, double p_a, double p_d);
// h1 with |h1| floored at A_v sqrt(2 dp_min / rho), its sign kept (zero counts as negative,
// the sign both metering edges have under normal operation). 9.7 vanishes while D drains to a
// tank at p_D -> 0 (x1 > 0 at beta_max); 9.14 divides by it.
double fblz_valve_gain_floored(const FblzValveModel& m, double x1, double p_a, double p_d);
// The drift of 9.2 in its stable form: x2' = -omega^2 x1 - 2 zeta omega x2 (+ omega^2 u). The
// printed +2 zeta omega x2 has its poles in the right half-plane.
double fblz_valve_drift(const FblzValveModel& m, double x1, double x2);

// --- the displacement model of 9.17-9.19 -------------------------------------------------------

// f2, f3, g3 of (9.18) and the partials of L_f^2 h (9.20-9.22) at one state. Built on
// engine::stator_moment (free zone, p_SC = 0: 9.18 has neither the stops nor the spring chamber),
// so the spring's k and k' are the engine's (6.7) in SI.
struct FblzDisplacementTerms {
  double f2 = 0;  // beta'' = L_f^2 h [rad/s^2], with +M_1*/I_S (engine sign; 9.18 agrees)
  double f3 = 0;  // -(K_mix/V_D) V_beta beta' [Pa/s]
  double g3 = 0;  // K_mix / V_D [Pa/m^3]
  double a1 = 0;  // d L_f^2 h / d beta (9.20) [1/s^2]
  double a2 = 0;  // d L_f^2 h / d beta' = -C_S/I_S (9.21) [1/s]
  double a3 = 0;  // d L_f^2 h / d p_D = tau_RC/I_S (9.22) [rad/(Pa s^2)]
};
FblzDisplacementTerms fblz_displacement_terms(const engine::AdjustmentSystem& a, double beta,
                                              double beta_dot, double p_d, double m1_star,
                                              double k_mix, double v_d);

// --- options ---------------------------------------------------------------------------------

struct FblzParams {
  // Valve-flow loop (9.15-9.16): double pole at flow_pole_hz (40 Hz: 160 pi, (80 pi)^2).
  double flow_pole_hz = 40.0;
  // Feedforward coefficient of Q_ref'' in 9.16: -0.01 as printed (flag: odd sign and size), or
  // 1 for the exact model-following form.
  double flow_feedforward = -0.01;
  // Displacement loop (9.26-9.27): triple pole at displacement_pole_hz (160 Hz: gamma = 320 pi).
  double displacement_pole_hz = 160.0;
  // Feedforward coefficient of beta_ref''' in 9.27: -0.001 as printed, or 1 (exact).
  double displacement_feedforward = -0.001;
  // 9.25 drops the (tau_RC/I_S) f3 term of L_f^3 h (L1986); true keeps it (exact linearisation).
  bool keep_chamber_term = false;
  // M_1* inside 9.25: the full surrogate signal (with its 7/rev ripple), or its mean M_1M only.
  bool m1_mean_only = false;
  // Reference derivatives: critically damped state-variable filters, 3rd order on beta_d and
  // 2nd order on Q_ref. <= 0: 5x the loop's pole (800 Hz and 200 Hz by default).
  double beta_filter_hz = 0.0;
  double flow_filter_hz = 0.0;

  // Supervisory law. Feedforward (9.28): as printed (its constants, p in bar, n in rpm), or
  // derived: the beta that delivers the load's flow at p_ref with the pump's theoretical
  // displacement (for the 8.23 load: (10 sqrt(p + 0.3025) - 5.5)/(0.025 n)).
  bool feedforward_derived = false;
  double ff_filter_hz = 50.0;  // the 100 pi/(s + 100 pi) of 9.28
  // Feedback (9.29) = fb_scale (kp + ki/s) 4 pi/(s + 4 pi) on e_p in bar: the 8.20 PI / 100.
  double fb_kp_per_bar = 0.05, fb_ki_per_bar_s = 0.1;
  double fb_filter_hz = 2.0;
  // (9.30): beta_d = beta_max clamp(ff + fb, lo, hi); the printed beta_max is 5.6 deg.
  double beta_max = units::deg_to_rad(5.6);  // [rad]
  double clamp_lo = 0.1, clamp_hi = 1.0;
  // The derived feedforward's displacement per revolution at beta_max [m^3/rev] (9.28 prints
  // 25 cc/rev); the system reader sets it from the pump's geometry unless the file gives it.
  double displacement_m3_per_rev = 25e-6;
  // Where the filters start: beta_d and beta_ref at this fraction of beta_max (Step 3 of
  // Sec. 8.3.1: the pump starts at full displacement), Q_ref at 0.
  double initial_fraction = 1.0;

  // The plant and valve the controller models, filled by the system reader from the pump and
  // valve sections (not the controller section).
  engine::AdjustmentSystem adjustment;
  FblzValveModel valve;

  double beta_filter() const {
    return beta_filter_hz > 0 ? beta_filter_hz : 5 * displacement_pole_hz;
  }
  double flow_filter() const { return flow_filter_hz > 0 ? flow_filter_hz : 5 * flow_pole_hz; }
  std::string IsValid() const;  // "" when valid, else the field and why
};

// --- components ------------------------------------------------------------------------------

// A critically damped state-variable filter of order n (n = 2 or 3): y^(n) = -sum_k C(n,k)
// w^(n-k) y^(k) + w^n u, i.e. w^n/(s + w)^n. Input "u"; states x0 = y, x1 = y', ..; outputs y,
// d1 .. dn (the n-th derivative reads the input). LinearBlock gives y only; a model-following law
// needs the reference's derivatives, consistent with the reference it tracks.
class StateVariableFilter final : public engine::Component {
 public:
  StateVariableFilter(std::string name, int order, double f_hz, double initial, std::string unit);
  void initial_state(double* x) const override;
  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;
  bool derivatives(const engine::Context& c, engine::Scratch* s, double* xdot) const override;
  bool jacobian(const engine::Context& c, engine::Scratch* s,
                engine::JacobianBlocks& J) const override;

 private:
  double highest(const engine::Context& c) const;
  int n_;
  double w_, y0_;
  double coef_[4];  // C(n,k) w^(n-k), k = 0..n-1
};

// Valve-flow law (9.14-9.16). Inputs x_v, x_v_dot, p_a, p_d, q_r, q_r1, q_r2 (the filtered
// reference and its derivatives); outputs u (spool command, normalised), q_model (9.3 at the
// measured state), h1 (unfloored 9.7), eps (9.15).
class FblzFlowController final : public engine::Component {
 public:
  FblzFlowController(std::string name, const FblzValveModel& m, double pole_hz, double ff);
  enum In { kXv, kXvDot, kPa, kPd, kQr, kQr1, kQr2 };
  enum Out { kU, kQModel, kH1, kEps };
  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;

 private:
  FblzValveModel m_;
  double a_, ff_;  // pole [rad/s], feedforward coefficient
};

// Displacement law (9.25-9.27). Inputs beta, beta_dot, p_d, m1, k_mix, v_d, b_r, b_r1, b_r2, b_r3
// (filtered beta_ref and derivatives); outputs q_ref [m^3/s], eps (9.26), v (9.27).
class FblzDisplacementController final : public engine::Component {
 public:
  FblzDisplacementController(std::string name, const engine::AdjustmentSystem& a, double pole_hz,
                             double ff, bool keep_chamber_term);
  enum In { kBeta, kBetaDot, kPd, kM1, kKmix, kVd, kBr, kBr1, kBr2, kBr3 };
  enum Out { kQref, kEps, kV };
  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;

 private:
  engine::AdjustmentSystem a_;
  double g_, ff_;
  bool keep_;
};

// Supervisory law (9.28-9.30), static part. Inputs p_ref, p_a [Pa gauge], omega [rad/s], load_a,
// load_b, q_demand (the cycle's load), ff (the 50 Hz-filtered feedforward) and fb (the filtered
// PI); outputs e_p_bar (into the PI), ff_raw (normalised, into the 50 Hz filter), beta_d [rad].
class FblzSupervisor final : public engine::Component {
 public:
  explicit FblzSupervisor(std::string name, const FblzParams& p);
  enum In { kPref, kPa, kOmega, kLoadA, kLoadB, kQdemand, kFf, kFb };
  enum Out { kEpBar, kFfRaw, kBetaD };
  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;

 private:
  FblzParams p_;
};

// The normalised feedforward of 9.28 as printed, p_ref [Pa gauge], omega [rad/s] (the speed is
// floored at 1 rad/s so a stopped pump asks for full displacement rather than infinity).
double fblz_feedforward_printed(double p_ref, double omega);
// The derived feedforward: Q from p = a Q^2 + b Q at p_ref (q_demand when a = b = 0), over the
// theoretical flow n V_max.
double fblz_feedforward_derived(double p_ref, double omega, double load_a, double load_b,
                                double q_demand, double displacement_m3_per_rev);

// --- wiring ------------------------------------------------------------------------------------

// The valve's signals the controller reads and the input its command drives.
struct FblzValveSignals {
  std::string x_v;      // spool position the metering sees, normalised [-]
  std::string x_v_dot;  // its rate [1/s]
  std::string command;  // the valve's command input (normalised, G_v(0) = 1)
};

// Signals the controller publishes.
struct FblzOutputs {
  std::string command;   // spool command u
  std::string beta_d;    // supervisory displacement reference [rad]
  std::string beta_ref;  // its filtered form the displacement loop tracks [rad]
  std::string q_ref;     // displacement law's flow reference [m^3/s]
  std::string q_model;   // the flow law's model of Q_D [m^3/s]
  std::string eps_beta;  // beta - beta_ref [rad]
  std::string eps_q;     // Q_D(model) - Q_ref(filtered) [m^3/s]
};

// Adds the controller's components (names "fblz_*") to `b` and wires them to the plant, the cycle
// (p_ref and the PlantInputs signals) and the valve; the command drives valve.command. m1_mean
// names the plant's M_1M signal, needed only with p.m1_mean_only. InputError for invalid params.
FblzOutputs add_fblz_controller(engine::SystemBuilder& b, const FblzParams& p,
                                const PlantSignals& plant, const std::string& p_ref,
                                const PlantInputs& cycle, const FblzValveSignals& valve,
                                const std::string& m1_mean = "");

}  // namespace vdvp::control

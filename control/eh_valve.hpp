#pragma once
// The electrohydraulic 3/2 proportional control valve of Ch. 8 (Fig. 74, 77): amplifier (8.5),
// spool dynamics (8.6) with an optional spool slew limit, deadband and saturation (8.9) and the
// 3/2 metering (8.10-8.12). Command u normalised (1 = full stroke, so G_v(0) = 1, control-notes
// 1B on 8.20); pressures gauge [Pa]; flow into the control chamber D positive.
//
// "K_v" means two things in the text (control-notes 0.3): the linear gain of 8.4 in
// (L/min)/bar and the orifice area of 8.10-8.11 in m^2. Here the metering carries only the
// effective area A_v = Cd A [m^2]; the one set of conversions below relates it to a rated flow
// at a rated pressure drop per edge and to the 8.4 secant gain at a stated pressure drop.
#include <string>

#include "control/plant.hpp"
#include "engine/component.hpp"
#include "engine/system.hpp"
#include "solvers/transfer_function.hpp"

namespace vdvp::control {

// --- Metering ratings (one conversion set; SI: m^3/s, Pa, kg/m^3, m^2) ---------------------
// Effective area from a rated flow at a rated drop per metering edge (orifice law, 8.10):
// A_v = Q_N / sqrt(2 dp_N / rho). 25 L/min at 5 bar and 850 kg/m^3 gives 12.15 mm^2.
double metering_area(double q_rated, double dp_rated, double rho);
// Flow through one fully open edge of area A_v at a drop dp: Q = A_v sqrt(2 dp / rho).
double metering_flow(double area, double dp, double rho);
// The 8.4 linear (secant) gain K_v,lin = Q(dp) / dp [m^3/(s Pa)] of that edge at a stated dp
// (the text: 5 (L/min)/bar ~ 25 L/min at 5 bar per edge).
double metering_linear_gain(double area, double dp, double rho);
// Its inverse: the area whose secant gain at dp is k_lin.
double metering_area_from_linear_gain(double k_lin, double dp, double rho);

// 8.9 as printed: x_v jumps from 0 to +-delta at the deadband edge. Shifted overlap: the opening
// grows from 0 at the overlap edge, x_v = sgn(x)(min(|x|, 1) - delta)/(1 - delta), continuous,
// still 1 at full stroke so the rated flow holds.
enum class DeadbandForm { kJump, kShiftedOverlap };

struct EhValveParams {
  // Amplifier (8.5): current i per command u. f = 0: unity (electrical dynamics fast enough).
  double amp_f_hz = 100.0, amp_zeta = 0.7;
  // Spool (8.6), small-signal natural frequency and damping.
  double spool_f_hz = 20.0, spool_zeta = 0.7;
  // Spool velocity limit [strokes/s] (0: none, the linear 8.6). See EhValveSpool.
  double slew_rate = 0.0;
  double deadband = 0.015;  // half-width of 8.9 [fraction of stroke]
  DeadbandForm deadband_form = DeadbandForm::kJump;
  double area = 0.0;            // effective metering area A_v per edge at full stroke [m^2]
  double switch_gain = 100.0;   // the 100 of tanh(100 x_v) in 8.10-8.11 [1/stroke]
  double p_tank_gauge = 0.0;    // tank pressure [Pa gauge]
  double dp_transition = 1.0;   // S(dp) = tanh(dp/dp_transition) sqrt(2|dp|/rho): the text's
                                // tanh(p_A - p_D) with pressures in Pa (control-notes 1B) [Pa]
  std::string IsValid() const;  // "" when valid, else the field and why
};

// G_v = G_amp G_CV (8.7), the small-signal command-to-spool transfer function.
solvers::TransferFunction small_signal_tf(const EhValveParams& p);

// 8.9: metering opening x_v from the spool position x (= x_v* of 8.8); dxv_dx its slope (zero
// inside the deadband and beyond the stops; the jump itself is an event, not a slope).
double deadband_saturation(const EhValveParams& p, double x, double* dxv_dx = nullptr);

// 8.10-8.12: flow into D [m^3/s] at opening x_v and gauge pressures [Pa], with rho the mixture
// density [kg/m^3]; optional partial derivatives.
struct MeteringFlow {
  double q = 0, dq_dxv = 0, dq_dpa = 0, dq_dpd = 0;
};
MeteringFlow metering_flow_into_d(const EhValveParams& p, double rho, double x_v, double p_a_gauge,
                                  double p_d_gauge);

// The spool with its metering: states x_spool (x_v* of 8.8, normalised) and v_spool [strokes/s];
// inputs i (the amplifier's output, normalised), p_a_gauge, p_d_gauge [Pa]; outputs q_d [m^3/s]
// and x_v (after 8.9).
//
// Spool form (two states): 8.6 written as a velocity loop, v' = 2 zeta w (v_cmd - v), x' = v, with
// the velocity demand v_cmd = (w / 2 zeta)(i - x): that is exactly w^2 (i - x) - 2 zeta w v. The
// slew limit saturates the demand smoothly, v_cmd = V sigma(v_lin / V) with
// sigma(s) = s / (1 + s^4)^(1/4) (linear to fourth order, so small signals see 8.6 unchanged),
// so |v| <= V: a large stroke is rate limited (f(A) ~ V / (2 pi A)) while a small one keeps the
// small-signal bandwidth, as real valves' amplitude-dependent responses do (control-notes 4).
//
// Events at +-deadband and +-1 of x_spool (8.9's edges); the jump form re-initialises the
// integrator at the deadband edges.
class EhValveSpool final : public engine::Component {
 public:
  EhValveSpool(std::string name, const EhValveParams& p, double rho);
  enum In { kI, kPa, kPd };
  enum Out { kQd, kXv };
  void initial_state(double* x) const override;
  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;
  bool derivatives(const engine::Context& c, engine::Scratch* s, double* xdot) const override;
  bool jacobian(const engine::Context& c, engine::Scratch* s,
                engine::JacobianBlocks& J) const override;
  bool events_read_inputs() const override { return false; }  // the spool position only
  bool event_functions(const engine::Context& c, engine::Scratch* s, double* g) const override;
  bool on_event(double t, int k, int direction, double* x) const override;
  // Starts at rest at this spool position (default 0).
  void set_initial_position(double x0) { x0_ = x0; }
  const EhValveParams& params() const { return p_; }

 private:
  double velocity_demand(double i, double x, double* dv_dlin) const;
  EhValveParams p_;
  double rho_, w_, x0_ = 0.0;
  int n_deadband_events_ = 0;
};

// Signal names of a valve added to a system.
struct EhValveSignals {
  std::string command;  // the input the command connects to (amplifier's, or the spool's)
  std::string q_d, x_v, x_spool, v_spool;
};

// Adds the valve as components "<name>_amp" (a LinearBlock of 8.5, absent for a unity
// amplifier) and "<name>" (EhValveSpool), connects the command and pressures from the given
// signals (command may be "" to leave the input for the caller) and returns the signals.
// x0: the spool position (and amplifier output) the valve starts at rest from.
EhValveSignals add_eh_valve(engine::SystemBuilder& b, const std::string& name,
                            const EhValveParams& p, double rho, const std::string& command,
                            const std::string& p_a_gauge, const std::string& p_d_gauge,
                            double x0 = 0.0);

// The same, wired to a plant (control/plant.hpp): pressures from its p_a_gauge and p_d_gauge, the
// valve's q_d into its q_d_input.
EhValveSignals add_eh_valve(engine::SystemBuilder& b, const std::string& name,
                            const EhValveParams& p, double rho, const std::string& command,
                            const PlantSignals& plant, double x0 = 0.0);

// A stepped-sine test of the spool (command u = A sin(2 pi f t), constant pressures):
// gain and phase of the fundamental of x_spool over whole periods after settling.
struct SineResponse {
  double gain = 0, phase_rad = 0;
};
SineResponse spool_sine_response(const EhValveParams& p, double amplitude, double f_hz,
                                 int settle_periods = 6, int measure_periods = 4);
// The -3 dB frequency of that response at an amplitude [fraction of stroke], by bisection on
// log f between lo_hz and hi_hz (InputError when the gain does not cross 1/sqrt 2 there).
double spool_bandwidth_hz(const EhValveParams& p, double amplitude, double lo_hz = 1.0,
                          double hi_hz = 1000.0, double rel_tol = 1e-3);

}  // namespace vdvp::control

#pragma once
// The PI pressure loop of Ch. 8 linearised at an operating point (issue 10 item 3, the "loop
// margins of the linearised PI loop" constraint): PI (8.20), valve amplifier and spool (8.5-8.7),
// deadband (8.9) and metering (8.10-8.12) linearised at the steady opening, and the simplified
// plant (8.13-8.16): stator (6.1) with M_1M (8.17), control chamber (8.13), delivery line/load
// (8.15 or a line volume). The loop is broken at the controller output: u_in drives the valve,
// u_out is what the PI would command, and L(s) = -u_out/u_in is the loop under unity negative
// feedback, so its margins are the usual ones (solvers/lti.hpp).
//
// Operating point (speed, p_ref, load): the steady state with p_A = p_ref (the integrator removes
// the error): the load takes Q = Q_load(p_ref), beta solves Q_A*(n, p_ref, beta) = Q (8.19),
// p_D holds the stator there (8.2: engine::holding_pressure), the valve's opening x_v0 supplies
// the pivot leakage Q_SE,D (0 for the solid pivot of 8.13). M_1's 7/rev ripple (8.16) is a
// periodic disturbance of that point, not part of the loop: M_1M only.
//
// The metering at the null (x_v0 = 0): 8.10-8.11 flow is |x_v| times an edge's root law, with a
// kink at 0 (the tanh(100 x_v) blend smooths the edge switch). The linear model takes each edge
// on its own, as 8.22 does: Q_D = -K_v sqrt(2 dp/rho) x_v with dp across the filling edge
// (p_A - p_D) or the draining edge (p_D - p_T), and reports the worse. The deadband (8.9) is
// taken at its slope outside the band (1 for the jump form, 1/(1 - delta) shifted): its
// describing function never exceeds that, so the margins are the conservative ones.
#include <complex>
#include <limits>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "control/duty_cycle.hpp"
#include "control/duty_system.hpp"
#include "solvers/transfer_function.hpp"

namespace vdvp::control {

struct PiLoopOptions {
  // The load p = a Q|Q| + b Q at the point, SI (Pa/(m^3/s)^2, Pa/(m^3/s)), for the cycle's load
  // (PlantLoad::kCycle). NaN: the 8.23 impedance. The resistance and 8.23 plants use their own.
  double load_a = std::numeric_limits<double>::quiet_NaN();
  double load_b = std::numeric_limits<double>::quiet_NaN();
  double temperature_C = 50, air_fraction = 0.03;  // the cycle header's oil state
  double p_tank_abs_Pa = 101325;
};

// The options at time t of a cycle: that segment's load (a, b) and the header's oil state (after
// apply_scenario, the scenario's). InputError naming the cycle where it draws a flow demand
// (q_demand > 0): a flow sink has no load law to linearise about.
PiLoopOptions pi_loop_options(const DutyCycle& c, double t_s);

// The steady state the loop is linearised about (SI; gauge pressures).
struct PiLoopPoint {
  double omega = 0, p_a = 0, q_a = 0, beta = 0, p_d = 0;
  double load_a = 0, load_b = 0;
  double q_se = 0;      // pivot leakage out of D the valve supplies
  double x_v0 = 0;      // metering opening (8.9's output); 0: the null
  double x_spool0 = 0;  // spool position (= the command u0, G_v(0) = 1)
  double rho = 0, k_mix_d = 0, v_d = 0;
};

enum class MeteringEdge { kOpen, kFill, kDrain };  // kOpen: x_v0 != 0, the model's own slopes
const char* metering_edge_name(MeteringEdge e);    // "open", "fill", "drain"

// The loop as transfer functions, from the equations (analytic linearisation).
struct PiLoopModel {
  PiLoopPoint point;
  MeteringEdge edge = MeteringEdge::kOpen;
  double k_x = 0, k_pa = 0, k_pd = 0;  // dQ_D / d(x_v, p_A, p_D) of the metering
  double k_deadband = 1;               // dx_v / dx_spool used
  solvers::StateSpace plant;  // x_v -> p_A [Pa]: states beta, beta', p_D (, p_A with a volume)
  solvers::TransferFunction plant_tf, valve_tf, pi_tf, loop;  // L = PI G_v k_db P (dimensionless)
  solvers::TransferFunction closed_loop;                      // p_A / p_ref = L / (1 + L)
};

// The operating point (InputError naming the system file when the load's flow cannot be met
// inside the surrogates' box, or the valve cannot supply the leakage).
PiLoopPoint pi_loop_point(const DutySystem& sys, double speed_rpm, double p_ref_bar,
                          const PiLoopOptions& o = {});
// The analytic model on one edge (kOpen only when x_v0 != 0; at the null kFill or kDrain).
PiLoopModel pi_loop_model(const DutySystem& sys, double speed_rpm, double p_ref_bar,
                          MeteringEdge edge, const PiLoopOptions& o = {});

// The composed time-domain system (the duty runner's components: simplified plant, valve, PI)
// at the operating point, linearised by central differences of its right-hand side: states in
// the system's order, input u_in (the valve command), output u_out (the PI's u_v). For checking
// the analytic model (needs x_v0 != 0: at the null the metering has no derivative).
struct FdLinearisation {
  solvers::StateSpace ss;        // u_in -> u_out
  std::vector<double> residual;  // the right-hand side at the point (0 at a steady state)
};
FdLinearisation pi_loop_finite_difference(const DutySystem& sys, double speed_rpm, double p_ref_bar,
                                          const PiLoopOptions& o = {});
// L(jw) = -(C (jw - A)^-1 B + D) of such a state space.
std::complex<double> loop_response(const solvers::StateSpace& ss, double omega);

// A state space's transfer function: den = det(sI - A), num = det(sI - A + B C) - den + D den
// (SISO), the determinants from the eigenvalues of the state-scaled matrices.
solvers::TransferFunction state_space_tf(const solvers::StateSpace& ss);

struct PiLoopEdge {
  MeteringEdge edge = MeteringEdge::kOpen;
  double gain_margin_db = std::numeric_limits<double>::infinity();
  double phase_margin_deg = std::numeric_limits<double>::infinity();
  double crossover_hz = std::numeric_limits<double>::quiet_NaN();        // |L| = 1
  double phase_crossover_hz = std::numeric_limits<double>::quiet_NaN();  // arg L = -180
  bool closed_loop_stable = false;
};

// The loop has no steady operating point to linearise at (the holding pressure at or below
// tank, or a valve that cannot supply the pivot leakage there): a property of the point and the
// valve, which the sizing reports as a violated requirement; elsewhere it is bad input.
class NoSteadyPoint : public InputError {
 public:
  using InputError::InputError;
};

struct PiLoopMargins {
  // The worse edge's (the smaller phase margin; the gain margin is the smaller of the edges').
  double gain_margin_db = std::numeric_limits<double>::infinity();
  double phase_margin_deg = std::numeric_limits<double>::infinity();
  double crossover_hz = std::numeric_limits<double>::quiet_NaN();
  double phase_crossover_hz = std::numeric_limits<double>::quiet_NaN();
  bool closed_loop_stable = false;  // on every edge
  MeteringEdge governing = MeteringEdge::kOpen;
  std::vector<PiLoopEdge> edges;
  // The operating point, engineering units.
  double speed_rpm = 0, p_ref_bar = 0, q_lpm = 0, beta_deg = 0, p_d_bar = 0, x_v0 = 0;
};
PiLoopMargins pi_loop_margins(const DutySystem& sys, double speed_rpm, double p_ref_bar,
                              const PiLoopOptions& o = {});

}  // namespace vdvp::control

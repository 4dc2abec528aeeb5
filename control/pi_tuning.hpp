#pragma once
// PI gains by the text's procedure (Sec. 8.2.3, L1779-1785): tune u_v = (K_p + K_i/s) e_p (8.20)
// on a linear model of the loop for the least closed-loop response time, here with the
// robustness the text leaves implicit made explicit: gain margin >= 6 dB and phase margin
// >= 45 deg at every operating point (worst case over a set, e.g. the cycle's events) and on
// both metering edges at the valve null (control/pi_loop.hpp).
//
// Response time (predicted): the text's own 7.13-7.14, t_r = ln 9 / (2 pi f_BW), with f_BW the
// -3 dB bandwidth of the closed loop p_A/p_ref; the worst (largest) over the loops. The linear
// step's 10-90 % rise is reported beside it. The target (the text's "< 20 ms"): the search
// minimises max(t_r, target); among gains that reach it, it takes the ones with the largest
// worst-case margin slack (so a reachable target buys robustness, as MATLAB's tuners trade it).
//
// Two linear models of the plant (u_v -> p_A, bar):
//  - kLinearised: control/pi_loop's analytic linearisation of 8.7-8.16 with 6.1 (the notes'
//    preference: an integrator plus the hydraulic mode of the chamber);
//  - kText: 8.21 + 8.22 + 8.7 as printed, beta* = dV_D/dbeta^-1 (s + C_S/I_S)/(s^2 + C_S/I_S s +
//    b_L^2 kbar/I_S) Q_D*, Q_D* = -A_v sqrt(2 dp_nom/rho) x_v* (dp_nom = 3 bar), x_v* = G_v u_v,
//    and p_A = (dp_A/dbeta) beta* from the load line at the point: to reproduce L1785's claim.
//
// Search: deterministic, a grid over log K_p x log K_i (or log K_p alone when K_i is held at 0)
// refined by successive zooms around the best point; margins on a fixed frequency grid of each
// plant with crossings refined on the exact response. The result is re-assessed with
// solvers::margins on the composed loop (assess_pi).
#include <limits>
#include <string>
#include <vector>

#include "control/duty_cycle.hpp"
#include "control/duty_system.hpp"
#include "control/pi_loop.hpp"
#include "solvers/transfer_function.hpp"

namespace vdvp::control {

enum class TuningModel { kLinearised, kText };
const char* tuning_model_name(TuningModel m);  // "linearised", "text"

// One loop to tune: the plant from the normalised valve command u_v to p_A in bar, so the loop
// under unity negative feedback is L = (K_p + K_i/s) plant.
struct TuningLoop {
  std::string label;  // "2000 rpm 10 bar fill", ...
  solvers::TransferFunction plant;
  double speed_rpm = 0, p_ref_bar = 0;
  std::string edge;  // metering_edge_name, or "text"
};

struct PiTuningOptions {
  double target_rise_s = 0.020;  // the text's "< 20 ms"; 0: plain minimisation
  double gain_margin_db_min = 6.0, phase_margin_deg_min = 45.0;
  double kp_min = 1e-3, kp_max = 1e2;  // search box [1/bar]
  double ki_min = 1e-3, ki_max = 1e4;  // [1/(bar s)]; ki_max = 0: proportional only
  int grid = 25;                       // points per axis of the first stage
  int zooms = 8;                       // refinement stages (each halves the step)
};

// The margins and response of one loop at given gains.
struct LoopAssessment {
  std::string label, edge;
  double speed_rpm = 0, p_ref_bar = 0;
  // Gain margin: 1/|L| at the phase crossovers, the smallest, in dB (NaN-free: +inf when none).
  double gain_margin_db = std::numeric_limits<double>::infinity();
  double phase_margin_deg = std::numeric_limits<double>::infinity();
  double crossover_hz = std::numeric_limits<double>::quiet_NaN();
  double phase_crossover_hz = std::numeric_limits<double>::quiet_NaN();
  double bandwidth_hz = std::numeric_limits<double>::quiet_NaN();  // closed loop, -3 dB
  double rise_time_s = std::numeric_limits<double>::infinity();    // ln 9 / (2 pi f_BW)
  double step_rise_s = std::numeric_limits<double>::quiet_NaN();   // linear step, 10-90 %
  bool closed_loop_stable = false;
  bool meets = false;  // stable and both margins at their minimum
};

// A point the tuner could not linearise about (no steady state there), with why.
struct SkippedPoint {
  double t_s = 0, speed_rpm = 0, p_ref_bar = 0;
  std::string reason;
};

struct PiTuning {
  TuningModel model = TuningModel::kLinearised;
  bool feasible = false;  // some gains in the box meet the margins on every loop
  double kp = 0, ki = 0;
  double rise_time_s = 0;  // worst predicted over the loops
  bool target_met = false;
  double target_rise_s = 0;
  std::string binding;  // the loop (label) with the least margin slack
  std::vector<LoopAssessment> loops;
  std::vector<SkippedPoint> skipped;
  int evaluations = 0;
};

// The generic tuner over loops (no pump knowledge). InputError for an empty set or a bad box.
PiTuning tune_pi(const std::vector<TuningLoop>& loops, const PiTuningOptions& o);
// Exact assessment of one loop at given gains (solvers::margins, poles, step response).
LoopAssessment assess_pi(const TuningLoop& loop, double kp, double ki, const PiTuningOptions& o);

// An operating point of a system, with its load and oil state.
struct TuningPoint {
  double t_s = 0, speed_rpm = 0, p_ref_bar = 0;
  PiLoopOptions loop;
  bool flow_demand = false;  // the cycle draws a flow there: no load law, skipped
};
// The cycle's event points: the steady state just before each event starts and at its end,
// duplicates merged, in time order.
std::vector<TuningPoint> cycle_tuning_points(const DutyCycle& c);
// The cycle's state at one time (speed, reference, load, oil).
TuningPoint cycle_tuning_point(const DutyCycle& c, double t_s);

// The loops of a PI system at the points (both edges at the null). Points without a steady state
// are appended to `skipped` (may be null: then they throw InputError).
std::vector<TuningLoop> pi_tuning_loops(const DutySystem& sys, const std::vector<TuningPoint>& pts,
                                        TuningModel model, std::vector<SkippedPoint>* skipped);
// The plant of one loop from control/pi_loop's model (u_v -> p_A bar, deadband slope included).
solvers::TransferFunction linearised_plant(const PiLoopModel& m);
// The text's 8.21 + 8.22 + 8.7 plant at a point (dp_nom = 3 bar).
solvers::TransferFunction text_plant(const DutySystem& sys, double speed_rpm, double p_ref_bar,
                                     const PiLoopOptions& o, double dp_nominal_Pa = 3e5);

// The procedure for a system over a cycle's events.
PiTuning tune_system_pi(const DutySystem& sys, const DutyCycle& cycle, TuningModel model,
                        const PiTuningOptions& o);
// The same over given points.
PiTuning tune_system_pi(const DutySystem& sys, const std::vector<TuningPoint>& pts,
                        TuningModel model, const PiTuningOptions& o);

}  // namespace vdvp::control

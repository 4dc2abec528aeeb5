#pragma once
// The flow-gain requirement of Sec. 8.1 (issue 10 item 1): for every event of a duty cycle the
// desired stator angle beta(t), the control pressure p_D* that moves the stator along it (8.2),
// the drop across the metering edge that must pass the flow (8.1), the flow itself (8.3 plus the
// pivot leakage of a grooved pivot) and the valve size that passes it: the 8.4 linear gain
// K_v = |Q| / dp and the orifice-law rated flow per edge at a rated drop (Q sqrt(dp_N / dp)).
//
// Desired beta (FlowGainOptions::desired):
//  - kSteadyInverse: beta_ss(t) solves Q_A*(omega, p_ref, beta) = Q_load(p_ref) (8.19 against
//    the segment's load; control/duty_cycle.hpp steady_displacement) on a grid of dt_s over the
//    event window, passed through a slew limiter: beta_0 = beta_ss just before the window,
//    r_k = max_t |beta_ss(t) - beta_0| / T_k, beta_{i+1} = beta_i + clamp(beta_ss,i+1 - beta_i,
//    +-r_k dt). A step to the event's furthest value is therefore the constant-rate ramp that
//    arrives in exactly T_k; a slower change (a speed ramp) passes unchanged. T_k is the event's
//    rise-time target, or default_rise_time_s for an event without one (flow steps, speed
//    transients). p_A is 8.15 solved at the desired beta (the load line; p_ref for a flow-sink
//    cycle). 8.2 takes the C_S beta' term; not I_S beta'' (the ramp's acceleration is an impulse
//    at its corners, and 8.2 drops inertia).
//  - kModel: the system simulated over the cycle (run_duty on the simplified plant, as the text
//    took Fig. 75's beta from its model); beta(t) and p_A(t) from the trace, beta smoothed by a
//    centred moving average of model_smooth_s (the 7/rev ripple would otherwise dominate beta'),
//    beta', beta'' by central differences, and 8.2 with both the C_S beta' and I_S beta'' terms.
// Direction: the sign of the flow the valve must pass into D, Q_D = dV_D/dbeta beta' + Q_SE,D.
// For a solid pivot that is 8.1's case split on beta' (dV_D/dbeta < 0: beta rising drains D);
// with the grooved pivot's leakage a slowly rising beta may still need D filled. +1 filling D
// from A (dp = p_A - p_D*), -1 draining D to tank (dp = p_D* - p_tank), 0 no flow needed.
#include <cstddef>
#include <string>
#include <vector>

#include "control/duty_cycle.hpp"
#include "control/duty_system.hpp"

namespace vdvp::control {

enum class DesiredBeta { kModel, kSteadyInverse };
const char* desired_beta_name(DesiredBeta d);  // "model", "steady"

struct FlowGainOptions {
  DesiredBeta desired = DesiredBeta::kSteadyInverse;
  double margin = 1.0;               // factor applied to the requirement (reported)
  double rated_dp_Pa = 5e5;          // rated drop per metering edge for the orifice-law figure
  double dt_s = 1e-3;                // grid of the desired trajectory
  double default_rise_time_s = 0.1;  // T_k of an event without a rise-time target
  double dp_min_Pa = 1e3;            // 8.1's drop at or below this counts as vanished
  double q_min_m3_s = 1e-9;          // |Q_D| above this counts as flow needed (6e-5 L/min)
  double model_smooth_s = 0.01;      // kModel: moving-average width on beta
  std::string IsValid() const;       // "" when valid
};

// The per-sample quantities of one event (SI; NaN where the requirement is undefined).
struct FlowGainTrace {
  std::vector<double> t_s, beta_rad, beta_dot_rad_s, p_a_Pa, p_d_Pa, dp_Pa, q_m3_s;
  std::vector<double> k_v_m3_per_s_Pa, rated_flow_m3_s;
  std::vector<int> direction;
};

struct EventFlowGain {
  std::size_t event = 0;
  double t_s = 0;
  std::string kind, label;
  bool rate_feasible = true;          // false when dp (8.1) vanishes where flow is needed
  double k_v_lin_m3_per_s_Pa = 0;     // 8.4 linear gain, max over the event (SI)
  double flow_gain_lpm_per_bar = 0;   // the same in (L/min)/bar
  double rated_flow_lpm_at_5bar = 0;  // orifice-law rated flow per edge at rated_dp
  double t_at_max_s = 0;
  int direction = 0;  // +1 filling D, -1 draining; of the 8.4 maximum
  // Added: the orifice-law maximum's time and direction (it may sit elsewhere than 8.4's, as
  // 1/dp and 1/sqrt(dp) weigh the drop differently), the flow and drop at the 8.4 maximum.
  double t_at_max_rated_s = 0;
  int direction_rated = 0;
  double q_at_max_m3_s = 0, dp_at_max_Pa = 0;
  double infeasible_at_s = 0;           // first time dp vanished while flow was needed
  double rise_time_s = 0;               // T_k used (kSteadyInverse)
  double beta0_rad = 0, beta1_rad = 0;  // start and furthest steady beta of the event
  FlowGainTrace trace;
};

struct FlowGainReport {
  std::vector<EventFlowGain> events;
  std::size_t governing = 0;  // index into events of the largest requirement (rated flow)
  double margin = 1.0;
  // governing x margin: the largest orifice-law rated flow over the rate-feasible events, and
  // the largest 8.4 linear gain over them (event governing_linear), each times the margin.
  double flow_gain_lpm_per_bar = 0, rated_flow_lpm_at_5bar = 0;
  // Added.
  std::size_t governing_linear = 0;
  bool rate_feasible = true;  // every event rate-feasible
  DesiredBeta desired = DesiredBeta::kSteadyInverse;
  double rated_dp_Pa = 5e5, rho = 0;  // density of the conversions [kg/m^3]
};

// InputError (naming the cycle or the system) for a cycle without events, bad options, a system
// without surrogates; SolverError when the model run fails (kModel).
FlowGainReport flow_gain_requirement(const DutySystem&, const DutyCycle&, const FlowGainOptions&);

// --- The pieces, shared with control/nlp_bound -------------------------------------------

// The stator balance and metering physics of 8.1-8.3 for one system and cycle (SI, gauge).
class SizingPhysics {
 public:
  SizingPhysics(const DutySystem& sys, const DutyCycle& cycle);
  // 8.15 at beta: p_A and dp_A/dbeta; p_ref (and 0) for a flow-sink cycle.
  double p_a(double t, double beta, double* dpa_dbeta = nullptr) const;
  // 8.2 with p_SC = 0: p_D* = (I_S beta'' - M_spring(beta) + C_S beta' - M_1M(omega, p_A, beta))
  // / tau_RC, with its partial derivatives in beta (through p_A too), beta' and p_A given.
  double p_d_star(double t, double beta, double beta_dot, double beta_ddot, double p_a,
                  double dpa_dbeta = 0, double* dpd_dbeta = nullptr,
                  double* dpd_dbeta_dot = nullptr) const;
  // Q_SE,D (6.14) out of D at p_D (zero for the solid pivot) and its slope.
  double leakage(double p_d, double* dq_dpd = nullptr) const;
  double dvd_dbeta() const { return dvd_; }
  double p_tank() const { return p_tank_; }
  double rho() const { return rho_; }
  bool grooved() const { return grooved_; }

 private:
  const DutySystem& sys_;
  const DutyCycle& cycle_;
  double dvd_ = 0, p_tank_ = 0, rho_ = 0, mu_ = 0;
  bool grooved_ = false;
};

// The kSteadyInverse desired beta of one event on a grid of dt over its window (header above).
struct DesiredTrajectory {
  std::vector<double> t_s, beta_rad;
  double beta0_rad = 0, beta1_rad = 0, rise_time_s = 0, rate_rad_s = 0;
};
DesiredTrajectory steady_desired_beta(const DutySystem& sys, const DutyCycle& cycle,
                                      std::size_t event, const FlowGainOptions& o);

}  // namespace vdvp::control

#pragma once
// The smallest valve that can meet one event (issue 10 item 2; control-notes Sec. 4 "Ipopt, the
// smooth NLP"), independent of any controller: the stator is moved from the event's start beta_0
// to its furthest steady beta_1 (control/flow_gain.hpp steady_desired_beta) within the event's
// rise-time target T_k, along whatever trajectory needs the least metering capacity.
//
// Trapezoidal collocation on N + 1 equally spaced nodes over [t_0, t_0 + T_k]. Variables per
// node: s_k = (beta_k - beta_0) / (beta_1 - beta_0), v_k = beta'_k T_k / (beta_1 - beta_0) in
// [0, 50] (monotone motion), p_D,k [bar]; plus the capacity Q_N [L/min at rated_dp per edge].
//   s_k+1 - s_k = (v_k + v_k+1) / (2N)                    (trapezoidal rule on beta' )
//   p_D,k = p_D*(t_k, beta_k, beta'_k)                    (8.2, the stator balance, equality)
//   d Q_D,k <= Q_N sqrt(dp_k / rated_dp), dp_k >= dp_min (metering limit, orifice law)
//   s_0 = 0, s_N = 1;  minimise Q_N.
// Q_D = dV_D/dbeta beta' + Q_SE,D(p_D) is the flow into D, d the sign-fixed direction of the
// event (+1 filling D when dV_D/dbeta (beta_1 - beta_0) > 0, else -1), dp by 8.1 in that
// direction with p_A from 8.15 at beta_k (control/flow_gain.hpp SizingPhysics). Solved by
// solvers/ipopt_nlp (limited-memory Hessian), started from the constant-rate ramp with a
// capacity that makes it feasible. For a constant-rate ramp along which dp does not change, the
// ramp is optimal and the bound equals flow_gain_requirement's rated flow for that ramp.
#include <cstddef>
#include <string>
#include <vector>

#include "control/duty_cycle.hpp"
#include "control/duty_system.hpp"

namespace vdvp::control {

struct NlpBoundOptions {
  int nodes = 40;
  double rated_dp_Pa = 5e5;
  // Added: as FlowGainOptions.
  double default_rise_time_s = 0.1;
  double dp_min_Pa = 1e3;
};

struct NlpBound {
  bool feasible = false;
  std::string message;
  // The smallest capacity: rated flow per edge at rated_dp, and the largest 8.4 linear gain
  // |Q_D| / dp along the ideal trajectory at that capacity.
  double rated_flow_lpm_at_5bar = 0, flow_gain_lpm_per_bar = 0;
  std::vector<double> t_s, beta_rad, p_d_Pa;  // ideal trajectory
  // Added.
  std::vector<double> beta_dot_rad_s;
  int nodes = 0, iterations = 0, direction = 0;
  double rise_time_s = 0, beta0_rad = 0, beta1_rad = 0;
};

// InputError for an event index out of range, nodes < 2, a system without surrogates; an event
// that cannot be met (no trajectory keeps dp above dp_min) is feasible = false with the message.
NlpBound nlp_bound(const DutySystem&, const DutyCycle&, std::size_t event, const NlpBoundOptions&);

}  // namespace vdvp::control

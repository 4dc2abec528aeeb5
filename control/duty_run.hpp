#pragma once
// A control system over a duty cycle (issue 9 item 9): the cycle source, the plant (simplified
// 8.13-8.16 or the full model of Ch. 3 and 6) and the compensator composed into one system,
// integrated over the cycle with the integrator stopping at every jump of a held column, then
// the per-event and per-cycle metrics of control/metrics.hpp.
#include <string>
#include <vector>

#include "control/duty_cycle.hpp"
#include "control/duty_system.hpp"
#include "control/metrics.hpp"
#include "engine/transient.hpp"

namespace vdvp::control {

struct DutyRunOptions {
  PlantKind plant = PlantKind::kSimplified;
  double dt_out = 1e-3;  // sampling of the recorded trace [s]
  double rtol = 1e-6;
  // Part of the cycle only (tests): [t_from, t_to] inside the cycle; NaN: the whole cycle.
  double t_from = std::numeric_limits<double>::quiet_NaN();
  double t_to = std::numeric_limits<double>::quiet_NaN();
  MetricsOptions metrics;  // ripple_per_rev 0 is taken as the pump's vane count
  // Check the plant's state against the surrogates' box at every sample (simplified plant).
  bool check_box = true;
  // How far (share of each range) the state may leave the fitted box before the run stops.
  double box_margin = 1.0;
  // true: a sustained oscillation above the system's limit (DutySystem::oscillation_limit_Pa)
  // fails the run (SolverError, exit 3), as `vdvp duty` does unless --allow-oscillation. false:
  // the metric is only reported, for a sweep or the sizing optimiser, which read it as a data
  // point or constraint (the batch engine, studies/duty_evaluator, keeps this default: most
  // shipped electrohydraulic systems limit-cycle, studies/control/README.md).
  bool fail_on_oscillation = false;
};

// The recorded columns, SI, in this order.
struct DutyTrace {
  std::vector<std::string> names;  // "t_s", "speed_rpm", "p_ref_bar", "p_a_bar", ... (units)
  std::vector<std::vector<double>> columns;
};

struct DutyRunResult {
  CycleMetrics metrics;
  DutyTrace trace;
  double simulated_s = 0, wall_time_s = 0;
  double real_time_factor = 0;  // simulated time per wall time (> 1: faster than real time)
  double outside_box_s = 0;     // time the plant spent outside the surrogates' fitted box
  solvers::OdeStats solver;
};

// InputError (exit 2) for a system the plant cannot run (no surrogates for the simplified plant,
// a cycle outside the surrogates' box), SolverError (exit 3) naming the time and the state when
// the run fails (a controller gone unstable drives the state out of range), or, with
// fail_on_oscillation, when the largest 0.5 s RMS of the band-passed p_A (CycleMetrics::
// oscillation_peak_rms_Pa) exceeds the system's limit: a loop that settles into a bounded limit
// cycle (a saturating valve keeps it bounded) is unstable too. The message names the system
// file, the window and the state there (beta, p_A and x_v ranges, the share of time on the
// valve's stops).
// The full plant takes the system's pivot (PlantOptions::pivot) as the simplified plant does.
DutyRunResult run_duty(const DutySystem& sys, const DutyCycle& cycle, const DutyRunOptions& o);

// The metrics and run figures as the JSON (metrics_to_json plus real_time_factor, the
// system, the plant, the oscillation limit "oscillation_limit_bar" and the solver counters).
nlohmann::json duty_result_json(const DutySystem& sys, const DutyRunOptions& o,
                                const DutyRunResult& r);

}  // namespace vdvp::control

#pragma once
// Duty-cycle runs as cases of the batch engine (issue 9 item 9): a study with "base_duty" instead
// of "base_case" sweeps a control system over a duty cycle (control::run_duty), so valve
// bandwidth, flow gain or controller gains go into the results database like any other factor.
//
//   "base_duty": {"system": "../control/pi-20hz.json" | {...},  // a control system file
//                 "cycle": "../cycles/transmission.csv",          // with its JSON sidecar
//                 "plant": "simplified" | "full",                 // default simplified
//                 "from_s": 17, "to_s": 19}                       // run window (default: all)
//
// The resolved case inlines the system (and its valve file, with the {"value", "source"} pairs
// reduced to their values, so "system.valve.spool.natural_frequency_hz" addresses a number);
// every other file it names (pump, surrogates, schedules, the cycle and its sidecar) is resolved
// relative to the file naming it and listed under "files" with the SHA-256 of its content, so the
// case key changes when a file does. Factors address paths in the resolved case:
// "system.controller.kp", "system.valve.metering.rated_flow_lpm", "to_s", ...
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "control/duty_cycle.hpp"
#include "control/duty_run.hpp"
#include "control/duty_system.hpp"
#include "studies/outcome.hpp"

namespace vdvp::studies {

// base_duty (an object) as written in `study_path` into a resolved duty case. InputError naming
// the study file and key for a bad section, the file for one that cannot be read.
nlohmann::json resolve_duty_base(const nlohmann::json& base_duty, const std::string& study_path);

// What loading a study checks of every duty case without running it: the system parses
// (control/io/system_io), the plant is known, the window lies in the cycle, the files are
// unchanged. InputError naming `where` and the key.
void check_duty_case(const nlohmann::json& resolved, const std::string& where);

// The scalars a duty case stores, fixed names (bar, s): response_time_median_s, rms_error_bar,
// max_error_bar, time_below_ref_s, time_below_floor_s, time_outside_band_s, spool_within_20,
// spool_within_50 (NaN without a spool), outside_surrogate_box_s, simulated_s,
// oscillation_rms_bar, oscillation_peak_rms_bar (control/metrics: band-passed p_A); per event i of the
// window (in the cycle's order) event<i>_delay_s, event<i>_rise_time_s, event<i>_overshoot_bar,
// event<i>_settling_s (NaN where undefined) and event<i>_max_error_bar. The real-time factor is
// not one of them (it depends on the machine; the store keeps the case's wall time).
Evaluator duty_evaluator();

// The pieces of duty_evaluator, for evaluators that change the system before the run (valve
// sizing applies a scenario): a resolved duty case parsed and checked (InputError naming `where`),
// and a run's outcome with the scalars above.
struct PreparedDuty {
  control::DutySystem system;
  control::DutyCycle cycle;
  control::DutyRunOptions options;
};
PreparedDuty prepare_duty_case(const nlohmann::json& resolved, const std::string& where);
CaseOutcome duty_outcome(const control::DutyRunResult& r);
// Part of every duty case's key.
std::string duty_model_version();
// The fixed scalar names (a factor column may not shadow them) and the per-event prefix.
const std::set<std::string>& duty_output_names();
inline constexpr const char* kDutyEventPrefix = "event";

}  // namespace vdvp::studies

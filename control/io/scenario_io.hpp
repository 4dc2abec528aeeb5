#pragma once
// The "scenarios" section of a sizing study file (issue 10 item 4) into a control::ScenarioSet.
// Strict (common/json.hpp): unknown keys refused, InputError (exit 2) naming the file and key.
//
//   "scenarios": {
//     "worst_case_corners": true,          // optional: the 32 corners (scenario.hpp)
//     "grid": {                            // optional: the product of these axes (absent axis:
//       "temperature_C": [-40, 150],       //   nominal; temperature/air absent: the cycle's)
//       "air_fraction": [0.03, 0.09],
//       "spring_rate_factor": [0.83, 1.17],
//       "tau_rc_factor": [0.95, 1.05],
//       "v_d0_factor": [0.9, 1.1]},
//     "monte_carlo": {                     // optional
//       "samples": 200, "seed": 1,
//       "temperature_C": [-40, 150],       // [lo, hi] of the uniform draws (defaults:
//       scenario.hpp) "air_fraction": [0.03, 0.09], "spring_rate_spread": 0.17,        // Table 4;
//       normal, 3 sigma, truncated there "tau_rc_factor": [0.95, 1.05], "v_d0_factor": [0.9, 1.1]}}
// Grid values and ranges must lie inside ScenarioLimits (the oil model's -40..150 degC, ...).
// "worst_case_corners" with a "grid" is refused (say which one is meant); "grid": "worst_case" is
// the same as "worst_case_corners": true. "list": [{"name", "temperature_C", "air_fraction",
// "spring_rate_factor", "tau_rc_factor", "v_d0_factor"}] adds named scenarios after the grid's
// (absent fields nominal; temperature/air absent: the cycle's). "note" keys are free text.
#include <nlohmann/json.hpp>
#include <string>

#include "control/scenario.hpp"

namespace vdvp::control {

// `where` is the file and section, e.g. "study.json: scenarios".
ScenarioSet parse_scenarios(const nlohmann::json& j, const std::string& where);
// A file whose top level is that section (for tests and stand-alone scenario files).
ScenarioSet load_scenarios(const std::string& path);

}  // namespace vdvp::control

#pragma once
// Readers of the electrohydraulic valve's parameter sets (studies/control/valves/*.json) and of
// the PI controller section of a system file. Strict (common/json.hpp): unknown keys refused,
// the unit in every key, InputError (exit 2) naming the file and key.
//
// Every value may be a plain number (or string) or {"value": ..., "source": "..."}: the shipped
// files cite the dissertation line of each value that way.
//
// Valve file:
//   {"name", "description", "source",
//    "amplifier": {"natural_frequency_hz", "damping_ratio"} | "unity"   (absent: unity),
//    "spool": {"natural_frequency_hz", "damping_ratio", "slew_rate_stroke_per_s" (0/absent: none)},
//    "deadband": {"half_width_stroke", "form": "jump" | "shifted_overlap"},
//    "metering": {"rated_flow_lpm" | "flow_gain_lpm_per_bar", "rated_pressure_drop_bar",
//                 "rating_density_kg_per_m3" (850), "switch_gain_per_stroke" (100),
//                 "tank_pressure_gauge_bar" (0), "transition_pressure_pa" (1)},
//    "datasheet": {"<figure_with_unit>": number, ...}   (informational, kept as read)}
// PI section: {"type": "pi", "kp": 5, "ki_per_s": 10, "anti_windup": "none" | "back_calculation",
//   "u_limit" (1), "tracking_time_s" (0: kp/ki), "integral_initial" (0)}.
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "control/eh_valve.hpp"
#include "control/pi_controller.hpp"

namespace vdvp::control {

struct ValveSet {
  std::string name, description, where;
  EhValveParams params;
  // The rating the area came from (SI): flow per edge at a drop, and the rating oil's density.
  double rated_flow = 0, rated_dp = 0, rating_density = 0;
  std::map<std::string, double> datasheet;  // as in the file, unit in the key
};

// A valve section: an inline object or a path (relative to base_dir) to a valve file.
ValveSet parse_valve(const nlohmann::json& v, const std::string& where,
                     const std::string& base_dir);
ValveSet load_valve(const std::string& path);

// A controller section of type "pi".
PiParams parse_pi_controller(const nlohmann::json& j, const std::string& where);

}  // namespace vdvp::control

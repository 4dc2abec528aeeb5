#pragma once
// A control system file (studies/control/*.json) into a control::DutySystem:
//
//   {"name", "description",
//    "pump": "../pumps/reference.json",                  // a pump file (engine/io/pump_io)
//    "surrogates": "reference-surrogates.json",          // coefficients for the simplified plant
//    "plant": {...},                                     // control/io/plant_io.hpp (optional)
//    "valve": "valves/design-20hz.json" | {...},         // control/io/valve_io.hpp (pi, fblz)
//    "controller": {"type": "baseline" | "pi" | "fblz", ...},
//    "limits": {"oscillation_rms_bar": 0.5}}           // optional: the run fails (exit 3) when
//                                                      // the sustained-oscillation peak exceeds it
//
// Paths are relative to the file that holds them. Strict: unknown keys are refused, InputError
// (exit 2) names the file and key.
#include <nlohmann/json.hpp>
#include <string>

#include "control/duty_system.hpp"

namespace vdvp::control {

DutySystem load_duty_system(const std::string& path);
// The same from an object; `where` names it in messages, relative paths resolve from base_dir.
DutySystem parse_duty_system(const nlohmann::json& j, const std::string& where,
                             const std::string& base_dir);

}  // namespace vdvp::control

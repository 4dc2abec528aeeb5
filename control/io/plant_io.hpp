#pragma once
// The simplified plant's inputs from files: the "plant" section of a system file
// (control-contract) and the surrogate coefficient file it runs on.
//
//   "plant": {
//     "line_volume_cc": 0,          // 0 (default): 8.15 solved for p_A at every evaluation;
//                                   // > 0: p_A a state behind this line volume
//     "load": {"type": "cycle"}     // default: the duty cycle's p = a Q^2 + b Q or flow demand
//           | {"type": "impedance_8_23"}                       // the test rig, 8.23
//           | {"type": "resistance", "r_line_bar_per_lpm": R}  // 8.15 as printed, p = R Q
//     "pivot": "solid" | "grooved", // default solid (8.13: Q_SE,D = 0); grooved: 6.14
//     "m1": "ripple" | "mean_only", // default ripple (8.16); mean_only: M_1^* = M_1M
//     "ripple": "stepped" | "harmonic", // with m1 = ripple: default stepped (integrated step by
//                                   // step); harmonic: the 7/rev response superposed
//                                   // analytically (control/simplified_plant.hpp, RippleMode)
//     "note": "..."
//   }
// Every key is optional; unknown keys are refused (InputError naming the file and key, exit 2).
#include <nlohmann/json.hpp>
#include <string>

#include "control/simplified_plant.hpp"
#include "engine/pump.hpp"
#include "engine/surrogate.hpp"

namespace vdvp::control {

// `where` names the section in messages ("system.json: plant").
PlantOptions parse_plant_options(const nlohmann::json& j, const std::string& where);

// Reads a surrogate coefficient file (engine::load_surrogates) for the simplified plant and
// refuses one for another pump or polynomial spec (check_surrogates_for_pump), naming the file.
engine::PlantSurrogates load_plant_surrogates(const std::string& path, const engine::Pump& pump);

}  // namespace vdvp::control

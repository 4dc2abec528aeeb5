#pragma once
// The controller section {"type": "fblz", ...} of a control system file (Ch. 9). Every key is
// optional and carries its unit; an absent key keeps the value of `defaults`, which the system
// reader fills from the pump and valve sections first (the controller's models of the pump and
// valve, and the pump's displacement for the derived feedforward). Keys:
//   flow_pole_hz (40), flow_feedforward "printed" (-0.01, 9.16) | "exact" (+1),
//   displacement_pole_hz (160), displacement_feedforward "printed" (-0.001, 9.27) | "exact",
//   chamber_term "dropped" (9.25 as printed) | "kept", m1_star "full" | "mean",
//   beta_filter_hz, flow_filter_hz (state-variable filters; default 5x the loop's pole),
//   dp_min_bar (0.1: the floor of |h1|), feedforward "printed" (9.28) | "derived",
//   ff_filter_hz (50), fb_kp_per_bar (0.05), fb_ki_per_bar_s (0.1), fb_filter_hz (2),
//   beta_max_deg (5.6), beta_d_min_fraction (0.1), beta_d_max_fraction (1),
//   displacement_cc_per_rev (the derived feedforward's), initial_beta_fraction (1).
#include <nlohmann/json.hpp>
#include <string>

#include "control/fblz.hpp"

namespace vdvp::control {

// `where` is "<file>: controller" (every message names it and the key); InputError (exit 2) for
// an unknown key, a wrong type, a value out of range or an unknown option.
FblzParams parse_fblz(const nlohmann::json& j, const std::string& where,
                      const FblzParams& defaults = {});

}  // namespace vdvp::control

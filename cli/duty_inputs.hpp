#pragma once
// The two inputs of the commands that run or analyse a control system over a duty cycle (vdvp
// duty, analyze flow-gain, analyze pi-tune): the SYSTEM file and its --cycle, registered and
// read the same way, the cycle checked against the operating range of the system's surrogates.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "control/duty_cycle.hpp"
#include "control/duty_system.hpp"

namespace vdvp::cli {

struct DutyInputPaths {
  std::string system, cycle;
};

// Adds the required positional SYSTEM and the required --cycle, with the command's help texts.
void add_duty_input_options(CLI::App& sub, DutyInputPaths& paths, const std::string& system_help,
                            const std::string& cycle_help);

struct DutyInputs {
  control::DutySystem system;
  control::DutyCycle cycle;
};

// Loads the system; `check_system` (may be empty) refuses a system the command cannot use before
// the cycle is read. Then reads the cycle, points outside the system's surrogate range refused.
// With `no_events` non-empty a cycle without events is an InputError on its sidecar: "\"events\":
// the cycle has none, <no_events>".
DutyInputs load_duty_inputs(const DutyInputPaths& paths,
                            const std::function<void(const control::DutySystem&)>& check_system,
                            const std::string& no_events = "");

}  // namespace vdvp::cli

#include "cli/duty_inputs.hpp"

#include "common/error.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/io/system_io.hpp"

namespace vdvp::cli {

void add_duty_input_options(CLI::App& sub, DutyInputPaths& paths, const std::string& system_help,
                            const std::string& cycle_help) {
  sub.add_option("SYSTEM", paths.system, system_help)->required();
  sub.add_option("--cycle", paths.cycle, cycle_help)->required();
}

DutyInputs load_duty_inputs(const DutyInputPaths& paths,
                            const std::function<void(const control::DutySystem&)>& check_system,
                            const std::string& no_events) {
  DutyInputs in{control::load_duty_system(paths.system), {}};
  if (check_system) check_system(in.system);
  control::CycleReadOptions ro;
  if (in.system.surrogates)
    ro.range = control::range_from_surrogates(*in.system.surrogates, in.system.surrogate_source);
  in.cycle = control::read_duty_cycle(paths.cycle, ro);
  if (!no_events.empty() && in.cycle.events.empty())
    throw InputError(control::sidecar_path(paths.cycle),
                     "\"events\": the cycle has none, " + no_events);
  return in;
}

}  // namespace vdvp::cli

// vdvp: parameter-study and optimisation engine for variable displacement vane pumps.
#include <iostream>

#include "cli/commands.hpp"
#include "common/error.hpp"

namespace vdvp::cli {

std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}

}  // namespace vdvp::cli

int main(int argc, char** argv) {
  using namespace vdvp;
  CLI::App app{
      "vdvp - simulate, sweep and fit pressure-compensated variable displacement vane pumps.\n"
      "SI inside; inputs and outputs carry their unit in the key (speed_rpm, p_out_bar, ...).\n"
      "Exit codes: 0 ok, 2 bad input, 3 solver or run failure, 1 anything else."};
  app.require_subcommand(1);
  std::function<int()> action;
  for (auto& cmd : cli::registry()) {
    CLI::App* sub = app.add_subcommand(cmd.name, cmd.description);
    auto run = cmd.setup(*sub);
    sub->callback([&action, run] { action = run; });
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : exit_code::bad_input;
  }
  try {
    return action ? action() : exit_code::ok;
  } catch (const InputError& e) {
    std::cerr << "vdvp: error: " << e.what() << "\n";
    return exit_code::bad_input;
  } catch (const SolverError& e) {
    std::cerr << "vdvp: solver failure: " << e.what() << "\n";
    return exit_code::solver_failure;
  } catch (const std::exception& e) {
    std::cerr << "vdvp: " << e.what() << "\n";
    return exit_code::other;
  }
}

#pragma once
// Each subcommand lives in its own cli/cmd_*.cpp and registers itself here, so commands can be
// added without touching main.cpp. A command's run callback returns the process exit code.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace vdvp::cli {

struct Command {
  std::string name;
  // Adds options to `sub` and returns the function to call when the subcommand was chosen.
  std::function<std::function<int()>(CLI::App& sub)> setup;
  std::string description;
};

std::vector<Command>& registry();

struct Registrar {
  explicit Registrar(Command c) { registry().push_back(std::move(c)); }
};

}  // namespace vdvp::cli

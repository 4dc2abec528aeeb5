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

// The global -q/--quiet and -v/--verbose flags, accepted before the subcommand and on every
// subcommand; main.cpp sets them while parsing, before a command runs. Quiet drops progress and
// informational stderr lines (warnings stay); verbose adds a closing line on stderr naming the
// command, its input files and the elapsed time.
struct Verbosity {
  bool quiet = false;
  bool verbose = false;
};
Verbosity& verbosity();

// Writes the man page ("man") or the bash completion ("bash") of `root`'s command tree.
// Hidden subcommands (empty group) are left out. Used by `vdvp internal-docs` at build time.
std::string man_page(const CLI::App& root);
std::string bash_completion(const CLI::App& root);

}  // namespace vdvp::cli

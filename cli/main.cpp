// vdvp: parameter-study and optimisation engine for variable displacement vane pumps.
#include <chrono>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "common/error.hpp"
#include "engine/case.hpp"
#include "results/provenance.hpp"

namespace vdvp::cli {

std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}

Verbosity& verbosity() {
  static Verbosity v;
  return v;
}

namespace {

// Options whose value is read (not written) by the command, besides the positionals.
bool is_input_option(const CLI::Option& o) {
  for (const char* n : {"db", "points", "steps", "pump"})
    if (o.check_lname(n)) return true;
  return false;
}

void add_global_flags(CLI::App& app) {
  app.add_flag_callback(
      "-q,--quiet", [] { verbosity().quiet = true; },
      "no progress display and no informational lines on stderr (warnings "
      "stay)");
  app.add_flag_callback(
      "-v,--verbose", [] { verbosity().verbose = true; },
      "a closing line on stderr: command, input files, elapsed time");
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) add_global_flags(*sub);
}

// The chosen command path ("fit spring") and the input files it was given.
std::string describe_invocation(const CLI::App& app) {
  std::string path, inputs;
  const CLI::App* a = &app;
  while (true) {
    const auto chosen = a->get_subcommands();
    if (chosen.empty()) break;
    a = chosen.front();
    path += (path.empty() ? "" : " ") + a->get_name();
  }
  for (const CLI::Option* o : a->get_options()) {
    if (o->count() == 0 || (o->nonpositional() && !is_input_option(*o))) continue;
    for (const std::string& v : o->results()) inputs += (inputs.empty() ? "" : ", ") + v;
  }
  return path + " (inputs: " + (inputs.empty() ? "none" : inputs) + ")";
}

void print_version(bool json) {
  const results::Provenance& p = results::provenance();
  if (json) {
    const nlohmann::json j = {{"version", p.vdvp_version},
                              {"git_sha", p.git_sha},
                              {"git_dirty", p.git_dirty},
                              {"model_version", engine::kModelVersion}};
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "vdvp " << p.vdvp_version << "\ngit " << p.git_sha
              << (p.git_dirty ? " (dirty)" : "") << "\nmodel " << engine::kModelVersion << "\n";
  }
}

// With --json an error is one JSON object on stderr, so a script can parse it.
int report_error(bool json, const std::string& kind, int code, const std::string& where,
                 const std::string& message, const std::string& prefix) {
  if (json) {
    const nlohmann::json j = {
        {"error", {{"message", message}, {"where", where}, {"exit_code", code}, {"kind", kind}}}};
    std::cerr << j.dump() << "\n";
  } else {
    std::cerr << prefix << message << "\n";
  }
  return code;
}

}  // namespace
}  // namespace vdvp::cli

int main(int argc, char** argv) {
  using namespace vdvp;
  const auto t0 = std::chrono::steady_clock::now();
  // Known before parsing, so even a parse error can be reported as JSON.
  bool json = false;
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--json") == 0) json = true;

  CLI::App app{
      "vdvp - simulate, sweep and fit pressure-compensated variable displacement vane pumps.\n"
      "SI inside; inputs and outputs carry their unit in the key (speed_rpm, p_out_bar, ...).\n"
      "Exit codes: 0 ok, 2 bad input, 3 solver or run failure, 4 validity warnings under "
      "--strict,\n"
      "1 anything else.",
      "vdvp"};
  app.require_subcommand(1);
  // Runs during parsing, before the subcommand requirement is checked.
  app.add_flag_callback(
      "--version",
      [&json] {
        cli::print_version(json);
        throw CLI::Success();
      },
      "print the version, git SHA (+dirty) and model version, then exit");
  app.add_flag("--json", json, "with --version: print it as one JSON object; errors as JSON");
  std::function<int()> action;
  for (auto& cmd : cli::registry()) {
    CLI::App* sub = app.add_subcommand(cmd.name, cmd.description);
    auto run = cmd.setup(*sub);
    sub->callback([&action, run] { action = run; });
  }
  cli::add_global_flags(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    if (json) return cli::report_error(true, "bad_input", exit_code::bad_input, "", e.what(), "");
    app.exit(e);
    return exit_code::bad_input;
  }
  int rc = exit_code::ok;
  try {
    rc = action ? action() : exit_code::ok;
  } catch (const InputError& e) {
    // The message without the "where: " prefix, since "where" is its own key.
    std::string msg = e.what();
    if (json && !e.where().empty() && msg.rfind(e.where() + ": ", 0) == 0)
      msg = msg.substr(e.where().size() + 2);
    rc =
        cli::report_error(json, "bad_input", exit_code::bad_input, e.where(), msg, "vdvp: error: ");
  } catch (const SolverError& e) {
    rc = cli::report_error(json, "solver_failure", exit_code::solver_failure, "", e.what(),
                           "vdvp: solver failure: ");
  } catch (const std::exception& e) {
    rc = cli::report_error(json, "other", exit_code::other, "", e.what(), "vdvp: ");
  }
  // Not after a JSON error: stderr then holds exactly one JSON object.
  if (cli::verbosity().verbose && (rc == exit_code::ok || !json)) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "vdvp: " << cli::describe_invocation(app) << " exit " << rc << " in " << s
              << " s\n";
  }
  return rc;
}

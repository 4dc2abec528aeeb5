// vdvp simulate CASE.json: one full-model run (Ch. 3 + 6) with a summary, JSON or CSV outputs.
#include <iostream>

#include "cli/commands.hpp"
#include "cli/input.hpp"
#include "common/error.hpp"
#include "engine/case.hpp"
#include "engine/io/case_io.hpp"
#include "engine/simulate.hpp"
#include "studies/sim_output.hpp"

namespace vdvp::cli {
namespace {

struct SimulateArgs {
  std::string case_file, profile, timeseries;
  std::vector<std::string> sets;
  bool json = false;
  bool strict = false;
};

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<SimulateArgs>();
  sub.add_option("CASE", a->case_file,
                 "case JSON: {pump, operating_point {speed_rpm, p_out_bar (gauge), "
                 "displacement_fraction | beta_deg, temperature_C, air_fraction}, model}; - "
                 "reads it from stdin")
      ->required();
  add_set_option(sub, a->sets);
  sub.add_flag("--strict", a->strict,
               "exit 4 when the result carries validity warnings (README \"Warnings\"); the "
               "summary is printed first");
  sub.add_flag("--json", a->json, "print the summary as one JSON object (keys in README)");
  sub.add_option("--profile", a->profile,
                 "write the last revolution, phi-resolved (phi_deg from DC 1's ODC), as CSV: "
                 "pressures bar gauge, flows L/min, moments N m");
  sub.add_option("--timeseries", a->timeseries, "write every sample of the run as CSV (t_s first)");
  return [a]() {
    InputDocument doc = read_input(a->case_file, "case file");
    apply_overrides(doc, a->sets);
    engine::Case c;
    validate_with_overrides(doc,
                            [&] { c = engine::parse_case(doc.json, doc.where, doc.base_dir); });
    engine::SimulateOptions opt;
    opt.keep_timeseries = !a->timeseries.empty();
    const engine::SimulationResult r = engine::simulate(c, opt);
    const int n_dc = c.pump->geometry.n_dc();
    if (!a->profile.empty()) studies::write_profile_csv(a->profile, r, n_dc);
    if (!a->timeseries.empty()) {
      const auto& g = c.pump->geometry;
      studies::write_timeseries_csv(a->timeseries, r, n_dc,
                                    engine::eccentricity(g, g.beta_max).theta);
    }
    if (a->json) {
      std::cout << studies::summary_json(c, r).dump(2) << "\n";
    } else {
      std::cout << studies::summary_text(c, r);
    }
    if (a->strict) {
      const auto w = studies::validity_warnings(c, r);
      if (!w.empty()) {
        std::string codes;
        for (const auto& x : w) codes += (codes.empty() ? "" : ", ") + x.code;
        const std::string msg = "--strict: the result carries " + std::to_string(w.size()) +
                                " validity warning" + (w.size() == 1 ? "" : "s") + " (" + codes +
                                ")";
        if (a->json) {  // stderr holds one JSON object, as for errors
          const nlohmann::json e = {{"error",
                                     {{"message", msg},
                                      {"where", doc.where},
                                      {"exit_code", exit_code::warnings},
                                      {"kind", "warnings"},
                                      {"warnings", studies::warnings_json(w)}}}};
          std::cerr << e.dump() << "\n";
        } else {
          std::cerr << "vdvp: " << msg << "\n";
        }
        return exit_code::warnings;
      }
    }
    return 0;
  };
}

const Registrar reg{
    {"simulate", setup, "simulate one case with the full model until periodic steady state"}};

}  // namespace
}  // namespace vdvp::cli

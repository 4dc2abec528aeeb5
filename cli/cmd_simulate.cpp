// vdvp simulate CASE.json: one full-model run (Ch. 3 + 6) with a summary, JSON or CSV outputs.
#include <iostream>

#include "cli/commands.hpp"
#include "engine/io/case_io.hpp"
#include "engine/case.hpp"
#include "engine/simulate.hpp"
#include "studies/sim_output.hpp"

namespace vdvp::cli {
namespace {

struct SimulateArgs {
  std::string case_file, profile, timeseries;
  bool json = false;
};

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<SimulateArgs>();
  sub.add_option("CASE", a->case_file,
                 "case JSON: {pump, operating_point {speed_rpm, p_out_bar (gauge), "
                 "displacement_fraction | beta_deg, temperature_C, air_fraction}, model}")
      ->required();
  sub.add_flag("--json", a->json, "print the summary as one JSON object (keys in README)");
  sub.add_option("--profile", a->profile,
                 "write the last revolution, phi-resolved (phi_deg from DC 1's ODC), as CSV: "
                 "pressures bar gauge, flows L/min, moments N m");
  sub.add_option("--timeseries", a->timeseries, "write every sample of the run as CSV (t_s first)");
  return [a]() {
    const engine::Case c = engine::load_case(a->case_file);
    engine::SimulateOptions opt;
    opt.keep_timeseries = !a->timeseries.empty();
    const engine::SimulationResult r = engine::simulate(c, opt);
    const int n_dc = c.pump->geometry.n_dc();
    if (!a->profile.empty()) studies::write_profile_csv(a->profile, r, n_dc);
    if (!a->timeseries.empty()) {
      const auto& g = c.pump->geometry;
      studies::write_timeseries_csv(a->timeseries, r, n_dc, engine::eccentricity(g, g.beta_max).theta);
    }
    if (a->json) {
      std::cout << studies::summary_json(c, r).dump(2) << "\n";
    } else {
      std::cout << studies::summary_text(c, r);
    }
    return 0;
  };
}

const Registrar reg{{"simulate", setup,
                     "simulate one case with the full model until periodic steady state"}};

}  // namespace
}  // namespace vdvp::cli

#include "studies/evaluate.hpp"

#include <cmath>
#include <filesystem>

#include "engine/io/case_io.hpp"
#include "engine/table_cache.hpp"
#include "studies/sim_output.hpp"

namespace vdvp::studies {

std::string model_version() { return engine::kModelVersion; }

Profile revolution_profile(const engine::Case& c, const engine::SimulationResult& r) {
  Profile p;
  p.name = "revolution";
  const int n_dc = c.pump->geometry.n_dc();
  auto cols = sample_columns(n_dc, false);
  p.columns.assign(cols.begin() + 1, cols.end());  // phi_deg is the profile's own axis
  for (size_t j = 0; j < r.last_revolution.size(); ++j) {
    p.phi_deg.push_back(r.profile_phi_deg[j]);
    const auto row = sample_row(r.last_revolution[j], r.profile_phi_deg[j], false);
    p.values.insert(p.values.end(), row.begin() + 1, row.end());
  }
  return p;
}

Evaluator engine_evaluator(bool record_profiles) {
  return [record_profiles](const DesignPoint& point) {
    // The pump is inlined in a resolved case; relative paths inside it resolve from the
    // working directory.
    const engine::Case c =
        engine::parse_case(point.resolved_case, "case " + std::to_string(point.index),
                           std::filesystem::current_path().string());
    // Tables from the process-wide cache: every case and thread of every study in this process
    // that has the same pump shares them (bit-identical to building them per case).
    engine::TableCache& tables = engine::TableCache::process();
    const engine::SimulationResult r =
        engine::simulate(c, {}, tables.geometry(c), tables.areas(*c.pump, c.run.tables));
    CaseOutcome out;
    out.status = "done";
    out.exit_class = "ok";
    out.wall_time_s = r.wall_time_s;
    out.solver = {{"steps", r.solver.steps},
                  {"rhs_evals", r.solver.rhs_evals},
                  {"jac_evals", r.solver.jac_evals},
                  {"failures", r.solver.failures()}};
    // wall_time_s varies run to run; keep scalars deterministic (the runner records wall time).
    for (const auto& [k, v] : r.scalars(c))
      if (k != "wall_time_s") out.scalars.emplace_back(k, v);
    if (!r.steady) {
      out.status = "failed";
      out.exit_class = "solver_failure";
      out.error = "no periodic steady state after " + std::to_string(std::lround(r.revolutions)) +
                  " revolutions (relative change " + std::to_string(r.last_change) + ")";
    }
    out.warnings = warnings_json(validity_warnings(c, r));  // stored with the case
    if (record_profiles) out.profiles.push_back(revolution_profile(c, r));
    return out;
  };
}

}  // namespace vdvp::studies

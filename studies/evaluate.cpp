#include "studies/evaluate.hpp"
#include "engine/io/case_io.hpp"

#include <filesystem>
#include <map>
#include <mutex>
#include <tuple>

#include "studies/sim_output.hpp"

namespace vdvp::studies {

namespace {

// Tables depend only on the pump, the table options and (locked stator) the beta window, so a
// DOE over operating points builds each set once. Building is deterministic, so two threads
// racing to build the same entry produce identical tables; the first one stored wins.
class TableCache {
 public:
  std::pair<std::shared_ptr<const engine::GeometryTables>, std::shared_ptr<const engine::AreaTable>>
  get(const engine::Case& c) {
    const std::string pump_key = c.pump->fingerprint;
    const bool locked = c.stator.kind == engine::StatorMode::Kind::kLocked;
    const auto gkey = std::make_tuple(pump_key, c.run.tables.dphi_deg, c.run.tables.n_beta,
                                      locked ? c.op.beta : -1e300);
    const auto akey = std::make_tuple(pump_key, c.run.tables.dphi_deg, 0, 0.0);
    {
      std::lock_guard<std::mutex> lock(mu_);
      auto g = geo_.find(gkey);
      auto a = areas_.find(akey);
      if (g != geo_.end() && a != areas_.end()) return {g->second, a->second};
    }
    auto g = engine::build_geometry_tables(c);
    auto a = engine::build_area_table(*c.pump, c.run.tables);
    std::lock_guard<std::mutex> lock(mu_);
    if (geo_.size() > 256) geo_.clear();  // bound memory on very large studies
    auto gi = geo_.emplace(gkey, g).first;
    auto ai = areas_.emplace(akey, a).first;
    return {gi->second, ai->second};
  }

 private:
  using Key = std::tuple<std::string, double, int, double>;
  std::mutex mu_;
  std::map<Key, std::shared_ptr<const engine::GeometryTables>> geo_;
  std::map<Key, std::shared_ptr<const engine::AreaTable>> areas_;
};

}  // namespace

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
  auto cache = std::make_shared<TableCache>();
  return [cache, record_profiles](const DesignPoint& point) {
    // The pump is inlined in a resolved case; relative paths inside it resolve from the
    // working directory.
    const engine::Case c = engine::parse_case(
        point.resolved_case, "case " + std::to_string(point.index),
        std::filesystem::current_path().string());
    auto [geo, areas] = cache->get(c);
    const engine::SimulationResult r = engine::simulate(c, {}, geo, areas);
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
      out.error = "no periodic steady state after " + std::to_string(r.revolutions) +
                  " revolutions (relative change " + std::to_string(r.last_change) + ")";
    }
    out.warnings = warnings_json(validity_warnings(c, r));  // stored with the case
    if (record_profiles) out.profiles.push_back(revolution_profile(c, r));
    return out;
  };
}

}  // namespace vdvp::studies

// Lookup-table cost (engine/table_cache.hpp): the area table, the two rows of a locked case, the
// free stator's whole (phi, beta) table built eagerly, and a 0.3 s free-stator run (the control-
// pressure step of the stator-dynamics test) with a fresh cache (blocks of rows built on demand
// while the stator moves: the first build in a process) and again with the tables cached.
// Run: ./build/benchmarks/bench_tables
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

#include "engine/case.hpp"
#include "engine/io/case_io.hpp"
#include "engine/simulate.hpp"
#include "engine/table_cache.hpp"

namespace {

using namespace vdvp::engine;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

nlohmann::json table2() {
  std::ifstream in(std::string(VDVP_SOURCE_DIR) + "/studies/cases/table2.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["pump"] = std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json";
  return j;
}

void free_run(TableCache& cache, const Case& c, const char* label) {
  const TableCacheStats s0 = cache.stats();
  const auto t0 = std::chrono::steady_clock::now();
  auto geo = cache.geometry(c);
  const double blocks_per_row = static_cast<double>(geo->n_dc()) * geo->rows()->n_blocks();
  auto areas = cache.areas(*c.pump, c.run.tables);
  const double acquire = seconds_since(t0);
  const SimulationResult r = simulate(c, {}, geo, areas);
  const double total = seconds_since(t0);
  const TableCacheStats s1 = cache.stats();
  const double build = acquire + (s1.rows_build_s - s0.rows_build_s);
  const long long blocks = s1.blocks_built - s0.blocks_built;
  std::printf(
      "free stator 0.3 s, %s: run %.3f s; tables %.4f s = %.1f %% of the run (acquisition %.4f s, "
      "%lld blocks of %d phi cells in %lld rows built during the run in %.4f s = %.1f full rows' "
      "worth, %lld area builds); beta %.2f -> %.2f deg\n",
      label, total, build, 100 * build / total, acquire, blocks, GeometryRows::kBlock,
      static_cast<long long>(s1.rows_built - s0.rows_built), s1.rows_build_s - s0.rows_build_s,
      static_cast<double>(blocks) / blocks_per_row,
      static_cast<long long>(s1.area_builds - s0.area_builds),
      c.pump->geometry.beta_max * 180 / 3.141592653589793, r.beta_final * 180 / 3.141592653589793);
}

}  // namespace

int main() {
  const nlohmann::json j = table2();
  const Case locked = parse_case(j, "bench", VDVP_SOURCE_DIR);
  TableCache cache;

  auto t0 = std::chrono::steady_clock::now();
  cache.areas(*locked.pump, locked.run.tables);
  const double area_first = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  cache.areas(*locked.pump, locked.run.tables);
  const double area_cached = seconds_since(t0);
  std::printf("area table: first %.4f s, cached %.6f s\n", area_first, area_cached);

  t0 = std::chrono::steady_clock::now();
  cache.geometry(locked);
  const double locked_first = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  cache.geometry(locked);
  const double locked_cached = seconds_since(t0);
  std::printf(
      "locked geometry (2 rows + blend): first %.4f s, again at that beta (blend cached) %.4f s\n",
      locked_first, locked_cached);

  {  // freed before the runs below, which then start from a process without tables
    t0 = std::chrono::steady_clock::now();
    const GeometryTables full(locked.pump->geometry, locked.run.tables);
    for (int ib = 0; ib <= full.n_beta(); ++ib) full.rows()->build_row(ib);
    const double full_s = seconds_since(t0);
    std::printf(
        "whole (phi, beta) table built eagerly: %d rows in %.4f s (%.2f ms per row of %d DCs x %d "
        "phi, %.1f MB)\n",
        full.n_beta() + 1, full_s, 1e3 * full_s / (full.n_beta() + 1), full.n_dc(), full.n_phi(),
        full.rows()->bytes() / 1e6);
  }

  nlohmann::json jf = j;
  jf["model"]["stator"] = {{"mode", "free"},
                           {"p_D_bar", {{0.0, 0.0}, {0.02, 0.0}, {0.0201, 3.5}, {1.0, 3.5}}}};
  jf["model"]["run"] = {{"duration_s", 0.3}};
  const Case fc = parse_case(jf, "bench", VDVP_SOURCE_DIR);
  TableCache fresh;
  free_run(fresh, fc, "first in the process");
  free_run(fresh, fc, "tables cached");
  return 0;
}

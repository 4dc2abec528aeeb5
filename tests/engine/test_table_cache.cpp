#include <gtest/gtest.h>

#include <memory>
#include <numbers>
#include <thread>
#include <vector>

#include "engine/io/case_io.hpp"
#include "engine/simulate.hpp"
#include "engine/table_cache.hpp"
#include "tests/engine/fixtures.hpp"

namespace vdvp::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Case locked_case(double speed_rpm, double fraction) {
  nlohmann::json j = testing::table2_json();
  j["operating_point"]["speed_rpm"] = speed_rpm;
  j["operating_point"]["displacement_fraction"] = fraction;
  return parse_case(j, "test", VDVP_SOURCE_DIR);
}

// A short free-stator run: a control-pressure step moves the stator off its stop.
Case free_case() {
  nlohmann::json j = testing::table2_json();
  j["model"]["stator"] = {{"mode", "free"},
                          {"p_D_bar", {{0.0, 0.0}, {0.002, 0.0}, {0.0021, 4.0}, {1.0, 4.0}}}};
  j["model"]["run"] = {{"duration_s", 0.02}};
  return parse_case(j, "test", VDVP_SOURCE_DIR);
}

// Every summary number and solver counter of two runs, bit for bit (wall times aside).
void expect_identical(const Case& c, const SimulationResult& a, const SimulationResult& b) {
  const auto sa = a.scalars(c), sb = b.scalars(c);
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t i = 0; i < sa.size(); ++i) {
    if (sa[i].first == "wall_time_s") continue;
    EXPECT_EQ(sa[i].second, sb[i].second) << sa[i].first;
  }
  EXPECT_EQ(a.solver.steps, b.solver.steps);
  EXPECT_EQ(a.solver.rhs_evals, b.solver.rhs_evals);
  EXPECT_EQ(a.beta_final, b.beta_final);
}

// Two cases of one pump: one row set, its two rows around beta built once, one area table.
TEST(TableCache, CasesOfOnePumpShareOneBuild) {
  TableCache cache;
  const Case a = locked_case(1500, 0.5), b = locked_case(3000, 0.5);
  auto ga = cache.geometry(a);
  auto aa = cache.areas(*a.pump, a.run.tables);
  auto gb = cache.geometry(b);
  auto ab = cache.areas(*b.pump, b.run.tables);
  TableCacheStats s = cache.stats();
  EXPECT_EQ(s.row_sets, 1);
  EXPECT_EQ(s.rows_built, 2);
  EXPECT_EQ(s.area_builds, 1);
  EXPECT_EQ(s.geometry_requests, 2);
  EXPECT_EQ(s.area_requests, 2);
  EXPECT_EQ(aa, ab);
  EXPECT_EQ(ga->rows(), gb->rows());
  EXPECT_EQ(ga, gb);  // one beta: one blend, shared
  EXPECT_EQ(s.blends_built, 1);
  // Another beta between the same two rows (row width 0.056 deg) reuses them; a far one adds two.
  cache.geometry(locked_case(1500, 0.5 + 0.3 / 100));
  EXPECT_EQ(cache.stats().rows_built, 2);
  cache.geometry(locked_case(1500, 0.9));
  EXPECT_EQ(cache.stats().rows_built, 4);
  EXPECT_EQ(cache.stats().bytes, 4 * ga->rows()->row_bytes());
  EXPECT_EQ(cache.stats().blends_built, 3);
}

// Through the cache or built for the case alone: the same result to the last bit.
TEST(TableCache, LockedResultIdenticalWithAndWithoutCache) {
  TableCache cache;
  const Case warm = locked_case(2000, 0.77);  // fills the rows first, from another case
  cache.geometry(warm);
  const Case c = locked_case(1500, 0.77);
  const SimulationResult own = simulate(c);
  const SimulationResult cached =
      simulate(c, {}, cache.geometry(c), cache.areas(*c.pump, c.run.tables));
  expect_identical(c, own, cached);
}

// The free stator's whole table is one cached object: a second run builds no row and gives the
// result of a run with its own tables.
TEST(TableCache, FreeStatorTableCachedAcrossCases) {
  TableCache cache;
  const Case c = free_case();
  auto g1 = cache.geometry(c);
  const SimulationResult first = simulate(c, {}, g1, cache.areas(*c.pump, c.run.tables));
  const int built = cache.stats().rows_built;
  EXPECT_GT(built, 2);                    // the stator moved through several rows
  EXPECT_LT(built, c.run.tables.n_beta);  // but not the whole stroke: rows are built on demand
  // and of most rows only the blocks the stator read while crossing them
  const int64_t blocks = cache.stats().blocks_built;
  EXPECT_LT(blocks, built * g1->n_dc() * g1->rows()->n_blocks() / 2);
  EXPECT_LT(first.beta_final, c.pump->geometry.beta_max - 0.1 * kDeg);
  auto g2 = cache.geometry(c);
  EXPECT_EQ(g1, g2);
  const SimulationResult second = simulate(c, {}, g2, cache.areas(*c.pump, c.run.tables));
  EXPECT_EQ(cache.stats().rows_built, built);
  EXPECT_EQ(cache.stats().blocks_built, blocks);
  EXPECT_EQ(cache.stats().row_sets, 1);
  expect_identical(c, first, second);
  expect_identical(c, simulate(c), second);
}

// Threads asking for one key at once: one row set, two rows, one area table.
TEST(TableCache, ParallelLookupsOfOneKeyBuildOnce) {
  TableCache cache;
  const Case c = locked_case(1500, 0.3);
  std::vector<std::shared_ptr<const GeometryTables>> geo(8);
  std::vector<std::shared_ptr<const AreaTable>> areas(8);
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i)
    threads.emplace_back([&, i] {
      geo[i] = cache.geometry(c);
      areas[i] = cache.areas(*c.pump, c.run.tables);
    });
  for (auto& t : threads) t.join();
  const TableCacheStats s = cache.stats();
  EXPECT_EQ(s.row_sets, 1);
  EXPECT_EQ(s.rows_built, 2);
  EXPECT_EQ(s.area_builds, 1);
  EXPECT_EQ(s.blends_built, 1);
  for (int i = 1; i < 8; ++i) {
    EXPECT_EQ(geo[i], geo[0]);
    EXPECT_EQ(areas[i], areas[0]);
  }
}

// Keys: any geometry or option difference separates tables; the oil does not.
TEST(TableCache, KeysFollowTheTableInputs) {
  const Case c = locked_case(1500, 0.5);
  const Pump& p = *c.pump;
  const TableOptions o = c.run.tables;
  PumpGeometry g2 = p.geometry;
  g2.alpha[3] += 1e-12;
  EXPECT_NE(geometry_key(p.geometry, o), geometry_key(g2, o));
  TableOptions o2 = o;
  o2.n_beta = 50;
  EXPECT_NE(geometry_key(p.geometry, o), geometry_key(p.geometry, o2));
  Pump q = p;
  q.ports.delivery.max_area_m2 *= 1.01;
  EXPECT_NE(area_key(p, o), area_key(q, o));
  Pump r = p;
  r.oil = nullptr;
  r.fingerprint = "another oil";
  EXPECT_EQ(area_key(p, o), area_key(r, o));
  EXPECT_EQ(geometry_key(p.geometry, o), geometry_key(r.geometry, o));
}

// Over its byte budget the cache drops the least recently used row set; a holder keeps using it.
TEST(TableCache, MemoryIsBounded) {
  const Case c = locked_case(1500, 0.5);
  auto probe = std::make_shared<const GeometryRows>(c.pump->geometry, c.run.tables);
  TableCache cache(3 * probe->row_bytes());
  auto first = cache.geometry(c);  // 2 rows
  TableOptions other = c.run.tables;
  other.n_beta = 50;
  auto rows2 = cache.rows(c.pump->geometry, other);
  rows2->build_row(0);
  rows2->build_row(1);  // 4 rows held: over budget from the next acquisition on
  cache.rows(c.pump->geometry, other);
  const TableCacheStats s = cache.stats();
  EXPECT_EQ(s.evicted_row_sets, 1);
  EXPECT_EQ(s.bytes, 2 * probe->row_bytes());
  EXPECT_EQ(s.rows_built, 4);  // counted also for the dropped set
  EXPECT_EQ(s.blocks_built, 4 * probe->n_dc() * probe->n_blocks());
  double out[kGeoCount];
  first->lookup(0, 0.1, c.op.beta, out);  // still valid
  EXPECT_GT(out[kV], 0);
  // Asking again for the dropped key makes a new set.
  cache.geometry(c);
  EXPECT_EQ(cache.stats().row_sets, 3);
}

}  // namespace
}  // namespace vdvp::engine

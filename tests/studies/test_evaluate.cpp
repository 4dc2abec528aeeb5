#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "engine/table_cache.hpp"
#include "studies/batch.hpp"
#include "studies/evaluate.hpp"
#include "studies/study.hpp"

namespace vdvp::studies {
namespace {

// Four points of the shipped surrogate DOE: two displacement levels, two speeds each.
std::vector<BatchJob> four_jobs() {
  const Study s = load_study(std::string(VDVP_SOURCE_DIR) + "/studies/doe/surrogate.json");
  std::vector<BatchJob> jobs;
  for (const size_t i : {0u, 1u, 16u, 17u}) {
    BatchJob j;
    j.point = s.points.at(i);
    j.point.index = static_cast<int64_t>(jobs.size());
    jobs.push_back(std::move(j));
  }
  return jobs;
}

std::vector<CaseOutcome> run(const std::vector<BatchJob>& jobs, int threads) {
  MemorySink sink(jobs.size());
  BatchOptions bo;
  bo.threads = threads;
  bo.quiet = true;
  bo.handle_signals = false;
  run_batch(jobs, engine_evaluator(), sink, bo);
  std::vector<CaseOutcome> out;
  for (const auto& o : sink.outcomes()) {
    EXPECT_TRUE(o.has_value());
    if (o) out.push_back(*o);
  }
  return out;
}

// The evaluator takes its tables from the process cache: the cases of a study share one row set
// and one area table, and the outcomes are the same to the bit with 1 and 2 threads (and with the
// tables already cached or not).
TEST(EngineEvaluator, SharedTablesAndDeterministicAcrossThreads) {
  const std::vector<BatchJob> jobs = four_jobs();
  const engine::TableCacheStats before = engine::TableCache::process().stats();
  const std::vector<CaseOutcome> one = run(jobs, 1);
  const engine::TableCacheStats mid = engine::TableCache::process().stats();
  EXPECT_LE(mid.row_sets - before.row_sets, 1);
  EXPECT_LE(mid.area_builds - before.area_builds, 1);
  EXPECT_LE(mid.rows_built - before.rows_built, 4);  // two betas, two rows each
  EXPECT_EQ(mid.geometry_requests - before.geometry_requests, 4);
  const std::vector<CaseOutcome> two = run(jobs, 2);
  const engine::TableCacheStats after = engine::TableCache::process().stats();
  EXPECT_EQ(after.rows_built, mid.rows_built);  // everything cached the second time
  EXPECT_EQ(after.area_builds, mid.area_builds);
  ASSERT_EQ(one.size(), jobs.size());
  ASSERT_EQ(two.size(), jobs.size());
  for (size_t i = 0; i < jobs.size(); ++i) {
    EXPECT_EQ(one[i].status, "done") << one[i].error;
    ASSERT_EQ(one[i].scalars.size(), two[i].scalars.size());
    for (size_t k = 0; k < one[i].scalars.size(); ++k) {
      EXPECT_EQ(one[i].scalars[k].first, two[i].scalars[k].first);
      EXPECT_EQ(one[i].scalars[k].second, two[i].scalars[k].second)
          << "case " << i << " " << one[i].scalars[k].first;
    }
    EXPECT_EQ(one[i].solver, two[i].solver);
  }
}

}  // namespace
}  // namespace vdvp::studies

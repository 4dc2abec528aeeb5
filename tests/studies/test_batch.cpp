// run_batch on jobs built in code (no study file): stored, interrupted, resumed; outcomes in
// memory; the store and memory chained.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <mutex>
#include <set>
#include <thread>

#include "common/error.hpp"
#include "studies/batch.hpp"
#include "tests/studies/sweep_fixture.hpp"

namespace vdvp::studies {
namespace {

using namespace testing;

constexpr int kJobs = 20;
constexpr int64_t kThrows = 13;  // the one job whose evaluation throws
constexpr const char* kModel = "batch-test-1";

std::vector<BatchJob> code_jobs() {
  std::vector<BatchJob> jobs;
  for (int i = 0; i < kJobs; ++i) {
    const double x = 0.5 * i, y = static_cast<double>(i % 3);
    jobs.push_back(make_job(i, {{"x", x}, {"y", y}, {"kind", "optimiser generation"}},
                            {{"x", x}, {"y", y}}, kModel));
  }
  return jobs;
}

// Slow for every 5th job, throws for kThrows; records which jobs it evaluated and asks the
// batch to stop once `stop_after` evaluations began (0 = never).
struct Recorder {
  std::mutex mu;
  std::set<int64_t> seen;
  std::atomic<int> calls{0};
};

Evaluator code_evaluator(Recorder& rec, int stop_after = 0) {
  return [&rec, stop_after](const DesignPoint& p) {
    {
      std::lock_guard lk(rec.mu);
      rec.seen.insert(p.index);
    }
    if (rec.calls.fetch_add(1) + 1 == stop_after) request_stop(SIGTERM);
    if (p.index % 5 == 2) std::this_thread::sleep_for(std::chrono::milliseconds(30));
    if (p.index == kThrows) throw SolverError("job 13 diverged");
    const double x = p.resolved_case.at("x").get<double>();
    const double y = p.resolved_case.at("y").get<double>();
    CaseOutcome o;
    o.scalars = {{"idx", static_cast<double>(p.index)}, {"sq", x * x + y}};  // name order
    o.solver = {{"steps", p.index * 3}};
    return o;
  };
}

BatchOptions quiet(int threads) {
  BatchOptions o;
  o.name = "gen";
  o.threads = threads;
  o.quiet = true;
  return o;
}

StoreSinkOptions sink_options(bool recall = false) {
  StoreSinkOptions o;
  o.writer.max_delay_ms = 10;
  o.recall = recall;
  o.study = "gen";
  return o;
}

// One run of the batch into the database at `db`; the run is closed as run_sweep closes it.
BatchSummary stored_run(const std::string& db, const Evaluator& eval, int threads,
                        bool retry_failed = true) {
  results::Store store(db);
  results::RunSpec rs;
  rs.threads = threads;
  rs.retry_failed = retry_failed;
  const auto jobs = code_jobs();
  const results::RunPlan plan = store_batch(store, "gen", jobs, kModel, rs, false, {{"gen", 4}});
  StoreSink sink(store, plan, sink_options());
  const BatchSummary s = run_batch(jobs, eval, sink, quiet(threads));
  store.finish_run(plan.run_id, s.interrupted, s.done, s.failed);
  return s;
}

// What the database holds of every case, without timing and run bookkeeping.
std::vector<std::string> stored(const std::string& db) {
  results::StoreOptions so;
  so.read_only = true;
  results::Store store(db, so);
  std::vector<std::string> rows;
  for (const auto& c : store.list_cases("gen")) {
    nlohmann::json j = {{"idx", c.index},     {"key", c.key},
                        {"status", c.status}, {"class", c.exit_class},
                        {"error", c.error},   {"params", c.params},
                        {"solver", c.solver}, {"attempts_ok", c.attempts >= 1}};
    for (const auto& [n, v] : c.factors) j["f_" + n] = v ? *v : -1e300;
    for (const auto& [n, v] : c.scalars) j["s_" + n] = v ? *v : -1e300;
    rows.push_back(j.dump());
  }
  return rows;
}

std::set<int64_t> not_done(const std::string& db) {
  results::StoreOptions so;
  so.read_only = true;
  results::Store store(db, so);
  std::set<int64_t> out;
  for (const auto& c : store.list_cases("gen"))
    if (c.status != "done") out.insert(c.index);
  return out;
}

TEST(Batch, InterruptedAndResumedEqualsAnUninterruptedRunOnOneAndTwoThreads) {
  TempDir dir;
  std::vector<std::string> reference;
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    const std::string full = dir.file("full" + std::to_string(threads) + ".db");
    Recorder all;
    const BatchSummary whole = stored_run(full, code_evaluator(all), threads);
    EXPECT_FALSE(whole.interrupted);
    EXPECT_EQ(whole.total, kJobs);
    EXPECT_EQ(whole.done, kJobs - 1);
    EXPECT_EQ(whole.failed, 1);
    EXPECT_EQ(all.seen.size(), static_cast<size_t>(kJobs));

    const std::string db = dir.file("resumed" + std::to_string(threads) + ".db");
    Recorder first;
    const BatchSummary cut = stored_run(db, code_evaluator(first, 6), threads);
    EXPECT_TRUE(cut.interrupted);
    EXPECT_EQ(cut.signal, SIGTERM);
    EXPECT_GE(cut.done + cut.failed, 6);
    EXPECT_LT(cut.done + cut.failed, kJobs);
    const std::set<int64_t> missing = not_done(db);
    EXPECT_EQ(static_cast<int64_t>(missing.size()), kJobs - cut.done);

    Recorder second;
    const BatchSummary rest = stored_run(db, code_evaluator(second), threads);
    EXPECT_FALSE(rest.interrupted);
    EXPECT_EQ(second.seen, missing);  // only what was not done, each once
    EXPECT_EQ(second.calls.load(), static_cast<int>(missing.size()));
    EXPECT_EQ(rest.skipped, cut.done);
    EXPECT_EQ(rest.done + rest.failed, static_cast<int64_t>(missing.size()));

    // The failure stayed with its job; everything else is done.
    EXPECT_EQ(not_done(db), std::set<int64_t>{kThrows});
    const auto rows = stored(db);
    EXPECT_EQ(rows, stored(full));
    ASSERT_EQ(rows.size(), static_cast<size_t>(kJobs));
    const auto failed = nlohmann::json::parse(rows[kThrows]);
    EXPECT_EQ(failed["class"], "solver_failure");
    EXPECT_EQ(failed["error"], "job 13 diverged");
    const auto ok = nlohmann::json::parse(rows[4]);
    EXPECT_EQ(ok["s_sq"], 2.0 * 2.0 + 1.0);
    EXPECT_EQ(ok["f_x"], 2.0);
    if (reference.empty())
      reference = rows;
    else
      EXPECT_EQ(rows, reference);  // 1 and 2 threads store the same
  }
}

TEST(Batch, StoredBatchIsRegisteredAsAProgrammaticStudy) {
  TempDir dir;
  Recorder rec;
  stored_run(dir.file("b.db"), code_evaluator(rec), 2);
  results::Store store(dir.file("b.db"));
  const auto info = store.study("gen");
  EXPECT_EQ(info.factor_columns, (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(info.n_cases, kJobs);
  const auto def = nlohmann::json::parse(info.definition);
  EXPECT_EQ(def.at("programmatic_batch"), true);
  EXPECT_EQ(def.at("definition").at("gen"), 4);
  EXPECT_EQ(info.model_version, kModel);
  EXPECT_TRUE(info.finished_at.has_value());  // nothing pending: a failed case counts as evaluated
  EXPECT_EQ(info.status_counts.at("failed"), 1);
}

TEST(Batch, KeptFailuresAreSkippedAndRetriedOnesRedone) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  Recorder a, b, c;
  stored_run(db, code_evaluator(a), 2);
  const BatchSummary kept = stored_run(db, code_evaluator(b), 2, /*retry_failed=*/false);
  EXPECT_EQ(kept.skipped, kJobs);
  EXPECT_TRUE(b.seen.empty());
  const BatchSummary retried = stored_run(db, code_evaluator(c), 2);
  EXPECT_EQ(retried.skipped, kJobs - 1);
  EXPECT_EQ(c.seen, std::set<int64_t>{kThrows});
  EXPECT_EQ(retried.failed, 1);
}

TEST(Batch, MemorySinkReturnsOutcomesInIndexOrder) {
  std::vector<BatchJob> jobs = code_jobs();
  for (auto& j : jobs) j.key.clear();  // memory only: no keys needed
  for (int threads : {1, 2}) {
    Recorder rec;
    MemorySink memory(jobs.size());
    const BatchSummary s = run_batch(jobs, code_evaluator(rec), memory, quiet(threads));
    EXPECT_EQ(s.done, kJobs - 1);
    EXPECT_EQ(s.failed, 1);
    ASSERT_EQ(memory.outcomes().size(), static_cast<size_t>(kJobs));
    for (int64_t i = 0; i < kJobs; ++i) {
      const auto& o = memory.outcomes()[static_cast<size_t>(i)];
      ASSERT_TRUE(o.has_value()) << i;
      if (i == kThrows) {
        EXPECT_EQ(o->status, "failed");
        EXPECT_EQ(o->exit_class, "solver_failure");
        continue;
      }
      EXPECT_EQ(o->status, "done");
      ASSERT_EQ(o->scalars.size(), 2u);
      EXPECT_EQ(o->scalars[0].second, static_cast<double>(i));
      EXPECT_EQ(o->solver.at("steps"), i * 3);
    }
  }
}

TEST(Batch, ChainedSinkStoresAndHandsBackEveryOutcomeAlsoOnResume) {
  TempDir dir;
  const std::string db = dir.file("c.db");
  Recorder first;
  const BatchSummary cut = stored_run(db, code_evaluator(first, 5), 2);
  ASSERT_TRUE(cut.interrupted);

  // Resume with the store as resume authority and the outcomes also in memory.
  const auto jobs = code_jobs();
  results::Store store(db);
  const results::RunPlan plan = store_batch(store, "gen", jobs, kModel, {}, false, {{"gen", 4}});
  StoreSink to_store(store, plan, sink_options(/*recall=*/true));
  MemorySink memory(jobs.size());
  ChainSink both({&to_store, &memory});
  Recorder second;
  const BatchSummary rest = run_batch(jobs, code_evaluator(second), both, quiet(2));
  store.finish_run(plan.run_id, rest.interrupted, rest.done, rest.failed);
  EXPECT_EQ(rest.skipped, cut.done);
  EXPECT_EQ(static_cast<int64_t>(second.seen.size()), kJobs - cut.done);

  // In memory: every job, the skipped ones recalled from the store, equal to a fresh evaluation.
  Recorder fresh;
  MemorySink reference(jobs.size());
  run_batch(jobs, code_evaluator(fresh), reference, quiet(1));
  for (size_t i = 0; i < jobs.size(); ++i) {
    SCOPED_TRACE("job " + std::to_string(i));
    const auto& got = memory.outcomes()[i];
    const auto& want = reference.outcomes()[i];
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(got->status, want->status);
    EXPECT_EQ(got->exit_class, want->exit_class);
    EXPECT_EQ(got->error, want->error);
    EXPECT_EQ(got->scalars, want->scalars);
    EXPECT_EQ(got->solver, want->solver);
  }
  EXPECT_EQ(not_done(db), std::set<int64_t>{kThrows});
}

TEST(Batch, JobsOutOfOrderOrNoEvaluatorAreBadInput) {
  auto jobs = code_jobs();
  MemorySink memory(jobs.size());
  EXPECT_THROW(run_batch(jobs, Evaluator{}, memory, quiet(1)), InputError);
  std::swap(jobs[2], jobs[3]);
  Recorder rec;
  EXPECT_THROW(run_batch(jobs, code_evaluator(rec), memory, quiet(1)), InputError);
  EXPECT_TRUE(rec.seen.empty());
  TempDir dir;
  results::Store store(dir.file("x.db"));
  EXPECT_THROW(store_batch(store, "gen", jobs, kModel, {}), InputError);
  jobs = code_jobs();
  jobs[7].key.clear();
  EXPECT_THROW(store_batch(store, "gen", jobs, kModel, {}), InputError);
}

TEST(Batch, ASinkErrorStopsTheBatchAndIsRethrown) {
  struct Broken : BatchSink {
    std::atomic<int> n{0};
    void finished(const BatchJob&, CaseOutcome&&) override {
      if (n.fetch_add(1) == 3) throw std::runtime_error("disk full");
    }
  } broken;
  Recorder rec;
  EXPECT_THROW(run_batch(code_jobs(), code_evaluator(rec), broken, quiet(2)), std::runtime_error);
  EXPECT_LT(rec.seen.size(), static_cast<size_t>(kJobs));
}

}  // namespace
}  // namespace vdvp::studies

// A 3-rank MPI sweep (mpirun on this test binary; the ranks run the sweep from MpiChild's
// SetUp and exit) must store exactly what a local run stores.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "common/error.hpp"
#include "results/store.hpp"
#include "studies/mpi_runner.hpp"
#include "studies/runner.hpp"
#include "tests/studies/sweep_fixture.hpp"

namespace vdvp::studies {
namespace {

using namespace testing;

constexpr int64_t kCases = 80;

SyntheticOptions evaluator_options() {
  SyntheticOptions so;
  so.sleep_ms = 1;
  so.fail_every = 9;  // failures travel through MPI too
  so.profiles = true;
  return so;
}

Study mpi_study() {
  Study st = synthetic_study(kCases, "mpi");
  st.record_profiles = true;
  return st;
}

SweepOptions options(const std::string& db, int threads) {
  SweepOptions o;
  o.db_path = db;
  o.threads = threads;
  o.quiet = true;
  o.model_version = kSyntheticModelVersion;
  return o;
}

// The points of mpi_study() as jobs of a batch that is not a study.
std::vector<BatchJob> mpi_jobs() {
  std::vector<BatchJob> jobs;
  for (const auto& p : mpi_study().points)
    jobs.push_back(make_job(p.index, p.resolved_case, p.factors, kSyntheticModelVersion));
  return jobs;
}

BatchOptions batch_options(int threads) {
  BatchOptions o;
  o.threads = threads;
  o.quiet = true;
  return o;
}

// run_batch (or run_batch_mpi) of mpi_jobs() into `db` as batch "mpibatch", the outcomes also
// in memory. Only rank 0 touches the database. 0 = every outcome reached the memory sink.
int stored_batch(const std::string& db, int threads, bool mpi) {
  const bool rank0 = [] {
    const char* r = std::getenv("OMPI_COMM_WORLD_RANK");
    return r == nullptr || std::string(r) == "0";
  }();
  const auto jobs = mpi_jobs();
  const Evaluator eval = synthetic_evaluator(evaluator_options());
  MemorySink memory(jobs.size());
  if (!rank0) {
#ifdef VDVP_HAVE_MPI
    run_batch_mpi(jobs, eval, memory, batch_options(threads));  // workers ignore the sink
#endif
    return 0;
  }
  results::Store store(db);
  results::RunSpec rs;
  rs.threads = threads;
  const auto plan = store_batch(store, "mpibatch", jobs, kSyntheticModelVersion, rs, true);
  StoreSinkOptions so;
  so.keep_profiles = true;
  so.recall = true;  // skipped jobs' outcomes reach the memory sink too
  so.study = "mpibatch";
  StoreSink to_store(store, plan, so);
  ChainSink both({&to_store, &memory});
  BatchSummary s;
#ifdef VDVP_HAVE_MPI
  if (mpi) s = run_batch_mpi(jobs, eval, both, batch_options(threads));
#endif
  if (!mpi) s = run_batch(jobs, eval, both, batch_options(threads));
  store.finish_run(plan.run_id, s.interrupted, s.done, s.failed);
  for (const auto& o : memory.outcomes())
    if (!o) return 5;
  return s.interrupted ? 1 : 0;
}

#ifdef VDVP_HAVE_MPI
class MpiChild : public ::testing::Environment {
 public:
  void SetUp() override {
    if (const char* db = std::getenv("VDVP_MPI_BATCH_DB")) {
      int code = 0;
      {
        // Two generations under one session (MPI cannot be initialised twice); the second
        // resumes: done jobs come back from the store, the failed ones are evaluated again.
        MpiSession session;
        code = stored_batch(db, 1, true);
        if (code == 0) code = stored_batch(db, 1, true);
      }
      std::_Exit(code);
    }
    const char* db = std::getenv("VDVP_MPI_CHILD_DB");
    if (db == nullptr) return;
    int code = 0;
    try {
      code = sweep_exit_code(
          run_sweep_mpi(mpi_study(), synthetic_evaluator(evaluator_options()), options(db, 1)));
    } catch (const InputError&) {
      code = exit_code::bad_input;
    }
    std::_Exit(code);
  }
};
[[maybe_unused]] ::testing::Environment* const mpi_child =
    ::testing::AddGlobalTestEnvironment(new MpiChild);

int mpirun(int ranks, const std::string& db, const std::string& var = "VDVP_MPI_CHILD_DB") {
  std::vector<std::string> argv = {"mpirun", "--quiet", "--oversubscribe", "-np",
                                   std::to_string(ranks)};
  if (geteuid() == 0) argv.insert(argv.begin() + 1, "--allow-run-as-root");
  argv.push_back(self_exe());
  const pid_t pid = spawn(argv, {var + "=" + db});
  return pid > 0 ? wait_exit(pid) : -1;
}
#endif

TEST(Mpi, ThreeRanksStoreExactlyWhatALocalRunStores) {
#ifndef VDVP_HAVE_MPI
  GTEST_SKIP() << "built without MPI";
#else
  TempDir dir;
  const SweepSummary local = run_sweep(mpi_study(), synthetic_evaluator(evaluator_options()),
                                       options(dir.file("local.db"), 2));
  EXPECT_EQ(sweep_exit_code(local), exit_code::solver_failure);  // the deliberate failures

  EXPECT_EQ(mpirun(3, dir.file("mpi.db")), exit_code::solver_failure);
  const std::string a = export_without_timing(dir.file("local.db"), "mpi");
  const std::string b = export_without_timing(dir.file("mpi.db"), "mpi");
  EXPECT_EQ(a, b);
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), kCases + 1);

  results::StoreOptions ro;
  ro.read_only = true;
  results::Store s1(dir.file("local.db"), ro), s2(dir.file("mpi.db"), ro);
  EXPECT_EQ(s2.db().scalar_int("SELECT ranks FROM runs"), 3);
  EXPECT_EQ(s2.db().scalar_int("SELECT count(*) FROM runs WHERE status='finished'"), 1);
  EXPECT_EQ(s1.db().scalar_int("SELECT count(*) FROM profiles"),
            s2.db().scalar_int("SELECT count(*) FROM profiles"));
  {  // Profile BLOBs are byte-identical. (Scoped: a live statement pins the read snapshot.)
    auto q1 = s1.db().prepare("SELECT case_id, data FROM profiles ORDER BY case_id");
    auto q2 = s2.db().prepare("SELECT case_id, data FROM profiles ORDER BY case_id");
    while (q1.step()) {
      ASSERT_TRUE(q2.step());
      EXPECT_EQ(q1.col_int(0), q2.col_int(0));
      EXPECT_EQ(q1.col_blob(1), q2.col_blob(1));
    }
    EXPECT_FALSE(q2.step());
  }

  // A second MPI run resumes: only the failed cases are evaluated again (and fail again).
  EXPECT_EQ(mpirun(3, dir.file("mpi.db")), exit_code::solver_failure);
  EXPECT_EQ(s2.db().scalar_int("SELECT count(*) FROM cases WHERE attempts = 2"),
            s2.db().scalar_int("SELECT count(*) FROM cases WHERE status = 'failed'"));
  EXPECT_EQ(s2.db().scalar_int("SELECT count(*) FROM cases"), kCases);
#endif
}

TEST(Mpi, ABatchThatIsNotAStudyRunsAcrossRanksAsLocally) {
#ifndef VDVP_HAVE_MPI
  GTEST_SKIP() << "built without MPI";
#else
  TempDir dir;
  EXPECT_EQ(stored_batch(dir.file("local.db"), 2, false), 0);
  EXPECT_EQ(mpirun(3, dir.file("mpi.db"), "VDVP_MPI_BATCH_DB"), 0);
  const std::string a = export_without_timing(dir.file("local.db"), "mpibatch");
  EXPECT_EQ(a, export_without_timing(dir.file("mpi.db"), "mpibatch"));
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), kCases + 1);
  results::StoreOptions ro;
  ro.read_only = true;
  results::Store s(dir.file("mpi.db"), ro);
  EXPECT_EQ(s.db().scalar_int("SELECT count(*) FROM cases WHERE status='failed'"), kCases / 9);
  EXPECT_EQ(s.db().scalar_int("SELECT count(*) FROM runs WHERE status='finished'"), 2);
  EXPECT_EQ(s.db().scalar_int("SELECT count(*) FROM cases WHERE attempts = 2"), kCases / 9);
  EXPECT_EQ(s.db().scalar_int("SELECT count(*) FROM profiles"),
            s.db().scalar_int("SELECT count(*) FROM cases WHERE status='done'"));
#endif
}

TEST(Mpi, BadDatabaseIsReportedByEveryRank) {
#ifndef VDVP_HAVE_MPI
  GTEST_SKIP() << "built without MPI";
#else
  TempDir dir;
  results::testing::write_text(dir.file("notes.db"), "not a database\n");
  EXPECT_EQ(mpirun(3, dir.file("notes.db")), exit_code::bad_input);
  EXPECT_EQ(results::testing::read_text(dir.file("notes.db")), "not a database\n");
#endif
}

TEST(Mpi, LaunchIsDetectedFromTheEnvironment) {
  // This test process was not started by mpirun (the children exit before any test).
  EXPECT_FALSE(launched_by_mpi());
}

}  // namespace
}  // namespace vdvp::studies

// SIGKILL a sweep at arbitrary moments, then resume: nothing lost, nothing duplicated. The
// child is this test binary re-executed with VDVP_KILL_CHILD_DB set (see KillChild), so no
// extra program or CLI build is needed.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "results/store.hpp"
#include "studies/runner.hpp"
#include "tests/studies/sweep_fixture.hpp"

namespace vdvp::studies {
namespace {

using namespace testing;

constexpr int64_t kCases = 300;

SweepOptions child_options(const std::string& db) {
  SweepOptions o;
  o.db_path = db;
  o.threads = 2;
  o.quiet = true;
  o.model_version = kSyntheticModelVersion;
  o.writer.batch_size = 16;  // many small transactions: more moments to be killed in
  o.writer.max_delay_ms = 10;
  return o;
}

SyntheticOptions child_evaluator_options() {
  SyntheticOptions so;
  so.sleep_ms = 2;  // ~1 s for the whole study on 2 threads
  so.profiles = true;
  return so;
}

// In the child, the sweep runs from a gtest environment's SetUp (after main started, so every
// static object exists) and the process exits there, before any test.
class KillChild : public ::testing::Environment {
 public:
  void SetUp() override {
    const char* db = std::getenv("VDVP_KILL_CHILD_DB");
    if (db == nullptr) return;
    Study st = synthetic_study(kCases, "killme");
    st.record_profiles = true;
    const SweepSummary s =
        run_sweep(st, synthetic_evaluator(child_evaluator_options()), child_options(db));
    std::_Exit(sweep_exit_code(s));
  }
};
[[maybe_unused]] ::testing::Environment* const kill_child =
    ::testing::AddGlobalTestEnvironment(new KillChild);

int64_t done_count(const std::string& db) {
  try {
    results::StoreOptions so;
    so.read_only = true;
    so.busy_timeout_ms = 1000;
    results::Store s(db, so);
    auto info = s.find_study("killme");
    return info ? info->status_counts.at("done") : 0;
  } catch (const std::exception&) {
    return 0;  // not created yet
  }
}

// Starts a child sweep and SIGKILLs it once at least `target` cases are done. Returns false
// if the child finished (or died) before that.
bool run_and_kill(const std::string& db, int64_t target, int* exit_code) {
  const pid_t pid = spawn({self_exe()}, {"VDVP_KILL_CHILD_DB=" + db});
  if (pid <= 0) return false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      *exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      return false;
    }
    if (done_count(db) >= target) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  kill(pid, SIGKILL);
  *exit_code = wait_exit(pid);
  return *exit_code == 128 + SIGKILL;
}

void expect_consistent(const std::string& db) {
  results::StoreOptions so;
  so.read_only = true;
  results::Store s(db, so);
  auto& d = s.db();
  auto ic = d.prepare("PRAGMA integrity_check");
  ASSERT_TRUE(ic.step());
  EXPECT_EQ(ic.col_text(0), "ok");
  EXPECT_EQ(d.scalar_int("SELECT count(*) FROM cases"), kCases);
  EXPECT_EQ(d.scalar_int("SELECT count(DISTINCT key) FROM cases"), kCases);
  // A done case has all its outputs, anything else none: no half-written case.
  EXPECT_EQ(d.scalar_int("SELECT count(*) FROM cases c WHERE status='done' AND "
                         "(SELECT count(*) FROM scalars WHERE case_id=c.case_id) <> 4"),
            0);
  EXPECT_EQ(d.scalar_int("SELECT count(*) FROM cases c WHERE status='done' AND "
                         "(SELECT count(*) FROM profiles WHERE case_id=c.case_id) <> 1"),
            0);
  EXPECT_EQ(d.scalar_int("SELECT count(*) FROM scalars x JOIN cases c USING(case_id) "
                         "WHERE c.status <> 'done'"),
            0);
}

TEST(KillResume, SigkillAtAnyMomentThenResumeCompletesExactlyTheMissingCases) {
  TempDir dir;
  const std::string db = dir.file("kill.db");
  int64_t done_before = 0;
  for (int64_t target : {30, 110, 190}) {
    int code = 0;
    ASSERT_TRUE(run_and_kill(db, target, &code))
        << "the child ended (exit " << code << ") before it could be killed at " << target;
    expect_consistent(db);
    const int64_t now = done_count(db);
    EXPECT_GE(now, done_before);  // committed cases stay committed
    EXPECT_LT(now, kCases);
    done_before = now;
  }
  // Resume in-process, counting what is evaluated.
  Study st = synthetic_study(kCases, "killme");
  st.record_profiles = true;
  std::atomic<int64_t> evaluated{0};
  const Evaluator base = synthetic_evaluator(child_evaluator_options());
  SweepOptions o = child_options(db);
  const SweepSummary s = run_sweep(
      st,
      [&](const DesignPoint& p) {
        ++evaluated;
        return base(p);
      },
      o);
  EXPECT_FALSE(s.interrupted);
  EXPECT_EQ(s.skipped, done_before);
  EXPECT_EQ(s.done, kCases - done_before);
  EXPECT_EQ(evaluated.load(), kCases - done_before);
  expect_consistent(db);
  EXPECT_EQ(done_count(db), kCases);

  results::StoreOptions so;
  so.read_only = true;
  results::Store store(db, so);
  const auto rows = store.select_scalars("killme", {"syn_sum"});
  ASSERT_EQ(rows.size(), static_cast<size_t>(kCases));
  for (int64_t i = 0; i < kCases; ++i)
    EXPECT_DOUBLE_EQ(rows[static_cast<size_t>(i)].values.at("syn_sum"), expected_syn_sum(st, i));
  EXPECT_EQ(store.db().scalar_int("SELECT count(*) FROM runs WHERE status='aborted'"), 3);
  EXPECT_EQ(store.db().scalar_int("SELECT count(*) FROM runs WHERE status='finished'"), 1);
  EXPECT_TRUE(store.study("killme").finished_at.has_value());
}

TEST(KillResume, SigtermStopsCleanlyWithExitCode143) {
  TempDir dir;
  const std::string db = dir.file("term.db");
  const pid_t pid = spawn({self_exe()}, {"VDVP_KILL_CHILD_DB=" + db});
  ASSERT_GT(pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (done_count(db) < 20 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 143);
  expect_consistent(db);
  results::StoreOptions so;
  so.read_only = true;
  results::Store store(db, so);
  EXPECT_EQ(store.db().scalar_int("SELECT count(*) FROM runs WHERE status='interrupted'"), 1);
  EXPECT_EQ(store.study("killme").status_counts.at("running"), 0);
  EXPECT_FALSE(store.study("killme").finished_at.has_value());
  EXPECT_LT(store.study("killme").status_counts.at("done"), kCases);
}

}  // namespace
}  // namespace vdvp::studies

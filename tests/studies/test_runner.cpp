#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <memory>
#include <mutex>
#include <set>

#include "common/error.hpp"
#include "studies/runner.hpp"
#include "tests/studies/sweep_fixture.hpp"

namespace vdvp::studies {
namespace {

using namespace testing;

SweepOptions quiet_options(const std::string& db, int threads = 2) {
  SweepOptions o;
  o.db_path = db;
  o.threads = threads;
  o.quiet = true;
  o.model_version = kSyntheticModelVersion;
  o.writer.max_delay_ms = 20;
  return o;
}

TEST(Runner, FailingCasesAreRecordedAndTheRestCompletes) {
  TempDir dir;
  const Study st = synthetic_study(40);
  const Evaluator base = synthetic_evaluator();
  // Indices 3, 13, ... throw InputError; 7, 17, ... SolverError; 9, 19, ... anything else.
  const Evaluator eval = [&](const DesignPoint& p) -> CaseOutcome {
    if (p.index % 10 == 3) throw InputError("case", "bad point " + std::to_string(p.index));
    if (p.index % 10 == 7) throw SolverError("CVODE gave up");
    if (p.index % 10 == 9) throw 42;
    return base(p);
  };
  const SweepSummary s = run_sweep(st, eval, quiet_options(dir.file("r.db")));
  EXPECT_EQ(s.total, 40);
  EXPECT_EQ(s.done, 28);
  EXPECT_EQ(s.failed, 12);
  EXPECT_FALSE(s.interrupted);
  EXPECT_EQ(sweep_exit_code(s), exit_code::solver_failure);

  results::Store store(dir.file("r.db"), {.read_only = true});
  for (const auto& r : store.list_cases("synthetic")) {
    const int64_t k = r.index % 10;
    if (k == 3) {
      EXPECT_EQ(r.exit_class, "bad_input");
      EXPECT_NE(r.error.find("bad point " + std::to_string(r.index)), std::string::npos);
    } else if (k == 7) {
      EXPECT_EQ(r.exit_class, "solver_failure");
      EXPECT_EQ(r.error, "CVODE gave up");
    } else if (k == 9) {
      EXPECT_EQ(r.exit_class, "other");
      EXPECT_EQ(r.error, "unknown exception");
    } else {
      EXPECT_EQ(r.status, "done");
      EXPECT_EQ(r.exit_class, "ok");
      EXPECT_EQ(r.scalars.size(), 4u);
      continue;
    }
    EXPECT_EQ(r.status, k == 3 ? "invalid" : "failed");  // an input error is its own status
    EXPECT_TRUE(r.scalars.empty());
  }
  EXPECT_TRUE(store.study("synthetic").finished_at.has_value());
}

TEST(Runner, ResultsAreIdenticalForOneAndTwoThreads) {
  TempDir dir;
  const Study st = synthetic_study(60);
  SyntheticOptions so;
  so.sleep_ms = 0.5;  // every 4th case 4x slower: completion order differs between runs
  so.fail_every = 11;
  so.profiles = true;
  Study with_profiles = st;
  with_profiles.record_profiles = true;
  run_sweep(with_profiles, synthetic_evaluator(so), quiet_options(dir.file("one.db"), 1));
  run_sweep(with_profiles, synthetic_evaluator(so), quiet_options(dir.file("two.db"), 2));
  const std::string a = export_without_timing(dir.file("one.db"), "synthetic");
  const std::string b = export_without_timing(dir.file("two.db"), "synthetic");
  EXPECT_EQ(a, b);
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 61);
  // Case ids, keys, profiles and scalar values match row by row, bit for bit.
  results::Store s1(dir.file("one.db"), {.read_only = true});
  results::Store s2(dir.file("two.db"), {.read_only = true});
  const auto r1 = s1.select_scalars("synthetic", {"syn_sum", "syn_sin", "speed_rpm"});
  const auto r2 = s2.select_scalars("synthetic", {"syn_sum", "syn_sin", "speed_rpm"});
  ASSERT_EQ(r1.size(), r2.size());
  for (size_t i = 0; i < r1.size(); ++i) {
    EXPECT_EQ(r1[i].case_id, r2[i].case_id);
    EXPECT_EQ(r1[i].key, r2[i].key);
    EXPECT_EQ(r1[i].values, r2[i].values);
    const auto p1 = s1.profiles(r1[i].case_id), p2 = s2.profiles(r2[i].case_id);
    ASSERT_EQ(p1.size(), 1u);
    ASSERT_EQ(p2.size(), 1u);
    EXPECT_EQ(p1[0].values, p2[0].values);
  }
}

TEST(Runner, ProfilesAreStoredOnlyWhenTheStudyRecordsThem) {
  TempDir dir;
  SyntheticOptions so;
  so.profiles = true;
  run_sweep(synthetic_study(3), synthetic_evaluator(so), quiet_options(dir.file("r.db")));
  results::Store store(dir.file("r.db"), {.read_only = true});
  EXPECT_EQ(store.db().scalar_int("SELECT count(*) FROM profiles"), 0);
}

TEST(Runner, StopFinishesInFlightCasesAndResumeCompletesExactlyTheRest) {
  TempDir dir;
  const Study st = synthetic_study(50);
  std::mutex mu;
  std::multiset<int64_t> evaluated;
  std::atomic<int> calls{0};
  const Evaluator base = synthetic_evaluator();
  const Evaluator eval = [&](const DesignPoint& p) {
    if (++calls == 10) request_stop(SIGINT);
    {
      std::lock_guard lk(mu);
      evaluated.insert(p.index);
    }
    return base(p);
  };
  const SweepSummary first = run_sweep(st, eval, quiet_options(dir.file("r.db")));
  EXPECT_TRUE(first.interrupted);
  EXPECT_EQ(first.signal, SIGINT);
  EXPECT_EQ(sweep_exit_code(first), 130);
  EXPECT_LT(first.done, 50);
  EXPECT_EQ(first.done, static_cast<int64_t>(evaluated.size()));  // in-flight cases were kept
  {
    results::Store store(dir.file("r.db"), {.read_only = true});
    EXPECT_FALSE(store.study("synthetic").finished_at.has_value());
    EXPECT_EQ(store.db().scalar_int("SELECT count(*) FROM runs WHERE status='interrupted'"), 1);
    EXPECT_EQ(store.study("synthetic").status_counts.at("running"), 0);
  }
  calls = -1000000;  // no second stop
  const SweepSummary second = run_sweep(st, eval, quiet_options(dir.file("r.db")));
  EXPECT_FALSE(second.interrupted);
  EXPECT_EQ(second.skipped, first.done);
  EXPECT_EQ(second.done, 50 - first.done);
  EXPECT_EQ(sweep_exit_code(second), 0);
  EXPECT_EQ(evaluated.size(), 50u);
  for (int64_t i = 0; i < 50; ++i) EXPECT_EQ(evaluated.count(i), 1u) << i;  // each exactly once
}

TEST(Runner, RealSignalInterruptsWithItsExitCode) {
  TempDir dir;
  SyntheticOptions slow;
  slow.sleep_ms = 1;
  const Evaluator base = synthetic_evaluator(slow);
  std::atomic<int> calls{0};
  const Evaluator eval = [&](const DesignPoint& p) {
    // Process-directed, as from `kill`: TBB workers block signals, another thread takes it.
    if (++calls == 5) kill(getpid(), SIGTERM);
    return base(p);
  };
  const SweepSummary s = run_sweep(synthetic_study(200), eval, quiet_options(dir.file("r.db")));
  EXPECT_TRUE(s.interrupted);
  EXPECT_EQ(s.signal, SIGTERM);
  EXPECT_EQ(sweep_exit_code(s), 143);
  EXPECT_GT(s.pending_in_study, 0);
}

TEST(Runner, FailedCasesAreRetriedInPlaceByDefaultOrKept) {
  TempDir dir;
  const Study st = synthetic_study(20);
  SyntheticOptions failing;
  failing.fail_every = 4;
  const SweepSummary first =
      run_sweep(st, synthetic_evaluator(failing), quiet_options(dir.file("r.db")));
  EXPECT_EQ(first.failed, 5);
  SweepOptions keep = quiet_options(dir.file("r.db"));
  keep.retry_failed = false;
  const SweepSummary kept = run_sweep(st, synthetic_evaluator(), keep);
  EXPECT_EQ(kept.done + kept.failed, 0);
  EXPECT_EQ(kept.skipped, 20);
  EXPECT_EQ(sweep_exit_code(kept), exit_code::solver_failure);
  const SweepSummary retried =
      run_sweep(st, synthetic_evaluator(), quiet_options(dir.file("r.db")));
  EXPECT_EQ(retried.done, 5);
  EXPECT_EQ(retried.skipped, 15);
  EXPECT_EQ(sweep_exit_code(retried), 0);
  results::Store store(dir.file("r.db"), {.read_only = true});
  EXPECT_EQ(store.db().scalar_int("SELECT count(*) FROM cases"), 20);
  EXPECT_EQ(store.db().scalar_int("SELECT count(*) FROM scalars"), 80);
  EXPECT_EQ(store.db().scalar_int("SELECT count(*) FROM cases WHERE attempts=2"), 5);
  EXPECT_EQ(store.db().scalar_int("SELECT count(*) FROM cases WHERE error IS NOT NULL"), 0);
}

TEST(Runner, MalformedOutcomesBecomeFailedCases) {
  const DesignPoint p = synthetic_study(1).points[0];
  const CaseOutcome bad_status = evaluate_isolated(
      [](const DesignPoint&) {
        CaseOutcome o;
        o.status = "finished";
        return o;
      },
      p);
  EXPECT_EQ(bad_status.status, "failed");
  EXPECT_EQ(bad_status.exit_class, "other");
  const CaseOutcome bad_profile = evaluate_isolated(
      [](const DesignPoint&) {
        CaseOutcome o;
        o.profiles.push_back({"p", {0, 1}, {"a"}, {1.0}});
        return o;
      },
      p);
  EXPECT_EQ(bad_profile.status, "failed");
  EXPECT_NE(bad_profile.error.find("profile 'p'"), std::string::npos);
  const CaseOutcome failed_ok = evaluate_isolated(
      [](const DesignPoint&) {
        CaseOutcome o;
        o.status = "failed";
        o.exit_class = "ok";
        return o;
      },
      p);
  EXPECT_EQ(failed_ok.exit_class, "other");
  EXPECT_GE(failed_ok.wall_time_s, 0.0);
}

TEST(Runner, BadInputLeavesTheDatabaseUntouched) {
  TempDir dir;
  const Study st = synthetic_study(5);
  SweepOptions bad = quiet_options(dir.file("r.db"));
  bad.threads = -1;
  EXPECT_THROW(run_sweep(st, synthetic_evaluator(), bad), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir.file("r.db")));
  EXPECT_THROW(run_sweep(Study{}, synthetic_evaluator(), quiet_options(dir.file("r.db"))),
               InputError);

  // Not vdvp's: a text file.
  results::testing::write_text(dir.file("t.db"), "hello\n");
  EXPECT_THROW(run_sweep(st, synthetic_evaluator(), quiet_options(dir.file("t.db"))), InputError);
  EXPECT_EQ(results::testing::read_text(dir.file("t.db")), "hello\n");

  // Locked: another connection holds the write lock for longer than the busy timeout.
  run_sweep(synthetic_study(2, "other"), synthetic_evaluator(), quiet_options(dir.file("l.db")));
  results::Db holder(dir.file("l.db"), SQLITE_OPEN_READWRITE);
  holder.exec("BEGIN IMMEDIATE; CREATE TABLE scratch(x);");
  SweepOptions impatient = quiet_options(dir.file("l.db"));
  impatient.busy_timeout_ms = 100;
  EXPECT_THROW(run_sweep(st, synthetic_evaluator(), impatient), InputError);
  holder.exec("ROLLBACK");
  results::Store store(dir.file("l.db"), {.read_only = true});
  EXPECT_EQ(store.study_names(), std::vector<std::string>{"other"});

  // The same study name with other cases (one of its two dropped: a shrunk study).
  EXPECT_THROW(run_sweep(synthetic_study(1, "other"), synthetic_evaluator(),
                         quiet_options(dir.file("l.db"))),
               InputError);
}

TEST(Runner, DuplicatePointsInADesignAreBadInput) {
  TempDir dir;
  Study st = synthetic_study(4);
  st.points[3].resolved_case = st.points[1].resolved_case;
  try {
    run_sweep(st, synthetic_evaluator(), quiet_options(dir.file("r.db")));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("design points 1 and 3"), std::string::npos) << e.what();
  }
}

// --- the result cache across studies ------------------------------------------------------

// The synthetic evaluator, counting the points it is called for.
struct Counting {
  std::shared_ptr<std::mutex> mu = std::make_shared<std::mutex>();
  std::shared_ptr<std::set<int64_t>> seen = std::make_shared<std::set<int64_t>>();
  std::shared_ptr<std::atomic<int>> calls = std::make_shared<std::atomic<int>>(0);
  Evaluator eval() const {
    const Evaluator base = synthetic_evaluator();
    auto m = mu;
    auto s = seen;
    auto c = calls;
    return [=](const DesignPoint& p) {
      ++*c;
      std::lock_guard lk(*m);
      s->insert(
          static_cast<int64_t>(p.resolved_case["operating_point"]["speed_rpm"].get<double>()));
      return base(p);
    };
  }
};

// Points first..first+n-1 of synthetic_study as a study of their own.
Study slice(int64_t first, int64_t n, const std::string& name) {
  Study all = synthetic_study(first + n, name);
  Study s = all;
  s.points.assign(all.points.begin() + first, all.points.end());
  for (size_t i = 0; i < s.points.size(); ++i) s.points[i].index = static_cast<int64_t>(i);
  return s;
}

TEST(Runner, GrowingAStudyRunsOnlyTheNewCases) {
  TempDir dir;
  Counting c;
  const SweepSummary first =
      run_sweep(synthetic_study(10), c.eval(), quiet_options(dir.file("r.db")));
  EXPECT_EQ(first.done, 10);
  c.seen->clear();
  *c.calls = 0;
  const SweepSummary grown =
      run_sweep(synthetic_study(15), c.eval(), quiet_options(dir.file("r.db")));
  EXPECT_EQ(grown.total, 15);
  EXPECT_EQ(grown.added, 5);
  EXPECT_EQ(grown.done, 5);
  EXPECT_EQ(grown.skipped, 10);
  EXPECT_EQ(c.calls->load(), 5);
  EXPECT_EQ(*c.seen, (std::set<int64_t>{700, 710, 720, 730, 740}));  // points 10..14
  EXPECT_EQ(sweep_exit_code(grown), 0);
  results::Store store(dir.file("r.db"), {.read_only = true});
  EXPECT_EQ(store.study("synthetic").n_cases, 15);
  EXPECT_TRUE(store.study("synthetic").finished_at.has_value());
  EXPECT_EQ(store.db().scalar_int("SELECT count(*) FROM cases"), 15);
}

TEST(Runner, ASecondStudyWithOverlappingCasesComputesOnlyTheOthers) {
  TempDir dir;
  Counting c;
  run_sweep(slice(0, 10, "first"), c.eval(), quiet_options(dir.file("r.db")));
  *c.calls = 0;
  c.seen->clear();
  const SweepSummary second =
      run_sweep(slice(6, 8, "second"), c.eval(), quiet_options(dir.file("r.db")));  // 6..13
  EXPECT_EQ(second.reused, 4);
  EXPECT_EQ(second.done, 4);
  EXPECT_EQ(c.calls->load(), 4);
  EXPECT_EQ(*c.seen, (std::set<int64_t>{700, 710, 720, 730}));
  results::Store store(dir.file("r.db"), {.read_only = true});
  const auto rows = store.list_cases("second");
  ASSERT_EQ(rows.size(), 8u);
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].status, "done");
    EXPECT_EQ(rows[i].reused_from, i < 4 ? "first" : "") << i;
  }
  // The copies carry the same outputs as the cases they came from.
  const auto a = store.select_scalars("first", {"speed_rpm", "syn_sum"});
  const auto b = store.select_scalars("second", {"speed_rpm", "syn_sum"});
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(b[i].values, a[i + 6].values);
}

TEST(Runner, DryRunCountsNewCachedAndFailedBeforeAndWritesNothing) {
  TempDir dir;
  const std::string db = dir.file("r.db");
  const results::RunPreview none = preview_sweep(synthetic_study(12), quiet_options(db));
  EXPECT_EQ(none.fresh, 12);
  EXPECT_EQ(none.cached + none.failed_before, 0);
  EXPECT_FALSE(std::filesystem::exists(db));  // a dry run creates no database
  SyntheticOptions failing;
  failing.fail_every = 4;  // indices 3 and 7 fail
  run_sweep(synthetic_study(10), synthetic_evaluator(failing), quiet_options(db));
  const std::string before = results::testing::read_text(db);
  const results::RunPreview p = preview_sweep(synthetic_study(12), quiet_options(db));
  EXPECT_EQ(p.total, 12);
  EXPECT_EQ(p.cached, 8);
  EXPECT_EQ(p.failed_before, 2);
  EXPECT_EQ(p.fresh, 2);
  EXPECT_EQ(results::testing::read_text(db), before);
  const results::RunPreview other = preview_sweep(slice(5, 7, "other"), quiet_options(db));
  EXPECT_EQ(other.cached, 4);         // points 5, 6, 8, 9
  EXPECT_EQ(other.failed_before, 1);  // point 7
  EXPECT_EQ(other.fresh, 2);          // points 10, 11
  EXPECT_THROW(preview_sweep(synthetic_study(9), quiet_options(db)), InputError);
}

TEST(Runner, AShrunkStudyIsRefusedNamingTheCasesThatDiffer) {
  TempDir dir;
  run_sweep(synthetic_study(10), synthetic_evaluator(), quiet_options(dir.file("r.db")));
  try {
    run_sweep(synthetic_study(8), synthetic_evaluator(), quiet_options(dir.file("r.db")));
    FAIL() << "a shrunk study was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("2 of its 10 stored case(s)"), std::string::npos) << m;
    EXPECT_NE(m.find("design point 8 (speed_rpm=680, p_out_bar=6)"), std::string::npos) << m;
    EXPECT_NE(m.find("design point 9 (speed_rpm=690, p_out_bar=6.125)"), std::string::npos) << m;
  }
}

TEST(Runner, InputErrorsAreNotRetriedOnResumeRunFailuresAre) {
  TempDir dir;
  const Evaluator base = synthetic_evaluator();
  const Evaluator flaky = [&](const DesignPoint& p) -> CaseOutcome {
    if (p.index % 5 == 0) throw InputError("case", "p_out_bar out of range");
    if (p.index % 5 == 1) throw SolverError("CVODE gave up");
    return base(p);
  };
  const SweepSummary first = run_sweep(synthetic_study(10), flaky, quiet_options(dir.file("r.db")));
  EXPECT_EQ(first.failed, 4);
  Counting c;
  const SweepSummary resumed =
      run_sweep(synthetic_study(10), c.eval(), quiet_options(dir.file("r.db")));
  EXPECT_EQ(c.calls->load(), 2);  // the two run failures, not the two input errors
  EXPECT_EQ(*c.seen, (std::set<int64_t>{610, 660}));
  EXPECT_EQ(resumed.failed_in_study, 2);
  EXPECT_EQ(sweep_exit_code(resumed), exit_code::solver_failure);
  results::Store store(dir.file("r.db"), {.read_only = true});
  EXPECT_EQ(store.list_cases("synthetic", "invalid").size(), 2u);
}

}  // namespace
}  // namespace vdvp::studies

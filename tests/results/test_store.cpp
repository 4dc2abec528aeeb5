#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "common/error.hpp"
#include "results/export.hpp"
#include "results/provenance.hpp"
#include "results/schema.hpp"
#include "results/store.hpp"
#include "tests/results/temp_dir.hpp"

namespace vdvp::results {
namespace {

using namespace testing;

// Runs the sweep-side calls for a study of n cases and stores results for the first k.
RunPlan run_some(Store& s, int64_t n, int64_t k, const StudySpec& spec = make_spec()) {
  RunPlan plan = s.begin_run(spec, make_cases(n), {});
  std::vector<CaseResult> res;
  for (int64_t i = 0; i < k; ++i)
    res.push_back(done_result(plan.todo[i].case_id, static_cast<double>(plan.todo[i].index)));
  s.write_batch(plan.run_id, {}, res);
  return plan;
}

TEST(Store, NewStudyRegistersPendingCasesWithProvenance) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan plan = s.begin_run(make_spec(), make_cases(5), {});
  EXPECT_EQ(plan.total, 5);
  EXPECT_EQ(plan.already_done, 0);
  ASSERT_EQ(plan.todo.size(), 5u);
  for (size_t i = 0; i < 5; ++i) EXPECT_EQ(plan.todo[i].index, static_cast<int64_t>(i));
  const StudyInfo info = s.study("demo");
  EXPECT_EQ(info.n_cases, 5);
  EXPECT_EQ(info.status_counts.at("pending"), 5);
  EXPECT_EQ(info.git_sha, provenance().git_sha);
  EXPECT_FALSE(info.host.empty());
  EXPECT_FALSE(info.created_at.empty());
  EXPECT_FALSE(info.finished_at.has_value());
  EXPECT_EQ(info.view_name, "study_demo");
}

TEST(Store, ResumeSkipsDoneAndRedoesRunningAndFailed) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p1 = run_some(s, 6, 2);
  CaseResult failed;
  failed.case_id = p1.todo[2].case_id;
  failed.status = "failed";
  failed.exit_class = "solver_failure";
  failed.error = "boom";
  s.write_batch(p1.run_id, {p1.todo[3].case_id}, {failed});  // case 3 left 'running' (killed)
  EXPECT_EQ(s.study("demo").status_counts.at("running"), 1);

  RunPlan p2 = s.begin_run(make_spec(), make_cases(6), {});
  EXPECT_EQ(p2.already_done, 2);
  EXPECT_EQ(p2.already_failed, 1);
  ASSERT_EQ(p2.todo.size(), 4u);  // 2 (failed), 3 (was running), 4, 5
  EXPECT_EQ(p2.todo[0].index, 2);
  EXPECT_EQ(p2.todo[1].index, 3);
  EXPECT_EQ(s.study("demo").status_counts.at("running"), 0);

  RunSpec keep_failed;
  keep_failed.retry_failed = false;
  RunPlan p3 = s.begin_run(make_spec(), make_cases(6), keep_failed);
  EXPECT_EQ(p3.todo.size(), 3u);
  // The first run was left 'running' by a process that is us: marked aborted, not a conflict.
  Db raw(dir.file("r.db"), SQLITE_OPEN_READONLY);
  EXPECT_EQ(raw.scalar_int("SELECT count(*) FROM runs WHERE status='aborted'"), 2);
}

TEST(Store, RecordingAgainReplacesRowsInsteadOfDuplicating) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(1), {});
  CaseResult f;
  f.case_id = p.todo[0].case_id;
  f.status = "failed";
  f.exit_class = "other";
  f.error = "first attempt";
  f.scalars = {{"partial", 1.0}};
  s.write_batch(p.run_id, {}, {f});
  s.write_batch(p.run_id, {}, {done_result(p.todo[0].case_id, 3.0)});
  Db raw(dir.file("r.db"), SQLITE_OPEN_READONLY);
  EXPECT_EQ(raw.scalar_int("SELECT count(*) FROM cases"), 1);
  EXPECT_EQ(raw.scalar_int("SELECT count(*) FROM scalars"), 2);  // y, z; 'partial' gone
  EXPECT_EQ(raw.scalar_int("SELECT attempts FROM cases"), 2);
  auto rows = s.list_cases("demo");
  EXPECT_EQ(rows[0].status, "done");
  EXPECT_EQ(rows[0].error, "");
}

TEST(Store, DuplicateKeysAreImpossible) {
  TempDir dir;
  Store s(dir.file("r.db"));
  auto cases = make_cases(3);
  cases[2].key = cases[0].key;
  EXPECT_THROW(s.begin_run(make_spec(), cases, {}), InputError);
  EXPECT_TRUE(s.study_names().empty());
  // Even bypassing the check, the UNIQUE constraint refuses a second row with the same key.
  s.begin_run(make_spec(), make_cases(2), {});
  auto ins = s.db().prepare(
      "INSERT INTO cases(study_id, idx, key, params) SELECT study_id, 99, key, params FROM "
      "cases WHERE idx=0");
  EXPECT_THROW(ins.run(), StoreError);
}

TEST(Store, ChangedStudyIsRefusedAndLeavesTheDatabaseAlone) {
  TempDir dir;
  Store s(dir.file("r.db"));
  run_some(s, 4, 4);
  Db raw(dir.file("r.db"), SQLITE_OPEN_READONLY);
  const int64_t runs = raw.scalar_int("SELECT count(*) FROM runs");
  StudySpec other_model = make_spec();
  other_model.model_version = "test-model-2";
  EXPECT_THROW(s.begin_run(other_model, make_cases(4), {}), InputError);
  EXPECT_THROW(s.begin_run(make_spec(), make_cases(3), {}), InputError);  // shrunk
  EXPECT_THROW(s.begin_run(make_spec(), make_cases(4, 1), {}), InputError);
  EXPECT_EQ(raw.scalar_int("SELECT count(*) FROM runs"), runs);
  EXPECT_EQ(raw.scalar_int("SELECT count(*) FROM cases"), 4);
  // The same cases under a cosmetically different definition text are the same study.
  StudySpec reworded = make_spec();
  reworded.definition = "{\"name\":\"demo\",\"description\":\"new words\"}";
  EXPECT_EQ(s.begin_run(reworded, make_cases(4), {}).already_done, 4);
}

TEST(Store, ConcurrentSweepOfTheSameStudyIsRefused) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(2), {});
  // Pretend the run belongs to another live process on this host (our parent).
  auto up = s.db().prepare("UPDATE runs SET pid=? WHERE run_id=?");
  up.bind(1, static_cast<int64_t>(getppid())).bind(2, p.run_id).run();
  try {
    s.begin_run(make_spec(), make_cases(2), {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("being swept by process"), std::string::npos) << e.what();
  }
}

TEST(Store, FinishRunMarksTheStudyFinishedOnlyWhenComplete) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p = run_some(s, 3, 2);
  s.finish_run(p.run_id, false, 2, 0);
  EXPECT_FALSE(s.study("demo").finished_at.has_value());  // one case still pending
  RunPlan p2 = s.begin_run(make_spec(), make_cases(3), {});
  s.write_batch(p2.run_id, {}, {done_result(p2.todo[0].case_id, 2)});
  s.finish_run(p2.run_id, true, 1, 0);
  EXPECT_FALSE(s.study("demo").finished_at.has_value());  // interrupted
  RunPlan p3 = s.begin_run(make_spec(), make_cases(3), {});
  EXPECT_TRUE(p3.todo.empty());
  s.finish_run(p3.run_id, false, 0, 0);
  EXPECT_TRUE(s.study("demo").finished_at.has_value());
}

TEST(Store, SelectScalarsReturnsDoneCasesHavingAllNames) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(5), {});
  std::vector<CaseResult> res;
  for (int i = 0; i < 4; ++i) res.push_back(done_result(p.todo[i].case_id, i));
  res[1].scalars.pop_back();                // case 1 lacks z
  res[2].scalars[1].second = std::nan("");  // case 2: z is NaN -> NULL
  res[3].scalars.push_back({"x", 1000.0});  // a scalar shadowing the factor x
  res.push_back(done_result(p.todo[4].case_id, 4));
  res.back().status = "failed";
  res.back().exit_class = "other";
  s.write_batch(p.run_id, {}, res);
  auto rows = s.select_scalars("demo", {"x", "y", "z"});
  ASSERT_EQ(rows.size(), 2u);  // cases 0 and 3
  EXPECT_EQ(rows[0].case_id, p.todo[0].case_id);
  EXPECT_EQ(rows[0].key, fake_key(0));
  EXPECT_EQ(rows[0].values.at("y"), 0.0);
  EXPECT_EQ(rows[1].values.at("x"), 3.0);  // the factor wins
  EXPECT_EQ(rows[1].values.at("z"), 9.0);
  EXPECT_EQ(s.select_scalars("demo", {"y"}).size(), 4u);  // the failed case is left out
  EXPECT_EQ(s.select_scalars("demo", {}).size(), 4u);
  EXPECT_TRUE(s.select_scalars("demo", {"nope"}).empty());
  EXPECT_THROW(s.select_scalars("missing", {"y"}), InputError);
}

TEST(Store, StudyViewPivotsFactorsAndScalarsForPlainSql) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p = run_some(s, 3, 3);
  s.finish_run(p.run_id, false, 3, 0);
  Store reader(dir.file("r.db"), {.read_only = true});
  auto q = reader.db().prepare(
      "SELECT \"index\", x, y, z, status FROM study_demo WHERE status='done' ORDER BY x");
  int n = 0;
  while (q.step()) {
    EXPECT_EQ(q.col_double(1), n);
    EXPECT_EQ(q.col_double(2), 2.0 * n);
    EXPECT_EQ(q.col_double(3), 1.0 * n * n);
    ++n;
  }
  EXPECT_EQ(n, 3);
  EXPECT_EQ(reader.db().scalar_int("SELECT count(*) FROM case_scalars WHERE study='demo'"), 6);
}

TEST(Store, ListCasesFiltersByStatus) {
  TempDir dir;
  Store s(dir.file("r.db"));
  run_some(s, 4, 1);
  EXPECT_EQ(s.list_cases("demo").size(), 4u);
  auto done = s.list_cases("demo", "done");
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].solver.at("steps"), 10);
  ASSERT_EQ(done[0].factors.size(), 1u);
  EXPECT_EQ(done[0].factors[0].first, "x");
  ASSERT_EQ(done[0].scalars.size(), 2u);
  EXPECT_EQ(s.list_cases("demo", "pending").size(), 3u);
  EXPECT_THROW(s.list_cases("demo", "finished"), InputError);
}

TEST(Store, WarningsAreStoredAsJsonAndListedByStatusWarning) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(3), {});
  CaseResult a = done_result(p.todo[0].case_id, 0), b = done_result(p.todo[1].case_id, 1);
  a.warnings = nlohmann::json::array();
  b.warnings = {{{"code", "floor_makeup"}, {"message", "45 L/min of fluid"}}};
  s.write_batch(p.run_id, {}, {a, b});
  const auto rows = s.list_cases("demo");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].warnings, nlohmann::json::array());
  EXPECT_EQ(rows[1].warnings, b.warnings);
  EXPECT_TRUE(rows[2].warnings.is_null());  // not evaluated
  const auto warned = s.list_cases("demo", "warning");
  ASSERT_EQ(warned.size(), 1u);
  EXPECT_EQ(warned[0].index, 1);
  ASSERT_EQ(warned[0].scalars.size(), 2u);  // the case's values come with it
  EXPECT_EQ(s.db().scalar_int("SELECT count(*) FROM cases WHERE json_valid(warnings)"), 2);
}

TEST(Store, VersionOneDatabaseGainsTheWarningsColumn) {
  TempDir dir;
  const std::string path = dir.file("v1.db");
  {
    // A database as vdvp wrote it before schema version 2, with one done case.
    Db db(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    migrate(db, 0, 1);
  }
  {
    Store s(path);  // opening for writing migrates
    EXPECT_EQ(s.db().scalar_int("PRAGMA user_version"), kSchemaVersion);
    RunPlan p = s.begin_run(make_spec(), make_cases(1), {});
    CaseResult r = done_result(p.todo[0].case_id, 0);
    r.warnings = {{{"code", "not_steady"}, {"message", "m"}}};
    s.write_batch(p.run_id, {}, {r});
    EXPECT_EQ(s.list_cases("demo", "warning").size(), 1u);
  }
  // A read-only open of a version-1 file reads it as it is (no column: no case has warnings).
  {
    Db db(dir.file("old.db"), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    migrate(db, 0, 1);
  }
  StoreOptions ro;
  ro.read_only = true;
  const Store old(dir.file("old.db"), ro);
  EXPECT_EQ(old.db().scalar_int("PRAGMA user_version"), 1);
}

TEST(Store, ProfilesRoundTripThroughTheDatabase) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(1), {});
  CaseResult r = done_result(p.todo[0].case_id, 0);
  r.profiles.push_back({"dc1", {0, 10, 20}, {"p_bar", "q_lpm"}, {1, 2, 3, 4, 5, 6}});
  s.write_batch(p.run_id, {}, {r});
  auto got = s.profiles(p.todo[0].case_id);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].name, "dc1");
  EXPECT_EQ(got[0].columns, r.profiles[0].columns);
  EXPECT_EQ(got[0].phi_deg, r.profiles[0].phi_deg);
  EXPECT_EQ(got[0].values, r.profiles[0].values);
}

TEST(Store, InsertFitLinksCasesAtomically) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p = run_some(s, 3, 3);
  const int64_t id = s.insert_fit("surrogate", "demo", "", "{\"r2\":0.99}",
                                  {p.todo[0].case_id, p.todo[1].case_id});
  EXPECT_GT(id, 0);
  EXPECT_EQ(s.db().scalar_int("SELECT count(*) FROM fit_cases"), 2);
  EXPECT_EQ(s.db().scalar_int("SELECT count(*) FROM fits WHERE validate_study IS NULL"), 1);
  EXPECT_THROW(s.insert_fit("surrogate", "demo", "", "{}", {p.todo[0].case_id, 12345}), InputError);
  EXPECT_EQ(s.db().scalar_int("SELECT count(*) FROM fits"), 1);  // rolled back
  EXPECT_THROW(s.insert_fit("surrogate", "nope", "", "{}", {}), InputError);
  EXPECT_THROW(s.insert_fit("surrogate", "demo", "", "{not json", {}), InputError);
}

// --- bad input: each class throws InputError and leaves the file exactly as it was -------

class BadDatabase : public ::testing::Test {
 protected:
  void expect_refused(const std::string& path, const std::string& fragment, StoreOptions opt = {}) {
    const bool existed = std::filesystem::exists(path);
    const std::string before = existed ? read_text(path) : "";
    const auto listing = dir_listing(std::filesystem::path(path).parent_path());
    try {
      Store s(path, opt);
      FAIL() << "expected InputError for " << path;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
    if (existed) {
      EXPECT_EQ(read_text(path), before);
    }
    EXPECT_EQ(dir_listing(std::filesystem::path(path).parent_path()), listing);
  }
  TempDir dir;
};

TEST_F(BadDatabase, TextFile) {
  const std::string p = dir.file("notes.db");
  write_text(p, "this is not a database\n");
  expect_refused(p, "not a SQLite database");
}

TEST_F(BadDatabase, UnrelatedSqliteDatabase) {
  const std::string p = dir.file("other.db");
  {
    Db db(p, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    db.exec("CREATE TABLE customers(id INTEGER PRIMARY KEY, name TEXT)");
  }
  expect_refused(p, "not a vdvp results database");
  StoreOptions ro;
  ro.read_only = true;
  expect_refused(p, "not a vdvp results database", ro);
}

TEST_F(BadDatabase, NewerSchemaVersion) {
  const std::string p = dir.file("future.db");
  { Store s(p); }
  {
    Db db(p, SQLITE_OPEN_READWRITE);
    db.exec("PRAGMA user_version = " + std::to_string(kSchemaVersion + 1));
    db.exec("PRAGMA journal_mode = DELETE");  // fold the WAL in so the snapshot is the file
  }
  expect_refused(p, "newer than this vdvp supports");
}

TEST_F(BadDatabase, ReadOnlyFile) {
  const std::string p = dir.file("ro.db");
  {
    Store s(p);
    s.db().exec("PRAGMA journal_mode = DELETE");
  }
  chmod(p.c_str(), 0444);
  expect_refused(p, "read-only");
  StoreOptions ro;
  ro.read_only = true;
  Store reader(p, ro);  // queries still work
  EXPECT_TRUE(reader.study_names().empty());
}

TEST_F(BadDatabase, ReadOnlyDirectory) {
  const std::string sub = dir.file("locked-dir");
  std::filesystem::create_directory(sub);
  chmod(sub.c_str(), 0555);
  const std::string p = sub + "/new.db";
  expect_refused(p, "read-only");
  EXPECT_FALSE(std::filesystem::exists(p));
  chmod(sub.c_str(), 0755);
}

TEST_F(BadDatabase, MissingFileForReading) {
  StoreOptions ro;
  ro.read_only = true;
  expect_refused(dir.file("absent.db"), "no such database", ro);
}

// A directory inside the test's own, so the listing compared is not the shared /tmp's.
TEST_F(BadDatabase, DirectoryInsteadOfFile) {
  const std::string sub = dir.file("a-directory.db");
  std::filesystem::create_directory(sub);
  expect_refused(sub, "directory");
}

TEST_F(BadDatabase, LockedByAnotherWriter) {
  const std::string p = dir.file("busy.db");
  { Store s(p); }
  Db other(p, SQLITE_OPEN_READWRITE);
  other.exec("BEGIN EXCLUSIVE; CREATE TABLE scratch(x);");
  StoreOptions opt;
  opt.busy_timeout_ms = 100;
  Store s(p, opt);  // opening only reads: WAL readers are not blocked
  try {
    s.begin_run(make_spec(), make_cases(3), {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("locked"), std::string::npos) << e.what();
  }
  other.exec("ROLLBACK");
  EXPECT_TRUE(s.study_names().empty());
}

}  // namespace
}  // namespace vdvp::results

namespace vdvp::results {
namespace {

TEST(Store, AReaderLeavesNoWalOrShmFilesBehind) {
  testing::TempDir dir;
  const std::string p = dir.file("r.db");
  { Store s(p); }
  ASSERT_EQ(testing::dir_listing(dir.path()), std::vector<std::string>{"r.db"});
  {
    StoreOptions ro;
    ro.read_only = true;
    Store reader(p, ro);
    EXPECT_TRUE(reader.study_names().empty());
    EXPECT_THROW(reader.db().exec("CREATE TABLE x(y)"), StoreError);  // query_only
  }
  EXPECT_EQ(testing::dir_listing(dir.path()), std::vector<std::string>{"r.db"});
}

}  // namespace
}  // namespace vdvp::results

#include <sys/wait.h>

namespace vdvp::results {
namespace {

TEST(Store, MustExistRefusesAMissingOrEmptyFileAndCreatesNothing) {
  testing::TempDir dir;
  StoreOptions opt;
  opt.must_exist = true;
  const std::string p = dir.file("typo.db");
  try {
    Store s(p, opt);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no such database"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(testing::dir_listing(dir.path()).empty());
  testing::write_text(p, "");
  EXPECT_THROW(Store(p, opt), InputError);
  const std::string q = dir.file("r.db");
  { Store s(q); }
  Store s(q, opt);  // an existing vdvp database opens read-write
  EXPECT_TRUE(s.study_names().empty());
}

// Two processes create one new database at the same instant: both must succeed. A pipe is the
// starting gun: both children block reading it until the parent closes the write end.
TEST(Store, ConcurrentCreationOfOneNewDatabaseSucceedsInBothProcesses) {
  int failures = 0;
  for (int rep = 0; rep < 40; ++rep) {
    testing::TempDir dir;
    const std::string p = dir.file("new.db");
    int gun[2];
    ASSERT_EQ(pipe(gun), 0);
    pid_t kids[2];
    for (auto& k : kids) {
      k = fork();
      ASSERT_GE(k, 0);
      if (k == 0) {
        close(gun[1]);
        char c;
        [[maybe_unused]] const auto n = read(gun[0], &c, 1);
        int code = 0;
        try {
          Store s(p);
          if (!s.study_names().empty()) code = 3;
        } catch (const InputError& e) {
          fprintf(stderr, "child: %s\n", e.what());
          code = 2;
        } catch (...) {
          code = 1;
        }
        _exit(code);
      }
    }
    close(gun[0]);
    close(gun[1]);
    for (auto k : kids) {
      int st = 0;
      ASSERT_EQ(waitpid(k, &st, 0), k);
      const bool ok = WIFEXITED(st) && WEXITSTATUS(st) == 0;
      if (!ok) ++failures;
      EXPECT_TRUE(ok) << "repetition " << rep << ": child exit " << WEXITSTATUS(st);
    }
    StoreOptions ro;
    ro.read_only = true;
    EXPECT_TRUE(Store(p, ro).study_names().empty());  // one valid vdvp schema
  }
  EXPECT_EQ(failures, 0);
}

// --- the result cache across studies; growing studies --------------------------------------

CaseResult failed_result(int64_t case_id, const std::string& exit_class) {
  CaseResult r;
  r.case_id = case_id;
  r.status = "failed";
  r.exit_class = exit_class;
  r.error = exit_class == "bad_input" ? "x: out of range" : "CVODE gave up";
  return r;
}

int64_t count(const Store& s, const std::string& sql) { return s.db().scalar_int(sql); }

TEST(Store, AGrownStudyKeepsItsCasesAndRunsOnlyTheNewOnes) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p1 = run_some(s, 4, 4);
  s.finish_run(p1.run_id, false, 4, 0);
  // A new level in front shifts every stored case by one index: they keep rows and results.
  std::vector<CaseSpec> grown = make_cases(6);                 // keys 0..5
  std::rotate(grown.begin(), grown.begin() + 5, grown.end());  // key 5 first
  for (size_t i = 0; i < grown.size(); ++i) grown[i].index = static_cast<int64_t>(i);
  StudySpec spec = make_spec();
  spec.definition = "{\"name\":\"demo\",\"grown\":true}";
  RunPlan p2 = s.begin_run(spec, grown, {});
  EXPECT_EQ(p2.total, 6);
  EXPECT_EQ(p2.added, 2);
  EXPECT_EQ(p2.already_done, 4);
  ASSERT_EQ(p2.todo.size(), 2u);
  EXPECT_EQ(p2.todo[0].index, 0);  // key 5
  EXPECT_EQ(p2.todo[1].index, 5);  // key 4
  EXPECT_EQ(count(s, "SELECT count(*) FROM cases"), 6);
  const StudyInfo info = s.study("demo");
  EXPECT_EQ(info.n_cases, 6);
  EXPECT_EQ(info.definition, spec.definition);
  const auto rows = s.list_cases("demo");
  ASSERT_EQ(rows.size(), 6u);
  for (size_t i = 1; i < 5; ++i) {  // keys 0..3 now at indices 1..4, results intact
    EXPECT_EQ(rows[i].key, fake_key(static_cast<int64_t>(i - 1)));
    EXPECT_EQ(rows[i].status, "done");
    ASSERT_EQ(rows[i].scalars.size(), 2u);
    EXPECT_EQ(rows[i].scalars[0].second, 2.0 * static_cast<double>(i - 1));  // y = 2x
    EXPECT_EQ(rows[i].attempts, 1);
  }
  EXPECT_EQ(rows[0].status, "pending");
}

TEST(Store, AShrunkOrChangedStudyIsRefusedNamingTheCasesThatDiffer) {
  TempDir dir;
  Store s(dir.file("r.db"));
  run_some(s, 4, 4);
  const int64_t runs = count(s, "SELECT count(*) FROM runs");
  try {
    s.begin_run(make_spec(), make_cases(3), {});
    FAIL() << "a shrunk study was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(dir.file("r.db")), std::string::npos) << m;
    EXPECT_NE(m.find("1 of its 4 stored case(s) are not in this definition"), std::string::npos)
        << m;
    EXPECT_NE(m.find("design point 3 (x=3)"), std::string::npos) << m;
    EXPECT_NE(m.find("new name"), std::string::npos) << m;
  }
  try {
    s.begin_run(make_spec(), make_cases(4, 2), {});  // keys 2..5: 0 and 1 gone, 4 and 5 new
    FAIL() << "a changed study was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("2 of its 4 stored case(s)"), std::string::npos) << m;
    EXPECT_NE(m.find("design point 0 (x=0); design point 1 (x=1)"), std::string::npos) << m;
    EXPECT_NE(m.find("2 of its points are new"), std::string::npos) << m;
  }
  EXPECT_EQ(count(s, "SELECT count(*) FROM runs"), runs);
  EXPECT_EQ(count(s, "SELECT count(*) FROM cases"), 4);
  EXPECT_EQ(s.study("demo").n_cases, 4);
}

TEST(Store, ACaseDoneInAnotherStudyIsCopiedNotComputedAgain) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan pa = run_some(s, 4, 4, make_spec("a"));  // keys 0..3 done
  s.finish_run(pa.run_id, false, 4, 0);
  RunPlan pb = s.begin_run(make_spec("b"), make_cases(4, 2), {});  // keys 2..5
  EXPECT_EQ(pb.reused, 2);
  EXPECT_EQ(pb.already_done, 2);
  ASSERT_EQ(pb.todo.size(), 2u);
  EXPECT_EQ(pb.todo[0].index, 2);  // key 4
  EXPECT_EQ(pb.todo[1].index, 3);  // key 5
  const auto rows = s.list_cases("b");
  EXPECT_EQ(rows[0].status, "done");
  EXPECT_EQ(rows[0].reused_from, "a");
  EXPECT_EQ(rows[0].attempts, 0);
  ASSERT_EQ(rows[0].scalars.size(), 2u);
  EXPECT_EQ(rows[0].scalars[1].second, 4.0);  // z of key 2 = 2*2 as computed for study a
  ASSERT_TRUE(rows[0].solver.is_object());
  EXPECT_EQ(rows[0].solver.at("steps"), 10);
  EXPECT_EQ(rows[2].reused_from, "");
  // The copy links to the case it came from.
  EXPECT_EQ(count(s,
                  "SELECT count(*) FROM cases c JOIN cases o ON o.case_id=c.reused_from_case "
                  "WHERE c.key=o.key AND o.study_id<>c.study_id"),
            2);
  // A third study reusing b's copy still names the study that computed it.
  RunPlan pc = s.begin_run(make_spec("c"), make_cases(1, 3), {});
  EXPECT_EQ(pc.reused, 1);
  EXPECT_EQ(s.list_cases("c")[0].reused_from, "a");
  // Shown under the new study in the exports.
  std::ostringstream csv;
  export_csv(s, "b", csv);
  EXPECT_NE(csv.str().find(",reused_from,error\n"), std::string::npos) << csv.str();
  EXPECT_NE(csv.str().find(",a,\n"), std::string::npos) << csv.str();
  EXPECT_EQ(export_json(s, "b")[0]["reused_from"], "a");
  EXPECT_TRUE(export_json(s, "b")[2]["reused_from"].is_null());
}

TEST(Store, AStudyRecordingProfilesReusesOnlyCasesThatHaveThem) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan pa = s.begin_run(make_spec("a"), make_cases(2), {});
  CaseResult with = done_result(pa.todo[0].case_id, 0);
  with.profiles.push_back({"dc1", {0, 10}, {"p_bar"}, {1, 2}});
  s.write_batch(pa.run_id, {}, {with, done_result(pa.todo[1].case_id, 1)});
  StudySpec spec = make_spec("b");
  spec.record_profiles = true;
  RunPlan pb = s.begin_run(spec, make_cases(2), {});
  EXPECT_EQ(pb.reused, 1);
  ASSERT_EQ(pb.todo.size(), 1u);
  EXPECT_EQ(pb.todo[0].index, 1);  // no profiles in a: computed again
  const auto rows = s.list_cases("b");
  ASSERT_EQ(s.profiles(rows[0].case_id).size(), 1u);
  EXPECT_EQ(s.profiles(rows[0].case_id)[0].values, with.profiles[0].values);
}

TEST(Store, InputErrorsAreInvalidAndNeverRetriedRunFailuresAre) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(3), {});
  s.write_batch(p.run_id, {},
                {failed_result(p.todo[0].case_id, "bad_input"),
                 failed_result(p.todo[1].case_id, "solver_failure")});
  const auto rows = s.list_cases("demo");
  EXPECT_EQ(rows[0].status, "invalid");
  EXPECT_EQ(rows[0].exit_class, "bad_input");
  EXPECT_EQ(rows[1].status, "failed");
  EXPECT_EQ(s.study("demo").status_counts.at("invalid"), 1);
  EXPECT_EQ(s.list_cases("demo", "invalid").size(), 1u);
  RunPlan again = s.begin_run(make_spec(), make_cases(3), {});
  EXPECT_EQ(again.already_invalid, 1);
  EXPECT_EQ(again.already_failed, 1);
  ASSERT_EQ(again.todo.size(), 2u);  // the run failure and the pending case
  EXPECT_EQ(again.todo[0].index, 1);
  EXPECT_EQ(again.todo[1].index, 2);
  // Another study meeting the same invalid case takes the error over instead of running it.
  RunPlan other = s.begin_run(make_spec("other"), make_cases(1), {});
  EXPECT_EQ(other.reused, 1);
  EXPECT_TRUE(other.todo.empty());
  EXPECT_EQ(s.list_cases("other")[0].status, "invalid");
}

TEST(Store, PreviewCountsNewCachedAndFailedBeforeAndWritesNothing) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  {
    Store s(path);
    RunPlan p = s.begin_run(make_spec("a"), make_cases(5), {});
    s.write_batch(p.run_id, {},
                  {done_result(p.todo[0].case_id, 0), done_result(p.todo[1].case_id, 1),
                   failed_result(p.todo[2].case_id, "solver_failure"),
                   failed_result(p.todo[3].case_id, "bad_input")});
    s.finish_run(p.run_id, false, 2, 2);
  }
  Store ro(path, {.read_only = true});
  const int64_t changes = count(ro, "PRAGMA data_version");
  const RunPreview same = ro.preview_run(make_spec("a"), make_cases(5));
  EXPECT_EQ(same.total, 5);
  EXPECT_EQ(same.cached, 2);
  EXPECT_EQ(same.failed_before, 2);
  EXPECT_EQ(same.fresh, 1);
  const RunPreview other = ro.preview_run(make_spec("b"), make_cases(7));  // keys 0..6
  EXPECT_EQ(other.cached, 2);
  EXPECT_EQ(other.failed_before, 2);
  EXPECT_EQ(other.fresh, 3);
  EXPECT_THROW(ro.preview_run(make_spec("a"), make_cases(4)), InputError);  // shrunk
  EXPECT_EQ(count(ro, "PRAGMA data_version"), changes);
  EXPECT_EQ(count(ro, "SELECT count(*) FROM studies"), 1);
  EXPECT_EQ(count(ro, "SELECT count(*) FROM runs"), 1);
  // And begin_run then does what the preview said.
  Store rw(path);
  const RunPlan b = rw.begin_run(make_spec("b"), make_cases(7), {});
  EXPECT_EQ(b.reused, 3);        // 2 done + the invalid one taken over
  EXPECT_EQ(b.todo.size(), 4u);  // 3 new + 1 failed before elsewhere (a run failure: retried)
}

// --- contention and faults -----------------------------------------------------------------

TEST(Store, AStaleRunWhosePidWasReusedIsTakenOverAndForceTakesALiveOne) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(2), {});
  // The run's pid now names a live process (our parent), but its heartbeat is an hour old.
  auto up = s.db().prepare(
      "UPDATE runs SET pid=?, heartbeat_at=strftime('%Y-%m-%dT%H:%M:%fZ','now','-1 hour') "
      "WHERE run_id=?");
  up.bind(1, static_cast<int64_t>(getppid())).bind(2, p.run_id).run();
  RunPlan p2 = s.begin_run(make_spec(), make_cases(2), {});
  EXPECT_EQ(count(s, "SELECT status='aborted' FROM runs WHERE run_id=" + std::to_string(p.run_id)),
            1);
  // A fresh heartbeat of a live pid is a concurrent sweep: refused, with the way out named.
  auto fresh = s.db().prepare("UPDATE runs SET pid=? WHERE run_id=?");
  fresh.bind(1, static_cast<int64_t>(getppid())).bind(2, p2.run_id).run();
  try {
    s.begin_run(make_spec(), make_cases(2), {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("being swept by process"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
  }
  RunSpec force;
  force.force = true;
  EXPECT_NO_THROW(s.begin_run(make_spec(), make_cases(2), force));
  EXPECT_EQ(count(s, "SELECT status='aborted' FROM runs WHERE run_id=" + std::to_string(p2.run_id)),
            1);
}

TEST(Store, HeartbeatRenewsTheLease) {
  TempDir dir;
  Store s(dir.file("r.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(1), {});
  s.db().exec("UPDATE runs SET heartbeat_at='2000-01-01T00:00:00.000Z'");
  s.heartbeat(p.run_id);
  EXPECT_EQ(count(s, "SELECT heartbeat_at > '2020' FROM runs"), 1);
  s.db().exec("UPDATE runs SET heartbeat_at='2000-01-01T00:00:00.000Z'");
  s.write_batch(p.run_id, {}, {done_result(p.todo[0].case_id, 0)});
  EXPECT_EQ(count(s, "SELECT heartbeat_at > '2020' FROM runs"), 1);
}

TEST(Store, FaultMessagesNameTheFileSayNothingWasLostAndHowToResume) {
  for (int code : {SQLITE_FULL, SQLITE_BUSY, SQLITE_LOCKED, SQLITE_IOERR_WRITE}) {
    const std::string m = fault_message("/data/r.db", code, "sqlite: some detail", 5000);
    EXPECT_EQ(m.rfind("/data/r.db: ", 0), 0u) << m;
    EXPECT_NE(m.find("Nothing already stored was lost"), std::string::npos) << m;
    EXPECT_NE(m.find("run the same command again"), std::string::npos) << m;
    EXPECT_NE(m.find("some detail"), std::string::npos) << m;
  }
  EXPECT_NE(fault_message("r.db", SQLITE_FULL, "").find("disk is full"), std::string::npos);
  EXPECT_NE(fault_message("r.db", SQLITE_BUSY, "", 250)
                .find("locked by another process (waited "
                      "250 ms)"),
            std::string::npos);
}

// A real SQLITE_FULL: the page limit stands in for a full disk.
TEST(Store, AFullDatabaseFailsWithTheFaultMessageAndKeepsWhatWasStored) {
  TempDir dir;
  const std::string path = dir.file("full.db");
  {
    Store s(path);
    RunPlan p = s.begin_run(make_spec(), make_cases(40), {});
    std::vector<CaseResult> first;
    for (int i = 0; i < 10; ++i) first.push_back(done_result(p.todo[i].case_id, i));
    s.write_batch(p.run_id, {}, first);
    const int64_t pages = count(s, "PRAGMA page_count");
    s.db().exec("PRAGMA max_page_count = " + std::to_string(pages + 2));
    std::vector<CaseResult> big;
    for (int i = 10; i < 40; ++i) {
      CaseResult r = done_result(p.todo[i].case_id, i);
      std::vector<double> phi(500), v(500);
      for (int k = 0; k < 500; ++k) phi[k] = v[k] = k + i;
      r.profiles.push_back({"dc1", phi, {"p_bar"}, v});
      big.push_back(std::move(r));
    }
    try {
      s.write_batch(p.run_id, {}, big);
      FAIL() << "the batch fitted";
    } catch (const StoreError& e) {
      EXPECT_EQ(e.code() & 0xFF, SQLITE_FULL) << e.what();
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(path + ": ", 0), 0u) << m;
      EXPECT_NE(m.find("disk is full"), std::string::npos) << m;
      EXPECT_NE(m.find("Nothing already stored was lost"), std::string::npos) << m;
    }
  }
  Store again(path);
  EXPECT_EQ(again.study("demo").status_counts.at("done"), 10);
  EXPECT_EQ(again.study("demo").status_counts.at("pending"), 30);
  const RunPlan resumed = again.begin_run(make_spec(), make_cases(40), {});
  EXPECT_EQ(resumed.todo.size(), 30u);
}

// --- units and schema migration --------------------------------------------------------------

TEST(Store, TheUnitsTableNamesTheUnitOfEveryFactorAndOutput) {
  TempDir dir;
  Store s(dir.file("r.db"));
  StudySpec spec = make_spec();
  std::vector<CaseSpec> cases = make_cases(1);
  cases[0].factors = {{"speed_rpm", 1500}, {"x", 0}};
  spec.factor_columns = {"speed_rpm", "x"};
  RunPlan p = s.begin_run(spec, cases, {});
  CaseResult r = done_result(p.todo[0].case_id, 0);
  r.scalars = {{"q_a_mean_lpm", 30}, {"eta_v", 0.9}, {"m1_mean_nm", 1}, {"y", 0}};
  s.write_batch(p.run_id, {}, {r});
  const auto u = s.units();
  EXPECT_EQ(u.at("speed_rpm"), "rpm");
  EXPECT_EQ(u.at("q_a_mean_lpm"), "L/min");
  EXPECT_EQ(u.at("eta_v"), "1");
  EXPECT_EQ(u.at("m1_mean_nm"), "N*m");
  EXPECT_EQ(u.at("x"), "");
  EXPECT_EQ(u.size(), 6u);
  std::ostringstream side;
  export_units_csv(s, "demo", side);
  EXPECT_EQ(side.str(),
            "column,unit\nindex,\nkey,\nstatus,\nexit_class,\nspeed_rpm,rpm\nx,\neta_v,1\n"
            "m1_mean_nm,N*m\nq_a_mean_lpm,L/min\ny,\nwall_time_s,s\nattempts,1\nerror,\n");
}

// A version-1 file (as every vdvp before this one wrote) stays readable as it is and
// migrates in place on a read-write open, its data intact.
TEST(Store, AVersionOneDatabaseIsReadableAndMigratesInPlace) {
  TempDir dir;
  const std::string path = dir.file("v1.db");
  {
    Db db(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    db.exec("PRAGMA journal_mode = WAL");
    migrate(db, 0, 1);
    db.exec(
        "INSERT INTO studies(name, definition, factor_columns, model_version, n_cases, "
        "view_name, created_at, vdvp_version, git_sha, git_dirty, build_type, host) VALUES("
        "'old', '{}', '[\"x\"]', 'test-model-1', 2, 'study_old', '2026-01-01', '0', 'abc', 0, "
        "'Release', 'h');"
        "INSERT INTO cases(study_id, idx, key, params, status, exit_class, attempts) VALUES"
        "(1, 0, '" +
        fake_key(0) +
        "', '{}', 'done', 'ok', 1),"
        "(1, 1, '" +
        fake_key(1) +
        "', '{}', 'failed', 'bad_input', 1);"
        "INSERT INTO case_factors VALUES(1, 'x', 0), (2, 'x', 1);"
        "INSERT INTO scalars VALUES(1, 'q_a_mean_lpm', 30.5);");
  }
  {
    Store ro(path, {.read_only = true});
    EXPECT_EQ(ro.schema_version(), 1);
    const auto rows = ro.list_cases("old");
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[0].scalars[0].second, 30.5);
    EXPECT_EQ(rows[0].reused_from, "");
    EXPECT_TRUE(ro.units().empty());
    EXPECT_EQ(ro.preview_run(make_spec("new"), make_cases(3)).cached, 1);
  }
  Db raw(path, SQLITE_OPEN_READONLY);
  EXPECT_EQ(raw.scalar_int("PRAGMA user_version"), 1);  // the reader changed nothing
  Store rw(path);
  EXPECT_EQ(rw.schema_version(), kSchemaVersion);
  EXPECT_EQ(raw.scalar_int("PRAGMA user_version"), kSchemaVersion);
  EXPECT_EQ(rw.units().at("q_a_mean_lpm"), "L/min");
  EXPECT_EQ(rw.list_cases("old")[0].scalars[0].second, 30.5);
  EXPECT_EQ(rw.list_cases("old")[1].status, "invalid");  // its input error, now not retried
  // The widened status CHECK takes 'invalid' and still refuses what is not a status.
  rw.db().exec("UPDATE cases SET status='invalid' WHERE idx=1");
  EXPECT_THROW(rw.db().exec("UPDATE cases SET status='bogus' WHERE idx=1"), StoreError);
  EXPECT_EQ(rw.db().scalar_int("SELECT count(*) FROM pragma_quick_check WHERE quick_check='ok'"),
            1);
  const RunPlan p = rw.begin_run(make_spec("old"), make_cases(2), {});
  EXPECT_TRUE(p.todo.empty());  // done + invalid
  EXPECT_EQ(p.already_invalid, 1);
}

}  // namespace
}  // namespace vdvp::results

#include <gtest/gtest.h>

#include "results/schema.hpp"
#include "results/store.hpp"
#include "tests/results/temp_dir.hpp"

namespace vdvp::results {
namespace {

using testing::TempDir;

TEST(Schema, FreshDatabaseIsMarkedVersionedAndInWalMode) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  { Store s(path); }
  Db db(path, SQLITE_OPEN_READONLY);
  EXPECT_EQ(db.scalar_int("PRAGMA application_id"), kApplicationId);
  EXPECT_EQ(db.scalar_int("PRAGMA user_version"), kSchemaVersion);
  auto jm = db.prepare("PRAGMA journal_mode");
  ASSERT_TRUE(jm.step());
  EXPECT_EQ(jm.col_text(0), "wal");
  for (const char* t : {"meta", "studies", "runs", "cases", "case_factors", "scalars", "profiles",
                        "fits", "fit_cases", "case_summary", "case_scalars", "case_inputs"}) {
    auto q = db.prepare("SELECT count(*) FROM sqlite_master WHERE name = ?");
    q.bind(1, t);
    ASSERT_TRUE(q.step());
    EXPECT_EQ(q.col_int(0), 1) << t;
  }
  auto m = db.prepare("SELECT value FROM meta WHERE key='schema_version'");
  ASSERT_TRUE(m.step());
  EXPECT_EQ(m.col_text(0), std::to_string(kSchemaVersion));
}

TEST(Schema, MigrationAppliesOnlyTheMissingSteps) {
  TempDir dir;
  const std::string path = dir.file("m.db");
  Db db(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  std::vector<Migration> steps = {{1, "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT)"},
                                  {2, "CREATE TABLE two(x)"},
                                  {3, "CREATE TABLE three(x)"}};
  migrate(db, 0, 2, steps);
  EXPECT_EQ(db.scalar_int("PRAGMA user_version"), 2);
  EXPECT_EQ(db.scalar_int("SELECT count(*) FROM sqlite_master WHERE name='three'"), 0);
  migrate(db, 2, 3, steps);
  EXPECT_EQ(db.scalar_int("PRAGMA user_version"), 3);
  EXPECT_EQ(db.scalar_int("SELECT count(*) FROM sqlite_master WHERE name='three'"), 1);
}

TEST(Schema, FailedMigrationRollsBackEverything) {
  TempDir dir;
  const std::string path = dir.file("f.db");
  Db db(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  std::vector<Migration> steps = {{1, "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT)"},
                                  {2, "CREATE TABLE ok(x); THIS IS NOT SQL"}};
  migrate(db, 0, 1, steps);
  EXPECT_THROW(migrate(db, 1, 2, steps), StoreError);
  EXPECT_EQ(db.scalar_int("PRAGMA user_version"), 1);
  EXPECT_EQ(db.scalar_int("SELECT count(*) FROM sqlite_master WHERE name='ok'"), 0);
}

}  // namespace
}  // namespace vdvp::results

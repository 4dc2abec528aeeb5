// vdvp sweep: the result cache across studies seen from the command line (dry run, growing
// studies, reuse), and two processes creating one new database.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <thread>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

// The synthetic evaluator (results/README.md) for the lifetime of the guard.
struct SyntheticCases {
  SyntheticCases() { setenv("VDVP_TEST_EVALUATOR", "synthetic", 1); }
  ~SyntheticCases() { unsetenv("VDVP_TEST_EVALUATOR"); }
};

std::string speed_study(const TempDir& dir, const std::string& name,
                        const std::vector<double>& speeds) {
  const std::string path = dir.file(name + ".json");
  write_json(path, {{"name", name},
                    {"base_case", source_path("studies/cases/table2.json")},
                    {"factors", {{{"path", "operating_point.speed_rpm"}, {"levels", speeds}}}},
                    {"design", {{"type", "full_factorial"}}}});
  return path;
}

TEST(CliSweep, DryRunPrintsNewCachedFailedBeforeAndWritesNothing) {
  const TempDir dir;
  const SyntheticCases synthetic;
  const std::string db = dir.file("r.db");
  const std::string two = speed_study(dir, "map", {1000, 1500});
  const RunResult empty = run_vdvp({"sweep", two, "--db", db, "--dry-run", "--json"});
  ASSERT_EQ(empty.exit_code, 0) << describe(empty);
  EXPECT_EQ(nlohmann::json::parse(empty.out),
            (nlohmann::json{{"new", 2}, {"cached", 0}, {"failed_before", 0}}));
  EXPECT_FALSE(std::filesystem::exists(db));
  const RunResult run = run_vdvp({"-q", "sweep", two, "--db", db});
  ASSERT_EQ(run.exit_code, 0) << describe(run);

  // The grown study under its name, and an overlapping one under another.
  const std::string three = speed_study(dir, "map", {1000, 1500, 2000});
  const RunResult grown = run_vdvp({"sweep", three, "--db", db, "--dry-run", "--json"});
  ASSERT_EQ(grown.exit_code, 0) << describe(grown);
  const auto j = nlohmann::json::parse(grown.out);
  EXPECT_EQ(j, (nlohmann::json{{"new", 1}, {"cached", 2}, {"failed_before", 0}}));
  EXPECT_EQ(j.size(), 3u);
  const RunResult text = run_vdvp({"sweep", three, "--db", db, "--dry-run"});
  EXPECT_NE(text.out.find("1 new, 2 cached, 0 failed before"), std::string::npos) << describe(text);
  const RunResult cases = run_vdvp({"cases", "--db", db, "--study", "map", "--format", "json"});
  EXPECT_EQ(nlohmann::json::parse(cases.out).size(), 2u);  // the dry runs registered nothing

  const RunResult g = run_vdvp({"-q", "sweep", three, "--db", db, "--json"});
  ASSERT_EQ(g.exit_code, 0) << describe(g);
  const auto gs = nlohmann::json::parse(g.out);
  EXPECT_EQ(gs["done"], 1);
  EXPECT_EQ(gs["skipped"], 2);

  const std::string other = speed_study(dir, "other", {2000, 2500});
  const RunResult o = run_vdvp({"-q", "sweep", other, "--db", db, "--json"});
  ASSERT_EQ(o.exit_code, 0) << describe(o);
  EXPECT_EQ(nlohmann::json::parse(o.out)["done"], 1);
  EXPECT_EQ(nlohmann::json::parse(o.out)["reused"], 1);
  const RunResult listed = run_vdvp({"cases", "--db", db, "--study", "other", "--format", "json"});
  const auto rows = nlohmann::json::parse(listed.out);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0]["reused_from"], "map");
  EXPECT_EQ(rows[0]["status"], "done");
  EXPECT_TRUE(rows[1]["reused_from"].is_null());

  // Shrinking is refused with the differing case named.
  const RunResult shrunk =
      run_vdvp({"sweep", speed_study(dir, "map", {1000, 1500}), "--db", db});  // map.json again
  EXPECT_EQ(shrunk.exit_code, 2) << describe(shrunk);
  EXPECT_NE(shrunk.err.find("design point 2 (speed_rpm=2000)"), std::string::npos)
      << describe(shrunk);
}

// Two `vdvp sweep` processes create one new database at once: both succeed (before the
// creators were serialised: "table meta already exists", exit 1).
TEST(CliSweep, TwoProcessesCreatingOneNewDatabaseBothSucceed) {
  const TempDir dir;
  const SyntheticCases synthetic;
  const std::string a = speed_study(dir, "a", {1000, 1500});
  const std::string b = speed_study(dir, "b", {2000, 2500});
  for (int rep = 0; rep < 8; ++rep) {
    const std::string db = dir.file("new" + std::to_string(rep) + ".db");
    RunResult ra, rb;
    std::thread ta([&] { ra = run_vdvp({"-q", "sweep", a, "--db", db}); });
    std::thread tb([&] { rb = run_vdvp({"-q", "sweep", b, "--db", db}); });
    ta.join();
    tb.join();
    EXPECT_EQ(ra.exit_code, 0) << "repetition " << rep << ": " << describe(ra);
    EXPECT_EQ(rb.exit_code, 0) << "repetition " << rep << ": " << describe(rb);
    const RunResult list = run_vdvp({"cases", "--db", db});
    EXPECT_NE(list.out.find("\na "), std::string::npos) << describe(list);
    EXPECT_NE(list.out.find("\nb "), std::string::npos) << describe(list);
  }
}

TEST(CliSweep, ForceIsAcceptedAndRunsTheStudy) {
  const TempDir dir;
  const SyntheticCases synthetic;
  const std::string s = speed_study(dir, "f", {1000});
  const RunResult r = run_vdvp({"-q", "sweep", s, "--db", dir.file("f.db"), "--force", "--json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(nlohmann::json::parse(r.out)["done"], 1);
}

}  // namespace
}  // namespace vdvp::cli::testing

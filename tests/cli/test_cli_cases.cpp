// vdvp cases --status warning and vdvp sweep --strict through the built binary: the validity
// warnings of each case are stored in the cases table (a JSON column) and listed on request;
// --strict on a sweep exits 4 after storing them. Also sweep --set and a study from stdin.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

// A study of two Table 2 points, 800 and 1500 rpm, on a pump stated for 600-1000 rpm: the
// 1500 rpm case is done with an operating_range warning, the 800 rpm one is clean.
nlohmann::json two_speed_study(const std::string& name) {
  nlohmann::json pump = read_json(source_path("studies/pumps/reference.json"));
  pump["operating_range"] = {{"speed_rpm", {600, 1000}}};
  nlohmann::json base = read_json(source_path("studies/cases/table2.json"));
  base.erase("name");
  base.erase("note");
  base["pump"] = pump;
  return {{"name", name},
          {"base_case", base},
          {"factors", {{{"path", "operating_point.speed_rpm"}, {"levels", {800, 1500}}}}},
          {"design", {{"type", "full_factorial"}}}};
}

// One --strict sweep of the two-speed study, shared by the tests (run_).
class CasesWarnings : public SharedRunSuite<CasesWarnings> {
 public:
  static RunResult run(const TempDir& dir) {
    write_json(dir.file("study.json"), two_speed_study("speeds"));
    return run_vdvp({"sweep", dir.file("study.json"), "--db", dir.file("r.db"), "--strict", "-q"},
                    120);
  }
};

TEST_F(CasesWarnings, StrictSweepStoresThenExitsFour) {
  EXPECT_EQ(run_->exit_code, 4) << describe(*run_);
  EXPECT_NE(run_->err.find("--status warning"), std::string::npos) << describe(*run_);
  // Both cases were stored as done: --strict does not lose results.
  const RunResult all =
      run_vdvp({"cases", "--db", dir_->file("r.db"), "--study", "speeds", "--format", "json"});
  ASSERT_EQ(all.exit_code, 0) << describe(all);
  const nlohmann::json a = nlohmann::json::parse(all.out);
  ASSERT_EQ(a.size(), 2u);
  for (const auto& c : a) {
    EXPECT_EQ(c.at("status"), "done") << c.dump();
    ASSERT_TRUE(c.at("warnings").is_array()) << c.dump();
  }
  EXPECT_TRUE(a[0].at("warnings").empty()) << a[0].dump();  // 800 rpm
  ASSERT_EQ(a[1].at("warnings").size(), 1u) << a[1].dump();
  EXPECT_EQ(a[1].at("warnings")[0].at("code"), "operating_range");
}

TEST_F(CasesWarnings, StatusWarningListsOnlyTheWarnedCases) {
  const RunResult j = run_vdvp({"cases", "--db", dir_->file("r.db"), "--study", "speeds",
                                "--status", "warning", "--format", "json"});
  ASSERT_EQ(j.exit_code, 0) << describe(j);
  const nlohmann::json w = nlohmann::json::parse(j.out);
  ASSERT_EQ(w.size(), 1u) << j.out;
  EXPECT_EQ(w[0].at("factors").at("speed_rpm"), 1500.0);
  const RunResult t =
      run_vdvp({"cases", "--db", dir_->file("r.db"), "--study", "speeds", "--status", "warning"});
  ASSERT_EQ(t.exit_code, 0) << describe(t);
  EXPECT_NE(t.out.find("warnings: operating_range"), std::string::npos) << t.out;
}

TEST_F(CasesWarnings, WarningsAreAJsonColumnOfTheCasesTable) {
  // Read the file with sqlite3 itself (python's module): the column is plain JSON text.
  const std::string out = dir_->file("col.txt");
  const std::string cmd =
      "python3 -c \"import sqlite3,json,sys; c=sqlite3.connect(sys.argv[1]); "
      "print(json.dumps([json.loads(w) for (w,) in c.execute('SELECT warnings FROM cases ORDER BY "
      "idx')]))\" '" +
      dir_->file("r.db") + "' > '" + out + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const nlohmann::json col = nlohmann::json::parse(read_text(out));
  ASSERT_EQ(col.size(), 2u);
  EXPECT_EQ(col[0], nlohmann::json::array());
  EXPECT_EQ(col[1][0].at("code"), "operating_range");
  EXPECT_TRUE(col[1][0].at("message").is_string());
}

TEST(CliSweep, WithoutStrictWarningsDoNotFailTheSweep) {
  TempDir dir;
  nlohmann::json s = two_speed_study("one");
  s["factors"][0]["levels"] = {1500};
  write_json(dir.file("s.json"), s);
  const RunResult r = run_vdvp({"sweep", dir.file("s.json"), "--db", dir.file("r.db"), "-q"}, 120);
  EXPECT_EQ(r.exit_code, 0) << describe(r);
}

TEST(CliSweep, SetAndStdinShapeTheStudyAndItsKeys) {
  TempDir dir;
  nlohmann::json s = two_speed_study("piped");
  s["factors"][0]["levels"] = {800};
  write_json(dir.file("s.json"), s);
  // The override goes into the resolved case, so the key differs from the plain study's.
  const std::string cmd = "'" + vdvp_binary() + "' sweep - --db '" + dir.file("r.db") +
                          "' -q --set base_case.operating_point.p_out_bar=8 < '" +
                          dir.file("s.json") + "' 2> '" + dir.file("err") + "'";
  const int st = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(st));
  ASSERT_EQ(WEXITSTATUS(st), 0) << read_text(dir.file("err"));
  const RunResult c =
      run_vdvp({"cases", "--db", dir.file("r.db"), "--study", "piped", "--format", "json"});
  ASSERT_EQ(c.exit_code, 0) << describe(c);
  const nlohmann::json rows = nlohmann::json::parse(c.out);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_NEAR(rows[0].at("scalars").at("p_out_bar").get<double>(), 8.0, 1e-12);
  const RunResult typo = run_vdvp({"sweep", dir.file("s.json"), "--db", dir.file("r2.db"), "--set",
                                   "base_case.operating_point.sped_rpm=1"});
  EXPECT_EQ(typo.exit_code, 2) << describe(typo);
  EXPECT_NE(typo.err.find("--set base_case.operating_point.sped_rpm"), std::string::npos)
      << describe(typo);
}

}  // namespace
}  // namespace vdvp::cli::testing

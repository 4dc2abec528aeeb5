// Study inputs that fail early through the built vdvp binary: a study the engine would refuse
// at some design point exits 2 before the results database is created, so a typo never leaves
// registered failing cases behind to block the corrected study.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

// The shipped surrogate study around the shipped Table 2 case, with one factor changed.
std::string surrogate_with(const TempDir& dir, const std::string& name, size_t factor,
                           const std::string& key, const nlohmann::json& value) {
  nlohmann::json j = read_json(source_path("studies/doe/surrogate.json"));
  j["base_case"] = source_path("studies/cases/table2.json");
  j["factors"][factor][key] = value;
  write_json(dir.file(name), j);
  return dir.file(name);
}

// Sweeps that study in a fresh directory, expecting the refusal: exit 2 and no results
// database. Returns the run for the message checks.
RunResult expect_refused_before_any_database(const std::string& name, size_t factor,
                                             const std::string& key, const nlohmann::json& value) {
  SCOPED_TRACE(name);
  const TempDir dir;
  const std::string db = dir.file("results.db");
  const RunResult r =
      run_vdvp({"sweep", surrogate_with(dir, name, factor, key, value), "--db", db, "--quiet"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_FALSE(std::filesystem::exists(db)) << db;
  return r;
}

TEST(StudyValidation, OutOfRangeLevelIsRefusedBeforeAnyDatabaseExists) {
  const RunResult r = expect_refused_before_any_database("typo.json", 0, "max", 55000);
  // speed levels 600, 18733.3, 36866.7, 55000: point 32 is the first beyond 20000 rpm.
  EXPECT_NE(r.err.find("typo.json: design point 32 (speed_rpm=36866.666666666664, p_out_bar=5, "
                       "displacement_fraction=0.2): "),
            std::string::npos)
      << describe(r);
  EXPECT_NE(r.err.find("operating_point.speed_rpm"), std::string::npos) << describe(r);
  EXPECT_TRUE(r.out.empty()) << describe(r);
}

TEST(StudyValidation, NegativeOutletPressureIsRefused) {
  const RunResult r = expect_refused_before_any_database("neg.json", 1, "min", -5);
  EXPECT_NE(r.err.find("neg.json: design point 0 (speed_rpm=600, p_out_bar=-5, "),
            std::string::npos)
      << describe(r);
  EXPECT_NE(r.err.find("operating_point.p_out_bar"), std::string::npos) << describe(r);
}

// 500 bar passed the engine (its bound was the oil model's); the case range table refuses it,
// on the plain design points, naming the factor and the point; no database is created.
TEST(StudyValidation, OutletPressureAboveAnyRatingIsRefusedNamingTheFactor) {
  const RunResult r = expect_refused_before_any_database("p500.json", 1, "max", 500);
  // p_out levels 5, 170, 335, 500: point 8 (600 rpm, 335 bar, 20 %) is the first beyond 250.
  EXPECT_NE(r.err.find("p500.json: design point 8 (speed_rpm=600, p_out_bar=335, "
                       "displacement_fraction=0.2): factor factors[1] (operating_point.p_out_bar): "
                       "value 335 is out of range: expected -0.9 <= value <= 250"),
            std::string::npos)
      << describe(r);
}

// A pump naming an area file relative to itself, used through a case and a study in other
// directories and run from yet another working directory: `simulate` and `sweep` read the same
// file. Then resume: editing the pump's notes keeps the key, editing the CSV re-runs the case.
class NamedFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const RunResult g =
        run_vdvp({"geometry", source_path("studies/pumps/reference.json"), "--export-tables",
                  dir_.file("pumps/t"), "--dphi-deg", "2", "--n-beta", "2"});
    ASSERT_EQ(g.exit_code, 0) << describe(g);
    write_pump("first");
    nlohmann::json c = read_json(source_path("studies/cases/table2.json"));
    c["pump"] = "../pumps/pump.json";
    std::filesystem::create_directories(dir_.file("cases"));
    write_json(dir_.file("cases/case.json"), c);
    const nlohmann::json study = {{"name", "named-files"},
                                  {"base_case", "../cases/case.json"},
                                  {"factors", {{{"path", "operating_point.speed_rpm"}}}},
                                  {"design", {{"type", "list"}, {"points", {{1500}}}}}};
    std::filesystem::create_directories(dir_.file("doe"));
    write_json(dir_.file("doe/study.json"), study);
    std::filesystem::create_directories(dir_.file("elsewhere"));
  }
  void write_pump(const std::string& notes) {
    nlohmann::json p = read_json(source_path("studies/pumps/reference.json"));
    p.erase("ports");
    p["area_file"] = "t/areas.csv";  // relative to the pump file
    p["notes"] = notes;
    write_json(dir_.file("pumps/pump.json"), p);
  }
  nlohmann::json sweep() const {
    const RunResult r = run_vdvp({"sweep", dir_.file("doe/study.json"), "--db",
                                  dir_.file("results.db"), "--json", "--quiet"},
                                 60, dir_.file("elsewhere"));
    EXPECT_EQ(r.exit_code, 0) << describe(r);
    const nlohmann::json j = nlohmann::json::parse(r.out, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << describe(r);
    return j;
  }
  TempDir dir_;
};

TEST_F(NamedFiles, SimulateAndSweepResolveAgainstThePumpFileFromAnyDirectory) {
  const RunResult s =
      run_vdvp({"simulate", dir_.file("cases/case.json"), "--json"}, 60, dir_.file("elsewhere"));
  ASSERT_EQ(s.exit_code, 0) << describe(s);
  const nlohmann::json j = sweep();
  EXPECT_EQ(j["done"], 1) << j.dump();
  EXPECT_EQ(j["failed"], 0) << j.dump();
  // The sweep's case is the simulate case: the same Q_A.
  const RunResult e = run_vdvp({"export", "--db", dir_.file("results.db"), "--study", "named-files",
                                "--out", dir_.file("out.csv")});
  ASSERT_EQ(e.exit_code, 0) << describe(e);
  const Csv csv = read_csv(dir_.file("out.csv"));
  const int q = column(csv, "q_a_mean_lpm");
  ASSERT_GE(q, 0);
  ASSERT_EQ(csv.rows.size(), 1u);
  const double q_sim = nlohmann::json::parse(s.out)["q_a_mean_lpm"].get<double>();
  EXPECT_NEAR(std::stod(csv.rows[0][q]), q_sim, 1e-6 * std::abs(q_sim));
}

TEST_F(NamedFiles, ResumeFollowsTheFileContentNotTheNotes) {
  setenv("VDVP_TEST_EVALUATOR", "synthetic", 1);  // cheap cases: only the keys matter here
  EXPECT_EQ(sweep()["done"], 1);
  write_pump("edited notes");
  nlohmann::json again = sweep();
  EXPECT_EQ(again["skipped"], 1) << again.dump();
  EXPECT_EQ(again["done"], 0) << again.dump();
  // The same table with one comment line more: other bytes, so another key. The stored result
  // is not reused: resuming the study either runs the case again or refuses the changed point
  // (the store keeps a study's cases fixed: results/store.cpp), never skips it.
  write_text(dir_.file("pumps/t/areas.csv"),
             "# edited\n" + read_text(dir_.file("pumps/t/areas.csv")));
  const RunResult r = run_vdvp(
      {"sweep", dir_.file("doe/study.json"), "--db", dir_.file("results.db"), "--json", "--quiet"},
      60, dir_.file("elsewhere"));
  if (r.exit_code == 2) {
    // The store names the stored point the changed file took out of the definition.
    EXPECT_NE(r.err.find("are not in this definition (design point 0"), std::string::npos)
        << describe(r);
  } else {
    ASSERT_EQ(r.exit_code, 0) << describe(r);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["skipped"], 0) << j.dump();
    EXPECT_EQ(j["done"], 1) << j.dump();
  }
  // Under a new study name the edited table is run.
  nlohmann::json study = read_json(dir_.file("doe/study.json"));
  study["name"] = "named-files-2";
  write_json(dir_.file("doe/study.json"), study);
  again = sweep();
  EXPECT_EQ(again["done"], 1) << again.dump();
  unsetenv("VDVP_TEST_EVALUATOR");
}

}  // namespace
}  // namespace vdvp::cli::testing

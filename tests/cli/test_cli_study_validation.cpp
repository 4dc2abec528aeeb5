// Study inputs that fail early through the built vdvp binary: a study the engine would refuse
// at some design point exits 2 before the results database is created, so a typo never leaves
// registered failing cases behind to block the corrected study.
#include <gtest/gtest.h>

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

TEST(StudyValidation, OutOfRangeLevelIsRefusedBeforeAnyDatabaseExists) {
  const TempDir dir;
  const std::string db = dir.file("results.db");
  const RunResult r =
      run_vdvp({"sweep", surrogate_with(dir, "typo.json", 0, "max", 55000), "--db", db, "--quiet"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  // speed levels 600, 18733.3, 36866.7, 55000: point 32 is the first beyond 20000 rpm.
  EXPECT_NE(r.err.find("typo.json: design point 32 (speed_rpm=36866.666666666664, p_out_bar=5, "
                       "displacement_fraction=0.2): "),
            std::string::npos)
      << describe(r);
  EXPECT_NE(r.err.find("operating_point.speed_rpm"), std::string::npos) << describe(r);
  EXPECT_TRUE(r.out.empty()) << describe(r);
  EXPECT_FALSE(std::filesystem::exists(db)) << db;
}

TEST(StudyValidation, NegativeOutletPressureIsRefused) {
  const TempDir dir;
  const std::string db = dir.file("results.db");
  const RunResult r =
      run_vdvp({"sweep", surrogate_with(dir, "neg.json", 1, "min", -5), "--db", db, "--quiet"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("neg.json: design point 0 (speed_rpm=600, p_out_bar=-5, "),
            std::string::npos)
      << describe(r);
  EXPECT_NE(r.err.find("operating_point.p_out_bar"), std::string::npos) << describe(r);
  EXPECT_FALSE(std::filesystem::exists(db)) << db;
}

}  // namespace
}  // namespace vdvp::cli::testing

// Duty-cycle runs as batch cases: a base_duty study resolves into self-contained cases (the
// system and its valve inlined, every other file hashed), factors address the inlined system,
// loading checks every point, and the evaluator returns the metrics as scalars.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "studies/duty_evaluator.hpp"
#include "studies/study.hpp"
#include "tests/support.hpp"

namespace vdvp::studies {
namespace {

using nlohmann::json;
const std::string kSweep =
    std::string(VDVP_SOURCE_DIR) + "/studies/control/sweep-valve-bandwidth.json";

TEST(DutyEvaluator, ShippedSweepExpandsIntoInlinedSystems) {
  const Study s = load_study(kSweep);
  EXPECT_EQ(s.kind, StudyKind::duty);
  ASSERT_EQ(s.points.size(), 6u);  // 3 bandwidths x 2 gains
  EXPECT_EQ(s.factor_columns, (std::vector<std::string>{"spool_hz", "kp"}));
  const json& c = s.points[5].resolved_case;
  EXPECT_DOUBLE_EQ(c["system"]["valve"]["spool"]["natural_frequency_hz"].get<double>(), 60);
  EXPECT_DOUBLE_EQ(c["system"]["controller"]["kp"].get<double>(), 5);
  EXPECT_EQ(c["plant"], "simplified");
  EXPECT_DOUBLE_EQ(c["from_s"].get<double>(), 16.8);
  // The pump, surrogates, cycle and sidecar are hashed; the valve is inlined, not listed.
  EXPECT_EQ(c["files"].size(), 4u) << c["files"].dump();
  for (const auto& [path, sha] : c["files"].items()) {
    EXPECT_TRUE(std::filesystem::exists(path)) << path;
    EXPECT_EQ(sha.get<std::string>().size(), 64u);
  }
  EXPECT_NE(s.points[0].resolved_case, s.points[1].resolved_case);
}

TEST(DutyEvaluator, BadStudiesNameTheKeyOrPoint) {
  const json base = load_study(kSweep).definition;
  auto error = [&](const json& j) {
    return test_support::error_of([&] { parse_study(j, kSweep); });
  };
  json j = base;
  j["base_duty"]["plant"] = "fast";
  EXPECT_NE(error(j).find("plant"), std::string::npos);
  j = base;
  j["base_duty"]["to_s"] = 99.0;
  EXPECT_NE(error(j).find("not inside the cycle"), std::string::npos) << error(j);
  j = base;
  j["base_case"] = "../cases/table2.json";
  EXPECT_NE(error(j).find("not both"), std::string::npos);
  j = base;
  j["factors"][1]["levels"] = {-1, 5};  // a negative gain is refused by the PI reader
  const std::string e = error(j);
  EXPECT_NE(e.find("design point 0"), std::string::npos) << e;
  EXPECT_NE(e.find("kp"), std::string::npos) << e;
  j = base;
  j["factors"][1]["column"] = "rms_error_bar";
  EXPECT_NE(error(j).find("would shadow"), std::string::npos);
  j = base;
  j["record"] = {{"profiles", true}};
  EXPECT_NE(error(j).find("record.profiles"), std::string::npos);
}

TEST(DutyEvaluator, AChangedFileIsRefused) {
  test_support::TempDir dir;
  const std::string src = std::string(VDVP_SOURCE_DIR) + "/studies/cycles/transmission";
  for (const char* ext : {".csv", ".json"})
    std::filesystem::copy_file(src + ext, dir.file(std::string("c") + ext));
  json j = load_study(kSweep).definition;
  j["base_duty"]["cycle"] = dir.file("c.csv");
  const Study s = parse_study(j, kSweep);
  test_support::write_text(dir.file("c.csv"),
                           test_support::read_text(dir.file("c.csv")) + "# edited\n");
  const std::string e =
      test_support::error_of([&] { check_duty_case(s.points[0].resolved_case, "case"); });
  EXPECT_NE(e.find("changed since the study was loaded"), std::string::npos) << e;
}

TEST(DutyEvaluator, ReturnsTheMetricsAsScalars) {
  json j = load_study(kSweep).definition;
  j["factors"] = json::array({{{"path", "system.controller.kp"}, {"levels", {5}}}});
  const Study s = parse_study(j, kSweep);
  const CaseOutcome o = duty_evaluator()(s.points[0]);
  std::map<std::string, double> m(o.scalars.begin(), o.scalars.end());
  for (const std::string& k : duty_output_names()) EXPECT_TRUE(m.count(k)) << k;
  EXPECT_NEAR(m.at("simulated_s"), 2.2, 1e-9);  // 16.8-19 s
  ASSERT_TRUE(m.count("event0_rise_time_s"));   // the 6 -> 10 bar step at 17 s
  EXPECT_GT(m.at("event0_rise_time_s"), 0.0);
  EXPECT_LT(m.at("event0_rise_time_s"), 0.5);
  EXPECT_DOUBLE_EQ(m.at("response_time_median_s"), m.at("event0_rise_time_s"));
  EXPECT_GE(m.at("spool_within_50"), m.at("spool_within_20"));
  EXPECT_GT(m.at("max_error_bar"), 0.0);
  EXPECT_GT(o.solver["steps"].get<long>(), 0);
}

}  // namespace
}  // namespace vdvp::studies

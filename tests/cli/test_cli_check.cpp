// vdvp check FILE through the built binary: each kind (case, pump, study, cycle) detected from
// the content or given by --kind, its resolved form printed as JSON, bad input exit 2.
#include <gtest/gtest.h>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

nlohmann::json check_ok(const std::vector<std::string>& args) {
  std::vector<std::string> a = {"check"};
  a.insert(a.end(), args.begin(), args.end());
  const RunResult r = run_vdvp(a);
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  if (r.exit_code != 0) return nullptr;
  return nlohmann::json::parse(r.out);
}

TEST(CliCheck, CaseIsResolvedWithItsPumpInlinedAndKeyed) {
  const nlohmann::json j = check_ok({source_path("studies/cases/table2.json")});
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.at("kind"), "case");
  EXPECT_TRUE(j.at("resolved").at("pump").is_object());  // inlined
  EXPECT_EQ(j.at("resolved").at("operating_point").at("speed_rpm"), 1500);
  EXPECT_EQ(j.at("case_key").get<std::string>().size(), 64u);
  // An override is part of the resolved case and so of its key.
  const nlohmann::json o = check_ok(
      {source_path("studies/cases/table2.json"), "--set", "operating_point.speed_rpm=2000"});
  ASSERT_TRUE(o.is_object());
  EXPECT_EQ(o.at("resolved").at("operating_point").at("speed_rpm"), 2000);
  EXPECT_NE(o.at("case_key"), j.at("case_key"));
}

TEST(CliCheck, PumpStudyAndCycleAreDetected) {
  const nlohmann::json p = check_ok({source_path("studies/pumps/reference.json")});
  ASSERT_TRUE(p.is_object());
  EXPECT_EQ(p.at("kind"), "pump");
  EXPECT_NEAR(p.at("displacement_cc_per_rev").get<double>(), 25.0, 0.05);
  EXPECT_EQ(p.at("n_dc"), 7);

  const nlohmann::json s = check_ok({source_path("studies/doe/surrogate.json")});
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s.at("kind"), "study");
  EXPECT_EQ(s.at("n_points"), 64);
  EXPECT_EQ(s.at("points").size(), 64u);
  EXPECT_EQ(s.at("points")[0].at("case_key").get<std::string>().size(), 64u);

  const nlohmann::json c = check_ok({source_path("studies/cycles/speed-sweep.csv")});
  ASSERT_TRUE(c.is_object());
  EXPECT_EQ(c.at("kind"), "cycle");
  EXPECT_GT(c.at("samples").get<int>(), 10);
  // The sidecar names the same cycle; --kind forces the kind.
  const nlohmann::json sc = check_ok({source_path("studies/cycles/speed-sweep.json")});
  ASSERT_TRUE(sc.is_object());
  EXPECT_EQ(sc.at("kind"), "cycle");
  const nlohmann::json k =
      check_ok({source_path("studies/pumps/reference.json"), "--kind", "pump"});
  ASSERT_TRUE(k.is_object());
  EXPECT_EQ(k.at("kind"), "pump");
}

TEST(CliCheck, BadInputIsExitTwoWithTheUsualMessage) {
  TempDir dir;
  // A case whose speed is out of range: the engine's message, naming file and key.
  nlohmann::json c = read_json(source_path("studies/cases/table2.json"));
  c["pump"] = source_path("studies/pumps/reference.json");
  c["operating_point"]["speed_rpm"] = 50;
  write_json(dir.file("slow.json"), c);
  const RunResult r = run_vdvp({"check", dir.file("slow.json")});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find(dir.file("slow.json")), std::string::npos) << describe(r);
  EXPECT_NE(r.err.find("operating_point.speed_rpm"), std::string::npos) << describe(r);
  // A pump read as a study: refused by the study schema.
  const RunResult k =
      run_vdvp({"check", source_path("studies/pumps/reference.json"), "--kind", "study"});
  EXPECT_EQ(k.exit_code, 2) << describe(k);
  // Content of no known kind.
  write_text(dir.file("what.json"), R"({"hello": 1})");
  const RunResult u = run_vdvp({"check", dir.file("what.json")});
  EXPECT_EQ(u.exit_code, 2) << describe(u);
  EXPECT_NE(u.err.find("--kind"), std::string::npos) << describe(u);
  // Malformed JSON: line and column.
  write_text(dir.file("bad.json"), "{\"operating_point\": {b}}");
  const RunResult m = run_vdvp({"check", dir.file("bad.json")});
  EXPECT_EQ(m.exit_code, 2) << describe(m);
  EXPECT_NE(m.err.find(dir.file("bad.json") + ":1:"), std::string::npos) << describe(m);
}

}  // namespace
}  // namespace vdvp::cli::testing

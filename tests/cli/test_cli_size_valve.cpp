// vdvp size-valve: the --json keys of issue 10 on a short constructed cycle, an infeasible box as
// a result (exit 0, feasible false, the binding constraint named), bad input exit 2 naming the
// file and the key.
#include <gtest/gtest.h>

#include "step_cycle.hpp"
#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

using nlohmann::json;

class CliSizeValve : public ::testing::Test {
 protected:
  void SetUp() override { test_support::write_step_cycle(dir_, "test_cli_size_valve"); }

  json study() const {
    return json::parse(R"({
      "name": "cli", "system": ")" +
                       source_path("studies/control/pi-20hz.json") + R"(",
      "cycle": "step.csv",
      "decision": {"rated_flow_lpm_at_5bar": {"min": 2, "max": 20},
                   "bandwidth_hz": {"min": 20, "max": 60},
                   "kp": {"min": 2, "max": 2}, "ki_per_s": {"min": 2, "max": 2}},
      "constraints": {"max_time_outside_band_s": 0.2},
      "optimiser": {"batch_size": 0, "polish": "none", "flow_tolerance_lpm": 4,
                    "bandwidth_tolerance_hz": 20},
      "curves": {"flow_points": 2, "bandwidth_points": 2},
      "verify_full_model": false
    })");
  }

  RunResult size(const json& s, const std::vector<std::string>& extra = {"--json"}) const {
    write_json(dir_.file("study.json"), s);
    std::vector<std::string> args = {
        "size-valve", dir_.file("study.json"), "--db", dir_.file("s.db"), "--threads", "2"};
    args.insert(args.end(), extra.begin(), extra.end());
    return run_vdvp(args, 300);
  }

  TempDir dir_;
};

TEST_F(CliSizeValve, JsonKeys) {
  const RunResult r = size(study());
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const json j = json::parse(r.out);
  for (const char* k :
       {"feasible", "flow_gain_lpm_per_bar", "rated_flow_lpm_at_5bar", "bandwidth_hz_100",
        "bandwidth_hz_50", "binding_constraint", "robust", "evaluations", "verified_full_model",
        "requirement", "nlp_bound", "baseline", "dissertation", "curves"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* k : {"feasible", "flow_gain_lpm_per_bar", "rated_flow_lpm_at_5bar",
                        "bandwidth_hz_100", "bandwidth_hz_50", "binding_constraint"})
    EXPECT_TRUE(j["robust"].contains(k)) << k;
  EXPECT_TRUE(j["feasible"].get<bool>()) << j["binding_constraint"].dump();
  EXPECT_DOUBLE_EQ(j["flow_gain_lpm_per_bar"].get<double>(),
                   j["rated_flow_lpm_at_5bar"].get<double>() / 5);
  EXPECT_EQ(j["dissertation"]["flow_gain_lpm_per_bar"], 5.0);
  EXPECT_EQ(j["dissertation"]["bandwidth_hz_100"], 20.0);
  EXPECT_GT(j["evaluations"].get<int>(), 0);
  EXPECT_FALSE(j["verified_full_model"].get<bool>());  // the study turns it off
  for (const char* k : {"least_bandwidth_vs_flow_gain", "response_time_vs_bandwidth"}) {
    ASSERT_TRUE(j["curves"][k].is_string()) << k;
    EXPECT_NE(read_text(j["curves"][k].get<std::string>()).find("bandwidth_hz_100"),
              std::string::npos);
  }
  // Again on the same database: everything read back, same answer.
  const RunResult again = size(study());
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const json k = json::parse(again.out);
  EXPECT_EQ(k["simulations_this_run"], 0);
  EXPECT_EQ(k["rated_flow_lpm_at_5bar"], j["rated_flow_lpm_at_5bar"]);
  EXPECT_EQ(k["bandwidth_hz_100"], j["bandwidth_hz_100"]);
}

TEST_F(CliSizeValve, InfeasibleIsAResult) {
  json s = study();
  s["decision"]["rated_flow_lpm_at_5bar"] = {{"min", 0.2}, {"max", 0.3}};
  s["curves"] = {{"flow_points", 0}, {"bandwidth_points", 0}};
  const RunResult r = size(s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_FALSE(j["feasible"].get<bool>());
  EXPECT_FALSE(j["binding_constraint"]["met"].get<bool>());
  EXPECT_EQ(j["binding_constraint"]["event_label"], "step 6 -> 10 bar");
  EXPECT_EQ(j["binding_constraint"]["scenario"], "nominal");
  EXPECT_GT(j["binding_constraint"]["normalised"].get<double>(), 0);
  // The text form says so too.
  const RunResult t = size(s, {});
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("INFEASIBLE"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("missed by"), std::string::npos) << t.out;
}

TEST_F(CliSizeValve, BadInputExit2NamesFileAndKey) {
  json s = study();
  s["decision"]["bandwidth_hz"] = {{"min", 60}, {"max", 20}};
  RunResult r = size(s);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE((r.out + r.err).find("study.json"), std::string::npos) << r.out << r.err;
  EXPECT_NE((r.out + r.err).find("decision.bandwidth_hz"), std::string::npos) << r.out << r.err;

  write_text(dir_.file("cat.csv"), "name,bandwidth_hz\nv,20\n");
  s = study();
  s["objective"] = {{"type", "catalogue"}, {"file", "cat.csv"}};
  r = size(s);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE((r.out + r.err).find("cat.csv"), std::string::npos) << r.out << r.err;
  EXPECT_NE((r.out + r.err).find("rated_flow_lpm_at_5bar"), std::string::npos) << r.out << r.err;

  s = study();
  s["windows"] = json::array({{{"from_s", 1.0}, {"to_s", 0.5}}});
  r = size(s);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE((r.out + r.err).find("windows[0]"), std::string::npos) << r.out << r.err;
}

}  // namespace
}  // namespace vdvp::cli::testing

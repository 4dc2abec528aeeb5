// vdvp analyze flow-gain through the built binary: the --json keys (with units) on the shipped
// cycle cut to two events, the --csv trace, the text report, and bad input (exit 2 naming the
// file or option).
#include <gtest/gtest.h>

#include <string>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

using nlohmann::json;

const std::string kSystem = source_path("studies/control/pi-20hz.json");

class CliFlowGain : public ::testing::Test {
 protected:
  // The shipped transmission cycle with only the events whose labels start with the given
  // prefixes (all events are kept when none is given); returns the CSV path.
  std::string cycle(const std::string& name, const std::vector<std::string>& keep) const {
    const std::string csv = dir_.file(name + ".csv");
    write_text(csv, read_text(source_path("studies/cycles/transmission.csv")));
    json side = read_json(source_path("studies/cycles/transmission.json"));
    json events = json::array();
    for (const json& e : side.at("events"))
      for (const std::string& k : keep)
        if (e.at("label").get<std::string>().rfind(k, 0) == 0) events.push_back(e);
    side["events"] = events;
    write_json(dir_.file(name + ".json"), side);
    return csv;
  }
  TempDir dir_;
};

TEST_F(CliFlowGain, JsonKeysAndCsv) {
  const std::string c = cycle("two", {"sizing event", "Fig. 73"});
  const std::string out = dir_.file("kv.csv");
  const RunResult r = run_vdvp({"analyze", "flow-gain", kSystem, "--cycle", c, "--json", "--margin",
                                "1.5", "--nlp-nodes", "20", "--csv", out},
                               120);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const json j = json::parse(r.out);
  for (const char* k : {"flow_gain_lpm_per_bar", "rated_flow_lpm_at_5bar", "margin",
                        "governing_event", "rate_feasible", "rated_dp_bar", "desired", "events",
                        "nlp_bound", "nlp_bound_refined", "dissertation"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_DOUBLE_EQ(j.at("margin").get<double>(), 1.5);
  EXPECT_EQ(j.at("desired"), "steady");
  EXPECT_DOUBLE_EQ(j.at("dissertation").at("flow_gain_lpm_per_bar").get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(j.at("dissertation").at("rated_flow_lpm_at_5bar").get<double>(), 25.0);
  const json& ev = j.at("events");
  ASSERT_EQ(ev.size(), 2u);
  double rated = 0;
  for (const json& e : ev) {
    for (const char* k : {"event", "t_s", "kind", "label", "rate_feasible", "flow_gain_lpm_per_bar",
                          "rated_flow_lpm_at_5bar", "t_at_max_s", "direction", "dp_at_max_bar",
                          "q_at_max_lpm", "rise_time_s", "nlp_bound"})
      EXPECT_TRUE(e.contains(k)) << k;
    EXPECT_TRUE(e.at("rate_feasible").get<bool>());
    EXPECT_TRUE(e.at("nlp_bound").at("feasible").get<bool>());
    // The bound is never above the requirement of the rate-limited ramp it improves on.
    EXPECT_LE(e.at("nlp_bound").at("rated_flow_lpm_at_5bar").get<double>(),
              e.at("rated_flow_lpm_at_5bar").get<double>() * (1 + 1e-6));
    rated = std::max(rated, e.at("rated_flow_lpm_at_5bar").get<double>());
  }
  // Governing x margin: the Fig. 73 step (6 -> 10 bar in 100 ms) needs more than the tip-out.
  EXPECT_EQ(j.at("governing_event").get<int>(), 1);
  EXPECT_NEAR(j.at("rated_flow_lpm_at_5bar").get<double>(), 1.5 * rated, 1e-9 * rated);
  const Csv csv = read_csv(out);
  for (const char* k : {"event", "t_s", "beta_deg", "k_v_lpm_per_bar", "rated_flow_lpm_at_5bar",
                        "dp_bar", "q_lpm", "direction"})
    EXPECT_GE(column(csv, k), 0) << k;
  EXPECT_GT(csv.rows.size(), 1000u);  // two windows of 1 and 2 s at 1 ms
}

TEST_F(CliFlowGain, TextReportNamesTheGoverningEventAndTheText) {
  const RunResult r = run_vdvp({"analyze", "flow-gain", kSystem, "--cycle",
                                cycle("one", {"sizing event"}), "--nlp-nodes", "0"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("governing event 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("dissertation (L1700): 5"), std::string::npos) << r.out;
}

TEST_F(CliFlowGain, BadInputExitsTwoNamingFileOrOption) {
  const std::string none = cycle("none", {});
  RunResult r = run_vdvp({"analyze", "flow-gain", kSystem, "--cycle", none});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("none.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("events"), std::string::npos) << r.err;
  const std::string c = cycle("one", {"sizing event"});
  r = run_vdvp({"analyze", "flow-gain", kSystem, "--cycle", c, "--margin", "0.5"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("--margin"), std::string::npos) << r.err;
  r = run_vdvp({"analyze", "flow-gain", kSystem, "--cycle", c, "--desired", "ideal"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
}

}  // namespace
}  // namespace vdvp::cli::testing

// The sizing study's "scenarios" section (control/io/scenario_io): the grid, the worst-case
// corners, the Monte Carlo block, and the refusals naming file and key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "common/error.hpp"
#include "common/json.hpp"
#include "control/io/scenario_io.hpp"

namespace vdvp::control {
namespace {

ScenarioSet parse(const std::string& text) {
  return parse_scenarios(parse_json_text(text, "study.json"), "study.json: scenarios");
}

std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ScenarioIo, GridAndMonteCarlo) {
  const ScenarioSet s = parse(R"({
    "grid": {"temperature_C": [-40, 150], "air_fraction": [0.03, 0.09],
             "spring_rate_factor": [0.83, 1.0, 1.17]},
    "monte_carlo": {"samples": 50, "seed": 7, "temperature_C": [0, 100],
                    "spring_rate_spread": 0.1, "v_d0_factor": [0.95, 1.05]}})");
  ASSERT_EQ(s.grid.size(), 12u);
  EXPECT_EQ(s.grid[0].name, "T-40_air0.03_k0.83");
  EXPECT_EQ(s.grid[0].tau_rc_factor, 1.0);
  EXPECT_EQ(s.monte_carlo_samples, 50);
  EXPECT_EQ(s.seed, 7u);
  EXPECT_EQ(s.ranges.t_lo, 0);
  EXPECT_EQ(s.ranges.t_hi, 100);
  EXPECT_EQ(s.ranges.spring_spread, 0.1);
  EXPECT_EQ(s.ranges.air_lo, MonteCarloRanges{}.air_lo) << "an absent range keeps its default";
  const std::vector<Scenario> mc = monte_carlo_scenarios(s);
  ASSERT_EQ(mc.size(), 50u);
  for (const Scenario& x : mc) {
    EXPECT_GE(x.temperature_C, 0);
    EXPECT_LE(x.temperature_C, 100);
    EXPECT_LE(std::abs(x.spring_rate_factor - 1), 0.1 + 1e-15);
  }
}

TEST(ScenarioIo, WorstCaseCornersAndEmpty) {
  EXPECT_EQ(parse(R"({"worst_case_corners": true})").grid.size(), 32u);
  const ScenarioSet e = parse("{}");
  EXPECT_TRUE(e.grid.empty());
  EXPECT_EQ(e.monte_carlo_samples, 0);
}

// The shipped sizing study's form: named scenarios after the grid, "grid": "worst_case" as the
// corners, free-text notes; a named scenario outside the model's range names itself.
TEST(ScenarioIo, NamedListAndWorstCaseString) {
  const ScenarioSet s = parse(R"({"note": "one axis at a time",
    "grid": "worst_case",
    "list": [{"name": "cold", "temperature_C": -40},
             {"name": "soft", "spring_rate_factor": 0.83, "note": "Table 4"}]})");
  const std::size_t corners = scenario_grid(worst_case_axes()).size();
  ASSERT_EQ(s.grid.size(), corners + 2);
  EXPECT_EQ(s.grid[corners].name, "cold");
  EXPECT_EQ(s.grid[corners].temperature_C, -40);
  EXPECT_TRUE(std::isnan(s.grid[corners].air_fraction));
  EXPECT_EQ(s.grid[corners + 1].spring_rate_factor, 0.83);
  EXPECT_EQ(s.grid[corners + 1].tau_rc_factor, 1.0);
  EXPECT_NE(error_of(R"({"grid": "corners"})").find("study.json: scenarios.grid"),
            std::string::npos);
  const std::string e = error_of(R"({"list": [{"name": "frozen", "temperature_C": -60}]})");
  EXPECT_NE(e.find("frozen"), std::string::npos) << e;
}

TEST(ScenarioIo, FileReader) {
  const std::string path = ::testing::TempDir() + "/scenarios-io-test.json";
  {
    std::ofstream f(path);
    f << R"({"grid": {"v_d0_factor": [0.9, 1.1]}})";
  }
  const ScenarioSet s = load_scenarios(path);
  ASSERT_EQ(s.grid.size(), 2u);
  EXPECT_EQ(s.grid[1].name, "vd1.1");
  std::remove(path.c_str());
}

TEST(ScenarioIo, RefusalsNameFileAndKey) {
  struct Case {
    const char* text;
    const char* key;
  };
  const Case cases[] = {
      {R"({"grid": {"temperature_C": [-50]}})", "study.json: scenarios.grid.temperature_C[0]"},
      {R"({"grid": {"temperature": [20]}})", "temperature"},
      {R"({"grid": {"air_fraction": []}})", "scenarios.grid.air_fraction"},
      {R"({"grid": {"spring_rate_factor": [0.83, 0.83]}})", "spring_rate_factor[1]"},
      {R"({"grid": {"tau_rc_factor": "1.05"}})", "scenarios.grid.tau_rc_factor"},
      {R"({"worst_case_corners": true, "grid": {}})", "scenarios.grid"},
      {R"({"monte_carlo": {"seed": 3}})", "scenarios.monte_carlo.samples"},
      {R"({"monte_carlo": {"samples": -1}})", "scenarios.monte_carlo.samples"},
      {R"({"monte_carlo": {"samples": 5, "seed": 1.5}})", "scenarios.monte_carlo.seed"},
      {R"({"monte_carlo": {"samples": 5, "temperature_C": [100, 0]}})",
       "scenarios.monte_carlo.temperature_C"},
      {R"({"monte_carlo": {"samples": 5, "air_fraction": [0.03]}})",
       "scenarios.monte_carlo.air_fraction"},
      {R"({"monte_carlo": {"samples": 5, "v_d0_factor": [0.2, 1.0]}})",
       "scenarios.monte_carlo.v_d0_factor"},
      {R"({"monte_carlo": {"samples": 5, "spring_rate_spread": 0.9}})",
       "scenarios.monte_carlo.spring_rate_spread"},
      {R"({"montecarlo": {}})", "montecarlo"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.text);
    EXPECT_NE(e.find("study.json"), std::string::npos) << c.text << " -> " << e;
    EXPECT_NE(e.find(c.key), std::string::npos) << c.text << " -> " << e;
  }
  EXPECT_THROW(parse("[1]"), InputError);
}

}  // namespace
}  // namespace vdvp::control

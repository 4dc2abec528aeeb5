// vdvp duty: the --json keys on a short window, the bad inputs the issue names (exit 2) with a
// message naming the file, key or line, the time and the state; and duty runs as cases of the batch
// engine (a base_duty study swept into a database and exported).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "small_cycle.hpp"
#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

using nlohmann::json;

const char* kCsvHeader = test_support::kSmallCycleHeader;

// A 1 s cycle at 2000 rpm, 6 bar on the 8.23 load, one sample per 0.1 s (lines 2..12).
std::string small_csv() {
  std::string s = std::string(test_support::kSmallCycleComment) + kCsvHeader;
  for (int i = 0; i <= 10; ++i) s += std::to_string(i / 10.0) + ",2000,6,0.01,0.11\n";
  return s;
}

const std::string kSidecar = test_support::small_cycle_sidecar("test_cli_duty", "0", "0.2");

class CliDuty : public ::testing::Test {
 protected:
  void SetUp() override {
    system_ = dir_.file("pi.json");
    write_json(system_, pi_system());
  }
  json pi_system() const {
    return {{"pump", source_path("studies/pumps/reference.json")},
            {"surrogates", source_path("studies/control/reference-surrogates.json")},
            {"valve", source_path("studies/control/valves/moog-d633.json")},
            {"controller", {{"type", "pi"}, {"kp", 5}, {"ki_per_s", 10}}}};
  }
  // Writes NAME.csv and NAME.json; returns the CSV's path.
  std::string cycle(const std::string& name, const std::string& csv,
                    const std::string& sidecar = kSidecar) const {
    const std::string f = dir_.file(name + ".csv");
    write_text(f, csv);
    write_text(dir_.file(name + ".json"), sidecar);
    return f;
  }
  RunResult duty(const std::string& system, const std::string& cycle_csv,
                 std::vector<std::string> extra = {}) const {
    std::vector<std::string> args = {"duty", system, "--cycle", cycle_csv};
    args.insert(args.end(), extra.begin(), extra.end());
    return run_vdvp(args, 60);
  }
  TempDir dir_;
  std::string system_;
};

void expect_in(const std::string& text, const std::string& what) {
  EXPECT_NE(text.find(what), std::string::npos) << "missing \"" << what << "\" in: " << text;
}

TEST_F(CliDuty, JsonKeysOnAShortWindow) {
  // The 6 -> 12 bar step of the shipped speed sweep at 16 s, on the Moog valve.
  const RunResult r =
      run_vdvp({"duty", source_path("studies/control/pi-moog.json"), "--cycle",
                source_path("studies/cycles/speed-sweep.csv"), "--from", "15.9", "--to", "17.0",
                "--json"},  // the retuned gains settle after the step (8.20's limit-cycled)
               60);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  for (const char* k :
       {"events", "response_time_median_s", "rms_error_bar", "max_error_bar", "spool_within_20",
        "spool_within_50", "real_time_factor", "oscillation_rms_bar", "oscillation_peak_rms_bar",
        "oscillation_peak_window_s", "oscillation_limit_bar"})
    EXPECT_TRUE(j.contains(k)) << k;
  ASSERT_EQ(j["events"].size(), 1u) << j.dump(2);
  const json& e = j["events"][0];
  for (const char* k : {"t_s", "kind", "delay_s", "rise_time_s", "overshoot_bar", "settling_s"})
    EXPECT_TRUE(e.contains(k)) << k;
  EXPECT_EQ(e["kind"], "p_ref_step");
  EXPECT_DOUBLE_EQ(e["t_s"].get<double>(), 16.0);
  ASSERT_TRUE(e["rise_time_s"].is_number()) << e.dump();
  EXPECT_GT(e["rise_time_s"].get<double>(), 0.0);
  EXPECT_LT(e["rise_time_s"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["response_time_median_s"].get<double>(), e["rise_time_s"].get<double>());
  EXPECT_GE(j["spool_within_50"].get<double>(), j["spool_within_20"].get<double>());
  EXPECT_LE(j["spool_within_50"].get<double>(), 1.0);
  EXPECT_GT(j["real_time_factor"].get<double>(), 0.0);
  EXPECT_GE(j["max_error_bar"].get<double>(), j["rms_error_bar"].get<double>());
}

TEST_F(CliDuty, TheSmallCycleRuns) {  // the fixtures below differ from it in one thing only
  const RunResult r = duty(system_, cycle("ok", small_csv()), {"--json"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST_F(CliDuty, NonMonotoneTime) {
  std::string csv = small_csv();
  csv.replace(csv.find("0.500000,"), 9, "0.350000,");  // line 8 goes back behind line 7 (0.4)
  const std::string f = cycle("back", csv);
  const RunResult r = duty(system_, f);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  expect_in(r.err, f + ":8:");
  expect_in(r.err, "before the previous sample");
}

TEST_F(CliDuty, GappedTime) {
  std::string csv = small_csv();
  csv.erase(csv.find("0.400000,"), std::string("0.400000,2000,6,0.01,0.11\n").size());
  csv.erase(csv.find("0.500000,"), std::string("0.500000,2000,6,0.01,0.11\n").size());
  const std::string f = cycle("gap", csv);  // 0.3 -> 0.6 s: 0.3 s > max_gap_s 0.2
  const RunResult r = duty(system_, f);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  expect_in(r.err, f);
  expect_in(r.err, f + ":7:");
  expect_in(r.err, "gap of 0.3");
}

TEST_F(CliDuty, SpeedOutsideThePumpRange) {
  std::string csv = small_csv();
  csv.replace(csv.find("0.500000,2000"), 13, "0.500000,7000");  // line 8
  const std::string f = cycle("fast", csv);
  const RunResult r = duty(system_, f);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  expect_in(r.err, f);
  expect_in(r.err, f + ":8:");
  expect_in(r.err, "7000 rpm at t = 0.5 s");
}

TEST_F(CliDuty, CoefficientFileForAnotherPolynomialSpec) {
  json s = read_json(source_path("studies/control/reference-surrogates.json"));
  for (auto& v : s["models"]["m1_mean"]["variables"])
    if (v["name"] == "speed_rpm") v["max_order"] = 4;
  const std::string coef = dir_.file("order.json");
  write_json(coef, s);
  json sys = pi_system();
  sys["surrogates"] = coef;
  const std::string f = dir_.file("other-spec.json");
  write_json(f, sys);
  const RunResult r = duty(f, cycle("ok", small_csv()));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  expect_in(r.err, coef);
  expect_in(r.err, "another polynomial spec");
}

TEST_F(CliDuty, CycleThatLeavesTheSurrogatesBox) {
  // At 700 rpm the pump delivers at most 17.5 L/min; 8.23 takes 37 L/min at 18 bar: beta > 1.
  std::string csv = std::string(kCsvHeader);
  for (int i = 0; i <= 10; ++i)
    csv += std::to_string(i / 10.0) + (i < 5 ? ",2000,6" : ",700,18") + ",0.01,0.11\n";
  const std::string f = cycle("box", csv);
  const RunResult r = duty(system_, f);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  // Named: the coefficient file whose box it leaves, the time and the state (run_duty's
  // pre-check; the cycle file itself is not named there).
  expect_in(r.err, source_path("studies/control/reference-surrogates.json"));
  expect_in(r.err, "at t = 0.5 s (700 rpm, p_ref 18 bar)");
  expect_in(r.err, "more than the pump delivers at the box's largest displacement");
}

TEST_F(CliDuty, UnknownControllerType) {
  json sys = pi_system();
  sys["controller"]["type"] = "pid";
  const std::string f = dir_.file("pid.json");
  write_json(f, sys);
  const RunResult r = duty(f, cycle("ok", small_csv()));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  expect_in(r.err, f);
  expect_in(r.err, "controller.type");
  expect_in(r.err, "pid");
}

TEST_F(CliDuty, ValveMissingForPi) {
  json sys = pi_system();
  sys.erase("valve");
  const std::string f = dir_.file("novalve.json");
  write_json(f, sys);
  const RunResult r = duty(f, cycle("ok", small_csv()));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  expect_in(r.err, f);
  expect_in(r.err, "\"valve\"");
}

// A controller that goes unstable at run time (issue 9 item 10): K_p = 500 on the Moog valve limit-
// cycles between the valve's stops, bounded, from the start of the speed sweep's ramp: exit 3
// naming the system file, the window and the state. The shipped gains pass on the same window;
// with --allow-oscillation the run reports the figure instead.
TEST_F(CliDuty, AnUnstableControllerExitsThree) {
  json sys = pi_system();
  sys["controller"]["kp"] = 500;
  const std::string f = dir_.file("pi-kp500.json");
  write_json(f, sys);
  const std::string sweep = source_path("studies/cycles/speed-sweep.csv");
  const std::vector<std::string> window = {"--from", "2", "--to", "3.5"};
  const RunResult r = duty(f, sweep, window);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  for (const char* k : {"pi-kp500.json", "sustained oscillation", "over t = ",
                        "oscillation_rms_bar", "beta ", "p_A ", "x_v ", "on its stops"})
    expect_in(r.err, k);
  const RunResult ok = duty(system_, sweep, window);
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  std::vector<std::string> args = window;
  args.insert(args.end(), {"--json", "--allow-oscillation"});
  const RunResult rep = duty(f, sweep, args);
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  const json j = json::parse(rep.out);
  EXPECT_GT(j["oscillation_peak_rms_bar"].get<double>(), j["oscillation_limit_bar"].get<double>());
}

// Duty runs as batch cases: a 2-point base_duty study (kp) over the transmission cycle's
// Fig. 73-like step (16.9-19 s), swept into a database and exported with the metrics as columns.
TEST_F(CliDuty, SweepsADutyStudyIntoTheDatabaseAndExportsIt) {
  const json study = {
      {"name", "duty-kp"},
      {"base_duty",
       {{"system", source_path("studies/control/pi-20hz.json")},
        {"cycle", source_path("studies/cycles/transmission.csv")},
        {"plant", "simplified"},
        {"from_s", 16.9},
        {"to_s", 19.0}}},
      {"factors", {{{"path", "system.controller.kp"}, {"column", "kp"}, {"levels", {2.5, 5}}}}},
      {"design", {{"type", "full_factorial"}}}};
  const std::string sf = dir_.file("study.json"), db = dir_.file("duty.db"),
                    csv = dir_.file("out.csv");
  write_json(sf, study);
  const RunResult s = run_vdvp({"sweep", sf, "--db", db, "--threads", "1", "--json"}, 120);
  ASSERT_EQ(s.exit_code, 0) << s.out << s.err;
  const json sj = json::parse(s.out);
  EXPECT_EQ(sj["done"], 2);
  EXPECT_EQ(sj["failed"], 0);
  const RunResult e = run_vdvp({"export", "--db", db, "--study", "duty-kp", "--out", csv}, 60);
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const std::string text = read_text(csv);
  for (const char* k : {"kp", "response_time_median_s", "rms_error_bar", "max_error_bar",
                        "spool_within_20", "spool_within_50", "event0_rise_time_s"})
    expect_in(text.substr(0, text.find('\n')), k);
  // Two rows of data, one per kp; resumed, nothing is run again.
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 3) << text;
  const RunResult again = run_vdvp({"sweep", sf, "--db", db, "--json"}, 60);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(json::parse(again.out)["skipped"], 2);
  // A factor on a path the resolved duty case does not have names it.
  json bad = study;
  bad["factors"][0]["path"] = "system.controller.kd";
  write_json(sf, bad);
  const RunResult b = run_vdvp({"sweep", sf, "--db", db}, 60);
  EXPECT_EQ(b.exit_code, 2) << b.err;
  expect_in(b.err, "system.controller.kd");
}

}  // namespace
}  // namespace vdvp::cli::testing

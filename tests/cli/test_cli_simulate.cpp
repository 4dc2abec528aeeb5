// vdvp simulate through the built binary: the DESIGN.md interface contract of --json, the
// --profile and --timeseries CSV files, and the help text.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <set>
#include <string>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

const char* const kContractKeys[] = {"displacement_cc_per_rev",
                                     "speed_rpm",
                                     "p_out_bar",
                                     "beta_deg",
                                     "q_a_mean_lpm",
                                     "q_theoretical_lpm",
                                     "m1_mean_nm",
                                     "m1_amplitude_nm",
                                     "m_dc_mean_nm",
                                     "m_vo_mean_nm",
                                     "torque_mean_nm",
                                     "eta_v",
                                     "eta_m",
                                     "eta_t",
                                     "revolutions",
                                     "wall_time_s"};

// NaN and inf have no JSON form: nlohmann prints them as null, so a null anywhere is a
// non-finite value that leaked out.
void expect_no_null(const nlohmann::json& j, const std::string& path) {
  if (j.is_null()) {
    ADD_FAILURE() << path << " is null (a NaN or inf in the output)";
  }
  if (j.is_number_float()) {
    EXPECT_TRUE(std::isfinite(j.get<double>())) << path;
  }
  if (j.is_object())
    for (auto it = j.begin(); it != j.end(); ++it) expect_no_null(*it, path + "." + it.key());
  if (j.is_array())
    for (size_t i = 0; i < j.size(); ++i)
      expect_no_null(j[i], path + "[" + std::to_string(i) + "]");
}

void expect_numeric_csv(const Csv& c, const std::string& what) {
  ASSERT_FALSE(c.header.empty()) << what;
  for (size_t i = 0; i < c.rows.size(); ++i) {
    ASSERT_EQ(c.rows[i].size(), c.header.size()) << what << " row " << i + 1;
    for (const std::string& cell : c.rows[i]) {
      char* end = nullptr;
      const double x = std::strtod(cell.c_str(), &end);
      ASSERT_TRUE(!cell.empty() && *end == '\0' && std::isfinite(x))
          << what << " row " << i + 1 << ": \"" << cell << "\"";
    }
  }
}

// One run at the Table 2 point serves the JSON and both CSV checks (each run costs ~0.3 s).
class SimulateTable2 : public SharedRunSuite<SimulateTable2> {
 public:
  static RunResult run(const TempDir& dir) {
    return run_vdvp({"simulate", source_path("studies/cases/table2.json"), "--json", "--profile",
                     dir.file("profile.csv"), "--timeseries", dir.file("timeseries.csv")});
  }
};

TEST_F(SimulateTable2, JsonHasEveryContractKeyAndNoNonFiniteValue) {
  ASSERT_EQ(run_->exit_code, 0) << describe(*run_);
  EXPECT_EQ(run_->out.find("null"), std::string::npos) << run_->out;
  EXPECT_EQ(run_->out.find("nan"), std::string::npos) << run_->out;
  const nlohmann::json j = nlohmann::json::parse(run_->out);  // exactly one object on stdout
  ASSERT_TRUE(j.is_object());
  for (const char* k : kContractKeys) {
    ASSERT_TRUE(j.contains(k)) << "missing contract key " << k;
    EXPECT_TRUE(j[k].is_number()) << k << " = " << j[k].dump();
  }
  ASSERT_TRUE(j.contains("solver") && j["solver"].is_object());
  for (const char* k : {"steps", "rhs_evals", "jac_evals", "failures"}) {
    ASSERT_TRUE(j["solver"].contains(k)) << "missing solver." << k;
    EXPECT_TRUE(j["solver"][k].is_number_integer()) << k;
    EXPECT_GE(j["solver"][k].get<long long>(), 0) << k;
  }
  EXPECT_GT(j["solver"]["steps"].get<long long>(), 0);
  expect_no_null(j, "summary");

  // The operating point echoes the case file; the results are physical.
  EXPECT_DOUBLE_EQ(j["speed_rpm"].get<double>(), 1500.0);
  EXPECT_NEAR(j["p_out_bar"].get<double>(), 5.2, 1e-9);
  EXPECT_NEAR(j["beta_deg"].get<double>(), 5.6, 1e-9);
  EXPECT_NEAR(j["displacement_cc_per_rev"].get<double>(), 25.0, 0.05);
  EXPECT_NEAR(j["q_theoretical_lpm"].get<double>(), 37.5, 0.1);
  EXPECT_GT(j["q_a_mean_lpm"].get<double>(), 0.0);
  EXPECT_LT(j["q_a_mean_lpm"].get<double>(), j["q_theoretical_lpm"].get<double>());
  for (const char* k : {"eta_v", "eta_m", "eta_t"}) {
    EXPECT_GT(j[k].get<double>(), 0.0) << k;
    EXPECT_LE(j[k].get<double>(), 1.0) << k;
  }
  EXPECT_GT(j["torque_mean_nm"].get<double>(), 0.0);
  EXPECT_GE(j["revolutions"].get<int>(), 1);
  EXPECT_GT(j["wall_time_s"].get<double>(), 0.0);
}

TEST_F(SimulateTable2, ProfileCsvHasOneRowPerOutputStepOfTheLastRevolution) {
  ASSERT_EQ(run_->exit_code, 0) << describe(*run_);
  const Csv c = read_csv(dir_->file("profile.csv"));
  EXPECT_EQ(c.rows.size(), 720u);  // 360 deg / 0.5 deg default output step
  expect_numeric_csv(c, "profile.csv");
  const int phi = column(c, "phi_deg");
  ASSERT_GE(phi, 0) << "no phi_deg column";
  double prev = -1;
  for (const auto& row : c.rows) {  // ordered by the profile angle, within one revolution
    const double x = std::stod(row[phi]);
    EXPECT_GT(x, prev);
    EXPECT_GE(x, 0.0);
    EXPECT_LT(x, 360.0);
    prev = x;
  }
}

TEST_F(SimulateTable2, TimeseriesCsvCoversEveryRevolutionOfTheRun) {
  ASSERT_EQ(run_->exit_code, 0) << describe(*run_);
  // Simulated revolutions: a run may stop between whole revolutions (the steady test's window
  // moves in eighths), so 720 revs is a whole number of samples.
  const double revs = nlohmann::json::parse(run_->out)["revolutions"].get<double>();
  const Csv c = read_csv(dir_->file("timeseries.csv"));
  ASSERT_FALSE(c.header.empty());
  EXPECT_EQ(c.header[0], "t_s");
  // One sample per 0.5 deg of every simulated revolution (the initial point may be included).
  EXPECT_GE(c.rows.size(), static_cast<size_t>(std::lround(720 * revs)));
  EXPECT_LE(c.rows.size(), static_cast<size_t>(std::lround(720 * revs) + 1));
  expect_numeric_csv(c, "timeseries.csv");
  double prev = -1;
  for (const auto& row : c.rows) {
    const double t = std::stod(row[0]);
    EXPECT_GT(t, prev);
    prev = t;
  }
  // 1500 rpm: a revolution lasts 40 ms.
  EXPECT_NEAR(prev, revs * 0.04, 0.04 / 720 + 1e-9);
}

TEST(CliSimulate, HumanSummaryNamesTheResultsWithUnits) {
  const RunResult r = run_vdvp({"simulate", source_path("studies/cases/table2.json")});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("cc/rev"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("L/min"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("N m"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
}

TEST(CliSimulate, HelpListsCommandsAndUnits) {
  const RunResult top = run_vdvp({"--help"});
  ASSERT_EQ(top.exit_code, 0) << describe(top);
  for (const char* cmd : {"simulate", "geometry"})
    EXPECT_NE(top.out.find(cmd), std::string::npos) << "vdvp --help does not list " << cmd;
  EXPECT_NE(top.out.find("Exit codes"), std::string::npos);

  const RunResult sim = run_vdvp({"simulate", "--help"});
  ASSERT_EQ(sim.exit_code, 0) << describe(sim);
  for (const char* s : {"speed_rpm", "bar", "--profile", "--timeseries", "--json"})
    EXPECT_NE(sim.out.find(s), std::string::npos) << "simulate --help lacks " << s;
}

TEST(CliSimulate, UnknownOptionOrMissingCaseIsBadInput) {
  const RunResult r = run_vdvp({"simulate"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("CASE"), std::string::npos) << describe(r);
  const RunResult u = run_vdvp({"simulate", source_path("studies/cases/table2.json"), "--jsn"});
  EXPECT_EQ(u.exit_code, 2) << describe(u);
  EXPECT_NE(u.err.find("--jsn"), std::string::npos) << describe(u);
}

// `vdvp ARGS < input`: the command reading its input from stdin ("-").
RunResult run_with_stdin(const std::vector<std::string>& args, const std::string& input) {
  const TempDir io;
  std::string cmd = "'" + vdvp_binary() + "'";
  for (const auto& a : args) cmd += " '" + a + "'";
  cmd += " < '" + input + "' > '" + io.file("out") + "' 2> '" + io.file("err") + "'";
  const int st = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = read_text(io.file("out"));
  r.err = read_text(io.file("err"));
  return r;
}

// The Table 2 case with an absolute pump path, capped at `revs` revolutions when > 0.
nlohmann::json table2_case(int revs = 0) {
  nlohmann::json c = read_json(source_path("studies/cases/table2.json"));
  c["pump"] = source_path("studies/pumps/reference.json");
  if (revs > 0)
    c["model"]["run"] = {
        {"min_revolutions", 1}, {"max_revolutions", revs}, {"average_revolutions", 1}};
  return c;
}

TEST(CliSimulate, WarningsInJsonAndTextAndStrictExitsFour) {
  TempDir dir;
  // One revolution: too short for the steady test (its window needs 1.25), so not steady.
  nlohmann::json c = table2_case(1);
  c["pump"] = read_json(source_path("studies/pumps/reference.json"));
  c["pump"]["lines"]["A_filter_mm2"] = 15;  // a starved suction: the floor creates fluid
  c["operating_point"]["speed_rpm"] = 3000;
  const std::string file = dir.file("starved.json");
  write_json(file, c);

  const RunResult plain = run_vdvp({"simulate", file, "--json"});
  ASSERT_EQ(plain.exit_code, 0) << describe(plain);  // warnings alone do not fail a run
  const nlohmann::json j = nlohmann::json::parse(plain.out);
  std::set<std::string> codes;
  for (const auto& w : j.at("warnings")) {
    codes.insert(w.at("code").get<std::string>());
    EXPECT_FALSE(w.at("message").get<std::string>().empty());
  }
  EXPECT_TRUE(codes.count("floor_makeup")) << plain.out;
  EXPECT_TRUE(codes.count("not_steady")) << plain.out;
  EXPECT_GT(j.at("q_floor_lpm").get<double>(), 10.0);

  const RunResult text = run_vdvp({"simulate", file});
  ASSERT_EQ(text.exit_code, 0) << describe(text);
  EXPECT_NE(text.out.find("WARNING floor_makeup"), std::string::npos) << text.out;

  const RunResult strict = run_vdvp({"simulate", file, "--strict"});
  EXPECT_EQ(strict.exit_code, 4) << describe(strict);
  EXPECT_NE(strict.out.find("WARNING floor_makeup"), std::string::npos);  // printed first
  EXPECT_NE(strict.err.find("--strict"), std::string::npos) << describe(strict);

  // With --json the reason is one JSON object on stderr, as errors are.
  const RunResult sj = run_vdvp({"simulate", file, "--strict", "--json"});
  EXPECT_EQ(sj.exit_code, 4) << describe(sj);
  const nlohmann::json e = nlohmann::json::parse(sj.err);
  EXPECT_EQ(e.at("error").at("exit_code"), 4);
  EXPECT_EQ(e.at("error").at("kind"), "warnings");
  EXPECT_FALSE(e.at("error").at("warnings").empty());
  EXPECT_TRUE(nlohmann::json::parse(sj.out).contains("warnings"));

  // A clean result passes --strict.
  const RunResult ok = run_vdvp({"simulate", source_path("studies/cases/table2.json"), "--strict"});
  EXPECT_EQ(ok.exit_code, 0) << describe(ok);
}

TEST(CliSimulate, SetOverridesValuesBeforeValidation) {
  // Through the pump file reference (inlined), a key the file lacks (model.run, a JSON value)
  // and an operating-point value.
  const RunResult r = run_vdvp(
      {"simulate", source_path("studies/cases/table2.json"), "--json", "--set",
       "operating_point.speed_rpm=3000", "--set", "pump.lines.A_filter_mm2=15", "--set",
       R"(model.run={"min_revolutions": 2, "max_revolutions": 2, "average_revolutions": 1})"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("speed_rpm").get<double>(), 3000.0);
  EXPECT_EQ(j.at("revolutions").get<int>(), 2);
  EXPECT_GT(j.at("q_floor_lpm").get<double>(), 10.0);  // the 15 mm^2 filter was applied
}

TEST(CliSimulate, SetOnAnUnknownPathIsBadInputNamingIt) {
  const std::string t2 = source_path("studies/cases/table2.json");
  const RunResult typo = run_vdvp({"simulate", t2, "--set", "operating_point.sped_rpm=3000"});
  EXPECT_EQ(typo.exit_code, 2) << describe(typo);
  EXPECT_NE(typo.err.find("--set operating_point.sped_rpm"), std::string::npos) << describe(typo);
  const RunResult through = run_vdvp({"simulate", t2, "--set", "operating_point.speed_rpm.x=1"});
  EXPECT_EQ(through.exit_code, 2) << describe(through);
  EXPECT_NE(through.err.find("--set operating_point.speed_rpm.x"), std::string::npos)
      << describe(through);
  const RunResult no_eq = run_vdvp({"simulate", t2, "--set", "operating_point.speed_rpm"});
  EXPECT_EQ(no_eq.exit_code, 2) << describe(no_eq);
  EXPECT_NE(no_eq.err.find("dotted.path=value"), std::string::npos) << describe(no_eq);
  // A value of the wrong kind is the schema's message, naming the key.
  const RunResult str = run_vdvp({"simulate", t2, "--set", "operating_point.speed_rpm=fast"});
  EXPECT_EQ(str.exit_code, 2) << describe(str);
  EXPECT_NE(str.err.find("speed_rpm"), std::string::npos) << describe(str);
}

TEST(CliSimulate, CaseFromStdin) {
  TempDir dir;
  const std::string file = dir.file("case.json");
  write_json(file, table2_case(2));
  const RunResult r =
      run_with_stdin({"simulate", "-", "--json", "--set", "operating_point.p_out_bar=8"}, file);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("speed_rpm").get<double>(), 1500.0);
  EXPECT_EQ(j.at("p_out_bar").get<double>(), 8.0);
  // A malformed document on stdin is named as such.
  write_text(file, "{\"pump\": ");
  const RunResult bad = run_with_stdin({"simulate", "-"}, file);
  EXPECT_EQ(bad.exit_code, 2) << describe(bad);
  EXPECT_NE(bad.err.find("<stdin>:1:"), std::string::npos) << describe(bad);
}

}  // namespace
}  // namespace vdvp::cli::testing

// vdvp predict, and vdvp fit surrogate --spec feeding it: a custom spec on a small temperature x
// air study of the full model (which the 8.17-8.19 fit refuses), predictions at the training
// points equal to the fit's own fitted values, the shipped coefficient file predicted as the
// engine evaluates it, the outside_box flag and warning, CSV in and out, and bad input exit 2.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "engine/io/surrogate_io.hpp"
#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli {
namespace {

using namespace testing;
using json = nlohmann::json;
namespace fs = std::filesystem;

std::string reference_coeffs() { return source_path("studies/control/reference-surrogates.json"); }

// The Table 2 point with a loose steady-state test, so every case of the 3 x 3 settles (55 degC /
// 1 % air has a mean M_1 near zero, 0.18 N m against a 12 N m ripple; the steady test measures
// moment changes on M_DC and M_vo, so it settles in under 2 revolutions like the rest).
json tiny_base() {
  json c = read_json(source_path("studies/cases/table2.json"));
  c["pump"] = source_path("studies/pumps/reference.json");
  c["model"] = {{"run", {{"max_steps", 2000000}, {"steady_tol", 1e-3}, {"max_revolutions", 60}}}};
  return c;
}

// 3 x 3: oil temperature and air content at the Table 2 speed, pressure and displacement.
json temp_air_study(const std::string& base) {
  return {
      {"name", "temp-air"},
      {"description", "test_cli_predict: temperature x air around the Table 2 point"},
      {"base_case", base},
      {"factors",
       json::array({{{"path", "operating_point.temperature_C"}, {"levels", {30, 55, 80}}},
                    {{"path", "operating_point.air_fraction"}, {"levels", {0.01, 0.03, 0.06}}}})},
      {"design", {{"type", "full_factorial"}}}};
}

// One sweep of the temperature x air study (run_), fitted by each test.
class CliPredictCustomSpec : public SharedRunSuite<CliPredictCustomSpec> {
 public:
  static RunResult run(const TempDir& dir) {
    db_ = dir.file("ta.db");
    write_json(dir.file("base.json"), tiny_base());
    write_json(dir.file("ta.json"), temp_air_study(dir.file("base.json")));
    return run_vdvp({"sweep", dir.file("ta.json"), "--db", db_, "-q", "--threads", "2"}, 240);
  }

 protected:
  void SetUp() override { ASSERT_EQ(run_->exit_code, 0) << describe(*run_); }

  static std::string spec(const json& j, const std::string& name) {
    const std::string p = dir_->file(name);
    write_json(p, j);
    return p;
  }
  static RunResult fit(const std::string& spec_path, const std::string& out,
                       const std::vector<std::string>& extra = {}) {
    std::vector<std::string> a = {"fit",      "surrogate", "--db",    db_,     "--train",
                                  "temp-air", "--spec",    spec_path, "--out", out};
    a.insert(a.end(), extra.begin(), extra.end());
    return run_vdvp(a);
  }

  static inline std::string db_;
};

TEST_F(CliPredictCustomSpec, TheBuiltInFitRefusesTheStudyAndACustomSpecFitsIt) {
  // The 8.17-8.19 specs cannot be fitted to a temperature x air study (9 points, constant speed).
  const auto builtin = run_vdvp({"fit", "surrogate", "--db", db_, "--train", "temp-air", "--out",
                                 dir_->file("builtin.json")});
  EXPECT_EQ(builtin.exit_code, 2) << describe(builtin);
  EXPECT_NE(builtin.err.find("9 points for 64 coefficients"), std::string::npos) << builtin.err;

  const std::string out = dir_->file("ta-coeffs.json"), parity = dir_->file("ta-parity.csv");
  // As text: the variables' order in the file is their argument order (nlohmann::json would
  // sort the keys).
  const std::string s = dir_->file("spec.json");
  write_text(s,
             R"([{"response": "q_a_mean_lpm", "variables": {"temperature_C": 2, "air_fraction": 1}},
                    {"name": "m1", "response": "m1_mean_nm",
                     "variables": {"air_fraction": 2, "temperature_C": 2}, "total_order": 2}])");
  const auto r = fit(s, out, {"--parity-csv", parity, "--json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const json summary = json::parse(r.out);
  EXPECT_EQ(summary["q_a_mean_lpm"]["terms"], 6);  // (2 + 1)(1 + 1)
  EXPECT_EQ(summary["m1"]["terms"], 6);            // orders 2, 2 with i + j <= 2
  EXPECT_GT(summary["q_a_mean_lpm"]["train"]["r2"].get<double>(), 0.9);

  // The file carries the spec: variables in the spec's order, degrees, training box, rule.
  const json f = read_json(out);
  const json& q = f["models"]["q_a_mean_lpm"];
  EXPECT_EQ(q["response"]["name"], "q_a_mean_lpm");
  EXPECT_EQ(q["response"]["unit"], "L/min");
  ASSERT_EQ(q["variables"].size(), 2u);
  EXPECT_EQ(q["variables"][0]["name"], "temperature_C");
  EXPECT_EQ(q["variables"][0]["max_order"], 2);
  EXPECT_DOUBLE_EQ(q["variables"][0]["train_min"].get<double>(), 30.0);
  EXPECT_DOUBLE_EQ(q["variables"][0]["train_max"].get<double>(), 80.0);
  EXPECT_DOUBLE_EQ(q["variables"][1]["train_min"].get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(q["variables"][1]["train_max"].get<double>(), 0.06);
  EXPECT_EQ(f["models"]["m1"]["variables"][0]["name"], "air_fraction");
  EXPECT_EQ(f["models"]["m1"]["total_order"]["max_total"], 2);
  EXPECT_NE(f["description"].get<std::string>().find("--spec"), std::string::npos);
  EXPECT_EQ(f["train_case_ids"].size(), 9u);
  // Loadable as every coefficient file is.
  EXPECT_EQ(engine::load_surrogates(out).names(), (std::vector<std::string>{"m1", "q_a_mean_lpm"}));

  // Predict at each training point = the fit's stored fitted value (parity CSV, "predicted").
  const Csv p = read_csv(parity);
  ASSERT_EQ(p.header.front(), "model");  // the header is the first line
  const int cm = column(p, "model"), cs = column(p, "set"), cw = column(p, "where"),
            cp = column(p, "predicted");
  ASSERT_GE(cp, 0);
  // The export gives the factor values of each training point, by case key (the parity row's
  // "where" names the key's first 12 characters).
  std::map<std::string, std::pair<double, double>> point;  // key prefix -> (T, air)
  {
    const RunResult ex = run_vdvp(
        {"export", "--db", db_, "--study", "temp-air", "--out", dir_->file("ta-export.csv")});
    ASSERT_EQ(ex.exit_code, 0) << describe(ex);
    const Csv e = read_csv(dir_->file("ta-export.csv"));
    const int ck = column(e, "key"), ct = column(e, "temperature_C"),
              ca = column(e, "air_fraction");
    ASSERT_GE(ck, 0);
    ASSERT_GE(ct, 0);
    ASSERT_GE(ca, 0);
    for (const auto& row : e.rows)
      point[row[ck].substr(0, 12)] = {std::stod(row[ct]), std::stod(row[ca])};
  }
  int checked = 0;
  for (const auto& row : p.rows) {
    if (row[cs] != "train") continue;
    const std::string& where = row[cw];
    const auto at = where.find("(key ");
    ASSERT_NE(at, std::string::npos) << where;
    const std::string key = where.substr(at + 5, 12);
    ASSERT_TRUE(point.count(key)) << key;
    const auto [t, air] = point[key];
    const auto pr = run_vdvp({"predict", out, "--at", "temperature_C=" + std::to_string(t), "--at",
                              "air_fraction=" + std::to_string(air), "--json"});
    ASSERT_EQ(pr.exit_code, 0) << describe(pr);
    const json j = json::parse(pr.out);
    const std::string resp = row[cm] == "m1" ? "m1_mean_nm" : "q_a_mean_lpm";
    EXPECT_NEAR(j[resp].get<double>(), std::stod(row[cp]),
                1e-9 * std::abs(std::stod(row[cp])) + 1e-12)
        << row[cm] << " " << key;
    EXPECT_EQ(j["outside_box"], false);
    EXPECT_TRUE(pr.err.empty()) << pr.err;
    ++checked;
  }
  EXPECT_EQ(checked, 18);  // 9 points x 2 models

  // Outside the box (air 10 %): still evaluated, flagged, and warned about on stderr.
  const auto o =
      run_vdvp({"predict", out, "--at", "temperature_C=55", "--at", "air_fraction=0.1", "--json"});
  ASSERT_EQ(o.exit_code, 0) << describe(o);
  EXPECT_EQ(json::parse(o.out)["outside_box"], true);
  EXPECT_NE(o.err.find("air_fraction = 0.1 outside [0.01, 0.06]"), std::string::npos) << o.err;
}

TEST_F(CliPredictCustomSpec, BadSpecsAreExit2WithNothingWrittenOrStored) {
  struct Case {
    json spec;
    std::string needle;
  };
  const std::vector<Case> cases = {
      // Not a factor or output of the study.
      {{{"response", "q_a_mean_lpm"}, {"variables", {{"temperature_degC", 1}}}},
       "'temperature_degC' is neither a factor nor an output of any done case"},
      {{{"response", "q_total_lpm"}, {"variables", {{"temperature_C", 1}}}},
       "'q_total_lpm' is neither a factor nor an output"},
      // 3 levels of temperature cannot carry a cubic.
      {{{"response", "q_a_mean_lpm"}, {"variables", {{"temperature_C", 3}, {"air_fraction", 1}}}},
       "'temperature_C' takes 3 distinct value(s); order 3 needs at least 4"},
      {{{"response", "q_a_mean_lpm"}, {"variables", {{"temperature_C", 1}}}, {"total_order", "2"}},
       "expected an integer (over every variable)"},
      {{{"response", "q_a_mean_lpm"}, {"variables", {{"temperature_C", "2"}}}},
       "expected the variable's maximum degree"},
      {{{"response", "q_a_mean_lpm"}, {"variables", {{"temperature_C", 1}}}, {"order", 2}},
       "unknown key 'order'"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(cases[i].spec.dump());
    const std::string out = dir_->file("bad" + std::to_string(i) + ".json");
    const auto r = fit(spec(cases[i].spec, "bad-spec" + std::to_string(i) + ".json"), out);
    EXPECT_EQ(r.exit_code, 2) << describe(r);
    EXPECT_NE(r.err.find(cases[i].needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  // Malformed spec JSON: line and column, before the database is even opened.
  write_text(dir_->file("broken.json"), "{\"response\": \"q_a_mean_lpm\",\n \"variables\": {");
  const auto r = fit(dir_->file("broken.json"), dir_->file("never.json"));
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("broken.json:2:"), std::string::npos) << r.err;
}

// The shipped 8.17-8.19 file, predicted through the binary, equals the engine's evaluation.
TEST(CliPredict, ShippedCoefficientsAsTheEngineEvaluatesThem) {
  const auto f = engine::load_surrogates(reference_coeffs());
  const auto r = run_vdvp({"predict", reference_coeffs(), "--at", "speed_rpm=1500", "--at",
                           "p_out_bar=10", "--at", "beta_deg=4", "--json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const json j = json::parse(r.out);
  const double x[3] = {1500, 10, 4};
  EXPECT_EQ(j.size(), 4u);  // three responses and the flag
  EXPECT_DOUBLE_EQ(j["m1_mean_nm"].get<double>(), f.model("m1_mean").evaluate(x));
  EXPECT_DOUBLE_EQ(j["m1_amplitude_nm"].get<double>(), f.model("m1_amplitude").evaluate(x));
  EXPECT_DOUBLE_EQ(j["q_a_mean_lpm"].get<double>(), f.model("q_a").evaluate(x));
  EXPECT_EQ(j["outside_box"], false);
  EXPECT_TRUE(r.err.empty()) << r.err;
  // The human form names each response with its unit.
  const auto h = run_vdvp({"predict", reference_coeffs(), "--at", "speed_rpm=1500", "--at",
                           "p_out_bar=10", "--at", "beta_deg=4"});
  ASSERT_EQ(h.exit_code, 0) << describe(h);
  EXPECT_NE(h.out.find("q_a_mean_lpm = "), std::string::npos) << h.out;
  EXPECT_NE(h.out.find(" L/min"), std::string::npos) << h.out;
  EXPECT_NE(h.out.find("inside the training box"), std::string::npos) << h.out;
}

TEST(CliPredict, OutsideTheBoxIsFlaggedAndWarned) {
  const auto r = run_vdvp({"predict", reference_coeffs(), "--at", "speed_rpm=7000", "--at",
                           "p_out_bar=10", "--at", "beta_deg=4", "--json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(json::parse(r.out)["outside_box"], true);
  EXPECT_NE(r.err.find("warning: outside the training box"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("speed_rpm = 7000 outside [600, 5500]"), std::string::npos) << r.err;
}

TEST(CliPredict, CsvInAndOutWithTheHeaderFirst) {
  TempDir t;
  const auto in = t.file("pts.csv"), out = t.file("pred.csv");
  // A spreadsheet's CSV: BOM, a quoted label with a comma, an extra column kept as it is.
  write_text(in,
             "\xEF\xBB\xBFlabel,speed_rpm,p_out_bar\n\"a, first\",1500,10\nb,7000,12\nc,3000,5\n");
  const auto r = run_vdvp(
      {"predict", reference_coeffs(), "--csv", in, "--at", "beta_deg=4", "--out", out, "--json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const json j = json::parse(r.out);
  EXPECT_EQ(j["points"], 3);
  EXPECT_EQ(j["outside_box"], 1);
  EXPECT_NE(r.err.find("1 of 3 points outside the training box"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("pts.csv:3"), std::string::npos) << r.err;
  const std::string text = read_text(out);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "label,speed_rpm,p_out_bar,m1_amplitude_nm,m1_mean_nm,q_a_mean_lpm,outside_box");
  EXPECT_NE(text.find("\"a, first\",1500,10,"), std::string::npos) << text;
  const auto f = engine::load_surrogates(reference_coeffs());
  const Csv c = read_csv(out);
  ASSERT_EQ(c.rows.size(), 3u);
  const double x[3] = {3000, 5, 4};
  const auto& last = c.rows[2];
  EXPECT_DOUBLE_EQ(std::stod(last[5]), f.model("q_a").evaluate(x));
  EXPECT_EQ(last[6], "false");
  EXPECT_EQ(c.rows[1].back(), "true");
  // pandas reads it with its defaults: one column per field, the flag as booleans.
  if (std::system("/usr/bin/python3 -c 'import pandas' 2>/dev/null") == 0) {
    const std::string py = "/usr/bin/python3 -c \"import pandas as pd; d = pd.read_csv('" + out +
                           "'); assert list(d.columns)[-1] == 'outside_box', d.columns; "
                           "assert d.shape == (3, 7), d.shape; "
                           "assert d['outside_box'].tolist() == [False, True, False]\"";
    EXPECT_EQ(std::system(py.c_str()), 0);
  }
}

TEST(CliPredict, BadInputIsExit2NamingIt) {
  TempDir t;
  struct Case {
    std::vector<std::string> args;
    std::string needle;
  };
  const std::string c = reference_coeffs();
  const std::vector<Case> cases = {
      {{"--at", "speed_rpm=1500", "--at", "p_out_bar=10"}, "missing beta_deg"},
      {{"--at", "speed_rpm=1500", "--at", "p_out_bar=10", "--at", "beta_deg=4", "--at",
        "temperature_C=50"},
       "'temperature_C' is not a variable of"},
      {{"--at", "speed_rpm=fast", "--at", "p_out_bar=10", "--at", "beta_deg=4"},
       "'fast' is not a finite number"},
      {{"--at", "speed_rpm=1500", "--at", "speed_rpm=1600", "--at", "p_out_bar=10", "--at",
        "beta_deg=4"},
       "'speed_rpm' given twice"},
      {{"--at", "speed_rpm"}, "expected NAME=VALUE"},
      {{"--csv", t.file("none.csv"), "--out", t.file("o.csv")}, "none.csv"},
  };
  for (const auto& k : cases) {
    std::vector<std::string> a = {"predict", c};
    a.insert(a.end(), k.args.begin(), k.args.end());
    const auto r = run_vdvp(a);
    EXPECT_EQ(r.exit_code, 2) << describe(r);
    EXPECT_NE(r.err.find(k.needle), std::string::npos) << r.err;
  }
  const auto missing = run_vdvp({"predict", t.file("nope.json"), "--at", "speed_rpm=1"});
  EXPECT_EQ(missing.exit_code, 2) << describe(missing);
  EXPECT_NE(missing.err.find("nope.json"), std::string::npos) << missing.err;
  // A CSV lacking a variable, and a non-number in a variable column.
  write_text(t.file("p.csv"), "speed_rpm,p_out_bar\n1500,10\n");
  auto r = run_vdvp({"predict", c, "--csv", t.file("p.csv"), "--out", t.file("o.csv")});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("no column beta_deg"), std::string::npos) << r.err;
  write_text(t.file("q.csv"), "speed_rpm,p_out_bar,beta_deg\n1500,10,x\n");
  r = run_vdvp({"predict", c, "--csv", t.file("q.csv"), "--out", t.file("o.csv")});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("q.csv:2"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t.file("o.csv")));
}

}  // namespace
}  // namespace vdvp::cli

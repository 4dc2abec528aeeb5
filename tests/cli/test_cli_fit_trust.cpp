// vdvp fit surrogate through the binary: a fit that would lie is exit 2 with the reason named,
// and leaves neither a coefficient file nor a fits row; a missing --db is not created.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <functional>

#include "results/store.hpp"
#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli {
namespace {

using namespace testing;

using Point = std::array<double, 3>;  // speed_rpm, p_out_bar, beta_deg

// Stores a done study whose cases carry the six surrogate columns as scalar outputs.
void store_study(const std::string& db, const std::string& name, const std::vector<Point>& pts,
                 double amp_scale = 1.0) {
  results::Store s(db);
  results::StudySpec spec;
  spec.name = name;
  spec.definition = "{\"name\":\"" + name + "\"}";
  spec.factor_columns = {"i"};
  spec.model_version = "test";
  std::vector<results::CaseSpec> cases;
  for (size_t i = 0; i < pts.size(); ++i) {
    results::CaseSpec c;
    c.index = static_cast<int64_t>(i);
    const std::string k = name + "-" + std::to_string(i);
    c.key = k + std::string(64 - k.size(), 'k');
    c.params = "{}";
    c.factors = {{"i", static_cast<double>(i)}};
    cases.push_back(c);
  }
  const auto plan = s.begin_run(spec, cases, {});
  std::vector<results::CaseResult> res;
  for (size_t i = 0; i < pts.size(); ++i) {
    const auto [n, p, b] = pts[i];
    results::CaseResult r;
    r.case_id = plan.todo[i].case_id;
    r.scalars = {{"speed_rpm", n},
                 {"p_out_bar", p},
                 {"beta_deg", b},
                 {"m1_mean_nm", -2.0 + 0.8 * p * (1.0 + 0.1 * b) - 1e-4 * n},
                 {"m1_amplitude_nm", amp_scale * (0.5 + 0.05 * p + 1e-4 * n + 0.02 * b * b)},
                 {"q_a_mean_lpm", n * 25e-3 * b / 5.6 * (0.96 - 0.002 * p)}};
    res.push_back(r);
  }
  s.write_batch(plan.run_id, {}, res);
  s.finish_run(plan.run_id, false, static_cast<int64_t>(pts.size()), 0);
}

std::vector<Point> grid(const std::function<double(double)>& speed = [](double n) { return n; }) {
  std::vector<Point> v;
  for (double n : {1000.0, 2000.0, 3000.0, 4000.0})
    for (double p : {2.0, 8.0, 14.0, 20.0})
      for (double b : {1.4, 2.8, 4.2, 5.6}) v.push_back({speed(n), p, b});
  return v;
}

std::vector<Point> inner() {
  std::vector<Point> v;
  for (double n : {1500.0, 3500.0})
    for (double p : {5.0, 17.0})
      for (double b : {2.0, 5.0}) v.push_back({n, p, b});
  return v;
}

int64_t fits_rows(const std::string& db) {
  results::StoreOptions ro;
  ro.read_only = true;
  return results::Store(db, ro).db().scalar_int("SELECT count(*) FROM fits");
}

int files_in(const std::filesystem::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(CliFitTrust, GoodFitIsWrittenAndStoredWithNoTemporaryLeft) {
  TempDir t;
  const auto db = t.file("r.db"), out = t.file("out") + "/coeffs.json";
  std::filesystem::create_directory(t.file("out"));
  store_study(db, "train", grid());
  store_study(db, "val", inner());
  const auto r = run_vdvp(
      {"fit", "surrogate", "--db", db, "--train", "train", "--validate", "val", "--out", out});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(fits_rows(db), 1);
  EXPECT_EQ(files_in(t.file("out")), 1);  // coeffs.json, no .tmp
  EXPECT_EQ(read_json(out)["models"].size(), 3u);
}

TEST(CliFitTrust, ConstantSpeedIsExit2NamingItAndNothingStored) {
  TempDir t;
  const auto db = t.file("r.db"), out = t.file("coeffs.json");
  // 1500 rpm in every case, up to round-off in the last digits.
  store_study(db, "train", grid([](double n) { return 1500.0 * (1.0 + 1e-13 * (n / 1000.0)); }));
  const auto r = run_vdvp({"fit", "surrogate", "--db", db, "--train", "train", "--out", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("'speed_rpm' takes 1 distinct value(s)"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(fits_rows(db), 0);
}

TEST(CliFitTrust, NegativeValidationR2IsExit2NamingTheModelAndNothingStored) {
  TempDir t;
  const auto db = t.file("r.db"), out = t.file("coeffs.json");
  store_study(db, "train", grid());
  store_study(db, "val", inner(), -4.0);  // M1A of another pump (or unit)
  const auto r = run_vdvp(
      {"fit", "surrogate", "--db", db, "--train", "train", "--validate", "val", "--out", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("model m1_amplitude"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("validation R^2 -"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(fits_rows(db), 0);
}

TEST(CliFitTrust, MissingDatabaseIsExit2AndNotCreated) {
  TempDir t;
  const auto db = t.file("typo.db");
  const auto r = run_vdvp(
      {"fit", "surrogate", "--db", db, "--train", "train", "--out", t.file("coeffs.json")});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("no such database"), std::string::npos) << r.err;
  EXPECT_EQ(files_in(t.path()), 0);
}

// A bilinear spec for M_1M (through --spec), so that a pressure-tied beta is the only defect.
std::string bilinear_spec(const TempDir& t) {
  const std::string p = t.file("bilinear.json");
  write_text(p, R"({"name": "m1_mean", "response": "m1_mean_nm",
                    "variables": {"speed_rpm": 1, "p_out_bar": 1, "beta_deg": 1}})");
  return p;
}

TEST(CliFitTrust, CollinearVariablesAreExit2NamingThemAndNothingStored) {
  TempDir t;
  const auto db = t.file("r.db"), out = t.file("coeffs.json");
  std::vector<Point> pts = grid();
  for (auto& q : pts) q[2] = 5.6 * (q[1] - 2.0) / 18.0;  // beta follows pressure exactly
  store_study(db, "train", pts);
  const auto r = run_vdvp({"fit", "surrogate", "--db", db, "--train", "train", "--spec",
                           bilinear_spec(t), "--out", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("the points are collinear: p_out_bar and beta_deg vary together"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(fits_rows(db), 0);
}

TEST(CliFitTrust, IllConditionedDesignIsExit2NamingTheConditionNumberAndNothingStored) {
  TempDir t;
  const auto db = t.file("r.db"), out = t.file("coeffs.json");
  std::vector<Point> pts = grid();
  // beta follows pressure up to a 5e-9 deg wobble: full rank, condition far above 1e8.
  for (size_t i = 0; i < pts.size(); ++i)
    pts[i][2] = 5.6 * (pts[i][1] - 2.0) / 18.0 + 5e-9 * ((i / 4) % 2 ? 1 : -1);
  store_study(db, "train", pts);
  const auto r = run_vdvp({"fit", "surrogate", "--db", db, "--train", "train", "--spec",
                           bilinear_spec(t), "--out", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("condition number"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("exceeds the threshold 1e+08"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(fits_rows(db), 0);
}

// The shipped spec file is the default: fitting with it gives the default's file byte for byte.
TEST(CliFitTrust, TheShippedSpecFileFitsExactlyAsTheDefault) {
  TempDir t;
  const auto db = t.file("r.db");
  store_study(db, "train", grid());
  store_study(db, "val", inner());
  const auto a = run_vdvp({"fit", "surrogate", "--db", db, "--train", "train", "--validate", "val",
                           "--out", t.file("default.json"), "--no-store"});
  ASSERT_EQ(a.exit_code, 0) << describe(a);
  const auto b = run_vdvp({"fit", "surrogate", "--db", db, "--train", "train", "--validate", "val",
                           "--spec", source_path("studies/doe/surrogate-spec.json"), "--out",
                           t.file("spec.json"), "--no-store"});
  ASSERT_EQ(b.exit_code, 0) << describe(b);
  EXPECT_EQ(read_text(t.file("default.json")), read_text(t.file("spec.json")));
  EXPECT_EQ(fits_rows(db), 0);  // --no-store
  EXPECT_NE(read_json(t.file("spec.json"))["description"].get<std::string>().find("8.17-8.19"),
            std::string::npos);
}

// The parity CSV opens with its header (pandas.read_csv with defaults reads every column).
TEST(CliFitTrust, ParityCsvStartsWithItsHeader) {
  TempDir t;
  const auto db = t.file("r.db"), csv = t.file("parity.csv");
  store_study(db, "train", grid());
  store_study(db, "val", inner());
  const auto r = run_vdvp({"fit", "surrogate", "--db", db, "--train", "train", "--validate", "val",
                           "--out", t.file("c.json"), "--parity-csv", csv});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const std::string text = read_text(csv);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "model,response,unit,set,where,case_id,observed,predicted,residual,leverage");
  EXPECT_NE(text.find("\nq_a,q_a_mean_lpm,L/min,validate,"), std::string::npos);
  if (std::system("/usr/bin/python3 -c 'import pandas' 2>/dev/null") == 0) {
    const std::string py = "/usr/bin/python3 -c \"import pandas as pd; d = pd.read_csv('" + csv +
                           "'); assert d.shape == (3 * (64 + 8), 10), d.shape; "
                           "assert set(d['set']) == {'train', 'validate'}\"";
    EXPECT_EQ(std::system(py.c_str()), 0);
  }
}

}  // namespace
}  // namespace vdvp::cli

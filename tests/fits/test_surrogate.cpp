#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "common/error.hpp"
#include "engine/io/surrogate_io.hpp"
#include "fits/surrogate.hpp"
#include "fits/synthetic.hpp"

namespace vdvp::fits {
namespace {

// Smooth stand-ins for the full model's outputs over the DOE box (not the pump: just
// functions the three polynomials can or cannot represent exactly).
double m1_mean(double n, double p, double b) {
  return -2.0 + 0.8 * p * (1.0 + 0.1 * b) - 1e-4 * n + 0.01 * std::sin(b);
}
double m1_amp(double n, double p, double b) { return 0.5 + 0.05 * p + 1e-4 * n + 0.02 * b * b; }
double q_a(double n, double p, double b) { return n * 25e-3 * b / 5.6 * (0.96 - 0.002 * p); }

Dataset cases(const std::vector<std::array<double, 3>>& pts, int64_t first_id) {
  Dataset d;
  d.source = "study";
  d.names = surrogate_columns();
  d.columns.assign(6, {});
  for (const auto& x : pts) {
    d.columns[0].push_back(x[0]);
    d.columns[1].push_back(x[1]);
    d.columns[2].push_back(x[2]);
    d.columns[3].push_back(m1_mean(x[0], x[1], x[2]));
    d.columns[4].push_back(m1_amp(x[0], x[1], x[2]));
    d.columns[5].push_back(q_a(x[0], x[1], x[2]));
    d.case_ids.push_back(first_id + d.rows());
    d.row_where.push_back("case " + std::to_string(d.case_ids.back()));
  }
  return d;
}

Dataset doe64() {
  std::vector<std::array<double, 3>> pts;
  for (double n : {1000.0, 2000.0, 3000.0, 4000.0})
    for (double p : {2.0, 8.0, 14.0, 20.0})
      for (double b : {1.4, 2.8, 4.2, 5.6}) pts.push_back({n, p, b});
  return cases(pts, 1);
}

Dataset random32(bool with_outlier) {
  Prng rng(2024);
  std::vector<std::array<double, 3>> pts;
  for (int i = 0; i < 32; ++i)
    pts.push_back({rng.uniform(1000, 4000), rng.uniform(2, 20), rng.uniform(1.4, 5.6)});
  if (with_outlier) pts[3][2] = 0.7;  // below the training beta range
  return cases(pts, 100);
}

TEST(Surrogate, FitsAllThreeAndValidates) {
  const Dataset train = doe64(), val = random32(false);
  std::vector<SurrogateFit> fits;
  for (const auto& s : builtin_surrogate_specs()) fits.push_back(fit_surrogate(s, train, &val));
  ASSERT_EQ(fits.size(), 3u);
  // M1M: 64 points, 64 terms: exactly determined; validation decides.
  EXPECT_TRUE(fits[0].fit.train.exactly_determined);
  EXPECT_GT(*fits[0].validate.r2, 0.999);
  EXPECT_LT(*fits[0].validate.mean_rel_error, 0.01);
  // M1A and Q_A* reproduce quadratic / bilinear stand-ins exactly.
  EXPECT_LT(*fits[1].validate.rmse, 1e-10);
  EXPECT_LT(*fits[2].validate.max_rel_error, 1e-10);
  EXPECT_EQ(fits[2].all.n, 96);

  const auto j = surrogate_summary_json(fits);
  for (const char* name : {"m1_mean", "m1_amplitude", "q_a"})
    for (const char* set : {"train", "validate"})
      for (const char* key : {"n", "r2", "rmse", "mean_rel_error", "max_rel_error"})
        EXPECT_TRUE(j[name][set].contains(key)) << name << "." << set << "." << key;
  EXPECT_EQ(j["m1_mean"]["validate"]["n"], 32);
  EXPECT_TRUE(j["m1_mean"]["train"]["adj_r2"].is_null());
  EXPECT_NE(surrogate_summary_text(fits).find("exactly determined"), std::string::npos);
}

TEST(Surrogate, NegativeValidationR2IsRefusedNamingTheModel) {
  const Dataset train = doe64();
  Dataset val = random32(false);
  // A validation study whose M1A disagrees with the training one (another pump, another unit).
  for (auto& y : val.columns[4]) y = 3.0 * y + 5.0;
  EXPECT_NO_THROW(fit_surrogate(builtin_surrogate_spec("m1_mean"), train, &val));
  std::string msg;
  try {
    fit_surrogate(builtin_surrogate_spec("m1_amplitude"), train, &val);
  } catch (const InputError& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("model m1_amplitude (Eq. 8.18): validation R^2 -"), std::string::npos) << msg;
  EXPECT_NE(msg.find("< 0"), std::string::npos) << msg;
}

TEST(Surrogate, ShippedLikeDesignConditionNumbers) {
  const Dataset train = doe64();
  for (const auto& s : builtin_surrogate_specs()) {
    const auto f = fit_surrogate(s, train, nullptr);
    std::cout << s.name << " scaled condition " << f.fit.condition << "\n";
    EXPECT_LT(f.fit.condition, 1e-3 * kMaxDesignCondition) << s.name;
  }
}

TEST(Surrogate, ExtrapolatingValidationPointIsAWarning) {
  const Dataset train = doe64(), val = random32(true);
  const auto f = fit_surrogate(builtin_surrogate_spec("q_a"), train, &val);
  int extrapolations = 0;
  for (const auto& w : f.warnings)
    if (w.find("extrapolation") != std::string::npos) {
      ++extrapolations;
      EXPECT_NE(w.find("case 103"), std::string::npos) << w;
      EXPECT_NE(w.find("beta_deg"), std::string::npos) << w;
    }
  EXPECT_EQ(extrapolations, 1);
}

TEST(Surrogate, CoefficientFileRoundTripAndParityCsv) {
  const Dataset train = doe64(), val = random32(false);
  std::vector<SurrogateFit> fits;
  for (const auto& s : builtin_surrogate_specs()) fits.push_back(fit_surrogate(s, train, &val));
  SurrogateProvenance prov{"x.sqlite", "doe", "doe-validation", train.case_ids, val.case_ids};
  const auto file = surrogate_file_json(fits, prov);
  const auto dir = std::filesystem::temp_directory_path() / "vdvp_test_surrogate";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "coeffs.json").string();
  std::ofstream(path) << file.dump(2);

  const engine::SurrogateFile loaded = engine::load_surrogates(path);
  EXPECT_EQ(loaded.names(), (std::vector<std::string>{"m1_amplitude", "m1_mean", "q_a"}));
  const double x[3] = {2500.0, 9.0, 3.1};
  for (const auto& f : fits) {
    const auto& name = f.fit.model.spec().name;
    EXPECT_DOUBLE_EQ(loaded.evaluate(name, x), f.fit.model.evaluate(x)) << name;
  }
  EXPECT_EQ(loaded.model("q_a").num_terms(), 24);
  EXPECT_TRUE(loaded.model("q_a").spec().relative_weights);
  EXPECT_FALSE(loaded.model("m1_mean").spec().relative_weights);
  EXPECT_EQ(loaded.model("q_a").box_max[2], 5.6);
  EXPECT_EQ(loaded.file()["train_case_ids"].size(), 64u);
  EXPECT_EQ(loaded.file()["models"]["m1_mean"]["terms"][6]["label"], "c_012");
  EXPECT_THROW(loaded.model("m2"), InputError);

  const std::string csv = (dir / "parity.csv").string();
  write_parity_csv(fits, train, &val, csv);
  std::ifstream in(csv);
  int lines = 0;
  std::string first;
  for (std::string l; std::getline(in, l);)
    if (lines++ == 0) first = l;
  // The header first (no comment line: pandas.read_csv reads it with its defaults), then a row
  // per model and point.
  EXPECT_EQ(first, "model,response,unit,set,where,case_id,observed,predicted,residual,leverage");
  EXPECT_EQ(lines, 1 + 3 * (64 + 32));
}

TEST(Surrogate, MalformedCoefficientFile) {
  const auto dir = std::filesystem::temp_directory_path() / "vdvp_test_surrogate";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "bad.json").string();
  auto expect_error = [&](const std::string& text, const std::string& needle) {
    std::ofstream(path) << text;
    try {
      engine::load_surrogates(path);
      ADD_FAILURE() << "no error for " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  // The one strict JSON reader (common/json.hpp) words a parse failure so.
  expect_error("{", "malformed JSON");
  expect_error(R"({"format":"other","version":1,"models":{}})", "expected \"vdvp-surrogates\"");
  expect_error(R"({"format":"vdvp-surrogates","version":9,"models":{}})", "reads version 1");
  expect_error(
      R"({"format":"vdvp-surrogates","version":1,"models":{"q_a":{"response":{"name":"q","unit":"L/min"},
      "variables":[{"name":"speed_rpm","unit":"rpm","max_order":1,"centre":0,"scale":0}],
      "terms":[{"exponents":[0],"coefficient":1}]}}})",
      "scale must be positive");
  expect_error(
      R"({"format":"vdvp-surrogates","version":1,"models":{"q_a":{"response":{"name":"q","unit":"L/min"},
      "variables":[{"name":"speed_rpm","unit":"rpm","max_order":1,"centre":0,"scale":1}],
      "terms":[{"exponents":[0,1],"coefficient":1}]}}})",
      "wrong number of exponents");
}

}  // namespace
}  // namespace vdvp::fits

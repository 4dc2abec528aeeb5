// The "plant" section and the surrogate file the simplified plant runs on: strict keys, the
// refusal of a coefficient file for another pump, and the shipped reference surrogates, whose
// validation metrics are recomputed here from the full model at the 32 validation points.
#include <gtest/gtest.h>

#include <cmath>

#include "common/json.hpp"
#include "common/random.hpp"
#include "common/units.hpp"
#include "control/io/plant_io.hpp"
#include "engine/io/case_io.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/io/surrogate_io.hpp"
#include "engine/simulate.hpp"
#include "tests/support.hpp"

namespace vdvp::control {
namespace {

const std::string kPumpFile = std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json";
const std::string kSurrogateFile =
    std::string(VDVP_SOURCE_DIR) + "/studies/control/reference-surrogates.json";

PlantOptions parse(const std::string& text) {
  return parse_plant_options(parse_json_text(text, "sys.json"), "sys.json: plant");
}
std::string error(const std::string& text) {
  return test_support::error_of([&] { parse(text); });
}

TEST(PlantIo, DefaultsAreTheTextsPlant) {
  const PlantOptions o = parse("{}");
  EXPECT_EQ(o.line_volume, 0.0);
  EXPECT_EQ(o.load, PlantLoad::kCycle);
  EXPECT_EQ(o.pivot, PivotLeakage::kSolid);
  EXPECT_EQ(o.m1, M1Mode::kRipple);
}

TEST(PlantIo, ReadsEveryOptionInSi) {
  const PlantOptions a = parse(
      R"({"line_volume_cc": 40, "load": {"type": "resistance", "r_line_bar_per_lpm": 0.2},
          "pivot": "grooved", "m1": "mean_only", "note": "x"})");
  EXPECT_DOUBLE_EQ(a.line_volume, 40e-6);
  EXPECT_EQ(a.load, PlantLoad::kResistance);
  EXPECT_DOUBLE_EQ(a.r_line, 0.2e5 / units::kM3sPerLpm);
  EXPECT_EQ(a.pivot, PivotLeakage::kGrooved);
  EXPECT_EQ(a.m1, M1Mode::kMeanOnly);
  EXPECT_EQ(a.ripple, RippleMode::kStepped);
  EXPECT_EQ(parse(R"({"ripple": "harmonic"})").ripple, RippleMode::kHarmonic);
  EXPECT_EQ(parse(R"({"ripple": "stepped"})").ripple, RippleMode::kStepped);
  EXPECT_EQ(parse(R"({"load": {"type": "impedance_8_23"}})").load, PlantLoad::kImpedance823);
  EXPECT_EQ(parse(R"({"load": {"type": "cycle"}, "m1": "ripple"})").load, PlantLoad::kCycle);
  // 8.23 in SI: 0.01 bar/(L/min)^2 and 0.11 bar/(L/min); 10 L/min gives 2.1 bar.
  const double q = units::lpm_to_m3_per_s(10);
  EXPECT_NEAR(impedance_823_a() * q * q + impedance_823_b() * q, 2.1e5, 1e-6);
}

TEST(PlantIo, RefusesUnknownKeysAndBadValuesNamingTheKey) {
  std::string e = error(R"({"line_volume": 4})");
  EXPECT_NE(e.find("sys.json: plant"), std::string::npos) << e;
  EXPECT_NE(e.find("line_volume"), std::string::npos) << e;
  e = error(R"({"line_volume_cc": -1})");
  EXPECT_NE(e.find("line_volume_cc"), std::string::npos) << e;
  e = error(R"({"load": {"type": "resistance"}})");
  EXPECT_NE(e.find("r_line_bar_per_lpm"), std::string::npos) << e;
  e = error(R"({"load": {"type": "resistance", "r_line_bar_per_lpm": 0}})");
  EXPECT_NE(e.find("r_line_bar_per_lpm"), std::string::npos) << e;
  e = error(R"({"load": {"type": "cycle", "r_line_bar_per_lpm": 0.2}})");
  EXPECT_NE(e.find("r_line_bar_per_lpm"), std::string::npos) << e;
  e = error(R"({"load": {"type": "orifice"}})");
  EXPECT_NE(e.find("load.type"), std::string::npos) << e;
  EXPECT_NE(e.find("orifice"), std::string::npos) << e;
  e = error(R"({"pivot": "leaky"})");
  EXPECT_NE(e.find("pivot"), std::string::npos) << e;
  e = error(R"({"m1": "mean"})");
  EXPECT_NE(e.find("m1"), std::string::npos) << e;
  e = error(R"({"ripple": "analytic"})");
  EXPECT_NE(e.find("ripple"), std::string::npos) << e;
  EXPECT_NE(e.find("stepped or harmonic"), std::string::npos) << e;
  e = error(R"({"m1": "mean_only", "ripple": "harmonic"})");
  EXPECT_NE(e.find("ripple"), std::string::npos) << e;
  e = error(R"([1, 2])");
  EXPECT_NE(e.find("expected an object"), std::string::npos) << e;
}

// --- the coefficient file --------------------------------------------------------------------

TEST(PlantIo, TheShippedSurrogatesLoadForTheReferencePump) {
  const engine::Pump pump = engine::load_pump(kPumpFile);
  const engine::PlantSurrogates s = load_plant_surrogates(kSurrogateFile, pump);
  // The box is the DOE's: 600-5500 rpm, 5-18 bar, 20-100 % of beta_max.
  EXPECT_NEAR(units::rad_per_s_to_rpm(s.box_min_si()[0]), 600, 1e-3);
  EXPECT_NEAR(units::rad_per_s_to_rpm(s.box_max_si()[0]), 5500, 1e-3);
  EXPECT_NEAR(s.box_min_si()[1], 5e5, 1e-8 * 13e5);  // PlantSurrogates widens by 1e-9 span
  EXPECT_NEAR(s.box_max_si()[1], 18e5, 1e-8 * 13e5);
  EXPECT_NEAR(s.box_max_si()[2], pump.geometry.beta_max, 1e-9);
  EXPECT_NEAR(s.box_min_si()[2], 0.2 * pump.geometry.beta_max, 1e-9);
}

TEST(PlantIo, RefusesACoefficientFileForAnotherPumpOrSpec) {
  const engine::Pump pump = engine::load_pump(kPumpFile);
  const nlohmann::json ref = read_json_file(kSurrogateFile, "surrogates");
  test_support::TempDir dir;
  // Fitted over a longer travel than this pump has.
  nlohmann::json j = ref;
  for (auto& [name, m] : j["models"].items())
    for (auto& v : m["variables"])
      if (v["name"] == "beta_deg") v["train_max"] = 8.0;
  const std::string f1 = dir.file("longer.json");
  test_support::write_text(f1, j.dump());
  std::string e = test_support::error_of([&] { load_plant_surrogates(f1, pump); });
  EXPECT_NE(e.find(f1), std::string::npos) << e;
  EXPECT_NE(e.find("another pump"), std::string::npos) << e;
  // Another polynomial order for 8.17.
  j = ref;
  for (auto& v : j["models"]["m1_mean"]["variables"])
    if (v["name"] == "speed_rpm") v["max_order"] = 4;
  const std::string f2 = dir.file("order.json");
  test_support::write_text(f2, j.dump());
  e = test_support::error_of([&] { load_plant_surrogates(f2, pump); });
  EXPECT_NE(e.find(f2), std::string::npos) << e;
  EXPECT_NE(e.find("8.17"), std::string::npos) << e;
  EXPECT_NE(e.find("another polynomial spec"), std::string::npos) << e;
  // A file without the amplitude model.
  j = ref;
  j["models"].erase("m1_amplitude");
  const std::string f3 = dir.file("missing.json");
  test_support::write_text(f3, j.dump());
  e = test_support::error_of([&] { load_plant_surrogates(f3, pump); });
  EXPECT_NE(e.find(f3), std::string::npos) << e;
  EXPECT_NE(e.find("m1_amplitude"), std::string::npos) << e;
}

// Metrics as fits/metrics.cpp defines them (validation_metrics): R^2 about the observed mean,
// RMSE, mean and max relative error over points with |y| > 1e-9 max |y|.
struct Metrics {
  double r2, rmse, mean_rel, max_rel;
};
Metrics metrics(const std::vector<double>& y, const std::vector<double>& f) {
  const double n = static_cast<double>(y.size());
  double mean = 0, ymax = 0;
  for (double v : y) {
    mean += v / n;
    ymax = std::max(ymax, std::abs(v));
  }
  double sse = 0, sst = 0, rel = 0, worst = 0;
  int used = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    sse += (y[i] - f[i]) * (y[i] - f[i]);
    sst += (y[i] - mean) * (y[i] - mean);
    if (std::abs(y[i]) > 1e-9 * ymax) {
      const double r = std::abs(y[i] - f[i]) / std::abs(y[i]);
      rel += r;
      worst = std::max(worst, r);
      ++used;
    }
  }
  return {1 - sse / sst, std::sqrt(sse / n), rel / used, worst};
}

TEST(PlantIo, TheShippedValidationMetricsAreWhatTheFullModelGivesToday) {
  // studies/doe/surrogate-validation.json: 32 uniform random points (seed 8222) over speed,
  // outlet pressure and displacement fraction, in that factor order, on the Table 2 case. The
  // full model run at each gives the observed responses; the file's polynomials the predicted.
  // A mismatch means the model changed since the file was made: run
  // scripts/make-reference-surrogates.sh.
  const nlohmann::json file = read_json_file(kSurrogateFile, "surrogates");
  ASSERT_EQ(file["validate_study"], "surrogate-validation");
  ASSERT_EQ(file["validate_case_ids"].size(), 32u);
  const engine::SurrogateFile sf = engine::load_surrogates(kSurrogateFile);
  nlohmann::json base =
      read_json_file(std::string(VDVP_SOURCE_DIR) + "/studies/cases/table2.json", "case");
  base["pump"] = kPumpFile;
  Rng rng(8222);
  const char* names[3] = {"m1_mean", "m1_amplitude", "q_a"};
  const char* responses[3] = {"m1_mean_nm", "m1_amplitude_nm", "q_a_mean_lpm"};
  std::vector<double> observed[3], predicted[3];
  for (int i = 0; i < 32; ++i) {
    nlohmann::json j = base;
    j["operating_point"]["speed_rpm"] = 600 + (5500 - 600) * rng.uniform();
    j["operating_point"]["p_out_bar"] = 5 + (18 - 5) * rng.uniform();
    j["operating_point"]["displacement_fraction"] = 0.2 + (1.0 - 0.2) * rng.uniform();
    const engine::Case c = engine::parse_case(j, "validation point", VDVP_SOURCE_DIR);
    const auto sc = engine::simulate(c).scalars(c);
    auto get = [&](const std::string& k) {
      for (const auto& [name, v] : sc)
        if (name == k) return v;
      ADD_FAILURE() << "no scalar " << k;
      return 0.0;
    };
    const double x[3] = {get("speed_rpm"), get("p_out_bar"), get("beta_deg")};
    for (int m = 0; m < 3; ++m) {
      observed[m].push_back(get(responses[m]));
      predicted[m].push_back(sf.model(names[m]).evaluate(x));
    }
  }
  for (int m = 0; m < 3; ++m) {
    const auto& v = file["models"][names[m]]["metrics"]["validate"];
    ASSERT_EQ(v["n"], 32) << names[m];
    const Metrics got = metrics(observed[m], predicted[m]);
    EXPECT_NEAR(got.r2, v["r2"].get<double>(), 1e-9) << names[m];
    EXPECT_NEAR(got.rmse, v["rmse"].get<double>(), 1e-6 * v["rmse"].get<double>()) << names[m];
    EXPECT_NEAR(got.mean_rel, v["mean_rel_error"].get<double>(), 1e-6) << names[m];
    EXPECT_NEAR(got.max_rel, v["max_rel_error"].get<double>(), 1e-6) << names[m];
  }
  // And they meet what Sec. 8.2.2 reports (L1763-1767): R^2 > 0.95 and mean error < 5 % for
  // M_1M and M_1A, Q_A* within 0.5 % mean error at R^2 > 0.99.
  for (int m = 0; m < 2; ++m) {
    EXPECT_GT(file["models"][names[m]]["metrics"]["validate"]["r2"].get<double>(), 0.95);
    EXPECT_LT(file["models"][names[m]]["metrics"]["validate"]["mean_rel_error"].get<double>(),
              0.05);
  }
  EXPECT_GT(file["models"]["q_a"]["metrics"]["validate"]["r2"].get<double>(), 0.99);
  EXPECT_LT(file["models"]["q_a"]["metrics"]["validate"]["mean_rel_error"].get<double>(), 0.005);
}

}  // namespace
}  // namespace vdvp::control

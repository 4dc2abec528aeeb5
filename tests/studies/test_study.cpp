#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <set>
#include <string>

#include "common/error.hpp"
#include "common/json.hpp"
#include "engine/simulate.hpp"
#include "studies/canonical.hpp"
#include "studies/design.hpp"
#include "studies/json_io.hpp"
#include "studies/study.hpp"
#include "tests/support.hpp"

namespace vdvp::studies {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test_support::error_of;

// The fixture's pump is a placeholder the engine would refuse; schema tests skip the engine check.
constexpr CaseCheck kSchema = CaseCheck::schema_only;

// A temporary study tree: pumps/p.json, cases/c.json and the study under doe/.
class StudyTest : public test_support::TempDirTest {
 protected:
  void SetUp() override {
    write("pumps/p.json", R"({"vanes": 7, "geometry": {"R_mm": 29.0, "spans_deg": [53.3, 49.3]}})");
    write("cases/c.json", R"({"pump": "../pumps/p.json", "operating_point": {
        "speed_rpm": 1500, "p_out_bar": 5.2, "displacement_fraction": 1.0,
        "temperature_C": 50, "air_fraction": 0.005}, "model": {"revolutions": 4}})");
    study_path_ = (dir_ / "doe" / "s.json").string();
  }
  // A study around the temporary case with the given factors and design.
  Study parse(const std::string& factors, const std::string& design) {
    return parse_study(study_json(factors, design), study_path_, kSchema);
  }
  json study_json(const std::string& factors, const std::string& design) {
    return json::parse(R"({"name": "t", "base_case": "../cases/c.json", "factors": )" + factors +
                       R"(, "design": )" + design + "}");
  }
  // Expects parse(factors, design) to fail with a message holding the study path and `part`.
  void expect_error(const std::string& factors, const std::string& design,
                    const std::string& part) {
    const std::string msg = error_of([&] { parse(factors, design); });
    EXPECT_EQ(msg.rfind(study_path_ + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(part), std::string::npos) << "expected \"" << part << "\" in: " << msg;
  }

  std::string study_path_;
};

const char* kSpeedPressure = R"([
    {"path": "operating_point.speed_rpm", "levels": [600, 3000]},
    {"path": "operating_point.p_out_bar", "column": "p_bar", "min": 5, "max": 18,
     "levels_count": 3}])";

TEST_F(StudyTest, FullFactorialAppliesFactorsToResolvedCase) {
  const Study s = parse(kSpeedPressure, R"({"type": "full_factorial"})");
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.source_path, study_path_);
  EXPECT_EQ(s.definition, study_json(kSpeedPressure, R"({"type": "full_factorial"})"));
  EXPECT_EQ(s.factor_columns, (std::vector<std::string>{"speed_rpm", "p_bar"}));
  EXPECT_FALSE(s.record_profiles);
  ASSERT_EQ(s.points.size(), 6u);
  const double p[] = {5, 11.5, 18};
  for (int i = 0; i < 6; ++i) {
    const DesignPoint& d = s.points[i];
    EXPECT_EQ(d.index, i);
    const double speed = i < 3 ? 600 : 3000;  // first factor slowest
    ASSERT_EQ(d.factors.size(), 2u);
    EXPECT_EQ(d.factors[0], (std::pair<std::string, double>{"speed_rpm", speed}));
    EXPECT_EQ(d.factors[1], (std::pair<std::string, double>{"p_bar", p[i % 3]}));
    const json& op = d.resolved_case["operating_point"];
    EXPECT_EQ(op["speed_rpm"].get<double>(), speed);
    EXPECT_EQ(op["p_out_bar"].get<double>(), p[i % 3]);
    EXPECT_EQ(op["temperature_C"], 50);              // untouched
    EXPECT_EQ(d.resolved_case["pump"]["vanes"], 7);  // pump inlined
    EXPECT_EQ(d.resolved_case["model"]["revolutions"], 4);
    EXPECT_FALSE(d.resolved_case.contains("label"));
  }
}

TEST_F(StudyTest, DesignLevelsCountAppliesToAllRanges) {
  const Study s = parse(R"([{"path": "operating_point.speed_rpm", "min": 600, "max": 5500},
      {"path": "operating_point.p_out_bar", "min": 5, "max": 18},
      {"path": "operating_point.displacement_fraction", "min": 0.2, "max": 1.0}])",
                        R"({"type": "full_factorial", "levels_count": 4})");
  ASSERT_EQ(s.points.size(), 64u);
  std::set<double> speeds;
  for (const auto& d : s.points) {
    speeds.insert(d.factors[0].second);
    EXPECT_GE(d.factors[2].second, 0.2);
    EXPECT_LE(d.factors[2].second, 1.0);
  }
  EXPECT_EQ(speeds, (std::set<double>{600, 600 + 4900.0 / 3, 600 + 2 * 4900.0 / 3, 5500}));
}

TEST_F(StudyTest, LatinHypercubeAndRandomMatchTheGenerators) {
  const char* factors = R"([{"path": "operating_point.speed_rpm", "min": 600, "max": 5500},
      {"path": "operating_point.p_out_bar", "min": 5, "max": 18}])";
  const std::vector<Range> box = {{600, 5500}, {5, 18}};
  const Study lhs = parse(factors, R"({"type": "latin_hypercube", "samples": 10, "seed": 5})");
  const Study rnd = parse(factors, R"({"type": "random", "samples": 10, "seed": 5})");
  const Points lp = latin_hypercube(box, 10, 5), rp = uniform_random(box, 10, 5);
  ASSERT_EQ(lhs.points.size(), 10u);
  ASSERT_EQ(rnd.points.size(), 10u);
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(lhs.points[i].factors[0].second, lp[i][0]);
    EXPECT_EQ(lhs.points[i].resolved_case["operating_point"]["p_out_bar"].get<double>(), lp[i][1]);
    EXPECT_EQ(rnd.points[i].factors[1].second, rp[i][1]);
  }
  const Study again = parse(factors, R"({"type": "random", "samples": 10, "seed": 5})");
  const Study other = parse(factors, R"({"type": "random", "samples": 10, "seed": 6})");
  EXPECT_EQ(again.points[3].resolved_case, rnd.points[3].resolved_case);
  EXPECT_NE(other.points[3].resolved_case, rnd.points[3].resolved_case);
}

TEST_F(StudyTest, ListWithLabels) {
  const Study s = parse(R"([{"path": "operating_point.speed_rpm"},
                            {"path": "operating_point.p_out_bar"}])",
                        R"({"type": "list", "points": [[1000, 6], [2000, 7.5]],
                            "labels": ["a", "b"]})");
  ASSERT_EQ(s.points.size(), 2u);
  EXPECT_EQ(s.points[1].resolved_case["operating_point"]["p_out_bar"].get<double>(), 7.5);
  EXPECT_EQ(s.points[1].resolved_case["label"], "b");
}

TEST_F(StudyTest, CsvRelativeToStudyFile) {
  write("doe/pts.csv", "p_out_bar,speed_rpm\n6,1000\n7.5,2000\n9,3000\n");
  const Study s = parse(R"([{"path": "operating_point.speed_rpm"},
                            {"path": "operating_point.p_out_bar"}])",
                        R"({"type": "csv", "file": "pts.csv"})");
  ASSERT_EQ(s.points.size(), 3u);
  EXPECT_EQ(s.points[2].factors[0].second, 3000);
  EXPECT_EQ(s.points[2].resolved_case["operating_point"]["p_out_bar"].get<double>(), 9);
  const std::string msg = error_of([&] {
    parse(R"([{"path": "operating_point.speed_rpm"}])", R"({"type": "csv", "file": "no.csv"})");
  });
  EXPECT_NE(msg.find((dir_ / "doe" / "no.csv").string()), std::string::npos) << msg;
}

TEST_F(StudyTest, OneAtATimeLabelsAndBaseValues) {
  const Study s = parse(R"([
      {"path": "operating_point.air_fraction", "levels": [0.02], "labels": ["Higher Air"]},
      {"path": "operating_point.speed_rpm", "levels": [3000, 4500]}])",
                        R"({"type": "one_at_a_time"})");
  ASSERT_EQ(s.points.size(), 4u);
  EXPECT_EQ(s.points[0].resolved_case["label"], "Baseline");
  EXPECT_EQ(s.points[1].resolved_case["label"], "Higher Air");
  EXPECT_EQ(s.points[2].resolved_case["label"], "speed_rpm=3000");
  EXPECT_EQ(s.points[3].resolved_case["label"], "speed_rpm=4500");
  // Columns hold the base values of the factors not moved.
  EXPECT_EQ(s.points[0].factors[0].second, 0.005);
  EXPECT_EQ(s.points[0].factors[1].second, 1500);
  EXPECT_EQ(s.points[1].factors[1].second, 1500);
  EXPECT_EQ(s.points[3].factors[0].second, 0.005);
  // Only the moved factor (and the label) differ from the base case.
  for (size_t i = 1; i < s.points.size(); ++i) {
    json a = s.points[0].resolved_case, b = s.points[i].resolved_case;
    a.erase("label");
    b.erase("label");
    EXPECT_EQ(json::diff(a, b).size(), 1u) << json::diff(a, b).dump();
  }
  const Study named = parse(R"([{"path": "operating_point.speed_rpm", "levels": [3000]}])",
                            R"({"type": "one_at_a_time", "base_label": "Table 2"})");
  EXPECT_EQ(named.points[0].resolved_case["label"], "Table 2");
}

TEST_F(StudyTest, DisplacementFractionAndBetaReplaceEachOther) {
  Study s = parse(R"([{"path": "operating_point.beta_deg", "levels": [2.8]}])",
                  R"({"type": "full_factorial"})");
  json op = s.points[0].resolved_case["operating_point"];
  EXPECT_EQ(op["beta_deg"].get<double>(), 2.8);
  EXPECT_FALSE(op.contains("displacement_fraction"));

  write("cases/beta.json", R"({"pump": "../pumps/p.json",
      "operating_point": {"speed_rpm": 1500, "beta_deg": 5.6}})");
  json j = json::parse(R"({"name": "t", "base_case": "../cases/beta.json", "factors": [
      {"path": "operating_point.displacement_fraction", "levels": [0.5]}],
      "design": {"type": "full_factorial"}})");
  s = parse_study(j, study_path_, kSchema);
  op = s.points[0].resolved_case["operating_point"];
  EXPECT_EQ(op["displacement_fraction"].get<double>(), 0.5);
  EXPECT_FALSE(op.contains("beta_deg"));
}

TEST_F(StudyTest, PumpPathsArrayIndicesAndIntegerTypes) {
  const Study s = parse(R"([{"path": "pump.vanes", "levels": [7, 9]},
      {"path": "pump.geometry.spans_deg.1", "column": "span1_deg", "levels": [50.5]}])",
                        R"({"type": "full_factorial"})");
  ASSERT_EQ(s.points.size(), 2u);
  const json& pump = s.points[1].resolved_case["pump"];
  EXPECT_TRUE(pump["vanes"].is_number_integer());
  EXPECT_EQ(pump["vanes"], 9);
  EXPECT_EQ(pump["geometry"]["spans_deg"], json::parse("[53.3, 50.5]"));
}

TEST_F(StudyTest, RecordProfilesAndInlineBaseCase) {
  json j = json::parse(R"({"name": "inline", "record": {"profiles": true},
      "base_case": {"pump": "pumps/p.json", "operating_point": {"speed_rpm": 1500}},
      "factors": [{"path": "operating_point.speed_rpm", "levels": [1000]}],
      "design": {"type": "full_factorial"}})");
  const Study s = parse_study(j, (dir_ / "inline.json").string(), kSchema);
  EXPECT_TRUE(s.record_profiles);
  EXPECT_EQ(s.points[0].resolved_case["pump"]["vanes"], 7);
}

TEST_F(StudyTest, LoadStudyFromFileAndMalformedJson) {
  const std::string good =
      write("doe/good.json", study_json(kSpeedPressure, R"({"type": "full_factorial"})").dump(2));
  EXPECT_EQ(load_study(good, kSchema).points.size(), 6u);
  const std::string bad = write("doe/bad.json", "{\"name\": \"x\",\n  \"design\": {\"type\": }\n}");
  const std::string msg = error_of([&] { load_study(bad, kSchema); });
  EXPECT_EQ(msg.rfind(bad + ":2:", 0), 0u) << msg;
}

TEST_F(StudyTest, UnknownFactorPath) {
  const std::string msg = error_of([&] {
    parse(R"([{"path": "operating_point.sped_rpm", "levels": [1]}])",
          R"({"type": "full_factorial"})");
  });
  EXPECT_EQ(msg.rfind(study_path_ + ": factors[0] (operating_point.sped_rpm): ", 0), 0u) << msg;
  EXPECT_NE(msg.find("operating_point.sped_rpm not found in base case"), std::string::npos);
  EXPECT_NE(msg.find("speed_rpm"), std::string::npos);  // lists what is there
  expect_error(R"([{"path": "pump.geometry.spans_deg.5", "levels": [1]}])",
               R"({"type": "full_factorial"})", "not found in base case");
  expect_error(R"([{"path": "operating_point..speed_rpm", "levels": [1]}])",
               R"({"type": "full_factorial"})", "empty segment");
  expect_error(R"([{"path": "pump.geometry", "levels": [1]}])", R"({"type": "full_factorial"})",
               "a factor must address a number");
  expect_error(R"([{"levels": [1]}])", R"({"type": "full_factorial"})", "needs \"path\"");
}

TEST_F(StudyTest, BadLevelsAndRanges) {
  expect_error(R"([{"path": "operating_point.speed_rpm", "levels": []}])",
               R"({"type": "full_factorial"})",
               "factors[0] (operating_point.speed_rpm): \"levels\" is empty");
  expect_error(R"([{"path": "operating_point.speed_rpm", "levels": [1, "2"]}])",
               R"({"type": "full_factorial"})", "levels[1] must be a number");
  expect_error(R"([{"path": "operating_point.speed_rpm", "levels": [1, 1]}])",
               R"({"type": "full_factorial"})", "level 1 is given twice");
  expect_error(R"([{"path": "operating_point.speed_rpm", "min": 10, "max": 10}])",
               R"({"type": "random", "samples": 2, "seed": 1})",
               "min (10) must be less than max (10)");
  expect_error(R"([{"path": "operating_point.speed_rpm", "min": 10}])",
               R"({"type": "random", "samples": 2, "seed": 1})", "give both \"min\" and \"max\"");
  expect_error(R"([{"path": "operating_point.speed_rpm", "min": 1, "max": 2}])",
               R"({"type": "full_factorial"})", "needs \"levels_count\"");
  expect_error(R"([{"path": "operating_point.speed_rpm", "min": 1, "max": 2, "levels_count": 1}])",
               R"({"type": "full_factorial"})", "levels_count must be an integer >= 2");
  expect_error(R"([{"path": "operating_point.speed_rpm", "levels": [1], "min": 1, "max": 2}])",
               R"({"type": "full_factorial"})", "either \"levels\" or \"min\"/\"max\"");
  expect_error(R"([{"path": "operating_point.speed_rpm", "levels": [1, 2], "labels": ["a"]}])",
               R"({"type": "one_at_a_time"})", "one per level");
  expect_error(R"([{"path": "operating_point.speed_rpm", "min": 1, "max": 2},
                   {"path": "operating_point.p_out_bar", "min": 1, "max": 2},
                   {"path": "operating_point.air_fraction", "min": 0, "max": 1}])",
               R"({"type": "full_factorial", "levels_count": 1000})", "at most 10000000");
}

TEST_F(StudyTest, BadSamplesAndSeeds) {
  const char* f = R"([{"path": "operating_point.speed_rpm", "min": 600, "max": 5500}])";
  expect_error(f, R"({"type": "latin_hypercube", "samples": 0, "seed": 1})",
               "design.samples must be an integer >= 1, got 0");
  expect_error(f, R"({"type": "random", "samples": 2.5, "seed": 1})", "design.samples");
  expect_error(f, R"({"type": "random", "seed": 1})", "design.samples is required");
  expect_error(f, R"({"type": "random", "samples": 3})", "design.seed is required");
  expect_error(f, R"({"type": "random", "samples": 3, "seed": -1})", "non-negative integer");
  expect_error(R"([{"path": "operating_point.speed_rpm", "levels": [600]}])",
               R"({"type": "latin_hypercube", "samples": 3, "seed": 1})",
               "\"levels\" is not used by design type latin_hypercube");
}

TEST_F(StudyTest, MisspelledKeysListAllowedOnes) {
  const std::string msg = error_of([&] {
    json j = study_json(kSpeedPressure, R"({"type": "full_factorial"})");
    j["desing"] = 1;
    parse_study(j, study_path_, kSchema);
  });
  EXPECT_NE(msg.find("unknown key \"desing\" in study; allowed: base_case, description, design, "
                     "factors, name, record"),
            std::string::npos)
      << msg;
  expect_error(kSpeedPressure, R"({"type": "full_factorial", "sead": 1})",
               "unknown key \"sead\" in design (full_factorial); allowed: levels_count, type");
  expect_error(R"([{"path": "operating_point.speed_rpm", "level": [1]}])",
               R"({"type": "full_factorial"})", "unknown key \"level\" in factors[0]; allowed:");
  expect_error(kSpeedPressure, R"({"type": "fractional_factorial"})",
               "design.type must be one of: csv, full_factorial, latin_hypercube, list, "
               "one_at_a_time, random; got \"fractional_factorial\"");
  expect_error(kSpeedPressure, R"({"samples": 3})", "design.type must be one of");
  const std::string rec = error_of([&] {
    json j = study_json(kSpeedPressure, R"({"type": "full_factorial"})");
    j["record"] = {{"profile", true}};
    parse_study(j, study_path_, kSchema);
  });
  EXPECT_NE(rec.find("unknown key \"profile\" in record; allowed: profiles"), std::string::npos);
}

TEST_F(StudyTest, OtherBadInputs) {
  expect_error(R"([])", R"({"type": "full_factorial"})", "non-empty \"factors\"");
  expect_error(R"([{"path": "operating_point.speed_rpm", "levels": [1]},
                   {"path": "operating_point.speed_rpm", "levels": [2]}])",
               R"({"type": "full_factorial"})", "path given twice");
  expect_error(R"([{"path": "operating_point.speed_rpm", "levels": [1]},
                   {"path": "pump.vanes", "column": "speed_rpm", "levels": [2]}])",
               R"({"type": "full_factorial"})", "column \"speed_rpm\" given twice");
  expect_error(R"([{"path": "pump.geometry.spans_deg.0", "levels": [1]}])",
               R"({"type": "full_factorial"})", "column name \"0\"");
  expect_error(R"([{"path": "operating_point.beta_deg", "levels": [1]},
                   {"path": "operating_point.displacement_fraction", "levels": [1]}])",
               R"({"type": "full_factorial"})", "cannot both be factors");
  expect_error(R"([{"path": "operating_point.speed_rpm"}])",
               R"({"type": "list", "points": [[1, 2]]})", "design.points[0] must hold 1 numbers");
  expect_error(R"([{"path": "operating_point.speed_rpm"}])", R"({"type": "list", "points": []})",
               "design.points must be a non-empty array");
  expect_error(R"([{"path": "operating_point.speed_rpm", "min": 1, "max": 2}])",
               R"({"type": "list", "points": [[1]]})", "its factors take only path and column");
  expect_error(R"([{"path": "operating_point.beta_deg", "levels": [1]}])",
               R"({"type": "one_at_a_time"})", "needs the base value of operating_point.beta_deg");
  const std::string msg = error_of(
      [&] { parse_study(json::parse(R"({"base_case": "../cases/c.json"})"), study_path_); });
  EXPECT_NE(msg.find("\"name\""), std::string::npos);
  const std::string nocase = error_of([&] {
    parse_study(json::parse(R"({"name": "x", "base_case": "../cases/none.json",
        "factors": [], "design": {"type": "list"}})"),
                study_path_);
  });
  EXPECT_NE(nocase.find((dir_ / "cases" / "none.json").string()), std::string::npos) << nocase;
}

// The shipped studies (studies/doe/). ShippedStudy tests their content against a stand-in
// base case so they do not depend on the engine's pump; ShippedStudyFiles loads them as a
// user would, through studies/cases/table2.json.
const std::string kDoe = std::string(VDVP_SOURCE_DIR) + "/studies/doe/";

class ShippedStudy : public StudyTest {
 protected:
  Study load(const std::string& file) {
    json j = read_json_file(kDoe + file, "study file");
    EXPECT_EQ(j["base_case"], "../cases/table2.json");
    j["base_case"] = (dir_ / "cases" / "c.json").string();
    return parse_study(j, kDoe + file, kSchema);
  }
};

void expect_surrogate_box(const Study& s) {
  EXPECT_EQ(s.factor_columns,
            (std::vector<std::string>{"speed_rpm", "p_out_bar", "displacement_fraction"}));
  EXPECT_FALSE(s.record_profiles);
  for (const auto& d : s.points) {
    const json& op = d.resolved_case["operating_point"];
    EXPECT_GE(op["speed_rpm"].get<double>(), 600);
    EXPECT_LE(op["speed_rpm"].get<double>(), 5500);
    EXPECT_GE(op["p_out_bar"].get<double>(), 5);
    EXPECT_LE(op["p_out_bar"].get<double>(), 18);
    EXPECT_GE(op["displacement_fraction"].get<double>(), 0.2);
    EXPECT_LE(op["displacement_fraction"].get<double>(), 1.0);
    EXPECT_FALSE(op.contains("beta_deg"));
  }
}

TEST_F(ShippedStudy, SurrogateIs4x4x4FullFactorial) {
  const Study s = load("surrogate.json");
  EXPECT_EQ(s.name, "surrogate");
  ASSERT_EQ(s.points.size(), 64u);
  expect_surrogate_box(s);
  std::set<double> levels[3];
  std::set<std::vector<double>> unique;
  for (const auto& d : s.points) {
    std::vector<double> v;
    for (int f = 0; f < 3; ++f) {
      levels[f].insert(d.factors[f].second);
      v.push_back(d.factors[f].second);
    }
    unique.insert(v);
    // Temperature and air stay at the base case's values.
    EXPECT_EQ(d.resolved_case["operating_point"]["temperature_C"], 50);
    EXPECT_EQ(d.resolved_case["operating_point"]["air_fraction"], 0.005);
  }
  EXPECT_EQ(unique.size(), 64u);
  EXPECT_EQ(levels[0], (std::set<double>{600, 600 + 4900.0 / 3, 600 + 9800.0 / 3, 5500}));
  EXPECT_EQ(levels[1], (std::set<double>{5, 5 + 13.0 / 3, 5 + 26.0 / 3, 18}));
  EXPECT_EQ(levels[2].size(), 4u);
  EXPECT_EQ(*levels[2].begin(), 0.2);
  EXPECT_EQ(*levels[2].rbegin(), 1.0);
}

TEST_F(ShippedStudy, ValidationIs32RandomPointsInTheSameBox) {
  const Study s = load("surrogate-validation.json");
  EXPECT_EQ(s.name, "surrogate-validation");
  ASSERT_EQ(s.points.size(), 32u);
  expect_surrogate_box(s);
  const Study train = load("surrogate.json");
  std::set<std::vector<double>> train_points, points;
  for (const auto& d : train.points) {
    train_points.insert({d.factors[0].second, d.factors[1].second, d.factors[2].second});
  }
  for (const auto& d : s.points) {
    const std::vector<double> v = {d.factors[0].second, d.factors[1].second, d.factors[2].second};
    EXPECT_FALSE(train_points.count(v));
    points.insert(v);
  }
  EXPECT_EQ(points.size(), 32u);
  // Pinned: the first point of seed 8222 over the box, so a generator change is noticed.
  const Points expected = uniform_random({{600, 5500}, {5, 18}, {0.2, 1.0}}, 32, 8222);
  EXPECT_EQ(s.points[0].factors[0].second, expected[0][0]);
  EXPECT_EQ(s.points[31].factors[2].second, expected[31][2]);
}

TEST_F(ShippedStudy, SensitivityIsTable3) {
  const Study s = load("sensitivity.json");
  EXPECT_EQ(s.name, "sensitivity");
  EXPECT_TRUE(s.record_profiles);
  ASSERT_EQ(s.points.size(), 6u);
  const std::vector<std::string> labels = {"Baseline",           "Higher Air Content",
                                           "Higher Temperature", "Higher Pressure",
                                           "Higher Pump Speed",  "Lower Displacement"};
  for (size_t i = 0; i < 6; ++i) EXPECT_EQ(s.points[i].resolved_case["label"], labels[i]);
  const json& base = s.points[0].resolved_case["operating_point"];
  EXPECT_EQ(s.points[4].resolved_case["operating_point"]["speed_rpm"].get<double>(),
            2 * base["speed_rpm"].get<double>());
  EXPECT_EQ(s.points[5].resolved_case["operating_point"]["displacement_fraction"].get<double>(),
            0.5);
}

// Each one-at-a-time case differs from the baseline in exactly its own factor.
void expect_one_change_each(const Study& s) {
  json base = s.points[0].resolved_case;
  base.erase("label");
  for (size_t i = 1; i < s.points.size(); ++i) {
    json c = s.points[i].resolved_case;
    c.erase("label");
    const json diff = json::diff(base, c);
    ASSERT_EQ(diff.size(), 1u) << s.points[i].resolved_case["label"] << ": " << diff.dump();
    EXPECT_EQ(diff[0]["op"], "replace") << diff.dump();
    EXPECT_EQ(diff[0]["path"], "/operating_point/" + s.factor_columns[i - 1]) << diff.dump();
  }
}

TEST_F(ShippedStudy, SensitivityChangesOneValueEach) {
  expect_one_change_each(load("sensitivity.json"));
}

TEST(ShippedStudyFiles, LoadThroughTable2) {
  const std::string table2 = std::string(VDVP_SOURCE_DIR) + "/studies/cases/table2.json";
  if (!fs::exists(table2)) GTEST_SKIP() << table2 << " not there yet";
  const Study surrogate = load_study(kDoe + "surrogate.json");
  const Study validation = load_study(kDoe + "surrogate-validation.json");
  const Study sensitivity = load_study(kDoe + "sensitivity.json");
  EXPECT_EQ(surrogate.points.size(), 64u);
  EXPECT_EQ(validation.points.size(), 32u);
  EXPECT_EQ(sensitivity.points.size(), 6u);
  expect_surrogate_box(surrogate);
  expect_surrogate_box(validation);
  expect_one_change_each(sensitivity);
  // The baseline is the Table 2 case itself, labelled.
  json base = sensitivity.points[0].resolved_case;
  EXPECT_EQ(base["label"], "Baseline");
  base.erase("label");
  EXPECT_EQ(base, resolve_case(table2, table2));
}

TEST_F(StudyTest, LevelAndSampleCountsAreRangeCheckedIn64Bits) {
  // 4294967298 = 2^32 + 2 once narrowed silently to 2 levels.
  expect_error(R"([{"path": "operating_point.speed_rpm", "min": 1, "max": 2,
                    "levels_count": 4294967298}])",
               R"({"type": "full_factorial"})",
               "factors[0] (operating_point.speed_rpm): levels_count must be an integer >= 2 and "
               "<= 10000000, got 4294967298");
  expect_error(R"([{"path": "operating_point.speed_rpm", "min": 1, "max": 2}])",
               R"({"type": "full_factorial", "levels_count": 18446744073709551615})",
               "design.levels_count must be an integer >= 2 and <= 10000000, got "
               "18446744073709551615");
  expect_error(R"([{"path": "operating_point.speed_rpm", "min": 1, "max": 2}])",
               R"({"type": "random", "samples": 18446744073709551615, "seed": 1})",
               "design.samples must be an integer >= 1, got 18446744073709551615");
  expect_error(R"([{"path": "operating_point.speed_rpm", "min": 1, "max": 2}])",
               R"({"type": "random", "samples": 10000001, "seed": 1})",
               "design.samples must be at most 10000000");
  // A count that fits is read exactly.
  EXPECT_EQ(parse(R"([{"path": "operating_point.speed_rpm", "min": 1, "max": 2,
                       "levels_count": 5}])",
                  R"({"type": "full_factorial"})")
                .points.size(),
            5u);
}

TEST_F(StudyTest, FactorColumnsMayNotShadowOutputs) {
  const char* ff = R"({"type": "full_factorial"})";
  expect_error(
      R"([{"path": "operating_point.speed_rpm", "column": "q_a_mean_lpm", "levels": [1]}])", ff,
      "factors[0] (operating_point.speed_rpm): column \"q_a_mean_lpm\" would shadow the "
      "simulation output q_a_mean_lpm");
  // beta_deg is an output echoing the operating point's beta_deg, not the fraction's column.
  expect_error(
      R"([{"path": "operating_point.displacement_fraction", "column": "beta_deg", "levels": [1]}])",
      ff, "would shadow the simulation output beta_deg");
  // The default column is the last segment: model.revolutions would shadow "revolutions".
  expect_error(R"([{"path": "model.revolutions", "levels": [4]}])", ff,
               "column \"revolutions\" would shadow the simulation output revolutions");
  expect_error(R"([{"path": "operating_point.speed_rpm", "column": "status", "levels": [1]}])", ff,
               "column \"status\" is one of the export's own columns");
  // Every scalar the engine reports is refused as another factor's column.
  engine::Case c;
  c.pump = std::make_shared<engine::Pump>();
  const auto scalars = engine::SimulationResult{}.scalars(c);
  EXPECT_GT(scalars.size(), 20u);
  for (const auto& [name, value] : scalars) {
    expect_error(R"([{"path": "model.revolutions", "column": ")" + name + R"(", "levels": [4]}])",
                 ff, "\"" + name + "\"");
  }
  // A factor on the operating-point input an output echoes keeps its natural name.
  const Study s = parse(R"([{"path": "operating_point.speed_rpm", "levels": [1000]},
      {"path": "operating_point.p_out_bar", "levels": [5]},
      {"path": "operating_point.temperature_C", "levels": [40]},
      {"path": "operating_point.air_fraction", "levels": [0.01]},
      {"path": "operating_point.displacement_fraction", "levels": [0.5]},
      {"path": "model.revolutions", "column": "revolutions_run", "levels": [4]}])",
                        ff);
  EXPECT_EQ(s.factor_columns,
            (std::vector<std::string>{"speed_rpm", "p_out_bar", "temperature_C", "air_fraction",
                                      "displacement_fraction", "revolutions_run"}));
}

// The key follows what decides a result: a different CSV under the same name gives another
// key, and so does an edit of it (so resume runs it again); notes and names do not count.
TEST_F(StudyTest, KeysFollowNamedFileContentNotFreeText) {
  write("pumps/areas.csv", "dc,phi_deg,beta_deg,A_HP_mm2,A_LP_mm2\n1,0,5.6,0,150\n");
  write("pumps/p.json", R"({"name": "p", "notes": "first", "area_file": "areas.csv"})");
  const std::string ff = R"({"type": "full_factorial"})";
  const char* factors = R"([{"path": "operating_point.speed_rpm", "levels": [600, 3000]}])";
  auto keys = [&] {
    std::vector<std::string> k;
    for (const DesignPoint& p : parse(factors, ff).points)
      k.push_back(case_key(p.resolved_case, "v1"));
    return k;
  };
  const auto k0 = keys();
  ASSERT_EQ(k0.size(), 2u);
  EXPECT_NE(k0[0], k0[1]);
  write("pumps/p.json",
        R"({"name": "renamed", "notes": {"why": "edited"}, "area_file": "areas.csv"})");
  EXPECT_EQ(keys(), k0);  // resume finds every case
  write("pumps/areas.csv", "dc,phi_deg,beta_deg,A_HP_mm2,A_LP_mm2\n1,0,5.6,0,151\n");
  const auto k1 = keys();
  EXPECT_NE(k1[0], k0[0]);
  EXPECT_NE(k1[1], k0[1]);
  // The same bytes in another directory under the same name: the first key again.
  write("other/areas.csv", "dc,phi_deg,beta_deg,A_HP_mm2,A_LP_mm2\n1,0,5.6,0,150\n");
  write("pumps/p.json", R"({"name": "p", "area_file": "../other/areas.csv"})");
  EXPECT_EQ(keys(), k0);
}

// The engine check, on the shipped reference pump: a point outside the ranges `vdvp simulate`
// accepts is refused at load, naming the point, its factors and the engine's reason.
class EngineCheckedStudy : public ::testing::Test {
 protected:
  json study(const std::string& factors) const {
    json j = json::parse(R"({"name": "t", "factors": )" + factors +
                         R"(, "design": {"type": "full_factorial"}})");
    j["base_case"] = std::string(VDVP_SOURCE_DIR) + "/studies/cases/table2.json";
    return j;
  }
  const std::string path_ = std::string(VDVP_SOURCE_DIR) + "/studies/doe/typo.json";
};

TEST_F(EngineCheckedStudy, OutOfRangeLevelNamesPointAndFactor) {
  const json j = study(R"([{"path": "operating_point.speed_rpm", "levels": [1500, 55000]},
      {"path": "operating_point.p_out_bar", "levels": [5, 10]}])");
  const std::string msg = error_of([&] { parse_study(j, path_); });
  EXPECT_EQ(msg.rfind(path_ + ": design point 2 (speed_rpm=55000, p_out_bar=5): ", 0), 0u) << msg;
  EXPECT_NE(msg.find("speed_rpm"), std::string::npos) << msg;
  // The schema alone does not know the engine's ranges.
  EXPECT_EQ(parse_study(j, path_, CaseCheck::schema_only).points.size(), 4u);
}

TEST_F(EngineCheckedStudy, NegativeOutletPressureAndGoodStudy) {
  const std::string msg = error_of([&] {
    parse_study(study(R"([{"path": "operating_point.p_out_bar", "levels": [5, -5]}])"), path_);
  });
  EXPECT_NE(msg.find("design point 1 (p_out_bar=-5): "), std::string::npos) << msg;
  EXPECT_NE(msg.find("p_out_bar"), std::string::npos) << msg;
  EXPECT_EQ(
      parse_study(study(R"([{"path": "operating_point.p_out_bar", "levels": [5, 10]}])"), path_)
          .points.size(),
      2u);
}

// Around the Table 2 case (3.6 kB of JSON, about 14.5 kB per expanded case) a million points
// would need about 14.5 GB: refused with the estimate before anything is generated.
TEST_F(EngineCheckedStudy, DesignsTooLargeForMemoryAreRefusedWithAnEstimate) {
  const auto t0 = std::chrono::steady_clock::now();
  json j = study(R"([{"path": "operating_point.speed_rpm", "min": 600, "max": 5500}])");
  j["design"] = json::parse(R"({"type": "random", "samples": 1000000, "seed": 1})");
  std::string msg = error_of([&] { parse_study(j, path_); });
  EXPECT_EQ(msg.rfind(path_ + ": random has 1000000 points; expanded they would take about ", 0),
            0u)
      << msg;
  EXPECT_NE(msg.find("more than the 4000 MB allowed"), std::string::npos) << msg;
  j = study(R"([{"path": "operating_point.speed_rpm", "min": 600, "max": 5500},
      {"path": "operating_point.p_out_bar", "min": 5, "max": 18},
      {"path": "operating_point.displacement_fraction", "min": 0.2, "max": 1}])");
  j["design"] = json::parse(R"({"type": "full_factorial", "levels_count": 100})");
  msg = error_of([&] { parse_study(j, path_); });
  EXPECT_EQ(msg.rfind(path_ + ": full_factorial has 1000000 points; expanded they would take ", 0),
            0u)
      << msg;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
}

TEST(ShippedStudyFiles, EngineCheckOfTheSurrogateIsCheap) {
  const auto t0 = std::chrono::steady_clock::now();
  const Study s = load_study(kDoe + "surrogate.json");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(s.points.size(), 64u);
  EXPECT_LT(seconds, 1.0);
  std::printf("surrogate.json (64 points) loaded and checked in %.3f s\n", seconds);
}

// Factor values are checked against the case ranges (engine/io/input_ranges.hpp) on the plain
// design points, before a case is expanded: 500 bar was accepted, and the message names the
// factor as well as the point.
TEST_F(EngineCheckedStudy, FactorValuesOutsideThePhysicalRangesAreRefusedNamingTheFactor) {
  std::string msg = error_of([&] {
    parse_study(study(R"([{"path": "operating_point.p_out_bar", "levels": [5, 500]}])"), path_);
  });
  EXPECT_EQ(msg, path_ +
                     ": design point 1 (p_out_bar=500): factor factors[0] "
                     "(operating_point.p_out_bar): value 500 is out of range: expected -0.9 "
                     "<= value <= 250 (gauge outlet pressure; no vane pump is rated above "
                     "about 250 bar)");
  json j = study(R"([{"path": "operating_point.p_out_bar", "levels": [5, 10]},
      {"path": "operating_point.speed_rpm", "min": -1500, "max": 3000, "levels_count": 2}])");
  msg = error_of([&] { parse_study(j, path_); });
  EXPECT_EQ(msg.rfind(path_ + ": design point 0 (p_out_bar=5, speed_rpm=-1500): factor "
                              "factors[1] (operating_point.speed_rpm): value -1500 is out of range",
                      0),
            0u)
      << msg;
  // A pump value reached by a factor: the same table as the pump reader.
  msg = error_of([&] {
    parse_study(study(R"([{"path": "pump.adjustment.tau_rc_m3", "levels": [-1e-4, 0]}])"), path_);
  });
  EXPECT_NE(msg.find("design point 1 (tau_rc_m3=0): factor factors[0] "
                     "(pump.adjustment.tau_rc_m3): value 0 is out of range: expected 1e-08 <= "
                     "|value| <= 0.01"),
            std::string::npos)
      << msg;
  msg = error_of([&] {
    parse_study(study(R"([{"path": "pump.ports.relief_grooves.0.area_mm2", "levels": [1e300]}])"),
                path_);
  });
  EXPECT_NE(msg.find("(pump.ports.relief_grooves.0.area_mm2): value 1e+300 is out of range"),
            std::string::npos)
      << msg;
}

}  // namespace
}  // namespace vdvp::studies

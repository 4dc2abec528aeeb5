#include <gtest/gtest.h>

#include "engine/io/surrogate_io.hpp"
#include "tests/support.hpp"

namespace vdvp::engine {
namespace {

using test_support::error_of;

nlohmann::json model_json() {
  return nlohmann::json::parse(R"({
    "equation": "8.18", "symbol": "a",
    "response": {"name": "m1_amplitude_nm", "unit": "N m"},
    "variables": [
      {"name": "speed_rpm", "unit": "rpm", "max_order": 1, "centre": 2500, "scale": 1500,
       "train_min": 1000, "train_max": 4000},
      {"name": "p_out_bar", "unit": "bar", "max_order": 1, "centre": 11, "scale": 9,
       "train_min": 2, "train_max": 20}],
    "nesting": ["speed_rpm", "p_out_bar"], "total_order": null, "weighting": "none",
    "terms": [{"label": "a_00", "exponents": [0, 0], "coefficient": 1.5},
              {"label": "a_01", "exponents": [0, 1], "coefficient": -0.25},
              {"label": "a_10", "exponents": [1, 0], "coefficient": 0.75},
              {"label": "a_11", "exponents": [1, 1], "coefficient": 0.125}],
    "rank": 4, "condition": 1.0, "metrics": {}, "warnings": []})");
}

TEST(SurrogateIo, ParsesAModelAndWritesItBackExactly) {
  const auto m = polynomial_from_json(model_json(), "m1_amplitude", "f.json: models.m1_amplitude");
  ASSERT_EQ(m.num_terms(), 4);
  const double x[2] = {4000.0, 2.0};  // z = (1, -1)
  EXPECT_DOUBLE_EQ(m.evaluate(x), 1.5 + 0.25 + 0.75 - 0.125);
  EXPECT_EQ(m.box_max[0], 4000.0);
  EXPECT_EQ(m.term_label(2), "a_10");
  const auto back = polynomial_from_json(to_json(m), "m1_amplitude", "again");
  EXPECT_EQ(back.coefficients(), m.coefficients());
  EXPECT_EQ(back.terms(), m.terms());
  EXPECT_EQ(back.centre(), m.centre());
  EXPECT_EQ(back.box_min, m.box_min);
}

TEST(SurrogateIo, StrictKeysAndValues) {
  auto j = model_json();
  j["variables"][1]["sacle"] = 2.0;
  auto msg = error_of([&] { polynomial_from_json(j, "q", "f.json: models.q"); });
  EXPECT_NE(msg.find("f.json: models.q.variables[1].sacle"), std::string::npos) << msg;
  EXPECT_NE(msg.find("did you mean 'scale'"), std::string::npos) << msg;

  j = model_json();
  j["weighting"] = "relatve";
  msg = error_of([&] { polynomial_from_json(j, "q", "f.json: models.q"); });
  EXPECT_NE(msg.find("f.json: models.q.weighting"), std::string::npos) << msg;

  j = model_json();
  j["terms"][1].erase("coefficient");
  msg = error_of([&] { polynomial_from_json(j, "q", "f.json: models.q"); });
  EXPECT_NE(msg.find("terms[1].coefficient: missing required key"), std::string::npos) << msg;

  j = model_json();
  j["variables"][0].erase("train_max");
  msg = error_of([&] { polynomial_from_json(j, "q", "f.json: models.q"); });
  EXPECT_NE(msg.find("variables[0].train_max"), std::string::npos) << msg;

  const nlohmann::json file = {{"format", kSurrogateFormat},
                               {"version", kSurrogateFormatVersion},
                               {"models", {{"m1_amplitude", model_json()}}},
                               {"trian_study", "doe"}};
  msg = error_of([&] { surrogates_from_json(file, "f.json"); });
  EXPECT_NE(msg.find("unknown key 'trian_study'"), std::string::npos) << msg;
}

TEST(SurrogateIo, LoadsAFileAndNamesItInMessages) {
  const test_support::TempDir dir;
  const std::string path = dir.file("c.json");
  nlohmann::json file = {{"format", kSurrogateFormat},
                         {"version", kSurrogateFormatVersion},
                         {"train_study", "doe"},
                         {"models", {{"m1_amplitude", model_json()}}}};
  test_support::write_text(path, file.dump());
  const SurrogateFile s = load_surrogates(path);
  EXPECT_EQ(s.source(), path);
  EXPECT_EQ(s.file()["train_study"], "doe");
  EXPECT_TRUE(s.has("m1_amplitude"));
  const auto msg = error_of([&] { s.model("m1_mean"); });
  EXPECT_NE(msg.find(path + ": no surrogate 'm1_mean' (file has: m1_amplitude)"), std::string::npos)
      << msg;
  // The simplified plant needs all three models and says which file lacks them.
  const auto plant = error_of([&] { PlantSurrogates{s}; });
  EXPECT_NE(plant.find(path), std::string::npos) << plant;
  EXPECT_NE(error_of([&] {
              load_surrogates(dir.file("none.json"));
            }).find("cannot open surrogate coefficient file"),
            std::string::npos);
}

// The shipped spec file is the one copy of 8.17-8.19: the library embeds it at build time, so
// reading the file gives the built-in specs exactly.
TEST(SurrogateIo, TheShippedSpecFileIsTheBuiltInSpecs) {
  const auto file =
      load_surrogate_specs(std::string(VDVP_SOURCE_DIR) + "/studies/doe/surrogate-spec.json");
  const auto built_in = plant_surrogate_specs();
  ASSERT_EQ(file.size(), built_in.size());
  for (size_t i = 0; i < file.size(); ++i) EXPECT_TRUE(same_spec(file[i], built_in[i])) << i;
}

TEST(SurrogateIo, AMissingSpecFileIsNamed) {
  EXPECT_NE(error_of([] {
              load_surrogate_specs("/nonexistent/spec.json");
            }).find("/nonexistent/spec.json: cannot open surrogate spec file"),
            std::string::npos);
}

}  // namespace
}  // namespace vdvp::engine

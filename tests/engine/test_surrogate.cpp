#include <gtest/gtest.h>

#include <cmath>

#include "common/units.hpp"
#include "engine/surrogate.hpp"
#include "tests/support.hpp"

namespace vdvp::engine {
namespace {

using test_support::error_of;

// y = 2 + 3 z0 - z1 z2^2 + 0.5 z0^2 z1 with z_v = (x_v - c_v) / s_v.
PolynomialModel hand_model(const std::string& name, std::vector<PolyVariable> vars,
                           const std::string& response_unit) {
  PolynomialSpec s;
  s.name = name;
  s.response = name + "_col";
  s.response_unit = response_unit;
  s.variables = std::move(vars);
  return PolynomialModel(s, {{0, 0, 0}, {1, 0, 0}, {0, 1, 2}, {2, 1, 0}}, {2000.0, 10.0, 3.0},
                         {1000.0, 8.0, 2.5}, {2.0, 3.0, -1.0, 0.5}, name);
}

double hand_value(const double* x) {
  const double z0 = (x[0] - 2000.0) / 1000.0, z1 = (x[1] - 10.0) / 8.0, z2 = (x[2] - 3.0) / 2.5;
  return 2.0 + 3.0 * z0 - z1 * z2 * z2 + 0.5 * z0 * z0 * z1;
}

std::vector<PolyVariable> plant_vars() {
  return {{"speed_rpm", "rpm", 2}, {"p_out_bar", "bar", 1}, {"beta_deg", "deg", 2}};
}

SurrogateModel plant_models() {
  SurrogateModel s;
  s.set_source("coeffs.json");
  s.add(hand_model("m1_mean", plant_vars(), "N m"));
  s.add(hand_model("m1_amplitude", plant_vars(), "N m"));
  s.add(hand_model("q_a", plant_vars(), "L/min"));
  return s;
}

TEST(Surrogate, EvaluatesCentredScaledPolynomialInFileUnitsAndSi) {
  const auto m = hand_model("m1_mean", plant_vars(), "N m");
  const double x[3] = {2600.0, 4.0, 5.1};
  EXPECT_NEAR(m.evaluate(x), hand_value(x), 1e-14);
  double g[3];
  EXPECT_NEAR(m.evaluate_with_gradient(x, g), hand_value(x), 1e-14);
  for (int v = 0; v < 3; ++v) {
    double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]};
    const double h = 1e-4 * std::abs(x[v]);
    xp[v] += h;
    xm[v] -= h;
    EXPECT_NEAR(g[v], (hand_value(xp) - hand_value(xm)) / (2 * h), 1e-7 * (1 + std::abs(g[v])));
  }
  ASSERT_TRUE(m.has_si());
  const double x_si[3] = {units::rpm_to_rad_per_s(x[0]), units::bar_to_pa(x[1]),
                          units::deg_to_rad(x[2])};
  double g_si[3];
  EXPECT_NEAR(m.evaluate_si_with_gradient(x_si, g_si), hand_value(x), 1e-13);
  EXPECT_NEAR(g_si[0], g[0] / units::rpm_to_rad_per_s(1.0), 1e-12 * std::abs(g[0]));
  EXPECT_NEAR(g_si[1], g[1] / units::kPaPerBar, 1e-12 * std::abs(g[1]) / units::kPaPerBar);
  EXPECT_NEAR(g_si[2], g[2] / units::kRadPerDeg, 1e-12 * std::abs(g[2]) / units::kRadPerDeg);
  // An unknown unit: evaluation in file units only.
  auto vars = plant_vars();
  vars[0].unit = "furlong/fortnight";
  EXPECT_FALSE(hand_model("m1_mean", vars, "N m").has_si());
}

TEST(Surrogate, InconsistentModelIsInputError) {
  PolynomialSpec s;
  s.name = "m";
  s.response = "y";
  s.variables = {{"speed_rpm", "rpm", 1}};
  EXPECT_NE(error_of([&] {
              PolynomialModel(s, {{0}, {1}}, {0.0}, {1.0}, {1.0}, "f");
            }).find("2 terms but 1 coefficients"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              PolynomialModel(s, {{0}}, {0.0}, {-1.0}, {1.0}, "f");
            }).find("scale must be positive"),
            std::string::npos);
}

TEST(Surrogate, PlantViewInSiFollowsTheFileUnitsAndVariableOrder) {
  const SurrogateModel s = plant_models();
  const PlantSurrogates plant(s);
  const double x[3] = {1800.0, 12.0, 2.0};
  const double w = units::rpm_to_rad_per_s(x[0]), p = units::bar_to_pa(x[1]),
               b = units::deg_to_rad(x[2]);
  EXPECT_NEAR(plant.m1_mean(w, p, b), hand_value(x), 1e-13);
  EXPECT_NEAR(plant.q_a(w, p, b), units::lpm_to_m3_per_s(hand_value(x)), 1e-18);
  const auto g = plant.q_a_grad(w, p, b);
  EXPECT_DOUBLE_EQ(g.value, plant.q_a(w, p, b));

  // The same polynomial with its variables listed beta, speed, pressure: the plant still
  // passes (omega, p, beta) to the right slots.
  SurrogateModel permuted = s;
  PolynomialSpec ps = s.model("m1_mean").spec();
  ps.variables = {ps.variables[2], ps.variables[0], ps.variables[1]};
  permuted.add(PolynomialModel(ps, {{0, 0, 0}, {0, 1, 0}, {2, 0, 1}, {0, 2, 1}},
                               {3.0, 2000.0, 10.0}, {2.5, 1000.0, 8.0}, {2.0, 3.0, -1.0, 0.5}));
  const PlantSurrogates pp(permuted);
  EXPECT_NEAR(pp.m1_mean(w, p, b), hand_value(x), 1e-13);
  const auto g1 = plant.m1_mean_grad(w, p, b), g2 = pp.m1_mean_grad(w, p, b);
  EXPECT_NEAR(g2.d_omega, g1.d_omega, 1e-15);
  EXPECT_NEAR(g2.d_p, g1.d_p, 1e-18);
  EXPECT_NEAR(g2.d_beta, g1.d_beta, 1e-12);
  // No stored box: nothing restricts the point.
  EXPECT_TRUE(plant.inside_box(1e6, -1e9, 3.0));
}

TEST(Surrogate, PlantViewNeedsTheThreeModelsWithPlantVariables) {
  SurrogateModel s = plant_models();
  SurrogateModel missing;
  missing.set_source("coeffs.json");
  missing.add(s.model("m1_mean"));
  missing.add(s.model("q_a"));
  auto msg = error_of([&] { PlantSurrogates{missing}; });
  EXPECT_NE(msg.find("coeffs.json"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'m1_amplitude' is missing"), std::string::npos) << msg;

  auto vars = plant_vars();
  vars[1].name = "p_in_bar";
  s.add(hand_model("q_a", vars, "L/min"));
  msg = error_of([&] { PlantSurrogates{s}; });
  EXPECT_NE(msg.find("surrogate 'q_a' has no variable 'p_out_bar'"), std::string::npos) << msg;

  s = plant_models();
  vars = plant_vars();
  vars[2].unit = "mm";
  s.add(hand_model("m1_amplitude", vars, "N m"));
  msg = error_of([&] { PlantSurrogates{s}; });
  EXPECT_NE(msg.find("'beta_deg' has unit 'mm'"), std::string::npos) << msg;

  s = plant_models();
  s.add(hand_model("q_a", plant_vars(), "N m"));
  msg = error_of([&] { PlantSurrogates{s}; });
  EXPECT_NE(msg.find("response unit 'N m'"), std::string::npos) << msg;
}

// --- spec files (vdvp fit surrogate --spec) ----------------------------------------------------

TEST(SurrogateSpec, TheIssueExampleReadsWithUnitsFromTheNamesAndTheVariablesInTextOrder) {
  const auto specs = surrogate_specs_from_text(
      R"({"response": "q_a_mean_lpm", "variables": {"speed_rpm": 3, "p_out_bar": 2},
          "total_order": 4, "weights": "relative"})",
      "spec.json");
  ASSERT_EQ(specs.size(), 1u);
  const auto& s = specs[0];
  EXPECT_EQ(s.name, "q_a_mean_lpm");  // the response when no name is given
  EXPECT_EQ(s.response_unit, "L/min");
  ASSERT_EQ(s.variables.size(), 2u);
  EXPECT_EQ(s.variables[0].name, "speed_rpm");  // text order, not alphabetical
  EXPECT_EQ(s.variables[0].unit, "rpm");
  EXPECT_EQ(s.variables[0].max_order, 3);
  EXPECT_EQ(s.variables[1].unit, "bar");
  EXPECT_EQ(s.variables[1].max_order, 2);
  ASSERT_TRUE(s.total_order.has_value());
  EXPECT_EQ(s.total_order->variables, (std::vector<std::string>{"speed_rpm", "p_out_bar"}));
  EXPECT_EQ(s.total_order->max_total, 4);
  EXPECT_TRUE(s.relative_weights);
  // (3 + 1)(2 + 1) = 12 terms, less the three with i + j > 4: (3, 2) ... i + j = 5 only.
  EXPECT_EQ(s.terms().size(), 11u);
  // A list, and a temperature x air spec: degC and the dimensionless fraction.
  const auto two = surrogate_specs_from_text(
      R"([{"response": "eta_v", "variables": {"temperature_C": 2, "air_fraction": 1}},
          {"name": "q2", "response": "q_a_mean_lpm", "variables": {"air_fraction": 2}}])",
      "spec.json");
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].variables[0].unit, "degC");
  EXPECT_EQ(two[0].variables[1].unit, "-");
  EXPECT_EQ(two[0].response_unit, "-");
  EXPECT_FALSE(two[0].total_order.has_value());
  EXPECT_FALSE(two[0].relative_weights);
  EXPECT_EQ(two[1].name, "q2");
}

TEST(SurrogateSpec, BadSpecsNameTheSpecAndKey) {
  auto msg = [](const std::string& text) {
    return test_support::error_of([&] { surrogate_specs_from_text(text, "s.json"); });
  };
  const std::string v = R"("variables": {"speed_rpm": 2})";
  EXPECT_NE(msg("{" + v + "}").find("missing required key"), std::string::npos);
  EXPECT_NE(msg(R"({"response": "q_a_mean_lpm", "variables": {}})").find("non-empty object"),
            std::string::npos);
  EXPECT_NE(msg(R"({"response": "q_a_mean_lpm", "variables": {"speed_rpm": 2.5}})")
                .find("s.json: variables.speed_rpm: expected the variable's maximum degree"),
            std::string::npos);
  EXPECT_NE(msg(R"({"response": "q_a_mean_lpm", "variables": {"speed_rpm": 13}})").find("0..12"),
            std::string::npos);
  EXPECT_NE(msg(R"({"response": "q_a_mean_lpm", "variables": {"speed_rpm": -1}})").find("0..12"),
            std::string::npos);
  EXPECT_NE(
      msg(R"({"response": "q_a_mean_lpm", )" + v + R"(, "weight": "relative"})").find("weight"),
      std::string::npos);
  EXPECT_NE(msg(R"({"response": "q_a_mean_lpm", )" + v + R"(, "weights": "log"})")
                .find("expected \"none\" or \"relative\""),
            std::string::npos);
  EXPECT_NE(
      msg(R"({"response": "q_a_mean_lpm", )" + v + R"(, "total_order": -1})").find("total order"),
      std::string::npos);
  EXPECT_NE(msg(R"({"response": "q_a_mean_lpm", )" + v +
                R"(, "total_order": {"variables": ["beta_deg"], "max_total": 2}})")
                .find("unknown variable 'beta_deg'"),
            std::string::npos);
  EXPECT_NE(msg(R"({"response": "speed_rpm", )" + v + "}").find("also the response"),
            std::string::npos);
  EXPECT_NE(msg(R"([{"response": "q_a_mean_lpm", )" + v + R"(}, {"response": "q_a_mean_lpm", )" +
                v + "}]")
                .find("s.json[1]: a second spec named 'q_a_mean_lpm'"),
            std::string::npos);
  EXPECT_NE(msg("[]").find("non-empty list"), std::string::npos);
  EXPECT_NE(msg("[3]").find("s.json[0]"), std::string::npos);
  EXPECT_NE(msg(R"({"response": "q_a_mean_lpm", "variables": {"speed_rpm": 2, "speed_rpm": 3}})")
                .find("duplicate key"),
            std::string::npos);
}

TEST(SurrogateSpec, TheBuiltInSpecsAreThoseOf8_17To8_19) {
  const auto specs = plant_surrogate_specs();
  ASSERT_EQ(specs.size(), 3u);
  EXPECT_EQ(specs[0].name, "m1_mean");
  EXPECT_EQ(specs[0].terms().size(), 64u);
  EXPECT_EQ(specs[1].name, "m1_amplitude");
  EXPECT_EQ(specs[1].terms().size(), 27u);
  EXPECT_EQ(specs[2].name, "q_a");
  EXPECT_EQ(specs[2].terms().size(), 24u);
  EXPECT_TRUE(specs[2].relative_weights);
  EXPECT_EQ(specs[2].nesting, (std::vector<std::string>{"speed_rpm", "beta_deg", "p_out_bar"}));
  for (const auto& s : specs) {
    EXPECT_EQ(s.variables[0].unit, "rpm");
    EXPECT_EQ(s.variables[1].unit, "bar");
    EXPECT_EQ(s.variables[2].unit, "deg");
  }
  EXPECT_TRUE(same_spec(specs[0], specs[0]));
  EXPECT_FALSE(same_spec(specs[0], specs[1]));
}

}  // namespace
}  // namespace vdvp::engine

// Readers of the valve parameter sets and the PI section: the shipped files (every value sourced),
// the rating conversions at the boundary, inline vs path sections, and bad input naming the file
// and key.
#include <gtest/gtest.h>

#include <functional>

#include "common/json.hpp"
#include "common/units.hpp"
#include "control/io/valve_io.hpp"
#include "tests/support.hpp"

namespace vdvp::control {
namespace {

using test_support::error_of;

std::string valves_dir() { return std::string(VDVP_SOURCE_DIR) + "/studies/control/valves"; }

TEST(ValveIo, ShippedDesignValvesAreTheTexts) {
  for (const auto& [file, f_hz] : std::vector<std::pair<std::string, double>>{
           {"design-20hz.json", 20}, {"design-60hz.json", 60}}) {
    const ValveSet v = load_valve(valves_dir() + "/" + file);
    EXPECT_EQ(v.params.amp_f_hz, 100.0) << file;
    EXPECT_EQ(v.params.amp_zeta, 0.7);
    EXPECT_EQ(v.params.spool_f_hz, f_hz);
    EXPECT_EQ(v.params.spool_zeta, 0.7);
    EXPECT_EQ(v.params.slew_rate, 0.0);
    EXPECT_EQ(v.params.deadband, 0.015);
    EXPECT_EQ(v.params.deadband_form, DeadbandForm::kJump);
    EXPECT_NEAR(units::m2_to_mm2(v.params.area), 12.15, 0.005);
    EXPECT_NEAR(units::m3_per_s_to_lpm(v.rated_flow), 25.0, 1e-12);
    EXPECT_NEAR(v.rated_dp, 5e5, 1e-9);
    EXPECT_EQ(v.params.switch_gain, 100.0);
    EXPECT_EQ(v.params.p_tank_gauge, 0.0);
  }
}

TEST(ValveIo, ShippedMoogSetIsAppendixC) {
  const ValveSet v = load_valve(valves_dir() + "/moog-d633.json");
  EXPECT_EQ(v.name, "moog-d633");
  EXPECT_EQ(v.params.deadband, 0.03);
  EXPECT_EQ(v.params.deadband_form, DeadbandForm::kShiftedOverlap);
  EXPECT_NEAR(units::m2_to_mm2(v.params.area), 1.84, 0.005);
  EXPECT_GT(v.params.slew_rate, 0.0);
  EXPECT_EQ(v.datasheet.at("frequency_response_hz"), 60.0);
  EXPECT_EQ(v.datasheet.at("full_stroke_current_mA"), 1000.0);
  EXPECT_EQ(v.datasheet.at("amplifier_flat_response_at_1A_hz"), 100.0);
}

// Every number or setting in a shipped file is {"value", "source"} with a non-empty source.
void expect_sourced(const nlohmann::json& j, const std::string& path) {
  if (j.is_object() && j.contains("value")) {
    ASSERT_TRUE(j.contains("source")) << path;
    EXPECT_FALSE(j.at("source").get<std::string>().empty()) << path;
    return;
  }
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string k = it.key();
      if (k == "name" || k == "description" || k == "source" || k == "note") continue;
      expect_sourced(*it, path + "." + k);
    }
    return;
  }
  ADD_FAILURE() << path << ": a bare value without a source";
}

TEST(ValveIo, EveryShippedValueCitesItsSource) {
  for (const char* f : {"design-20hz.json", "design-60hz.json", "moog-d633.json"}) {
    const auto j = read_json_file(valves_dir() + "/" + f, "valve");
    expect_sourced(j, f);
  }
}

const char* kMinimal = R"({
  "spool": {"natural_frequency_hz": 20, "damping_ratio": 0.7},
  "deadband": {"half_width_stroke": 0.015},
  "metering": {"flow_gain_lpm_per_bar": 5, "rated_pressure_drop_bar": 5}
})";

TEST(ValveIo, InlineSectionWithPlainNumbersAndTheLinearGainForm) {
  const ValveSet v = parse_valve(parse_json_text(kMinimal, "sys.json"), "sys.json: valve", ".");
  EXPECT_EQ(v.params.amp_f_hz, 0.0);                               // no amplifier: unity (L1717)
  EXPECT_NEAR(units::m3_per_s_to_lpm(v.rated_flow), 25.0, 1e-12);  // 5 (L/min)/bar at 5 bar
  EXPECT_NEAR(units::m2_to_mm2(v.params.area), 12.15, 0.005);
  EXPECT_EQ(v.params.deadband_form, DeadbandForm::kJump);
  EXPECT_EQ(v.rating_density, 850.0);
}

TEST(ValveIo, PathSectionIsReadRelativeToTheFileNamingIt) {
  const ValveSet v = parse_valve("valves/moog-d633.json", "sys.json: valve",
                                 std::string(VDVP_SOURCE_DIR) + "/studies/control");
  EXPECT_EQ(v.name, "moog-d633");
  const std::string m = error_of([] { parse_valve("nope.json", "sys.json: valve", "/tmp"); });
  EXPECT_NE(m.find("nope.json"), std::string::npos) << m;
}

// Parses kMinimal edited by `edit`, as file "v.json", and returns the error message.
std::string bad(const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = parse_json_text(kMinimal, "v.json");
  edit(j);
  return error_of([&] { parse_valve(j, "v.json", "."); });
}

TEST(ValveIo, BadInputNamesFileAndKey) {
  auto has = [](const std::string& m, const std::string& s) {
    return m.find(s) != std::string::npos;
  };
  std::string m = bad([](auto& j) { j["spool"]["natural_frequency"] = 20; });
  EXPECT_TRUE(has(m, "v.json: spool.natural_frequency") && has(m, "unknown key")) << m;
  m = bad([](auto& j) { j["spool"]["damping_ratio"] = -1; });
  EXPECT_TRUE(has(m, "v.json: spool.damping_ratio") && has(m, "range")) << m;
  m = bad([](auto& j) { j["deadband"]["form"] = "soft"; });
  EXPECT_TRUE(has(m, "v.json: deadband.form") && has(m, "shifted_overlap")) << m;
  m = bad([](auto& j) { j["metering"]["rated_flow_lpm"] = 25; });
  EXPECT_TRUE(has(m, "v.json: metering") && has(m, "exactly one")) << m;
  m = bad([](auto& j) { j["metering"].erase("rated_pressure_drop_bar"); });
  EXPECT_TRUE(has(m, "v.json: metering.rated_pressure_drop_bar") && has(m, "missing")) << m;
  m = bad([](auto& j) { j["deadband"]["half_width_stroke"] = {{"value", 0.01}}; });
  EXPECT_TRUE(has(m, "v.json: deadband.half_width_stroke.source") && has(m, "missing")) << m;
  m = bad([](auto& j) { j["deadband"]["half_width_stroke"] = {{"value", "x"}, {"source", "L1"}}; });
  EXPECT_TRUE(has(m, "v.json: deadband.half_width_stroke.value")) << m;
  m = bad([](auto& j) { j["amplifier"] = "fast"; });
  EXPECT_TRUE(has(m, "v.json: amplifier") && has(m, "unity")) << m;
  m = bad([](auto& j) { j.erase("spool"); });
  EXPECT_TRUE(has(m, "v.json: spool") && has(m, "missing")) << m;
  m = bad([](auto& j) { j["datasheet"] = {{"step_ms", "five"}}; });
  EXPECT_TRUE(has(m, "v.json: datasheet.step_ms")) << m;
}

TEST(ValveIo, BadFileNamesTheFileAndKey) {
  test_support::TempDir d;
  const std::string f = d.file("bad.json");
  nlohmann::json j = parse_json_text(kMinimal, "x");
  j["metering"]["rated_pressure_drop_bar"] = 0;
  test_support::write_text(f, j.dump());
  const std::string m = error_of([&] { load_valve(f); });
  EXPECT_NE(m.find(f + ": metering.rated_pressure_drop_bar"), std::string::npos) << m;
}

TEST(ValveIo, PiSectionDefaultsToTheTextAndReadsItsOptions) {
  const PiParams p =
      parse_pi_controller(parse_json_text(R"({"type": "pi"})", "s"), "s: controller");
  EXPECT_EQ(p.kp, 5.0);
  EXPECT_EQ(p.ki, 10.0);
  EXPECT_EQ(p.anti_windup, AntiWindup::kNone);
  const PiParams q = parse_pi_controller(
      parse_json_text(R"({"type": "pi", "kp": 3, "ki_per_s": 7, "anti_windup": "back_calculation",
                          "tracking_time_s": 0.05, "u_limit": 0.8})",
                      "s"),
      "s: controller");
  EXPECT_EQ(q.kp, 3.0);
  EXPECT_EQ(q.ki, 7.0);
  EXPECT_EQ(q.anti_windup, AntiWindup::kBackCalculation);
  EXPECT_EQ(q.tracking_time_s(), 0.05);
  EXPECT_EQ(q.u_limit, 0.8);
}

TEST(ValveIo, BadPiSectionNamesFileAndKey) {
  auto err = [](const char* text) {
    return error_of(
        [&] { parse_pi_controller(parse_json_text(text, "sys.json"), "sys.json: controller"); });
  };
  std::string m = err(R"({"type": "pi", "anti_windup": "clamp"})");
  EXPECT_NE(m.find("sys.json: controller.anti_windup"), std::string::npos) << m;
  EXPECT_NE(m.find("back_calculation"), std::string::npos) << m;
  m = err(R"({"type": "fblz"})");
  EXPECT_NE(m.find("sys.json: controller.type"), std::string::npos) << m;
  m = err(R"({"type": "pi", "ki": 10})");
  EXPECT_NE(m.find("sys.json: controller.ki"), std::string::npos) << m;
  EXPECT_NE(m.find("ki_per_s"), std::string::npos) << m;  // the suggestion
  m = err(R"({"type": "pi", "ki_per_s": 0})");
  EXPECT_NE(m.find("sys.json: controller.ki_per_s"), std::string::npos) << m;
}

}  // namespace
}  // namespace vdvp::control

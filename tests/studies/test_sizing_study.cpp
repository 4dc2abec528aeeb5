// The sizing study file: the shipped reference parses; bad input is InputError naming the file
// and the key (inverted bounds, a cycle without events, a catalogue with missing columns, ...).
#include <gtest/gtest.h>

#include <filesystem>

#include "common/error.hpp"
#include "common/json.hpp"
#include "studies/sizing_study.hpp"
#include "tests/support.hpp"

namespace vdvp::studies {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string src(const std::string& rel) { return (fs::path(VDVP_SOURCE_DIR) / rel).string(); }

json minimal() {
  return json::parse(R"({
    "name": "t", "system": ")" +
                     src("studies/control/pi-20hz.json") + R"(",
    "cycle": ")" + src("studies/cycles/transmission.csv") +
                     R"(",
    "windows": [{"from_s": 16.8, "to_s": 19.0}],
    "decision": {"rated_flow_lpm_at_5bar": {"min": 2, "max": 20},
                 "bandwidth_hz": {"min": 20, "max": 60}},
    "constraints": {"events": [13]}
  })");
}

std::string message_of(const json& j, const std::string& path = "study.json") {
  try {
    parse_sizing_study(j, path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SizingStudy, ShippedReferenceParses) {
  const SizingStudy s = load_sizing_study(src("studies/sizing/reference.json"));
  EXPECT_EQ(s.name, "reference");
  EXPECT_EQ(s.objective, SizingObjective::kLexicographic);
  EXPECT_LT(s.rated_flow_lpm.lo, s.rated_flow_lpm.hi);
  EXPECT_FALSE(s.windows.empty());
  EXPECT_FALSE(s.constraints.events.empty());
  // The PI retuned per candidate, the loop margins constrained.
  ASSERT_TRUE(s.pi_tuning);
  EXPECT_DOUBLE_EQ(s.pi_tuning->target_ms, 20.0);
  EXPECT_FALSE(s.kp);
  EXPECT_EQ(s.constraints.gain_margin_db_min.value_or(0), 6.0);
  EXPECT_EQ(s.constraints.phase_margin_deg_min.value_or(0), 45.0);
}

TEST(SizingStudy, PiTuningExcludesGainDecisions) {
  json j = minimal();
  j["pi_tuning"] = {{"target_ms", 20}};
  j["decision"]["kp"] = {{"min", 1}, {"max", 2}};
  const std::string m = message_of(j);
  EXPECT_NE(m.find("pi_tuning"), std::string::npos) << m;
  j["decision"].erase("kp");
  j["pi_tuning"]["target_ms"] = -1;
  EXPECT_NE(message_of(j).find("target_ms"), std::string::npos);
}

TEST(SizingStudy, Defaults) {
  const SizingStudy s = parse_sizing_study(minimal(), "study.json");
  EXPECT_EQ(s.optimiser.seed, 1u);
  EXPECT_EQ(s.optimiser.global, "bisection");
  EXPECT_EQ(s.optimiser.polish, "LN_COBYLA");
  EXPECT_FALSE(s.slew_limit);
  EXPECT_FALSE(s.kp);
  EXPECT_TRUE(s.scenarios.is_null());
  EXPECT_EQ(s.base_duty["plant"], "simplified");
}

TEST(SizingStudy, InvertedBoundsNameTheKey) {
  json j = minimal();
  j["decision"]["bandwidth_hz"] = {{"min", 60}, {"max", 20}};
  const std::string m = message_of(j);
  EXPECT_NE(m.find("study.json"), std::string::npos) << m;
  EXPECT_NE(m.find("decision.bandwidth_hz"), std::string::npos) << m;
  EXPECT_NE(m.find("inverted"), std::string::npos) << m;
}

TEST(SizingStudy, EmptyOrMissingBounds) {
  json j = minimal();
  j["decision"]["rated_flow_lpm_at_5bar"] = json::object();
  EXPECT_NE(message_of(j).find("rated_flow_lpm_at_5bar"), std::string::npos) << message_of(j);
  j = minimal();
  j["decision"].erase("bandwidth_hz");
  EXPECT_NE(message_of(j).find("bandwidth_hz"), std::string::npos) << message_of(j);
  j = minimal();
  j["decision"]["rated_flow_lpm_at_5bar"] = {{"min", -1}, {"max", 20}};
  EXPECT_NE(message_of(j).find("rated_flow_lpm_at_5bar"), std::string::npos) << message_of(j);
}

TEST(SizingStudy, UnknownKeysAndBadValues) {
  json j = minimal();
  j["decision"]["bandwith_hz"] = {{"min", 1}, {"max", 2}};
  EXPECT_NE(message_of(j).find("bandwith_hz"), std::string::npos);
  j = minimal();
  j["windows"] = json::array({{{"from_s", 50}, {"to_s", 70}}});
  EXPECT_NE(message_of(j).find("windows[0]"), std::string::npos) << message_of(j);
  j = minimal();
  j["pi_tuning"] = {{"target_ms", 20}, {"events", {0}}};  // a speed transient, no reference step
  EXPECT_NE(message_of(j).find("pi_tuning.events"), std::string::npos) << message_of(j);
  j = minimal();
  j["ripple"] = "smooth";
  EXPECT_NE(message_of(j).find("ripple"), std::string::npos) << message_of(j);
  j = minimal();
  j["ripple"] = "harmonic";
  EXPECT_EQ(parse_sizing_study(j, "study.json").ripple, "harmonic");
  j = minimal();
  j["constraints"]["events"] = {99};
  EXPECT_NE(message_of(j).find("constraints.events"), std::string::npos) << message_of(j);
  j = minimal();
  j["optimiser"] = {{"polish", "GN_DIRECT"}};
  EXPECT_NE(message_of(j).find("optimiser.polish"), std::string::npos) << message_of(j);
  j = minimal();
  j["objective"] = {{"type", "cheapest"}};
  EXPECT_NE(message_of(j).find("objective.type"), std::string::npos) << message_of(j);
}

TEST(SizingStudy, CycleWithoutEvents) {
  const test_support::TempDir dir;
  fs::copy_file(src("studies/cycles/transmission.csv"), dir.file("c.csv"));
  json side = read_json_file(src("studies/cycles/transmission.json"), "sidecar");
  side["events"] = json::array();
  test_support::write_text(dir.file("c.json"), side.dump());
  json j = minimal();
  j["cycle"] = dir.file("c.csv");
  const std::string m = message_of(j, dir.file("study.json"));
  EXPECT_NE(m.find("cycle"), std::string::npos) << m;
  EXPECT_NE(m.find("no events"), std::string::npos) << m;
}

TEST(SizingStudy, CatalogueWithMissingColumns) {
  const test_support::TempDir dir;
  test_support::write_text(dir.file("cat.csv"),
                           "name,rated_flow_lpm_at_5bar,bandwidth_hz,provenance\nv,25,20,x\n");
  json j = minimal();
  j["objective"] = {{"type", "catalogue"}, {"file", "cat.csv"}};
  const std::string m = message_of(j, dir.file("study.json"));
  EXPECT_NE(m.find("cat.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("slew_limit_strokes_per_s"), std::string::npos) << m;
}

TEST(SizingStudy, ShippedCatalogueReads) {
  const std::vector<CatalogueValve> c = read_valve_catalogue(src("studies/sizing/catalogue.csv"));
  ASSERT_GE(c.size(), 3u);
  for (const CatalogueValve& v : c) {
    EXPECT_FALSE(v.provenance.empty()) << v.name;
    EXPECT_GT(v.rated_flow_lpm_at_5bar, 0) << v.name;
  }
}

}  // namespace
}  // namespace vdvp::studies

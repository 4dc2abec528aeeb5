// Validity warnings of a result (issue 11 item 2): each code on a constructed case that triggers
// it (short runs), none on the Table 2 point, and their place in the summary JSON and text.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "common/error.hpp"
#include "engine/io/case_io.hpp"
#include "engine/simulate.hpp"
#include "studies/sim_output.hpp"

namespace vdvp::studies {
namespace {

nlohmann::json reference_pump() {
  std::ifstream in(std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json");
  return nlohmann::json::parse(in);
}

// A case of the reference pump; `revs` > 0 caps the run at that many revolutions (fast, and
// not steady unless it settles at once).
nlohmann::json make_case(double rpm, double p_bar, double fraction, int revs = 2) {
  nlohmann::json c = {{"pump", reference_pump()},
                      {"operating_point",
                       {{"speed_rpm", rpm},
                        {"p_out_bar", p_bar},
                        {"displacement_fraction", fraction},
                        {"temperature_C", 50},
                        {"air_fraction", 0.03}}}};
  if (revs > 0)
    c["model"]["run"] = {
        {"min_revolutions", 1}, {"max_revolutions", revs}, {"average_revolutions", 1}};
  return c;
}

struct SimRun {
  engine::Case c;
  engine::SimulationResult r;
  std::vector<ValidityWarning> w;
};

SimRun run(const nlohmann::json& j) {
  SimRun x;
  x.c = engine::parse_case(j, "test case", "");
  x.r = engine::simulate(x.c);
  x.w = validity_warnings(x.c, x.r);
  return x;
}

const ValidityWarning* find(const std::vector<ValidityWarning>& w, const std::string& code) {
  for (const auto& x : w)
    if (x.code == code) return &x;
  return nullptr;
}

TEST(ValidityWarnings, NoneAtTheTable2Point) {
  nlohmann::json j = make_case(1500, 5.2, 1.0, 0);  // a full run to steady state
  const SimRun x = run(j);
  ASSERT_TRUE(x.r.steady);
  EXPECT_TRUE(x.w.empty()) << x.w.front().code << ": " << x.w.front().message;
  EXPECT_EQ(summary_json(x.c, x.r).at("warnings"), nlohmann::json::array());
  EXPECT_NE(summary_text(x.c, x.r).find("warnings          none"), std::string::npos);
}

TEST(ValidityWarnings, StarvedSuctionIsFloorMakeupAndCavitation) {
  // A 15 mm^2 suction filter cannot feed 75 L/min: the 0.3 bar floor creates most of the flow.
  nlohmann::json j = make_case(3000, 10, 1.0);
  j["pump"]["lines"]["A_filter_mm2"] = 15;
  const SimRun x = run(j);
  EXPECT_GT(x.r.q_floor_mean, 0.3 * x.r.q_a.mean);  // the engine integrates the make-up
  const ValidityWarning* f = find(x.w, "floor_makeup");
  ASSERT_NE(f, nullptr);
  EXPECT_NE(f->message.find("L/min of fluid"), std::string::npos) << f->message;
  const ValidityWarning* cav = find(x.w, "cavitation");
  ASSERT_NE(cav, nullptr);
  EXPECT_GT(x.r.dc_floor_share, kCavitationShare);
  EXPECT_NE(cav->message.find("% of the revolution"), std::string::npos) << cav->message;
  // In the JSON summary, as {"code", "message"} objects.
  const nlohmann::json s = summary_json(x.c, x.r);
  bool listed = false;
  for (const auto& w : s.at("warnings")) {
    EXPECT_TRUE(w.at("message").is_string());
    listed = listed || w.at("code") == "floor_makeup";
  }
  EXPECT_TRUE(listed);
  EXPECT_NE(summary_text(x.c, x.r).find("WARNING floor_makeup: "), std::string::npos);
}

TEST(ValidityWarnings, RunThatNeverSettledIsNotSteady) {
  const SimRun x = run(make_case(1500, 5.2, 1.0, 1));  // one revolution: no steady-state test
  ASSERT_FALSE(x.r.steady);
  const ValidityWarning* w = find(x.w, "not_steady");
  ASSERT_NE(w, nullptr);
  EXPECT_NE(w->message.find("after 1 revolutions"), std::string::npos) << w->message;
}

TEST(ValidityWarnings, DeliveryPeakFarAboveTheOutlet) {
  // At 5500 rpm into an open outlet (0 bar) the chambers still compress to ~20 bar before the
  // delivery groove opens: the peak is many times the (1 bar floor of the) outlet pressure.
  const SimRun x = run(make_case(5500, 0.0, 1.0));
  const ValidityWarning* w = find(x.w, "peak_pressure");
  ASSERT_NE(w, nullptr);
  EXPECT_GT(x.r.p_peak - engine::kAtmosphere, kPeakPressureFactor * 1e5);
  EXPECT_NE(w->message.find("x the outlet pressure"), std::string::npos) << w->message;
}

TEST(ValidityWarnings, EfficiencyOutsideZeroOne) {
  // Zero displacement: no theoretical flow, so eta_V is 0 by definition (5.2).
  const SimRun x = run(make_case(1500, 5.2, 0.0));
  const ValidityWarning* w = find(x.w, "efficiency_range");
  ASSERT_NE(w, nullptr);
  EXPECT_NE(w->message.find("eta_v = 0"), std::string::npos) << w->message;
  EXPECT_NE(w->message.find("outside (0, 1]"), std::string::npos) << w->message;
}

TEST(ValidityWarnings, MechanicalEfficiencyAboveOneComesFromAirNotFromEnergy) {
  // 600 rpm, 18 bar, 20 %: with 3 % air eta_M = eta_T / eta_V exceeds 1 while eta_T stays below
  // 1 (shaft power covers the hydraulic power); without air eta_M is below 1 again.
  nlohmann::json j = make_case(600, 18, 0.2, 0);
  const SimRun air = run(j);
  EXPECT_GT(air.r.eta_m, 1.0);
  EXPECT_LE(air.r.eta_t, 1.0);
  const ValidityWarning* w = find(air.w, "efficiency_range");
  ASSERT_NE(w, nullptr);
  EXPECT_NE(w->message.find("no energy is created"), std::string::npos) << w->message;
  j["operating_point"]["air_fraction"] = 0.0;
  const SimRun pure = run(j);
  EXPECT_LE(pure.r.eta_m, 1.0);
  EXPECT_LE(pure.r.eta_t, 1.0);
  EXPECT_EQ(find(pure.w, "efficiency_range"), nullptr);
}

TEST(ValidityWarnings, OperatingPointOutsideThePumpsStatedRange) {
  nlohmann::json j = make_case(1500, 5.2, 1.0);
  j["pump"]["operating_range"] = {{"speed_rpm", {600, 1000}}, {"p_out_bar", {0, 20}}};
  const SimRun x = run(j);
  const ValidityWarning* w = find(x.w, "operating_range");
  ASSERT_NE(w, nullptr);
  EXPECT_NE(w->message.find("speed_rpm = 1500"), std::string::npos) << w->message;
  EXPECT_NE(w->message.find("[600, 1000]"), std::string::npos) << w->message;
  int n = 0;
  for (const auto& v : x.w) n += v.code == "operating_range";
  EXPECT_EQ(n, 1);  // p_out_bar 5.2 is inside [0, 20]
  // The shipped reference pump states the text's range (600-5500 rpm, up to 20 bar).
  const engine::Case ref = engine::parse_case(make_case(6000, 5.2, 1.0), "ref", "");
  ASSERT_FALSE(ref.pump->operating_range.limits.empty());
  EXPECT_EQ(ref.pump->operating_range.limits.front().first, "speed_rpm");
  EXPECT_EQ(ref.pump->operating_range.limits.front().second[1], 5500);
}

TEST(ValidityWarnings, OperatingRangeKeysAreChecked) {
  nlohmann::json j = make_case(1500, 5.2, 1.0);
  j["pump"]["operating_range"] = {{"speed_rpm", {1000, 600}}};
  EXPECT_THROW(engine::parse_case(j, "c", ""), InputError);
  j["pump"]["operating_range"] = {{"speed", {600, 1000}}};
  try {
    engine::parse_case(j, "c", "");
    ADD_FAILURE() << "an unknown range key was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("speed"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vdvp::studies

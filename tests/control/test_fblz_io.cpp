// The controller section {"type": "fblz", ...}: defaults, every option in its engineering unit,
// and bad input naming the file and the key.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "common/json.hpp"
#include "control/io/fblz_io.hpp"
#include "tests/support.hpp"

namespace vdvp::control {
namespace {

using test_support::error_of;
constexpr double kPi = std::numbers::pi;
const std::string kWhere = "studies/control/fblz-20hz.json: controller";

FblzParams parse(const std::string& text, const FblzParams& defaults = {}) {
  return parse_fblz(parse_json_text(text, "studies/control/fblz-20hz.json"), kWhere, defaults);
}

TEST(FblzIo, AnEmptySectionKeepsTheDefaultsAsPrinted) {
  FblzParams d;
  d.valve.area = 1.84e-6;  // set by the system reader from the valve section
  d.displacement_m3_per_rev = 23.4e-6;
  const FblzParams p = parse(R"({"type": "fblz"})", d);
  EXPECT_EQ(p.flow_pole_hz, 40);
  EXPECT_EQ(p.flow_feedforward, -0.01);
  EXPECT_EQ(p.displacement_pole_hz, 160);
  EXPECT_EQ(p.displacement_feedforward, -0.001);
  EXPECT_FALSE(p.keep_chamber_term);
  EXPECT_FALSE(p.m1_mean_only);
  EXPECT_FALSE(p.feedforward_derived);
  EXPECT_DOUBLE_EQ(p.beta_filter(), 800);
  EXPECT_DOUBLE_EQ(p.flow_filter(), 200);
  EXPECT_DOUBLE_EQ(p.valve.dp_min, 0.1e5);
  EXPECT_DOUBLE_EQ(p.valve.area, 1.84e-6);
  EXPECT_DOUBLE_EQ(p.displacement_m3_per_rev, 23.4e-6);
  EXPECT_DOUBLE_EQ(p.beta_max, 5.6 * kPi / 180);
  EXPECT_EQ(p.clamp_lo, 0.1);
  EXPECT_EQ(p.clamp_hi, 1.0);
}

TEST(FblzIo, EveryOptionIsReadInItsUnit) {
  const FblzParams p = parse(R"({"type": "fblz", "flow_pole_hz": 60, "flow_feedforward": "exact",
    "displacement_pole_hz": 10, "displacement_feedforward": "exact", "chamber_term": "kept",
    "m1_star": "mean", "beta_filter_hz": 50, "flow_filter_hz": 300, "dp_min_bar": 0.25,
    "feedforward": "derived", "ff_filter_hz": 40, "fb_kp_per_bar": 0.04, "fb_ki_per_bar_s": 0.2,
    "fb_filter_hz": 3, "beta_max_deg": 6, "beta_d_min_fraction": 0.2, "beta_d_max_fraction": 0.9,
    "displacement_cc_per_rev": 25, "initial_beta_fraction": 0.5})");
  EXPECT_EQ(p.flow_pole_hz, 60);
  EXPECT_EQ(p.flow_feedforward, 1.0);
  EXPECT_EQ(p.displacement_pole_hz, 10);
  EXPECT_EQ(p.displacement_feedforward, 1.0);
  EXPECT_TRUE(p.keep_chamber_term);
  EXPECT_TRUE(p.m1_mean_only);
  EXPECT_DOUBLE_EQ(p.beta_filter(), 50);
  EXPECT_DOUBLE_EQ(p.flow_filter(), 300);
  EXPECT_DOUBLE_EQ(p.valve.dp_min, 0.25e5);
  EXPECT_TRUE(p.feedforward_derived);
  EXPECT_EQ(p.ff_filter_hz, 40);
  EXPECT_EQ(p.fb_kp_per_bar, 0.04);
  EXPECT_EQ(p.fb_ki_per_bar_s, 0.2);
  EXPECT_EQ(p.fb_filter_hz, 3);
  EXPECT_DOUBLE_EQ(p.beta_max, 6 * kPi / 180);
  EXPECT_EQ(p.clamp_lo, 0.2);
  EXPECT_EQ(p.clamp_hi, 0.9);
  EXPECT_DOUBLE_EQ(p.displacement_m3_per_rev, 25e-6);
  EXPECT_EQ(p.initial_fraction, 0.5);
  // Without an explicit filter bandwidth it follows the loop: 5x.
  EXPECT_DOUBLE_EQ(parse(R"({"type": "fblz", "displacement_pole_hz": 10})").beta_filter(), 50);
}

TEST(FblzIo, BadInputNamesTheFileAndTheKey) {
  auto msg = error_of([] { parse(R"({"type": "fblz", "flow_pole": 40})"); });
  EXPECT_NE(msg.find("studies/control/fblz-20hz.json: controller"), std::string::npos) << msg;
  EXPECT_NE(msg.find("flow_pole"), std::string::npos) << msg;
  EXPECT_NE(msg.find("flow_pole_hz"), std::string::npos) << msg << " (suggestion)";

  msg = error_of([] { parse(R"({"type": "fblz", "flow_feedforward": "sometimes"})"); });
  EXPECT_NE(msg.find("studies/control/fblz-20hz.json: controller.flow_feedforward"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("\"printed\" or \"exact\""), std::string::npos) << msg;

  msg = error_of([] { parse(R"({"type": "fblz", "displacement_pole_hz": -5})"); });
  EXPECT_NE(msg.find("controller.displacement_pole_hz"), std::string::npos) << msg;
  EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;

  msg = error_of([] { parse(R"({"type": "fblz", "dp_min_bar": "0.1"})"); });
  EXPECT_NE(msg.find("controller.dp_min_bar"), std::string::npos) << msg;

  msg = error_of([] { parse(R"({"type": "pi"})"); });
  EXPECT_NE(msg.find("controller.type"), std::string::npos) << msg;

  msg = error_of([] { parse(R"({"flow_pole_hz": 40})"); });
  EXPECT_NE(msg.find("controller.type"), std::string::npos) << msg;

  msg = error_of(
      [] { parse(R"({"type": "fblz", "beta_d_min_fraction": 0.8, "beta_d_max_fraction": 0.5})"); });
  EXPECT_NE(msg.find("controller.beta_d_min_fraction"), std::string::npos) << msg;

  msg = error_of([] { parse(R"({"type": "fblz", "m1_star": "average"})"); });
  EXPECT_NE(msg.find("controller.m1_star"), std::string::npos) << msg;
  EXPECT_NE(msg.find("\"full\" or \"mean\""), std::string::npos) << msg;
}

TEST(FblzIo, AnInvalidModelFromTheOtherSectionsIsNamed) {
  FblzParams d;
  d.adjustment.tau_rc = 0;
  const auto msg = error_of([&] { parse(R"({"type": "fblz"})", d); });
  EXPECT_NE(msg.find("tau_RC"), std::string::npos) << msg;
  EXPECT_NE(msg.find(kWhere), std::string::npos) << msg;
}

}  // namespace
}  // namespace vdvp::control

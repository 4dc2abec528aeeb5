// Reader of a control system file: the pump as a file or as a file with its adjustment section
// patched (the calibrated control chamber, studies/control/README.md "Control-chamber
// calibration"), and the shipped system files all carrying that calibration.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/error.hpp"
#include "common/json.hpp"
#include "control/io/system_io.hpp"
#include "tests/support.hpp"

namespace vdvp::control {
namespace {

using test_support::error_of;

std::string src(const std::string& rel) { return std::string(VDVP_SOURCE_DIR) + "/" + rel; }

nlohmann::json pi_system(const nlohmann::json& pump) {
  return {{"pump", pump},
          {"valve", src("studies/control/valves/design-20hz.json")},
          {"controller", {{"type", "pi"}, {"kp", 5}, {"ki_per_s", 10}}}};
}

TEST(SystemIo, PumpAsAFileIsTheFile) {
  const DutySystem s =
      parse_duty_system(pi_system(src("studies/pumps/reference.json")), "sys.json", "");
  EXPECT_DOUBLE_EQ(s.pump->adjustment.tau_rc, -1e-4);
  EXPECT_DOUBLE_EQ(s.pump->adjustment.V_D0, 15e-6);
  EXPECT_DOUBLE_EQ(s.pump->adjustment.dVD_dbeta, -1e-4);
}

TEST(SystemIo, AdjustmentOverridePatchesOnlyWhatItNames) {
  const nlohmann::json pump = {
      {"file", src("studies/pumps/reference.json")},
      {"adjustment",
       {{"tau_rc_m3", -4e-4},
        {"control_chamber", {{"V0_cc", 60}, {"dV_dbeta_cc_per_rad", -400}}}}}};
  const DutySystem s = parse_duty_system(pi_system(pump), "sys.json", "");
  EXPECT_DOUBLE_EQ(s.pump->adjustment.tau_rc, -4e-4);
  EXPECT_NEAR(s.pump->adjustment.V_D0, 60e-6, 1e-18);
  EXPECT_NEAR(s.pump->adjustment.dVD_dbeta, -400e-6, 1e-18);
  // untouched: the damping, the spring chamber
  const DutySystem plain =
      parse_duty_system(pi_system(src("studies/pumps/reference.json")), "sys.json", "");
  EXPECT_EQ(s.pump->adjustment.C_S, plain.pump->adjustment.C_S);
  EXPECT_EQ(s.pump->adjustment.tau_sc, plain.pump->adjustment.tau_sc);
  EXPECT_EQ(s.pump->adjustment.V_SC0, plain.pump->adjustment.V_SC0);
  EXPECT_NE(s.pump->fingerprint, plain.pump->fingerprint);
}

TEST(SystemIo, BadOverridesAreInputErrors) {
  const std::string file = src("studies/pumps/reference.json");
  // an unknown key inside the patched section is refused by the pump reader
  EXPECT_NE(error_of([&] {
              parse_duty_system(pi_system({{"file", file}, {"adjustment", {{"tau_rc", -4e-4}}}}),
                                "sys.json", "");
            }).find("tau_rc"),
            std::string::npos);
  // a chamber that empties over the stroke: -400 cc/rad * 5.6 deg = -39 cc against 15 cc
  EXPECT_NE(
      error_of([&] {
        parse_duty_system(
            pi_system({{"file", file},
                       {"adjustment", {{"control_chamber", {{"dV_dbeta_cc_per_rad", -400}}}}}}),
            "sys.json", "");
      }).find("must stay > 0"),
      std::string::npos);
  EXPECT_NE(error_of([&] {
              parse_duty_system(pi_system({{"file", file}, {"adjustment", 3}}), "sys.json", "");
            }).find("adjustment"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              parse_duty_system(pi_system({{"file", file}, {"tau_rc_m3", -4e-4}}), "sys.json", "");
            }).find("tau_rc_m3"),
            std::string::npos);
}

// Every shipped system file runs the calibrated control chamber: tau_RC = dV_D/dbeta (virtual
// work), the value of studies/control/README.md, and V_D at least 5 cc over the stroke.
TEST(SystemIo, ShippedSystemsCarryTheCalibratedChamber) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(src("studies/control"))) {
    if (e.path().extension() != ".json") continue;
    const nlohmann::json j = read_json_file(e.path().string(), "control system");
    if (!j.contains("controller")) continue;  // the surrogate coefficients
    ++n;
    ASSERT_TRUE(j.at("pump").is_object()) << e.path() << ": the pump without the calibration";
    const auto& adj = j.at("pump").at("adjustment");
    EXPECT_EQ(adj.at("tau_rc_m3").get<double>(), -1.0e-4) << e.path();
    EXPECT_EQ(adj.at("control_chamber").at("V0_cc").get<double>(), 15.0) << e.path();
    const engine::Pump p = *load_duty_system(e.path().string()).pump;
    EXPECT_DOUBLE_EQ(p.adjustment.dVD_dbeta, p.adjustment.tau_rc) << e.path();
    const double v_min = p.adjustment.V_D0 + p.adjustment.dVD_dbeta * p.geometry.beta_max;
    EXPECT_GT(v_min, 5e-6) << e.path();
  }
  EXPECT_GE(n, 3);
}

// "limits": the sustained-oscillation limit the runner checks, in bar; the default without it.
TEST(SystemIo, OscillationLimitFromTheLimitsSection) {
  const std::string pump = src("studies/pumps/reference.json");
  EXPECT_DOUBLE_EQ(parse_duty_system(pi_system(pump), "sys.json", "").oscillation_limit_Pa,
                   kDefaultOscillationLimitPa);
  nlohmann::json j = pi_system(pump);
  j["limits"] = {{"oscillation_rms_bar", 0.8}, {"note", "why"}};
  EXPECT_DOUBLE_EQ(parse_duty_system(j, "sys.json", "").oscillation_limit_Pa, 0.8e5);
  j["limits"] = {{"oscillation_rms_bar", -1}};
  std::string msg = error_of([&] { parse_duty_system(j, "sys.json", ""); });
  EXPECT_NE(msg.find("sys.json: limits.oscillation_rms_bar"), std::string::npos) << msg;
  j["limits"] = {{"oscillation_bar", 1}};
  msg = error_of([&] { parse_duty_system(j, "sys.json", ""); });
  EXPECT_NE(msg.find("oscillation_bar"), std::string::npos) << msg;
}

}  // namespace
}  // namespace vdvp::control

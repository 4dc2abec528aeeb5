// Reading a pump: values that could only fail in the solver, geometry that cannot work, and the
// files a pump names (engine/io/pump_io.hpp).
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "common/error.hpp"
#include "engine/io/pump_io.hpp"

namespace vdvp::engine {
namespace {

nlohmann::json reference() {
  std::ifstream in(std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json");
  return nlohmann::json::parse(in);
}

std::string error_of(const std::function<void(nlohmann::json&)>& mutate) {
  nlohmann::json j = reference();
  mutate(j);
  try {
    parse_pump(j, "p.json", VDVP_SOURCE_DIR);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PumpIo, ReferenceIsAccepted) {
  EXPECT_EQ(error_of([](nlohmann::json&) {}), "");
}

TEST(PumpIo, SolverOnlyFailuresAreRefusedNamingKeyAndRange) {
  EXPECT_EQ(error_of([](nlohmann::json& j) { j["adjustment"]["tau_rc_m3"] = 0; })
                .rfind("p.json: adjustment.tau_rc_m3: value 0 is out of range: expected 1e-08 <= "
                       "|value| <= 0.01",
                       0),
            0u);
  // Either sign is a control chamber; only the magnitude is bounded.
  EXPECT_EQ(error_of([](nlohmann::json& j) { j["adjustment"]["tau_rc_m3"] = 2e-4; }), "");
  const std::string g =
      error_of([](nlohmann::json& j) { j["ports"]["relief_grooves"][0]["area_mm2"] = 1e300; });
  EXPECT_EQ(g.rfind("p.json: ports.relief_grooves[0].area_mm2: value 1e+300 is out of range: "
                    "expected 0.0001 <= value <= 1000",
                    0),
            0u)
      << g;
  EXPECT_NE(error_of([](nlohmann::json& j) {
              j["ports"]["suction"]["max_area_mm2"] = 1e9;
            }).find("ports.suction.max_area_mm2: value 1e+09 is out of range"),
            std::string::npos);
  EXPECT_NE(error_of([](nlohmann::json& j) {
              j["lines"]["A_filter_mm2"] = 5e5;
            }).find("lines.A_filter_mm2: value 500000 is out of range"),
            std::string::npos);
  EXPECT_NE(error_of([](nlohmann::json& j) {
              j["adjustment"]["tau_sc_m3"] = 0.5;
            }).find("adjustment.tau_sc_m3: value 0.5 is out of range"),
            std::string::npos);
}

TEST(PumpIo, ChambersBridgingThePortsAreRefused) {
  const std::string e = error_of([](nlohmann::json& j) {
    j["geometry"]["dc_spans_deg"] = {180, 180};
  });
  EXPECT_EQ(e.rfind("p.json: geometry.dc_spans_deg: dc_spans_deg[0] = 180 deg", 0), 0u) << e;
  EXPECT_NE(e.find("50 deg land from ports.delivery.end_deg (245) to ports.suction.start_deg"),
            std::string::npos)
      << e;
  // A vane half-angle that shuts the chambers enough clears the land again.
  EXPECT_EQ(error_of([](nlohmann::json& j) {
              j["geometry"]["dc_spans_deg"] = {60, 60, 60, 60, 60, 60};
              j["ports"]["vane_half_angle_deg"] = 5.1;
            }),
            "");
}

}  // namespace
}  // namespace vdvp::engine

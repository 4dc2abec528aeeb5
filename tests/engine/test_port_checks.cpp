// Port plate against the pump's chambers (engine/io/port_checks.hpp).
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "engine/io/port_checks.hpp"
#include "engine/io/pump_io.hpp"

namespace vdvp::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// The plate of tests/engine/test_port_plate.cpp.
// Suction 110..250 deg, delivery 290..430 deg (wraps through 0). Face area per rad of overlap:
// 27 mm * 4 mm = 108 mm^2/rad (suction), 27 mm * 3 mm = 81 mm^2/rad (delivery).
PortPlate plate(bool with_grooves = true) {
  PortPlate p;
  p.suction = {110 * kDeg, 250 * kDeg, 4e-3, 27e-3, 80e-6};
  p.delivery = {290 * kDeg, 430 * kDeg, 3e-3, 27e-3, 50e-6};
  p.vane_half_angle_rad = 1.0 * kDeg;
  if (with_grooves) {
    // A delivery groove ahead of the delivery kidney start, tip at 275 deg at beta_ref.
    p.grooves.push_back({true, 275 * kDeg, 25 * kDeg, 6.073e-6, 2 * kDeg});
    // A suction groove behind the suction kidney end, tip at 262 deg.
    p.grooves.push_back({false, 262 * kDeg, 20 * kDeg, 4e-6, 3 * kDeg});
  }
  return p;
}

// Lands narrower than a chamber's open arc connect delivery to suction through the chamber.
TEST(PortChecks, BridgingChambersAreNamed) {
  // Both lands of plate() are 40 deg; a chamber of span s is open over s - 2 deg.
  EXPECT_EQ(bridging_error(plate(), {10 * kDeg, 20 * kDeg, 20.9 * kDeg}), "");
  const std::string e = bridging_error(plate(), {10 * kDeg, 21.5 * kDeg, 20 * kDeg});
  EXPECT_NE(e.find("dc_spans_deg[1] = 43 deg"), std::string::npos) << e;
  EXPECT_NE(e.find("open over 41 deg"), std::string::npos) << e;
  EXPECT_NE(e.find("wider than the 40 deg land from ports."), std::string::npos)
      << e;  // both are 40
  // The narrower land decides: suction opened 5 deg earlier leaves 35 deg after delivery.
  PortPlate p = plate();
  p.suction.start_rad = 105 * kDeg;
  const std::string n = bridging_error(p, {19.0 * kDeg, 19.0 * kDeg});
  EXPECT_NE(
      n.find("35 deg land from ports.delivery.end_deg (430) to ports.suction.start_deg (105)"),
      std::string::npos)
      << n;
  // The shipped reference plate: its 50 deg land clears the widest 49.14 deg open arc.
  const nlohmann::json ref = nlohmann::json::parse(
      std::ifstream(std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json"));
  std::vector<double> alpha;
  for (double span : ref["geometry"]["dc_spans_deg"]) alpha.push_back(0.5 * span * kDeg);
  EXPECT_EQ(bridging_error(parse_port_plate(ref["ports"], "reference"), alpha), "");
}

}  // namespace
}  // namespace vdvp::engine

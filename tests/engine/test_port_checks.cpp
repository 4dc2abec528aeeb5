// Port plate against the pump's chambers (engine/io/port_checks.hpp).
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "engine/io/port_checks.hpp"
#include "engine/io/pump_io.hpp"
#include "sample_port_plate.hpp"

namespace vdvp::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

using test_support::sample_plate;

// Lands narrower than a chamber's open arc connect delivery to suction through the chamber.
TEST(PortChecks, BridgingChambersAreNamed) {
  // Both lands of sample_plate() are 40 deg; a chamber of span s is open over s - 2 deg.
  EXPECT_EQ(bridging_error(sample_plate(), {10 * kDeg, 20 * kDeg, 20.9 * kDeg}), "");
  const std::string e = bridging_error(sample_plate(), {10 * kDeg, 21.5 * kDeg, 20 * kDeg});
  EXPECT_NE(e.find("dc_spans_deg[1] = 43 deg"), std::string::npos) << e;
  EXPECT_NE(e.find("open over 41 deg"), std::string::npos) << e;
  EXPECT_NE(e.find("wider than the 40 deg land from ports."), std::string::npos)
      << e;  // both are 40
  // The narrower land decides: suction opened 5 deg earlier leaves 35 deg after delivery.
  PortPlate p = sample_plate();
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

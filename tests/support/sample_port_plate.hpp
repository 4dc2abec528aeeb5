#pragma once
// The port plate the port-plate geometry tests and the port checks against a pump's chambers
// both start from (tests/engine/test_port_plate.cpp, test_port_checks.cpp).
#include <numbers>

#include "engine/port_plate.hpp"

namespace vdvp::test_support {

// Suction 110..250 deg, delivery 290..430 deg (wraps through 0). Face area per rad of overlap:
// 27 mm * 4 mm = 108 mm^2/rad (suction), 27 mm * 3 mm = 81 mm^2/rad (delivery). Both lands are
// 40 deg.
inline engine::PortPlate sample_plate(bool with_grooves = true) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  engine::PortPlate p;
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

}  // namespace vdvp::test_support

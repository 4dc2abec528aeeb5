#include "engine/io/port_checks.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace vdvp::engine {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;

double wrap_0_2pi(double x) { return x - kTwoPi * std::floor(x / kTwoPi); }

}  // namespace

std::string bridging_error(const PortPlate& plate, const std::vector<double>& alpha_rad) {
  if (alpha_rad.empty()) return "";
  struct Land {
    double width;
    const char* from;
    const char* to;
    double from_deg, to_deg;
  };
  const Land lands[] = {
      {wrap_0_2pi(plate.delivery.start_rad - plate.suction.end_rad), "suction.end_deg",
       "delivery.start_deg", plate.suction.end_rad / kRadPerDeg,
       plate.delivery.start_rad / kRadPerDeg},
      {wrap_0_2pi(plate.suction.start_rad - plate.delivery.end_rad), "delivery.end_deg",
       "suction.start_deg", plate.delivery.end_rad / kRadPerDeg,
       plate.suction.start_rad / kRadPerDeg}};
  // The widest chamber against the narrowest land decides.
  const Land& land = lands[0].width <= lands[1].width ? lands[0] : lands[1];
  const size_t i =
      static_cast<size_t>(std::max_element(alpha_rad.begin(), alpha_rad.end()) - alpha_rad.begin());
  const double open = 2.0 * (alpha_rad[i] - plate.vane_half_angle_rad);
  if (open <= land.width + 1e-12) return "";
  std::ostringstream m;
  m << "dc_spans_deg[" << i << "] = " << 2.0 * alpha_rad[i] / kRadPerDeg
    << " deg leaves the chamber open over " << open / kRadPerDeg
    << " deg (span - 2 ports.vane_half_angle_deg), wider than the " << land.width / kRadPerDeg
    << " deg land from ports." << land.from << " (" << land.from_deg << ") to ports." << land.to
    << " (" << land.to_deg
    << "): the chamber would be open to delivery and suction both at once; every land must be "
       "at least as wide as the widest chamber's open arc";
  return m.str();
}

}  // namespace vdvp::engine

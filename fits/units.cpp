#include "fits/units.hpp"

#include <numbers>

namespace vdvp::fits {

std::optional<double> unit_to_si(const std::string& unit) {
  if (unit.empty() || unit == "-" || unit == "rad" || unit == "N m" || unit == "Pa" ||
      unit == "m^3/s" || unit == "s")
    return 1.0;
  if (unit == "rpm") return 2.0 * std::numbers::pi / 60.0;  // rad/s
  if (unit == "bar") return 1e5;
  if (unit == "deg") return std::numbers::pi / 180.0;
  if (unit == "L/min") return 1e-3 / 60.0;
  if (unit == "cP") return 1e-3;
  if (unit == "N/mm") return 1e3;
  return std::nullopt;
}

}  // namespace vdvp::fits

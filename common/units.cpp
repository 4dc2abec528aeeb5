#include "common/units.hpp"

namespace vdvp::units {

std::optional<double> si_per_unit(const std::string& unit) {
  if (unit.empty() || unit == "-" || unit == "rad" || unit == "N m" || unit == "Pa" ||
      unit == "m^3/s" || unit == "s" || unit == "rad/s" || unit == "m^3" || unit == "kg m^2")
    return 1.0;
  if (unit == "rpm") return 2.0 * kPi / 60.0;  // rad/s
  if (unit == "bar") return kPaPerBar;
  if (unit == "deg") return kRadPerDeg;
  if (unit == "L/min") return kM3sPerLpm;
  if (unit == "cP") return 1e-3;
  if (unit == "N/mm") return kNPerMPerNPerMm;
  if (unit == "mm") return 1e-3;
  if (unit == "cc") return 1e-6;
  return std::nullopt;
}

}  // namespace vdvp::units

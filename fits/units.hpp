#pragma once
// The few boundary units the fit files name, and their factor to SI (value_SI = factor * value).
#include <optional>
#include <string>

namespace vdvp::fits {

// rpm, bar, deg, rad, N m, L/min, cP, N/mm, Pa, m^3/s, "-" and "" (dimensionless).
std::optional<double> unit_to_si(const std::string& unit);

}  // namespace vdvp::fits

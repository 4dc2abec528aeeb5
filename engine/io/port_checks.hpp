#pragma once
// Checks of a parametric port plate against the pump's chambers, made when the pump is read
// (the plate alone is checked by PortPlate::IsValid, engine/port_plate.hpp).
#include <string>
#include <vector>

#include "engine/port_plate.hpp"

namespace vdvp::engine {

// "" if no chamber can be open to both kidneys at once, else why (naming the keys): each land
// between the kidneys (suction.end_deg to delivery.start_deg, delivery.end_deg to
// suction.start_deg) must be at least as wide as the widest chamber's open arc,
// 2 (alpha - vane half-angle), alpha_rad being the chambers' half-spans. Relief grooves may
// bridge (Sec. 5.4 wants a slight suction connection at the start of delivery); their passage is
// throttled by their cross-section.
std::string bridging_error(const PortPlate& plate, const std::vector<double>& alpha_rad);

}  // namespace vdvp::engine

#pragma once
// Shared inputs of the engine tests: the reference geometry (DESIGN.md starting values) and the
// shipped Table 2 case with its pump path made absolute.
#include <fstream>
#include <numbers>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/geometry.hpp"

namespace vdvp::engine::testing {

inline PumpGeometry reference_geometry() {
  constexpr double kDeg = std::numbers::pi / 180.0;
  PumpGeometry g;
  for (double span : {53.3, 49.3, 52.3, 50.1, 53.0, 49.8, 52.2}) g.alpha.push_back(0.5 * span * kDeg);
  g.offset = centroid_offsets(g.alpha);
  g.beta_max = 5.6 * kDeg;
  g.vane_mass = 7850 * g.w * g.H * g.l_v;
  return g;
}

inline nlohmann::json table2_json() {
  std::ifstream in(std::string(VDVP_SOURCE_DIR) + "/studies/cases/table2.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["pump"] = std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json";
  return j;
}

}  // namespace vdvp::engine::testing

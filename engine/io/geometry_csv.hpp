#pragma once
// The geometry lookup tables (Sec. 3.2-3.4) as CSV, one file per displacement chamber.
#include <string>

#include "engine/geometry_tables.hpp"

namespace vdvp::engine {

// Header `phi_deg,beta_deg,V_mm3,dV_dphi_mm3_per_rad,...`: one column per GeoQ quantity in GeoQ
// order, with its unit in the name (lengths mm, volumes mm^3, derivatives per rad). One row per
// beta level x phi of table dc (0-based), numbers in shortest round-trip form.
void write_geometry_csv(const std::string& path, const GeometryTables& t, int dc);

}  // namespace vdvp::engine

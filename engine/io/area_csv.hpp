#pragma once
// Area files A_rHPi, A_rLPi (Sec. 3.6) as CSV.
#include <string>

#include "engine/area_table.hpp"

namespace vdvp::engine {

// CSV (split by vdvp::read_csv_file, common/csv.hpp: '#' comments, blank lines, BOM and CRLF
// allowed) with the header exactly `dc,phi_deg,beta_deg,A_HP_mm2,A_LP_mm2`; dc is 1-based; one row
// per dc x beta level x phi, in any order; phi on a uniform grid over [0, 360) shared by every dc
// and level; a row at phi = 360 is allowed only if it equals the row at 0. Errors (InputError) name
// the file and the CSV line number where there is one.
AreaTable read_area_csv(const std::string& path, int expected_n_dc);
// Writes rows ordered dc, beta, phi; numbers with 15 significant digits.
void write_area_csv(const std::string& path, const AreaTable& t);

}  // namespace vdvp::engine

#pragma once
// The unit of a stored column (factor or scalar output), for the database's `units` table and
// the export's FILE.units.csv sidecar. Names carry their unit in the key (DESIGN.md "Units
// and names"): the unit is read from the name's suffix (`_lpm`, `_bar`, `_nm`, `_deg`, `_rpm`,
// `_pct`, `_hz`, `_s`, `_C`, ..., also `A_per_B`), with an explicit table for the names that
// carry none (efficiencies, fractions, counts). "1" = dimensionless; "" = not known.
#include <string>
#include <string_view>

namespace vdvp::results {

std::string column_unit(std::string_view name);

}  // namespace vdvp::results

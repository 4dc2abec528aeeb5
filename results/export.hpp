#pragma once
// Export of one study: CSV with one row per case, and JSON (an array of case objects) for
// `vdvp cases --format json` and scripts. Numbers are written in the shortest form that
// round-trips, so an export of the same results is byte-identical.
#include <ostream>
#include <string>
#include <vector>

#include "results/store.hpp"

namespace vdvp::results {

struct ExportOptions {
  std::string status;  // only cases with this status; "" = all
  bool timing = true;  // include wall_time_s and attempts (they differ between runs)
};

// Columns: index, key, status, exit_class, <factor columns in design order>, <scalar outputs
// by name>, [wall_time_s, attempts,] [reused_from,] error. Empty field = NULL / not available.
// reused_from (the study a copied result came from) appears when some row was copied.
// One header line only, so `pandas.read_csv` reads it with its defaults; the units are in
// the sidecar below.
void export_csv(const Store& store, const std::string& study, std::ostream& out,
                const ExportOptions& options = {});
// The units sidecar of export_csv (FILE.units.csv): `column,unit`, one row per column of the
// export in its order, the unit from the database's units table (results/column_units.hpp
// for columns it lacks); "" = no unit (text columns), "1" = dimensionless.
void export_units_csv(const Store& store, const std::string& study, std::ostream& out,
                      const ExportOptions& options = {});
// Array of {"index","key","status","exit_class","error","factors":{..},"scalars":{..},
// "solver":{..},"reused_from"[, "wall_time_s","attempts"]}; NULL values are JSON null.
nlohmann::json export_json(const Store& store, const std::string& study,
                           const ExportOptions& options = {});
// Fixed-width table for a terminal (index, status, exit class, wall time, key prefix, error).
void print_table(const std::vector<CaseRow>& rows, std::ostream& out);

// Shortest round-trip text of a double ("" for NaN/inf: the CSV has no NaN).
std::string format_number(double x);

}  // namespace vdvp::results

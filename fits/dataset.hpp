#pragma once
// A table of observations the fits work on, independent of where it came from (a CSV file or a
// study's done cases in the database). Every row remembers where it came from so that a bad
// value is reported as "file.csv:12, column 3 'p_out_bar'" or "study 'doe', case 17".
#include <cstdint>
#include <string>
#include <vector>

namespace vdvp::fits {

struct Dataset {
  std::string source;                           // file path or "study 'NAME'"
  std::vector<std::string> names;               // numeric columns, unit in the key
  std::vector<std::vector<double>> columns;     // columns[c][row]
  std::vector<std::string> text_names;          // text columns (e.g. leakage "path")
  std::vector<std::vector<std::string>> texts;  // texts[c][row]
  std::vector<std::string> row_where;           // per row: "file.csv:12" or "case 17 (key)"
  std::vector<int64_t> case_ids;                // per row when from the database, else empty
  std::vector<int> file_columns;                // per numeric column: 1-based CSV column, or 0

  int rows() const { return static_cast<int>(row_where.size()); }
  int find(const std::string& name) const;  // -1 when absent
  // The column; throws InputError naming the source and the columns present when absent.
  const std::vector<double>& column(const std::string& name) const;
  const std::vector<std::string>& text(const std::string& name) const;
  // "file.csv:12, column 'beta_deg'" for messages.
  std::string where(int row, const std::string& name) const;
  // Rows whose indices are given, in that order (same columns).
  Dataset subset(const std::vector<int>& rows) const;
};

// Reads a CSV through vdvp::read_csv_file (common/csv.hpp: quoted fields, BOM, CRLF): lines
// starting with '#' and blank lines are comments, the first other line is the header, every
// later line one row. Columns named in `text_columns` are kept as text, all
// others must be numbers. Throws InputError naming file, line and column on any bad field,
// a ragged row, a duplicate or missing header name, or an empty table.
Dataset read_csv(const std::string& path, const std::vector<std::string>& text_columns = {});

// Writes `d` as CSV with `comment` (may hold several lines) as '#' lines above the header.
// Numbers are written with `digits` significant digits (17: a read-back is exact).
void write_csv(const Dataset& d, const std::string& path, const std::string& comment,
               int digits = 17);

// Plausibility rule for one column, to catch unit mix-ups at the boundary.
struct RangeRule {
  std::string column;
  double lo = -1e300;  // every value must lie in [lo, hi] ...
  double hi = 1e300;
  std::string outside_hint;  // ... else this hint follows the message ("looks like Pa")
  // When > 0: the largest |value| must reach this, else the column as a whole looks like a
  // smaller unit (beta in rad where deg was expected); `small_hint` says which.
  double min_max_abs = 0.0;
  std::string small_hint;
};

// Throws InputError for the first NaN/inf in any of `columns` (naming file/line/column).
void require_finite(const Dataset& d, const std::vector<std::string>& columns);
// Throws InputError naming the first violating row (or the column, for min_max_abs).
void check_range(const Dataset& d, const RangeRule& rule);

// The rules for the DESIGN.md boundary names this folder reads (speed_rpm, p_out_bar,
// beta_deg, m1_*_nm, q_*_lpm, dp_bar, mu_cP, k_N_per_mm, p_D_bar, ...). Unknown names: none.
std::vector<RangeRule> default_range_rules(const std::vector<std::string>& columns);

}  // namespace vdvp::fits

#include "fits/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <optional>
#include <sstream>

#include "common/csv.hpp"
#include "common/error.hpp"

namespace vdvp::fits {

namespace {

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::string fmt(double v) {
  std::ostringstream os;
  os << std::setprecision(6) << v;
  return os.str();
}

}  // namespace

int Dataset::find(const std::string& name) const {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

const std::vector<double>& Dataset::column(const std::string& name) const {
  const int c = find(name);
  if (c < 0) throw InputError(source, "no column '" + name + "' (columns: " + join(names) + ")");
  return columns[c];
}

const std::vector<std::string>& Dataset::text(const std::string& name) const {
  const auto it = std::find(text_names.begin(), text_names.end(), name);
  if (it == text_names.end()) throw InputError(source, "no text column '" + name + "'");
  return texts[it - text_names.begin()];
}

std::string Dataset::where(int row, const std::string& name) const {
  const std::string r = row >= 0 && row < rows() ? row_where[row] : source;
  const int c = find(name);
  if (c >= 0 && c < static_cast<int>(file_columns.size()) && file_columns[c] > 0)
    return r + ", column " + std::to_string(file_columns[c]) + " '" + name + "'";
  return r + ", '" + name + "'";
}

Dataset Dataset::subset(const std::vector<int>& idx) const {
  Dataset out;
  out.source = source;
  out.names = names;
  out.text_names = text_names;
  out.file_columns = file_columns;
  out.columns.assign(columns.size(), {});
  out.texts.assign(texts.size(), {});
  for (int i : idx) {
    for (size_t c = 0; c < columns.size(); ++c) out.columns[c].push_back(columns[c][i]);
    for (size_t c = 0; c < texts.size(); ++c) out.texts[c].push_back(texts[c][i]);
    out.row_where.push_back(row_where[i]);
    if (!case_ids.empty()) out.case_ids.push_back(case_ids[i]);
  }
  return out;
}

namespace {

// A numeric field; NaN and infinities are kept so that require_finite reports them as what
// they are.
std::optional<double> field_number(const std::string& f) {
  if (const auto v = parse_number(f)) return v;
  std::string low = f;
  std::transform(low.begin(), low.end(), low.begin(), ::tolower);
  if (low == "+nan") return NAN;  // from_chars takes no leading '+'
  if (low == "+inf" || low == "+infinity") return INFINITY;
  return std::nullopt;
}

}  // namespace

Dataset read_csv(const std::string& path, const std::vector<std::string>& text_columns) {
  const CsvTable table = read_csv_file(path, "file");
  Dataset d;
  d.source = path;
  const std::vector<std::string>& header = table.header;
  std::vector<int> slot;  // per CSV column: index into columns (>= 0) or -1 - index into texts
  for (size_t c = 0; c < header.size(); ++c) {
    if (std::find(text_columns.begin(), text_columns.end(), header[c]) != text_columns.end()) {
      slot.push_back(-1 - static_cast<int>(d.text_names.size()));
      d.text_names.push_back(header[c]);
    } else {
      slot.push_back(static_cast<int>(d.names.size()));
      d.names.push_back(header[c]);
      d.file_columns.push_back(static_cast<int>(c) + 1);
    }
  }
  d.columns.assign(d.names.size(), {});
  d.texts.assign(d.text_names.size(), {});
  for (const CsvRow& row : table.rows) {
    const std::string where_line = table.where(row);
    for (size_t c = 0; c < row.fields.size(); ++c) {
      const std::string& f = row.fields[c];
      const std::string where_field =
          where_line + ", column " + std::to_string(c + 1) + " '" + header[c] + "'";
      if (slot[c] < 0) {
        if (f.empty()) throw InputError(where_field, "empty text field");
        d.texts[-1 - slot[c]].push_back(f);
        continue;
      }
      const auto v = field_number(f);
      if (!v) throw InputError(where_field, "'" + f + "' is not a number");
      d.columns[slot[c]].push_back(*v);
    }
    d.row_where.push_back(where_line);
  }
  if (d.rows() == 0) throw InputError(path, "no data rows after the header");
  return d;
}

void write_csv(const Dataset& d, const std::string& path, const std::string& comment, int digits) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot write file");
  for (size_t b = 0; b < comment.size();) {  // one '#' line per comment line
    const size_t e = std::min(comment.find('\n', b), comment.size());
    out << "# " << comment.substr(b, e - b) << "\n";
    b = e + 1;
  }
  std::vector<std::string> head = d.text_names;
  head.insert(head.end(), d.names.begin(), d.names.end());
  for (size_t c = 0; c < head.size(); ++c) out << (c ? "," : "") << head[c];
  out << "\n";
  out << std::setprecision(digits);
  for (int r = 0; r < d.rows(); ++r) {
    bool first = true;
    for (const auto& t : d.texts) {
      out << (first ? "" : ",") << t[r];
      first = false;
    }
    for (const auto& c : d.columns) {
      out << (first ? "" : ",") << c[r];
      first = false;
    }
    out << "\n";
  }
  if (!out) throw InputError(path, "write failed");
}

void require_finite(const Dataset& d, const std::vector<std::string>& columns) {
  for (const auto& name : columns) {
    const auto& c = d.column(name);
    for (int r = 0; r < d.rows(); ++r)
      if (!std::isfinite(c[r]))
        throw InputError(d.where(r, name), std::isnan(c[r]) ? "value is NaN" : "value is infinite");
  }
}

void check_range(const Dataset& d, const RangeRule& rule) {
  if (d.find(rule.column) < 0) return;
  const auto& c = d.column(rule.column);
  double max_abs = 0.0;
  for (int r = 0; r < d.rows(); ++r) {
    if (c[r] < rule.lo || c[r] > rule.hi)
      throw InputError(d.where(r, rule.column),
                       fmt(c[r]) + " is outside the plausible range [" + fmt(rule.lo) + ", " +
                           fmt(rule.hi) + "]" +
                           (rule.outside_hint.empty() ? "" : "; " + rule.outside_hint));
    max_abs = std::max(max_abs, std::abs(c[r]));
  }
  if (rule.min_max_abs > 0.0 && d.rows() > 1 && max_abs > 0.0 && max_abs < rule.min_max_abs)
    throw InputError(d.source + ", column '" + rule.column + "'",
                     "largest |value| is " + fmt(max_abs) + " (below " + fmt(rule.min_max_abs) +
                         ")" + (rule.small_hint.empty() ? "" : "; " + rule.small_hint));
}

std::vector<RangeRule> default_range_rules(const std::vector<std::string>& columns) {
  const std::string bar_hint = "looks like Pa; the column must be in bar";
  std::vector<RangeRule> all = {
      {"speed_rpm", 0.0, 50000.0, "speed must be in rpm", 50.0,
       "looks like rev/s; the column must be in rpm"},
      {"p_out_bar", -1.01325, 1000.0, bar_hint, 0.0, ""},
      {"p_D_bar", -1.01325, 1000.0, bar_hint, 0.0, ""},
      {"dp_bar", 0.0, 1000.0, "pressure differences must be >= 0 and in bar (not Pa)", 0.0, ""},
      {"beta_deg", -45.0, 45.0, "the eccentricity angle must be in degrees", 0.3,
       "looks like radians; the column must be in degrees"},
      {"m1_mean_nm", -5000.0, 5000.0, "looks like N mm; the column must be in N m", 0.0, ""},
      {"m1_amplitude_nm", -5000.0, 5000.0, "looks like N mm; the column must be in N m", 0.0, ""},
      {"m1_nm", -5000.0, 5000.0, "looks like N mm; the column must be in N m", 0.0, ""},
      {"q_a_mean_lpm", -10.0, 5000.0, "the column must be in L/min", 1e-2,
       "looks like m^3/s; the column must be in L/min"},
      {"q_lpm", 0.0, 5000.0, "flows must be >= 0 and in L/min", 1e-3,
       "looks like m^3/s; the column must be in L/min"},
      {"mu_cP", 0.5, 1e5, "viscosity must be in cP (mPa s); values below 0.5 look like Pa s", 0.0,
       ""},
      {"k_N_per_mm", 0.0, 1000.0, "looks like N/m; the column must be in N/mm", 0.5,
       "looks like kN/mm; the column must be in N/mm"},
  };
  std::vector<RangeRule> out;
  for (const auto& r : all)
    if (std::find(columns.begin(), columns.end(), r.column) != columns.end()) out.push_back(r);
  return out;
}

}  // namespace vdvp::fits

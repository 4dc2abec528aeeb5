#include "results/export.hpp"

#include <charconv>
#include <cmath>
#include <iomanip>
#include <set>
#include <sstream>
#include <vector>

#include "results/column_units.hpp"

#include "common/csv.hpp"

namespace vdvp::results {
namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

// A multi-line error message would break the table: show it on one line.
std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  return s;
}

std::string opt_number(const std::optional<double>& v) { return v ? format_number(*v) : ""; }
// Factors and the outputs that echo the operating point: at the precision the user gave them.
std::string opt_factor(const std::optional<double>& v) { return v ? format_factor(*v) : ""; }
bool echoes_input(const std::string& name) {
  for (const char* k : {"speed_rpm", "p_out_bar", "beta_deg", "displacement_fraction",
                        "temperature_C", "air_fraction"})
    if (name == k) return true;
  return false;
}

nlohmann::json opt_json(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return nullptr;
  return *v;
}

}  // namespace

std::string format_number(double x) {
  if (!std::isfinite(x)) return "";
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), x);
  (void)ec;
  return std::string(buf, end);
}

namespace {

struct ExportLayout {
  std::vector<std::string> factors, outputs;  // outputs sorted by name, factors win
  bool reused = false;                        // some row was copied from another study
};

ExportLayout layout_of(const StudyInfo& info, const std::vector<CaseRow>& rows) {
  ExportLayout l;
  l.factors = info.factor_columns;
  std::set<std::string> factor_set(info.factor_columns.begin(), info.factor_columns.end());
  std::set<std::string> outputs;
  for (const auto& r : rows) {
    for (const auto& [n, v] : r.scalars)
      if (!factor_set.count(n)) outputs.insert(n);
    if (!r.reused_from.empty()) l.reused = true;
  }
  l.outputs.assign(outputs.begin(), outputs.end());
  return l;
}

std::vector<std::string> column_names(const ExportLayout& l, const ExportOptions& options) {
  std::vector<std::string> c = {"index", "key", "status", "exit_class"};
  c.insert(c.end(), l.factors.begin(), l.factors.end());
  c.insert(c.end(), l.outputs.begin(), l.outputs.end());
  if (options.timing) {
    c.push_back("wall_time_s");
    c.push_back("attempts");
  }
  if (l.reused) c.push_back("reused_from");
  c.push_back("error");
  return c;
}

}  // namespace

void export_csv(const Store& store, const std::string& study, std::ostream& out,
                const ExportOptions& options) {
  const StudyInfo info = store.study(study);
  const auto rows = store.list_cases(study, options.status);
  const ExportLayout l = layout_of(info, rows);
  const auto names = column_names(l, options);
  for (size_t i = 0; i < names.size(); ++i) out << (i ? "," : "") << csv_field(names[i]);
  out << '\n';
  for (const auto& r : rows) {
    out << r.index << ',' << r.key << ',' << r.status << ',' << r.exit_class;
    for (const auto& f : l.factors) {
      std::string v;
      for (const auto& [n, x] : r.factors)
        if (n == f) v = opt_factor(x);
      out << ',' << v;
    }
    // r.scalars is sorted by name, as is `outputs`: merge.
    auto it = r.scalars.begin();
    for (const auto& s : l.outputs) {
      while (it != r.scalars.end() && it->first < s) ++it;
      const bool has = it != r.scalars.end() && it->first == s;
      out << ',' << (!has ? "" : echoes_input(s) ? opt_factor(it->second) : opt_number(it->second));
    }
    if (options.timing) out << ',' << opt_number(r.wall_time_s) << ',' << r.attempts;
    if (l.reused) out << ',' << csv_field(r.reused_from);
    out << ',' << csv_field(r.error) << '\n';
  }
}

void export_units_csv(const Store& store, const std::string& study, std::ostream& out,
                      const ExportOptions& options) {
  const StudyInfo info = store.study(study);
  const ExportLayout l = layout_of(info, store.list_cases(study, options.status));
  const auto stored = store.units();
  out << "column,unit\n";
  for (const auto& n : column_names(l, options)) {
    auto it = stored.find(n);
    out << csv_field(n) << ',' << csv_field(it != stored.end() ? it->second : column_unit(n))
        << '\n';
  }
}

nlohmann::json export_json(const Store& store, const std::string& study,
                           const ExportOptions& options) {
  const auto rows = store.list_cases(study, options.status);
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json o;
    o["index"] = r.index;
    o["key"] = r.key;
    o["status"] = r.status;
    o["exit_class"] = r.exit_class.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.exit_class);
    o["error"] = r.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.error);
    nlohmann::json f = nlohmann::json::object(), s = nlohmann::json::object();
    for (const auto& [n, v] : r.factors) f[n] = opt_json(v);
    for (const auto& [n, v] : r.scalars) s[n] = opt_json(v);
    o["factors"] = std::move(f);
    o["scalars"] = std::move(s);
    o["solver"] = r.solver;
    o["reused_from"] =
        r.reused_from.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.reused_from);
    o["warnings"] = r.warnings;  // [{"code","message"}], null when not evaluated
    if (options.timing) {
      o["wall_time_s"] = opt_json(r.wall_time_s);
      o["attempts"] = r.attempts;
    }
    arr.push_back(std::move(o));
  }
  return arr;
}

void print_table(const std::vector<CaseRow>& rows, std::ostream& out) {
  out << std::left << std::setw(7) << "index" << std::setw(9) << "status" << std::setw(16)
      << "exit_class" << std::right << std::setw(10) << "wall_s"
      << "  " << std::left << std::setw(14) << "key"
      << "error\n";
  for (const auto& r : rows) {
    std::ostringstream wall;
    if (r.wall_time_s) wall << std::fixed << std::setprecision(3) << *r.wall_time_s;
    out << std::left << std::setw(7) << r.index << std::setw(9) << r.status << std::setw(16)
        << (r.exit_class.empty() ? "-" : r.exit_class) << std::right << std::setw(10)
        << (wall.str().empty() ? "-" : wall.str()) << "  " << std::left << std::setw(14)
        << r.key.substr(0, 12)
        << (r.reused_from.empty() ? "" : "(reused from study '" + r.reused_from + "') ")
        << one_line(r.error);
    if (r.warnings.is_array() && !r.warnings.empty()) {
      std::string codes;
      for (const auto& w : r.warnings)
        codes += (codes.empty() ? "" : ", ") + w.value("code", std::string("?"));
      out << (r.error.empty() ? "" : "; ") << "warnings: " << codes;
    }
    out << '\n';
  }
}

}  // namespace vdvp::results

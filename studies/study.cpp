#include "studies/study.hpp"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "common/error.hpp"
#include "common/json.hpp"
#include "engine/io/case_io.hpp"
#include "engine/io/input_ranges.hpp"
#include "engine/simulate.hpp"
#include "studies/canonical.hpp"
#include "studies/design.hpp"
#include "studies/duty_evaluator.hpp"
#include "studies/json_io.hpp"
#include "studies/json_path.hpp"

namespace vdvp::studies {
namespace {

using nlohmann::json;

// Refuse designs that would not fit in memory or a day's work by accident: at most kMaxPoints,
// and the expanded resolved cases (about kJsonBytesPerChar times the base case's JSON text each:
// 13.7 kB in memory for the 3.6 kB Table 2 case) at most kMaxCaseBytes together.
constexpr int64_t kMaxPoints = 10'000'000;
constexpr double kJsonBytesPerChar = 4;
constexpr double kMaxCaseBytes = 4e9;

struct Factor {
  std::string path;
  std::vector<std::string> segments;
  std::string column;
  std::string where;  // "factors[i] (path)" for messages
  std::vector<double> levels;
  bool has_levels = false;
  bool has_range = false;
  double min = 0, max = 0;
  int64_t levels_count = 0;  // 0: not given
  std::vector<std::string> labels;
};

std::string join(const std::set<std::string>& keys) {
  std::string out;
  for (const auto& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& k : items) out += (out.empty() ? "" : ", ") + k;
  return out;
}

void check_keys(const json& obj, const std::set<std::string>& allowed, const std::string& file,
                const std::string& what) {
  for (const auto& [key, value] : obj.items()) {
    if (!allowed.count(key)) {
      throw InputError(file,
                       "unknown key \"" + key + "\" in " + what + "; allowed: " + join(allowed));
    }
  }
}

double get_number(const json& v, const std::string& file, const std::string& where) {
  if (!v.is_number()) throw InputError(file, where + " must be a number, got " + v.dump());
  return v.get<double>();
}

// Read as 64 bits and range-checked before any narrowing, so 4294967298 is an error, not 2.
int64_t get_integer(const json& v, const std::string& file, const std::string& where, int64_t min,
                    int64_t max = INT64_MAX) {
  const bool too_big = v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(max);
  if (!v.is_number_integer() || too_big || v.get<int64_t>() < min || v.get<int64_t>() > max) {
    throw InputError(file, where + " must be an integer >= " + std::to_string(min) +
                               (max == INT64_MAX ? "" : " and <= " + std::to_string(max)) +
                               ", got " + v.dump());
  }
  return v.get<int64_t>();
}

// Before a design of `count` points is generated or expanded.
void check_design_size(double count, const json& base, const std::string& what,
                       const std::string& file) {
  if (count > kMaxPoints) {
    throw InputError(file, what + " has " + canonical_json(count) + " points; at most " +
                               std::to_string(kMaxPoints) + " are allowed");
  }
  const double per_case = kJsonBytesPerChar * static_cast<double>(base.dump().size());
  if (count * per_case > kMaxCaseBytes) {
    throw InputError(file, what + " has " + canonical_json(count) +
                               " points; expanded they would take about " +
                               std::to_string(static_cast<int64_t>(count * per_case / 1e6)) +
                               " MB (" + std::to_string(static_cast<int64_t>(per_case)) +
                               " bytes per resolved case), more than the " +
                               std::to_string(static_cast<int64_t>(kMaxCaseBytes / 1e6)) +
                               " MB allowed; split the study");
  }
}

bool is_identifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

// The displacement is given either as a fraction of beta_max or as an angle; a factor that
// sets one replaces the other so every case stays unambiguous.
std::string alternate_of(const std::string& path) {
  if (path == "operating_point.displacement_fraction") return "beta_deg";
  if (path == "operating_point.beta_deg") return "displacement_fraction";
  return "";
}

// Walks `segments` through `root`. Returns the node or nullptr; on nullptr, *why says where
// the walk stopped. With `parent_only`, stops one segment short.
const json* walk(const json& root, const std::vector<std::string>& segments, bool parent_only,
                 std::string* why) {
  const json* node = &root;
  std::string at = "the case";
  const size_t n = segments.size() - (parent_only ? 1 : 0);
  for (size_t i = 0; i < n; ++i) {
    const std::string& s = segments[i];
    if (node->is_object()) {
      if (!node->contains(s)) {
        std::set<std::string> keys;
        for (const auto& [k, v] : node->items()) keys.insert(k);
        *why = at + " has no key \"" + s + "\"" + (keys.empty() ? "" : "; it has: " + join(keys));
        return nullptr;
      }
      node = &(*node)[s];
    } else if (node->is_array() && is_array_index(s) && std::stoul(s) < node->size()) {
      node = &(*node)[std::stoul(s)];
    } else {
      *why = at + " is " +
             (node->is_array() ? "an array of " + std::to_string(node->size()) + " (\"" + s +
                                     "\" is not an index in it)"
                               : "not an object");
      return nullptr;
    }
    at = at == "the case" ? s : at + "." + s;
  }
  return node;
}

void apply_factor(json& c, const Factor& f, double value) {
  json* node = &c;
  for (size_t i = 0; i + 1 < f.segments.size(); ++i) {
    node = node->is_array() ? &(*node)[std::stoul(f.segments[i])] : &(*node)[f.segments[i]];
  }
  const std::string& last = f.segments.back();
  json* target = node->is_array() ? &(*node)[std::stoul(last)] : &(*node)[last];
  // Keep integers integers (a vane count stays 7, not 7.0) for the engine's readers.
  if (target->is_number_integer() && value == std::trunc(value) && std::fabs(value) < 9.0e15) {
    *target = static_cast<int64_t>(value);
  } else {
    *target = value;
  }
  const std::string alt = alternate_of(f.path);
  if (!alt.empty()) node->erase(alt);
}

Factor parse_factor(const json& j, size_t i, const json& base, const std::string& file) {
  Factor f;
  const std::string at = "factors[" + std::to_string(i) + "]";
  if (!j.is_object()) throw InputError(file, at + " must be an object");
  check_keys(j, {"path", "column", "levels", "min", "max", "levels_count", "labels"}, file, at);
  if (!j.contains("path") || !j["path"].is_string() || j["path"].get<std::string>().empty()) {
    throw InputError(file, at + " needs \"path\", e.g. \"operating_point.speed_rpm\"");
  }
  f.path = j["path"].get<std::string>();
  f.where = at + " (" + f.path + ")";
  f.segments = split_dotted_path(f.path);
  for (const auto& s : f.segments) {
    if (s.empty()) throw InputError(file, f.where + ": empty segment in path");
  }

  std::string why;
  const json* node = walk(base, f.segments, false, &why);
  if (node == nullptr) {
    std::string alt_why;
    const std::string alt = alternate_of(f.path);
    const json* parent = walk(base, f.segments, true, &alt_why);
    const bool alt_ok = !alt.empty() && parent != nullptr && parent->contains(alt);
    if (!alt_ok)
      throw InputError(file, f.where + ": " + f.path + " not found in base case (" + why + ")");
  } else if (!node->is_number()) {
    throw InputError(file, f.where + ": " + f.path + " is " + node->dump() +
                               " in the base case; a factor must address a number");
  }

  f.column = f.segments.back();
  if (j.contains("column")) {
    if (!j["column"].is_string()) throw InputError(file, f.where + ": \"column\" must be a string");
    f.column = j["column"].get<std::string>();
  }
  if (!is_identifier(f.column) || f.column == "label") {
    throw InputError(file, f.where + ": column name \"" + f.column +
                               "\" must be letters, digits and '_' (not starting with a digit, "
                               "not \"label\"); set \"column\"");
  }

  if (j.contains("levels")) {
    f.has_levels = true;
    if (!j["levels"].is_array()) throw InputError(file, f.where + ": \"levels\" must be an array");
    if (j["levels"].empty()) throw InputError(file, f.where + ": \"levels\" is empty");
    std::set<double> seen;
    for (size_t k = 0; k < j["levels"].size(); ++k) {
      const double v =
          get_number(j["levels"][k], file, f.where + ": levels[" + std::to_string(k) + "]");
      if (!seen.insert(v).second) {
        throw InputError(file, f.where + ": level " + canonical_json(v) + " is given twice");
      }
      f.levels.push_back(v);
    }
  }
  if (j.contains("min") || j.contains("max")) {
    if (!j.contains("min") || !j.contains("max")) {
      throw InputError(file, f.where + ": give both \"min\" and \"max\"");
    }
    f.has_range = true;
    f.min = get_number(j["min"], file, f.where + ": min");
    f.max = get_number(j["max"], file, f.where + ": max");
    if (!(f.min < f.max)) {
      throw InputError(file, f.where + ": min (" + canonical_json(f.min) +
                                 ") must be less than max (" + canonical_json(f.max) + ")");
    }
  }
  if (f.has_levels && f.has_range) {
    throw InputError(file, f.where + ": give either \"levels\" or \"min\"/\"max\", not both");
  }
  if (j.contains("levels_count")) {
    f.levels_count =
        get_integer(j["levels_count"], file, f.where + ": levels_count", 2, kMaxPoints);
  }
  if (j.contains("labels")) {
    const json& l = j["labels"];
    if (!l.is_array() || l.size() != f.levels.size()) {
      throw InputError(file, f.where + ": \"labels\" must be an array of " +
                                 std::to_string(f.levels.size()) + " strings, one per level");
    }
    for (const auto& s : l) {
      if (!s.is_string()) throw InputError(file, f.where + ": labels must be strings");
      f.labels.push_back(s.get<std::string>());
    }
  }
  return f;
}

// Per design type: the design keys it accepts and the factor keys it uses.
struct DesignRule {
  std::set<std::string> design_keys;
  std::set<std::string> factor_keys;
};

const std::map<std::string, DesignRule>& design_rules() {
  static const std::map<std::string, DesignRule> rules = {
      {"full_factorial", {{"type", "levels_count"}, {"levels", "min", "max", "levels_count"}}},
      {"latin_hypercube", {{"type", "samples", "seed"}, {"min", "max"}}},
      {"random", {{"type", "samples", "seed"}, {"min", "max"}}},
      {"list", {{"type", "points", "labels"}, {}}},
      {"csv", {{"type", "file"}, {}}},
      {"one_at_a_time", {{"type", "base_label"}, {"levels", "labels"}}},
  };
  return rules;
}

std::vector<Range> ranges_of(const std::vector<Factor>& factors, const std::string& type,
                             const std::string& file) {
  std::vector<Range> out;
  for (const auto& f : factors) {
    if (!f.has_range) throw InputError(file, f.where + ": " + type + " needs \"min\" and \"max\"");
    out.push_back({f.min, f.max});
  }
  return out;
}

std::vector<std::string> parse_labels(const json& design, size_t n, const std::string& file) {
  std::vector<std::string> out;
  if (!design.contains("labels")) return out;
  const json& l = design["labels"];
  if (!l.is_array() || l.size() != n) {
    throw InputError(
        file, "design.labels must be an array of " + std::to_string(n) + " strings, one per point");
  }
  for (const auto& s : l) {
    if (!s.is_string()) throw InputError(file, "design.labels must be strings");
    out.push_back(s.get<std::string>());
  }
  return out;
}

Points list_points(const json& design, const std::vector<Factor>& factors,
                   const std::vector<std::string>& columns, const std::string& file) {
  if (!design.contains("points") || !design["points"].is_array() || design["points"].empty()) {
    throw InputError(
        file, "design.points must be a non-empty array of points, each [" + join(columns) + "]");
  }
  Points points;
  for (size_t i = 0; i < design["points"].size(); ++i) {
    const json& p = design["points"][i];
    const std::string at = "design.points[" + std::to_string(i) + "]";
    if (!p.is_array() || p.size() != factors.size()) {
      throw InputError(file, at + " must hold " + std::to_string(factors.size()) +
                                 " numbers, one per factor: [" + join(columns) + "]");
    }
    std::vector<double> point;
    for (size_t f = 0; f < p.size(); ++f) {
      point.push_back(get_number(p[f], file, at + "[" + std::to_string(f) + "]"));
    }
    points.push_back(std::move(point));
  }
  return points;
}

// Names a factor column may not take, as they would shadow another column of the same case in
// the store and the exports: the engine's scalar outputs (their keys do not depend on values, so
// a default result of a default case lists them) and export's fixed columns (results/export.hpp).
std::set<std::string> output_names() {
  engine::Case c;
  c.pump = std::make_shared<engine::Pump>();
  std::set<std::string> names;
  for (const auto& [name, value] : engine::SimulationResult{}.scalars(c)) names.insert(name);
  return names;
}
const std::set<std::string> kExportColumns = {"index",       "key",      "status", "exit_class",
                                              "wall_time_s", "attempts", "error"};

// An output that echoes an operating-point input (speed_rpm, p_out_bar, beta_deg, ...) may be the
// column of the factor setting that very input; any other factor named like an output shadows it.
void check_not_shadowing(const Factor& f, const std::string& file, StudyKind kind) {
  static const std::set<std::string> outputs = output_names();
  if (kExportColumns.count(f.column)) {
    throw InputError(file, f.where + ": column \"" + f.column +
                               "\" is one of the export's own columns; set \"column\"");
  }
  if (kind == StudyKind::duty) {
    const bool event_like = f.column.rfind(kDutyEventPrefix, 0) == 0 && f.column.size() > 5 &&
                            std::isdigit(static_cast<unsigned char>(f.column[5]));
    if (duty_output_names().count(f.column) || event_like)
      throw InputError(file, f.where + ": column \"" + f.column +
                                 "\" would shadow the duty run's output of that name in the "
                                 "database and exports; set \"column\" to another name");
    return;
  }
  if (outputs.count(f.column) && f.path != "operating_point." + f.column) {
    throw InputError(file, f.where + ": column \"" + f.column +
                               "\" would shadow the simulation output " + f.column +
                               " in the database and exports; set \"column\" to another name");
  }
}

std::string point_factors(const DesignPoint& p) {
  std::string out;
  for (const auto& [column, value] : p.factors)
    out += (out.empty() ? "" : ", ") + column + "=" + canonical_json(value);
  return out;
}

// Factor values against the physical ranges a case is read with (engine/io/input_ranges.hpp),
// on the plain design points before any case is expanded: the first value outside its range is
// refused naming the design point and the factor.
void check_factor_ranges(const std::vector<Factor>& factors, const Points& points,
                         const std::string& path) {
  std::vector<const engine::InputRange*> ranges;
  for (const Factor& f : factors) ranges.push_back(engine::find_input_range(f.path));
  for (size_t i = 0; i < points.size(); ++i) {
    for (size_t f = 0; f < factors.size(); ++f) {
      if (ranges[f] == nullptr) continue;
      const std::string e = engine::range_error(*ranges[f], points[i][f]);
      if (e.empty()) continue;
      std::string values;
      for (size_t k = 0; k < factors.size(); ++k)
        values += (k ? ", " : "") + factors[k].column + "=" + canonical_json(points[i][k]);
      throw InputError(path, "design point " + std::to_string(i) + " (" + values + "): factor " +
                                 factors[f].where + ": " + e);
    }
  }
}

// Every point through the engine's own reader. Files named inside an inlined pump are absolute
// by now (studies/json_io.hpp), so the working directory does not matter.
void check_cases(const Study& study, const std::string& path) {
  const std::string cwd = std::filesystem::current_path().string();
  for (const DesignPoint& p : study.points) {
    try {
      if (study.kind == StudyKind::duty)
        check_duty_case(p.resolved_case, "case");
      else
        engine::parse_case(p.resolved_case, "case", cwd);
    } catch (const InputError& e) {
      throw InputError(path, "design point " + std::to_string(p.index) + " (" + point_factors(p) +
                                 "): " + e.what());
    }
  }
}

}  // namespace

Study parse_study(const json& j, const std::string& path, CaseCheck check) {
  if (!j.is_object()) throw InputError(path, "a study must be a JSON object");
  // A duty study has base_duty where an engine study has base_case (a typo names the latter).
  if (j.contains("base_duty"))
    check_keys(j, {"name", "description", "base_case", "base_duty", "factors", "design", "record"},
               path, "study");
  else
    check_keys(j, {"name", "description", "base_case", "factors", "design", "record"}, path,
               "study");
  Study study;
  study.source_path = path;
  study.definition = j;
  if (!j.contains("name") || !j["name"].is_string() || j["name"].get<std::string>().empty()) {
    throw InputError(path, "study needs a non-empty string \"name\"");
  }
  study.name = j["name"].get<std::string>();
  if (j.contains("description") && !j["description"].is_string()) {
    throw InputError(path, "\"description\" must be a string");
  }
  if (j.contains("base_case") == j.contains("base_duty")) {
    throw InputError(path,
                     "study needs either \"base_case\" (a case file name or an inline case) or "
                     "\"base_duty\" (a control system over a duty cycle), not " +
                         std::string(j.contains("base_case") ? "both" : "neither"));
  }
  study.kind = j.contains("base_duty") ? StudyKind::duty : StudyKind::engine;
  const json base = study.kind == StudyKind::duty ? resolve_duty_base(j["base_duty"], path)
                                                  : resolve_case(j["base_case"], path);

  if (j.contains("record")) {
    const json& r = j["record"];
    if (!r.is_object()) throw InputError(path, "\"record\" must be an object");
    check_keys(r, {"profiles"}, path, "record");
    if (r.contains("profiles")) {
      if (!r["profiles"].is_boolean()) throw InputError(path, "record.profiles must be true/false");
      study.record_profiles = r["profiles"].get<bool>();
      if (study.record_profiles && study.kind == StudyKind::duty)
        throw InputError(path, "record.profiles: a duty study has no per-revolution profiles");
    }
  }

  if (!j.contains("design") || !j["design"].is_object()) {
    throw InputError(path, "study needs a \"design\" object with a \"type\"");
  }
  const json& design = j["design"];
  std::set<std::string> types;
  for (const auto& [name, rule] : design_rules()) types.insert(name);
  if (!design.contains("type") || !design["type"].is_string() ||
      !design_rules().count(design["type"].get<std::string>())) {
    throw InputError(path, "design.type must be one of: " + join(types) +
                               (design.contains("type") ? "; got " + design["type"].dump() : ""));
  }
  const std::string type = design["type"].get<std::string>();
  const DesignRule& rule = design_rules().at(type);
  check_keys(design, rule.design_keys, path, "design (" + type + ")");

  if (!j.contains("factors") || !j["factors"].is_array() || j["factors"].empty()) {
    throw InputError(path, "study needs a non-empty \"factors\" array");
  }
  std::vector<Factor> factors;
  std::set<std::string> paths, columns, displacement;
  for (size_t i = 0; i < j["factors"].size(); ++i) {
    Factor f = parse_factor(j["factors"][i], i, base, path);
    for (const auto& [key, value] : j["factors"][i].items()) {
      if (key != "path" && key != "column" && !rule.factor_keys.count(key)) {
        throw InputError(path, f.where + ": \"" + key + "\" is not used by design type " + type +
                                   (rule.factor_keys.empty()
                                        ? " (its factors take only path and column)"
                                        : " (its factors take: " + join(rule.factor_keys) + ")"));
      }
    }
    if (!paths.insert(f.path).second) throw InputError(path, f.where + ": path given twice");
    if (!columns.insert(f.column).second) {
      throw InputError(path, f.where + ": column \"" + f.column + "\" given twice");
    }
    check_not_shadowing(f, path, study.kind);
    if (!alternate_of(f.path).empty()) displacement.insert(f.path);
    factors.push_back(std::move(f));
  }
  if (displacement.size() > 1) {
    throw InputError(path, "displacement_fraction and beta_deg cannot both be factors");
  }
  for (const auto& f : factors) study.factor_columns.push_back(f.column);

  Points points;
  std::vector<std::string> labels;  // per point, empty = no label
  if (type == "full_factorial") {
    int64_t default_count = 0;
    if (design.contains("levels_count")) {
      default_count =
          get_integer(design["levels_count"], path, "design.levels_count", 2, kMaxPoints);
    }
    std::vector<std::vector<double>> levels;
    double total = 1;
    for (const auto& f : factors) {
      if (f.has_levels) {
        if (f.levels_count) {
          throw InputError(path, f.where + ": levels_count goes with min/max, not levels");
        }
        levels.push_back(f.levels);
      } else if (f.has_range) {
        const int64_t n = f.levels_count ? f.levels_count : default_count;
        if (n == 0) {
          throw InputError(path, f.where + ": a range needs \"levels_count\" (here or in design)");
        }
        levels.push_back(linspace(f.min, f.max, n));
      } else {
        throw InputError(path, f.where + ": full_factorial needs \"levels\" or \"min\"/\"max\"");
      }
      total *= static_cast<double>(levels.back().size());
    }
    check_design_size(total, base, "full_factorial", path);
    points = full_factorial(levels);
  } else if (type == "latin_hypercube" || type == "random") {
    if (!design.contains("samples")) throw InputError(path, "design.samples is required");
    if (!design.contains("seed")) throw InputError(path, "design.seed is required");
    const int64_t samples = get_integer(design["samples"], path, "design.samples", 1);
    if (samples > kMaxPoints) {
      throw InputError(path, "design.samples must be at most " + std::to_string(kMaxPoints));
    }
    check_design_size(static_cast<double>(samples), base, type, path);
    const json& s = design["seed"];
    if (!s.is_number_integer() || s.get<int64_t>() < 0) {
      throw InputError(path, "design.seed must be a non-negative integer, got " + s.dump());
    }
    const auto ranges = ranges_of(factors, type, path);
    points = type == "random" ? uniform_random(ranges, samples, s.get<uint64_t>())
                              : latin_hypercube(ranges, samples, s.get<uint64_t>());
  } else if (type == "list") {
    points = list_points(design, factors, study.factor_columns, path);
    labels = parse_labels(design, points.size(), path);
  } else if (type == "csv") {
    if (!design.contains("file") || !design["file"].is_string()) {
      throw InputError(path, "design.file must name a CSV file (relative to the study file)");
    }
    CsvPoints csv = read_points_csv(resolve_path(design["file"].get<std::string>(), path),
                                    study.factor_columns);
    points = std::move(csv.points);
    labels = std::move(csv.labels);
  } else {  // one_at_a_time
    std::string base_label = "Baseline";
    if (design.contains("base_label")) {
      if (!design["base_label"].is_string()) {
        throw InputError(path, "design.base_label must be a string");
      }
      base_label = design["base_label"].get<std::string>();
    }
    std::vector<double> base_values;
    std::vector<std::vector<double>> levels;
    for (const auto& f : factors) {
      if (!f.has_levels) throw InputError(path, f.where + ": one_at_a_time needs \"levels\"");
      std::string why;
      const json* node = walk(base, f.segments, false, &why);
      if (node == nullptr) {
        throw InputError(path, f.where + ": one_at_a_time needs the base value of " + f.path +
                                   " in the base case (" + why + ")");
      }
      base_values.push_back(node->get<double>());
      levels.push_back(f.levels);
    }
    const OneAtATime oat = one_at_a_time(base_values, levels);
    points = oat.points;
    for (size_t i = 0; i < points.size(); ++i) {
      if (oat.moved[i] < 0) {
        labels.push_back(base_label);
        continue;
      }
      const Factor& f = factors[oat.moved[i]];
      labels.push_back(f.labels.empty() ? f.column + "=" + canonical_json(f.levels[oat.level[i]])
                                        : f.labels[oat.level[i]]);
    }
  }

  check_design_size(static_cast<double>(points.size()), base, type, path);
  if (check == CaseCheck::engine && study.kind == StudyKind::engine)
    check_factor_ranges(factors, points, path);
  study.points.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    DesignPoint p;
    p.index = static_cast<int64_t>(i);
    p.resolved_case = base;
    for (size_t f = 0; f < factors.size(); ++f) {
      apply_factor(p.resolved_case, factors[f], points[i][f]);
      p.factors.emplace_back(factors[f].column, points[i][f]);
    }
    if (!labels.empty() && !labels[i].empty()) p.resolved_case["label"] = labels[i];
    study.points.push_back(std::move(p));
  }
  if (check == CaseCheck::engine) check_cases(study, path);
  return study;
}

Study load_study(const std::string& path, CaseCheck check) {
  return parse_study(read_json_file(path, "study file"), path, check);
}

}  // namespace vdvp::studies

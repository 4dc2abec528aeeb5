#include "studies/duty_evaluator.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include "common/error.hpp"
#include "common/json.hpp"
#include "common/units.hpp"
#include "control/duty_run.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/io/system_io.hpp"
#include "studies/canonical.hpp"
#include "studies/evaluate.hpp"
#include "studies/json_io.hpp"

namespace vdvp::studies {
namespace {

using nlohmann::json;

std::string file_text(const std::string& path, const std::string& where) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(where, "cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// {"value": x, "source": "..."} -> x throughout (the valve reader takes either form).
json values_only(const json& j) {
  if (j.is_object()) {
    if (j.contains("value") && j.size() <= 2 && (j.size() == 1 || j.contains("source")))
      return j["value"];
    json out = json::object();
    for (const auto& [k, v] : j.items()) out[k] = values_only(v);
    return out;
  }
  return j;
}

// The system file (or object) with its valve inlined and every path taken relative to the study's
// base (as resolve_path gives it); the files it names go into `files`.
json inline_system(const json& ref, const std::string& study_path, json& files) {
  std::string sys_file = study_path;
  json sys;
  if (ref.is_string()) {
    sys_file = resolve_path(ref.get<std::string>(), study_path);
    sys = read_json_file(sys_file, "control system");
  } else if (ref.is_object()) {
    sys = ref;
  } else {
    throw InputError(study_path, "base_duty.system must be a control system file or an object");
  }
  if (!sys.is_object()) throw InputError(sys_file, "a control system must be a JSON object");
  auto path_key = [&](json& obj, const std::string& key, const std::string& dflt) {
    if (!obj.contains(key) && dflt.empty()) return;
    const json v = obj.contains(key) ? obj[key] : json(dflt);
    if (!v.is_string()) throw InputError(sys_file, "\"" + key + "\" must be a file name (string)");
    const std::string p = resolve_path(v.get<std::string>(), sys_file);
    obj[key] = p;
    files[p] = sha256_hex(file_text(p, sys_file + ": " + key));
  };
  if (sys.contains("pump") && sys["pump"].is_object())
    path_key(sys["pump"], "file", "");  // a pump file with its adjustment patched
  else
    path_key(sys, "pump", "");
  path_key(sys, "surrogates", "");
  if (sys.contains("valve")) {
    if (sys["valve"].is_string()) {
      const std::string p = resolve_path(sys["valve"].get<std::string>(), sys_file);
      sys["valve"] = values_only(read_json_file(p, "valve"));
    } else {
      sys["valve"] = values_only(sys["valve"]);
    }
  }
  if (sys.contains("controller") && sys["controller"].is_object() &&
      sys["controller"].value("type", "") == "baseline")
    path_key(sys["controller"], "schedules", "baseline-schedules.csv");  // the reader's default
  sys.erase("description");  // describes the file, not the point: not part of the key
  return sys;
}

void check_files(const json& c, const std::string& where) {
  if (!c.contains("files")) return;
  for (const auto& [path, sha] : c["files"].items())
    if (sha256_hex(file_text(path, where)) != sha.get<std::string>())
      throw InputError(where, path + " changed since the study was loaded; load it again");
}

control::PlantKind plant_of(const json& c, const std::string& where) {
  const std::string p = c.value("plant", "simplified");
  if (p == "simplified") return control::PlantKind::kSimplified;
  if (p == "full") return control::PlantKind::kFull;
  throw InputError(where, "plant: expected \"simplified\" or \"full\", got \"" + p + "\"");
}

double window_end(const json& c, const char* key, const std::string& where) {
  if (!c.contains(key)) return std::numeric_limits<double>::quiet_NaN();
  if (!c[key].is_number()) throw InputError(where, std::string(key) + " must be a number [s]");
  return c[key].get<double>();
}

double or_nan(const std::optional<double>& v, double scale = 1.0) {
  return v ? *v * scale : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

PreparedDuty prepare_duty_case(const json& c, const std::string& where) {
  check_files(c, where);
  PreparedDuty p;
  p.system = control::parse_duty_system(c.at("system"), where + ": system", "");
  control::CycleReadOptions ro;
  if (p.system.surrogates)
    ro.range = control::range_from_surrogates(*p.system.surrogates, p.system.surrogate_source);
  p.cycle = control::read_duty_cycle(c.at("cycle").get<std::string>(), ro);
  p.options.plant = plant_of(c, where);
  p.options.t_from = window_end(c, "from_s", where);
  p.options.t_to = window_end(c, "to_s", where);
  const double t0 = std::isnan(p.options.t_from) ? p.cycle.t_begin() : p.options.t_from;
  const double t1 = std::isnan(p.options.t_to) ? p.cycle.t_end() : p.options.t_to;
  if (!(t0 >= p.cycle.t_begin() && t1 <= p.cycle.t_end() && t1 > t0))
    throw InputError(where, "run window from_s = " + canonical_json(t0) +
                                " to to_s = " + canonical_json(t1) +
                                " s is not inside the cycle [" + canonical_json(p.cycle.t_begin()) +
                                ", " + canonical_json(p.cycle.t_end()) + "] s");
  return p;
}

json resolve_duty_base(const json& b, const std::string& study_path) {
  if (!b.is_object())
    throw InputError(study_path,
                     "base_duty must be an object {system, cycle, plant, from_s, to_s}");
  for (const auto& [k, v] : b.items())
    if (k != "system" && k != "cycle" && k != "plant" && k != "from_s" && k != "to_s" &&
        k != "note")
      throw InputError(study_path, "unknown key \"" + k +
                                       "\" in base_duty; allowed: cycle, from_s, note, plant, "
                                       "system, to_s");
  if (!b.contains("system")) throw InputError(study_path, "base_duty needs \"system\"");
  if (!b.contains("cycle") || !b["cycle"].is_string())
    throw InputError(study_path, "base_duty needs \"cycle\", a duty-cycle CSV file name");
  json files = json::object();
  json out = json::object();
  out["system"] = inline_system(b["system"], study_path, files);
  const std::string cycle = resolve_path(b["cycle"].get<std::string>(), study_path);
  out["cycle"] = cycle;
  files[cycle] = sha256_hex(file_text(cycle, study_path + ": base_duty.cycle"));
  const std::string side = control::sidecar_path(cycle);
  files[side] = sha256_hex(file_text(side, study_path + ": base_duty.cycle (sidecar)"));
  if (b.contains("plant") && !b["plant"].is_string())
    throw InputError(study_path, "base_duty.plant must be \"simplified\" or \"full\"");
  out["plant"] = b.value("plant", "simplified");
  plant_of(out, study_path + ": base_duty");
  for (const char* k : {"from_s", "to_s"}) {
    if (!b.contains(k)) continue;
    window_end(b, k, study_path + ": base_duty");
    out[k] = b[k];
  }
  out["files"] = files;
  return out;
}

void check_duty_case(const json& resolved, const std::string& where) {
  prepare_duty_case(resolved, where);
}

std::string duty_model_version() { return model_version() + "+duty-1"; }

const std::set<std::string>& duty_output_names() {
  static const std::set<std::string> names = {
      "response_time_median_s",  "rms_error_bar",
      "max_error_bar",           "time_below_ref_s",
      "time_below_floor_s",      "time_outside_band_s",
      "spool_within_20",         "spool_within_50",
      "outside_surrogate_box_s", "simulated_s",
      "oscillation_rms_bar",     "oscillation_peak_rms_bar"};
  return names;
}

CaseOutcome duty_outcome(const control::DutyRunResult& r) {
  const control::CycleMetrics& m = r.metrics;
  constexpr double kBar = 1.0 / units::kPaPerBar;
  CaseOutcome out;
  out.wall_time_s = r.wall_time_s;
  out.solver = {{"steps", r.solver.steps},
                {"rhs_evals", r.solver.rhs_evals},
                {"jac_evals", r.solver.jac_evals},
                {"failures", r.solver.failures()}};
  auto& s = out.scalars;
  s.emplace_back("response_time_median_s", or_nan(m.response_time_median_s));
  s.emplace_back("rms_error_bar", m.rms_error_Pa * kBar);
  s.emplace_back("max_error_bar", m.max_error_Pa * kBar);
  s.emplace_back("time_below_ref_s", m.time_below_ref_s);
  s.emplace_back("time_below_floor_s", m.time_below_floor_s);
  s.emplace_back("time_outside_band_s", m.time_outside_band_s);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.emplace_back("spool_within_20", m.spool_within.size() > 0 ? m.spool_within[0] : nan);
  s.emplace_back("spool_within_50", m.spool_within.size() > 1 ? m.spool_within[1] : nan);
  s.emplace_back("outside_surrogate_box_s", r.outside_box_s);
  s.emplace_back("simulated_s", r.simulated_s);
  // Sustained oscillation (issue 9): the RMS of the band-passed p_A and its largest 0.5 s window.
  s.emplace_back("oscillation_rms_bar", m.oscillation_rms_Pa * kBar);
  s.emplace_back("oscillation_peak_rms_bar", m.oscillation_peak_rms_Pa * kBar);
  for (std::size_t i = 0; i < m.events.size(); ++i) {
    const control::EventMetrics& e = m.events[i];
    const std::string k = kDutyEventPrefix + std::to_string(i) + "_";
    s.emplace_back(k + "delay_s", or_nan(e.delay_s));
    s.emplace_back(k + "rise_time_s", or_nan(e.rise_time_s));
    s.emplace_back(k + "overshoot_bar", or_nan(e.overshoot_Pa, kBar));
    s.emplace_back(k + "settling_s", or_nan(e.settling_s));
    s.emplace_back(k + "max_error_bar", e.max_error_Pa * kBar);
  }
  return out;
}

Evaluator duty_evaluator() {
  return [](const DesignPoint& point) {
    const PreparedDuty p =
        prepare_duty_case(point.resolved_case, "case " + std::to_string(point.index));
    return duty_outcome(control::run_duty(p.system, p.cycle, p.options));
  };
}

}  // namespace vdvp::studies

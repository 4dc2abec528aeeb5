#include "studies/sizing_study.hpp"

#include <algorithm>
#include <cmath>

#include "common/csv.hpp"
#include "common/error.hpp"
#include "common/json.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "studies/json_io.hpp"

namespace vdvp::studies {
namespace {

using nlohmann::json;

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

SizingBounds bounds(const JsonReader& r, const char* key, double lo, double hi) {
  const JsonReader b = r.object(key);
  b.only({"min", "max", "note"});
  SizingBounds out{b.number_in("min", lo, hi), b.number_in("max", lo, hi)};
  if (!(out.hi >= out.lo))
    throw InputError(r.path(key), "inverted bounds: min " + num(out.lo) + " > max " + num(out.hi) +
                                      " (the unit is in the key)");
  return out;
}

}  // namespace

const char* objective_name(SizingObjective o) {
  switch (o) {
    case SizingObjective::kLexicographic:
      return "lexicographic";
    case SizingObjective::kCost:
      return "cost";
    case SizingObjective::kCatalogue:
      return "catalogue";
  }
  return "?";
}

std::vector<CatalogueValve> read_valve_catalogue(const std::string& path) {
  const CsvTable t = read_csv_file(path, "valve catalogue");
  const char* required[] = {"name", "rated_flow_lpm_at_5bar", "bandwidth_hz",
                            "slew_limit_strokes_per_s", "provenance"};
  for (const char* c : required)
    if (t.find(c) < 0)
      throw InputError(path, std::string("missing column \"") + c +
                                 "\"; a catalogue has name, rated_flow_lpm_at_5bar, bandwidth_hz, "
                                 "slew_limit_strokes_per_s (0: none), provenance");
  std::vector<CatalogueValve> out;
  for (const CsvRow& row : t.rows) {
    CatalogueValve v;
    v.name = row.fields[t.find("name")];
    v.provenance = row.fields[t.find("provenance")];
    v.rated_flow_lpm_at_5bar = csv_number(t, row, t.find("rated_flow_lpm_at_5bar"));
    v.bandwidth_hz = csv_number(t, row, t.find("bandwidth_hz"));
    v.slew_limit_strokes_per_s = csv_number(t, row, t.find("slew_limit_strokes_per_s"));
    if (v.name.empty()) throw InputError(t.where(row), "column \"name\" is empty");
    if (!(v.rated_flow_lpm_at_5bar > 0) || !(v.bandwidth_hz > 0) ||
        !(v.slew_limit_strokes_per_s >= 0))
      throw InputError(t.where(row),
                       "rated_flow_lpm_at_5bar and bandwidth_hz must be > 0, "
                       "slew_limit_strokes_per_s >= 0");
    out.push_back(v);
  }
  if (out.empty()) throw InputError(path, "the catalogue has no valves");
  return out;
}

SizingStudy parse_sizing_study(const json& j, const std::string& path) {
  const JsonReader r(j, path);
  r.only({"name", "description", "note", "system", "cycle", "plant", "windows", "decision",
          "pi_tuning", "objective", "constraints", "scenarios", "optimiser", "curves",
          "verify_full_model", "ripple"});
  SizingStudy s;
  s.path = path;
  s.definition = j;
  s.name = r.string("name");
  s.description = r.string("description", "");
  s.base_duty = json::object();
  if (!j.contains("system")) throw InputError(path, "needs \"system\", a control system file");
  s.base_duty["system"] = j["system"];
  s.base_duty["cycle"] = r.string("cycle");
  s.base_duty["plant"] = r.string("plant", "simplified");
  if (s.base_duty["plant"] != "simplified" && s.base_duty["plant"] != "full")
    throw InputError(r.path("plant"), "expected \"simplified\" or \"full\"");
  s.ripple = r.string("ripple", "");
  if (!s.ripple.empty() && s.ripple != "stepped" && s.ripple != "harmonic")
    throw InputError(r.path("ripple"),
                     "expected \"stepped\" or \"harmonic\", got \"" + s.ripple + "\"");

  // The cycle: it must have events with targets to size against.
  const std::string cycle_path = resolve_path(s.base_duty["cycle"].get<std::string>(), path);
  const control::DutyCycle cycle = control::read_duty_cycle(cycle_path);
  if (cycle.events.empty())
    throw InputError(r.path("cycle"),
                     cycle_path + " has no events: the sizing constraints are per event");

  if (r.has("windows")) {
    for (const JsonReader& w : r.objects("windows")) {
      w.only({"from_s", "to_s", "note"});
      SizingStudy::Window win{w.number("from_s"), w.number("to_s")};
      if (!(win.to_s > win.from_s) || win.from_s < cycle.t_begin() || win.to_s > cycle.t_end())
        throw InputError(w.where(), "window [" + num(win.from_s) + ", " + num(win.to_s) +
                                        "] s must be non-empty and inside the cycle [" +
                                        num(cycle.t_begin()) + ", " + num(cycle.t_end()) + "] s");
      s.windows.push_back(win);
    }
    if (s.windows.empty())
      throw InputError(r.path("windows"), "empty: omit it for the whole cycle");
  }

  const JsonReader d = r.object("decision");
  d.only({"rated_flow_lpm_at_5bar", "bandwidth_hz", "slew_limit_strokes_per_s", "kp", "ki_per_s",
          "note"});
  s.rated_flow_lpm = bounds(d, "rated_flow_lpm_at_5bar", 1e-3, 1e4);
  s.bandwidth_hz = bounds(d, "bandwidth_hz", 0.1, 1e4);
  if (d.has("slew_limit_strokes_per_s"))
    s.slew_limit = bounds(d, "slew_limit_strokes_per_s", 1e-3, 1e6);
  if (d.has("kp")) s.kp = bounds(d, "kp", 0, 1e6);
  if (d.has("ki_per_s")) s.ki_per_s = bounds(d, "ki_per_s", 0, 1e6);
  if (r.has("pi_tuning")) {
    const JsonReader t = r.object("pi_tuning");
    t.only({"target_ms", "events", "note"});
    SizingPiTuning pt;
    pt.target_ms = t.number_in("target_ms", 0, 1e4, pt.target_ms);
    if (t.has("events")) {
      for (double e : t.numbers("events")) {
        if (e != std::floor(e) || e < 0 || e >= static_cast<double>(cycle.events.size()) ||
            cycle.events[static_cast<std::size_t>(e)].kind != control::EventKind::kPRefStep)
          throw InputError(t.path("events"),
                           "event " + num(e) + " is not the index of a p_ref_step of the cycle's " +
                               std::to_string(cycle.events.size()) + " events");
        pt.events.push_back(static_cast<int>(e));
      }
      if (pt.events.empty())
        throw InputError(t.path("events"), "empty: omit it for every constrained reference step");
    }
    if (s.kp || s.ki_per_s)
      throw InputError(r.path("pi_tuning"),
                       "the PI gains are either tuned per candidate or decision variables "
                       "(decision.kp / decision.ki_per_s), not both");
    s.pi_tuning = pt;
  }

  if (r.has("objective")) {
    const JsonReader o = r.object("objective");
    o.only({"type", "q0_lpm", "f0_hz", "a", "b", "file", "note"});
    const std::string type = o.string("type", "lexicographic");
    if (type == "lexicographic") {
      s.objective = SizingObjective::kLexicographic;
    } else if (type == "cost") {
      s.objective = SizingObjective::kCost;
      s.cost_q0_lpm = o.number_in("q0_lpm", 1e-6, 1e6, 25);
      s.cost_f0_hz = o.number_in("f0_hz", 1e-6, 1e6, 20);
      s.cost_a = o.number_in("a", 0, 10, 1);
      s.cost_b = o.number_in("b", 0, 10, 1);
    } else if (type == "catalogue") {
      s.objective = SizingObjective::kCatalogue;
      s.catalogue_path = resolve_path(o.string("file"), path);
      s.catalogue = read_valve_catalogue(s.catalogue_path);
    } else {
      throw InputError(
          o.path("type"),
          "expected \"lexicographic\", \"cost\" or \"catalogue\", got \"" + type + "\"");
    }
  }

  if (r.has("constraints")) {
    const JsonReader c = r.object("constraints");
    c.only({"event_targets", "max_time_outside_band_s", "max_time_below_floor_s",
            "oscillation_rms_bar_max", "gain_margin_db_min", "phase_margin_deg_min",
            "flow_gain_margin", "events", "note"});
    SizingConstraints& k = s.constraints;
    k.event_targets = c.boolean("event_targets", true);
    k.max_time_outside_band_s = c.number_in("max_time_outside_band_s", 0, 1e6, 0);
    k.max_time_below_floor_s = c.number_in("max_time_below_floor_s", 0, 1e6, 0);
    if (c.has("oscillation_rms_bar_max"))
      k.oscillation_rms_bar_max = c.number_in("oscillation_rms_bar_max", 0, 1e3);
    if (c.has("gain_margin_db_min"))
      k.gain_margin_db_min = c.number_in("gain_margin_db_min", 0, 100);
    if (c.has("phase_margin_deg_min"))
      k.phase_margin_deg_min = c.number_in("phase_margin_deg_min", 0, 180);
    k.flow_gain_margin = c.number_in("flow_gain_margin", 0, 100, 0);
    if (c.has("events")) {
      for (double e : c.numbers("events")) {
        if (e != std::floor(e) || e < 0 || e >= static_cast<double>(cycle.events.size()))
          throw InputError(c.path("events"), "event " + num(e) +
                                                 " is not an index of the cycle's " +
                                                 std::to_string(cycle.events.size()) + " events");
        k.events.push_back(static_cast<int>(e));
      }
      if (k.events.empty()) throw InputError(c.path("events"), "empty: omit it for every event");
    }
  }
  if (s.constraints.event_targets) {
    bool any = false;
    for (std::size_t i = 0; i < cycle.events.size(); ++i) {
      const control::CycleEvent& e = cycle.events[i];
      const bool chosen = s.constraints.events.empty() ||
                          std::count(s.constraints.events.begin(), s.constraints.events.end(),
                                     static_cast<int>(i)) > 0;
      any =
          any || (chosen && (e.targets.rise_time_s || e.targets.delay_s || e.targets.overshoot_Pa));
    }
    if (!any)
      throw InputError(r.path("cycle"), cycle_path +
                                            ": no event states a rise-time, delay or overshoot "
                                            "target (constraints.event_targets is on)");
  }

  if (j.contains("scenarios")) {
    if (!j["scenarios"].is_object())
      throw InputError(r.path("scenarios"), "must be an object (control/io/scenario_io)");
    s.scenarios = j["scenarios"];
  }

  if (r.has("optimiser")) {
    const JsonReader o = r.object("optimiser");
    o.only({"seed", "batch_size", "global", "polish", "max_evaluations", "flow_tolerance_lpm",
            "bandwidth_tolerance_hz", "note"});
    SizingOptimiser& p = s.optimiser;
    p.seed = static_cast<uint64_t>(o.integer("seed", 0, 2000000000, 1));
    p.batch_size = o.integer("batch_size", 0, 100000, 16);
    p.global = o.string("global", "bisection");
    p.polish = o.string("polish", "LN_COBYLA");
    p.max_evaluations = o.integer("max_evaluations", 1, 1000000, 200);
    p.flow_tolerance_lpm = o.number_in("flow_tolerance_lpm", 1e-6, 1e4, 0.5);
    p.bandwidth_tolerance_hz = o.number_in("bandwidth_tolerance_hz", 1e-6, 1e4, 1.0);
    if (p.global != "bisection" && p.global.rfind("GN_", 0) != 0 && p.global.rfind("LN_", 0) != 0)
      throw InputError(
          o.path("global"),
          "expected \"bisection\" or a derivative-free NLopt name (GN_*, LN_*), got \"" + p.global +
              "\"");
    if (p.polish != "none" && p.polish.rfind("LN_", 0) != 0)
      throw InputError(o.path("polish"),
                       "expected \"none\" or a local derivative-free NLopt name (LN_*), got \"" +
                           p.polish + "\"");
  }
  if (r.has("curves")) {
    const JsonReader c = r.object("curves");
    c.only({"flow_points", "bandwidth_points", "note"});
    s.curves.flow_points = c.integer("flow_points", 0, 1000, 5);
    s.curves.bandwidth_points = c.integer("bandwidth_points", 0, 1000, 5);
  }
  s.verify_full_model = r.boolean("verify_full_model", true);
  return s;
}

SizingStudy load_sizing_study(const std::string& path) {
  return parse_sizing_study(read_json_file(path, "sizing study"), path);
}

}  // namespace vdvp::studies

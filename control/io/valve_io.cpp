#include "control/io/valve_io.hpp"

#include <filesystem>

#include "common/error.hpp"
#include "common/json.hpp"
#include "common/units.hpp"

namespace vdvp::control {

namespace {

// A value given plainly or as {"value": ..., "source": "..."} (the shipped files).
bool is_sourced(const JsonReader& r, const char* key) {
  return r.has(key) && r.raw().at(key).is_object();
}

double number_in(const JsonReader& r, const char* key, double lo, double hi) {
  if (!is_sourced(r, key)) return r.number_in(key, lo, hi);
  const JsonReader v = r.object(key);
  v.only({"value", "source"});
  v.string("source");
  return v.number_in("value", lo, hi);
}

double number_in(const JsonReader& r, const char* key, double lo, double hi, double fallback) {
  return r.has(key) ? number_in(r, key, lo, hi) : fallback;
}

std::string string_of(const JsonReader& r, const char* key, const std::string& fallback) {
  if (!r.has(key)) return fallback;
  if (!is_sourced(r, key)) return r.string(key);
  const JsonReader v = r.object(key);
  v.only({"value", "source"});
  v.string("source");
  return v.string("value");
}

ValveSet parse_valve_object(const nlohmann::json& j, const std::string& where) {
  const JsonReader r(j, where);
  r.only({"name", "description", "source", "note", "amplifier", "spool", "deadband", "metering",
          "datasheet"});
  ValveSet s;
  s.where = where;
  s.name = r.string("name", "");
  s.description = r.string("description", "");
  EhValveParams& p = s.params;

  // Amplifier (8.5): absent or "unity" is the unity gain of L1717.
  p.amp_f_hz = 0.0;
  if (r.has("amplifier")) {
    const auto& a = j.at("amplifier");
    if (a.is_string()) {
      if (a.get<std::string>() != "unity")
        throw InputError(r.path("amplifier"),
                         "expected an object or \"unity\", got \"" + a.get<std::string>() + "\"");
    } else {
      const JsonReader ar = r.object("amplifier");
      ar.only({"natural_frequency_hz", "damping_ratio", "note"});
      p.amp_f_hz = number_in(ar, "natural_frequency_hz", 1e-3, 1e6);
      p.amp_zeta = number_in(ar, "damping_ratio", 1e-3, 10.0);
    }
  }

  const JsonReader sp = r.object("spool");  // 8.6
  sp.only({"natural_frequency_hz", "damping_ratio", "slew_rate_stroke_per_s", "note"});
  p.spool_f_hz = number_in(sp, "natural_frequency_hz", 1e-3, 1e5);
  p.spool_zeta = number_in(sp, "damping_ratio", 1e-3, 10.0);
  p.slew_rate = number_in(sp, "slew_rate_stroke_per_s", 0.0, 1e6, 0.0);

  const JsonReader db = r.object("deadband");  // 8.9
  db.only({"half_width_stroke", "form", "note"});
  p.deadband = number_in(db, "half_width_stroke", 0.0, 0.49);
  const std::string form = string_of(db, "form", "jump");
  if (form == "jump") {
    p.deadband_form = DeadbandForm::kJump;
  } else if (form == "shifted_overlap") {
    p.deadband_form = DeadbandForm::kShiftedOverlap;
  } else {
    throw InputError(db.path("form"),
                     "expected \"jump\" or \"shifted_overlap\", got \"" + form + "\"");
  }

  // 8.10-8.12, rated per metering edge; the area follows by the one conversion set.
  const JsonReader m = r.object("metering");
  m.only({"rated_flow_lpm", "flow_gain_lpm_per_bar", "rated_pressure_drop_bar",
          "rating_density_kg_per_m3", "switch_gain_per_stroke", "tank_pressure_gauge_bar",
          "transition_pressure_pa", "note"});
  if (m.has("rated_flow_lpm") == m.has("flow_gain_lpm_per_bar"))
    throw InputError(m.where(),
                     "give exactly one of rated_flow_lpm or flow_gain_lpm_per_bar (at "
                     "rated_pressure_drop_bar per metering edge)");
  s.rated_dp = units::bar_to_pa(number_in(m, "rated_pressure_drop_bar", 0.01, 1000.0));
  s.rating_density = number_in(m, "rating_density_kg_per_m3", 100.0, 2000.0, 850.0);
  if (m.has("rated_flow_lpm")) {
    s.rated_flow = units::lpm_to_m3_per_s(number_in(m, "rated_flow_lpm", 1e-3, 1e4));
  } else {
    const double k = number_in(m, "flow_gain_lpm_per_bar", 1e-4, 1e3);
    s.rated_flow = units::lpm_to_m3_per_s(k * units::pa_to_bar(s.rated_dp));
  }
  p.area = metering_area(s.rated_flow, s.rated_dp, s.rating_density);
  p.switch_gain = number_in(m, "switch_gain_per_stroke", 1.0, 1e6, 100.0);
  p.p_tank_gauge = units::bar_to_pa(number_in(m, "tank_pressure_gauge_bar", -1.0, 100.0, 0.0));
  p.dp_transition = number_in(m, "transition_pressure_pa", 1e-6, 1e6, 1.0);

  if (r.has("datasheet")) {
    const JsonReader d = r.object("datasheet");
    for (auto it = j.at("datasheet").begin(); it != j.at("datasheet").end(); ++it)
      s.datasheet[it.key()] = number_in(d, it.key().c_str(), -1e12, 1e12);
  }
  if (const std::string e = p.IsValid(); !e.empty()) throw InputError(where, e);
  return s;
}

}  // namespace

ValveSet parse_valve(const nlohmann::json& v, const std::string& where,
                     const std::string& base_dir) {
  if (v.is_string()) {
    std::filesystem::path f = v.get<std::string>();
    if (f.is_relative()) f = std::filesystem::path(base_dir) / f;
    return load_valve(f.string());
  }
  return parse_valve_object(v, where);
}

ValveSet load_valve(const std::string& path) {
  const nlohmann::json j = read_json_file(path, "valve parameter set");
  return parse_valve_object(j, path);
}

PiParams parse_pi_controller(const nlohmann::json& j, const std::string& where) {
  const JsonReader r(j, where);
  r.only({"type", "kp", "ki_per_s", "anti_windup", "u_limit", "tracking_time_s", "integral_initial",
          "note", "source", "tuning"});
  if (const std::string t = string_of(r, "type", ""); t != "pi")
    throw InputError(r.path("type"), "expected \"pi\", got \"" + t + "\"");
  PiParams p;
  p.kp = number_in(r, "kp", 0.0, 1e6, p.kp);
  p.ki = number_in(r, "ki_per_s", 1e-9, 1e9, p.ki);
  const std::string aw = string_of(r, "anti_windup", "none");
  if (aw == "none") {
    p.anti_windup = AntiWindup::kNone;
  } else if (aw == "back_calculation") {
    p.anti_windup = AntiWindup::kBackCalculation;
  } else {
    throw InputError(r.path("anti_windup"),
                     "expected \"none\" or \"back_calculation\", got \"" + aw + "\"");
  }
  p.u_limit = number_in(r, "u_limit", 1e-6, 1e3, p.u_limit);
  p.tracking_time = number_in(r, "tracking_time_s", 0.0, 1e6, 0.0);
  p.integral_initial = number_in(r, "integral_initial", -1e3, 1e3, 0.0);
  if (const std::string e = p.IsValid(); !e.empty()) throw InputError(where, e);
  return p;
}

}  // namespace vdvp::control

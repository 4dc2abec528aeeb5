#include "control/io/system_io.hpp"

#include <filesystem>
#include <memory>

#include "common/error.hpp"
#include "common/json.hpp"
#include "common/units.hpp"
#include "control/io/baseline_io.hpp"
#include "control/io/fblz_io.hpp"
#include "control/io/plant_io.hpp"
#include "control/io/valve_io.hpp"
#include "engine/geometry.hpp"
#include "engine/io/pump_io.hpp"

namespace vdvp::control {

namespace {

std::string resolve(const std::string& p, const std::string& base_dir) {
  const std::filesystem::path f(p);
  return (f.is_absolute() || base_dir.empty() ? f : std::filesystem::path(base_dir) / f)
      .lexically_normal()
      .string();
}

// "pump": a pump file, or {"file": ..., "adjustment": {...}, "note"}: the file with its adjustment
// section patched (RFC 7396 merge), e.g. a calibrated control chamber, checked like the file.
engine::Pump read_pump(const JsonReader& r, const std::string& base_dir) {
  const nlohmann::json& p = r.raw().at("pump");
  if (p.is_string()) return engine::load_pump(resolve(p.get<std::string>(), base_dir));
  const JsonReader o = r.object("pump");
  o.only({"file", "adjustment", "note"});
  const std::string file = resolve(o.string("file"), base_dir);
  nlohmann::json j = read_json_file(file, "pump");
  if (o.has("adjustment")) {
    if (!o.raw().at("adjustment").is_object())
      throw InputError(o.path("adjustment"), "expected an object patching the pump's adjustment");
    if (!j.contains("adjustment"))
      throw InputError(file, "no \"adjustment\" section to patch (from " + r.where() + ")");
    j["adjustment"].merge_patch(o.raw().at("adjustment"));
  }
  return engine::parse_pump(j, file + " as patched by " + o.where(),
                            std::filesystem::path(file).parent_path().string());
}

}  // namespace

DutySystem parse_duty_system(const nlohmann::json& j, const std::string& where,
                             const std::string& base_dir) {
  const JsonReader r(j, where);
  r.only({"name", "description", "note", "pump", "surrogates", "plant", "valve", "controller",
          "limits"});
  DutySystem s;
  s.where = where;
  s.name = r.string("name", std::filesystem::path(where).stem().string());
  s.description = r.string("description", "");
  s.pump = std::make_shared<const engine::Pump>(read_pump(r, base_dir));
  if (r.has("surrogates")) {
    s.surrogate_source = resolve(r.string("surrogates"), base_dir);
    s.surrogates = load_plant_surrogates(s.surrogate_source, *s.pump);
  }
  if (r.has("plant")) s.plant = parse_plant_options(r.raw().at("plant"), r.path("plant"));
  if (r.has("limits")) {
    const JsonReader l = r.object("limits");
    l.only({"oscillation_rms_bar", "note"});
    s.oscillation_limit_Pa = units::bar_to_pa(l.number_in(
        "oscillation_rms_bar", 1e-6, 1e3, kDefaultOscillationLimitPa / units::kPaPerBar));
  }

  const JsonReader c = r.object("controller");
  const std::string type = c.string("type");
  if (type == "baseline") {
    s.controller = ControllerKind::kBaseline;
    s.baseline = parse_baseline_params(c, base_dir);
    s.schedules = read_baseline_schedules(s.baseline.schedules_path);
    if (r.has("valve"))
      throw InputError(r.path("valve"),
                       "the baseline block has its own valves (V1-V3); an "
                       "electrohydraulic \"valve\" goes with pi or fblz");
  } else if (type == "pi" || type == "fblz") {
    if (!r.has("valve")) throw InputError(where, "controller " + type + " needs a \"valve\"");
    const ValveSet v = parse_valve(r.raw().at("valve"), r.path("valve"), base_dir);
    s.valve = v.params;
    s.valve_name = v.name;
    if (type == "pi") {
      s.controller = ControllerKind::kPi;
      s.pi = parse_pi_controller(c.raw(), c.where());
    } else {
      // The controller's models of the pump and valve come from their sections (Ch. 9
      // linearises the plant it is given); the controller section may override them.
      s.controller = ControllerKind::kFblz;
      FblzParams d;
      const engine::Pump& pump = *s.pump;
      d.adjustment = pump.adjustment;
      d.beta_max = pump.geometry.beta_max;
      d.displacement_m3_per_rev = engine::displacement(pump.geometry, pump.geometry.beta_max);
      d.valve.omega = 2 * units::kPi * v.params.spool_f_hz;
      d.valve.zeta = v.params.spool_zeta;
      d.valve.area = v.params.area;
      d.valve.rho = v.rating_density;
      s.fblz = parse_fblz(c.raw(), c.where(), d);
    }
  } else {
    throw InputError(c.path("type"),
                     "expected \"baseline\", \"pi\" or \"fblz\", got \"" + type + "\"");
  }
  return s;
}

DutySystem load_duty_system(const std::string& path) {
  const nlohmann::json j = read_json_file(path, "control system");
  return parse_duty_system(j, path, std::filesystem::path(path).parent_path().string());
}

}  // namespace vdvp::control

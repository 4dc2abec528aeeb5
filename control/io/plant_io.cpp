#include "control/io/plant_io.hpp"

#include "common/error.hpp"
#include "common/json.hpp"
#include "common/units.hpp"
#include "engine/io/surrogate_io.hpp"

namespace vdvp::control {

PlantOptions parse_plant_options(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected an object");
  const JsonReader r(j, where);
  r.only({"line_volume_cc", "load", "pivot", "m1", "ripple", "note"});
  PlantOptions o;
  o.line_volume = units::cc_to_m3(r.number_in("line_volume_cc", 0.0, 1e5, 0.0));
  if (r.has("load")) {
    const JsonReader l = r.object("load");
    const std::string type = l.string("type");
    if (type == "cycle") {
      l.only({"type", "note"});
      o.load = PlantLoad::kCycle;
    } else if (type == "impedance_8_23") {
      l.only({"type", "note"});
      o.load = PlantLoad::kImpedance823;
    } else if (type == "resistance") {
      l.only({"type", "r_line_bar_per_lpm", "note"});
      o.load = PlantLoad::kResistance;
      if (!l.has("r_line_bar_per_lpm"))
        throw InputError(l.path("r_line_bar_per_lpm"),
                         "missing required key (R_Line of 8.15 in bar per L/min, > 0)");
      const double r_bar = l.number_in("r_line_bar_per_lpm", 1e-6, 1e4);
      o.r_line = r_bar * units::kPaPerBar / units::kM3sPerLpm;
    } else {
      throw InputError(l.path("type"),
                       "expected cycle, impedance_8_23 or resistance, got \"" + type + "\"");
    }
  }
  const std::string pivot = r.string("pivot", "solid");
  if (pivot == "solid")
    o.pivot = PivotLeakage::kSolid;
  else if (pivot == "grooved")
    o.pivot = PivotLeakage::kGrooved;
  else
    throw InputError(r.path("pivot"), "expected solid or grooved, got \"" + pivot + "\"");
  const std::string m1 = r.string("m1", "ripple");
  if (m1 == "ripple")
    o.m1 = M1Mode::kRipple;
  else if (m1 == "mean_only")
    o.m1 = M1Mode::kMeanOnly;
  else
    throw InputError(r.path("m1"), "expected ripple or mean_only, got \"" + m1 + "\"");
  const std::string ripple = r.string("ripple", "stepped");
  if (ripple == "stepped")
    o.ripple = RippleMode::kStepped;
  else if (ripple == "harmonic")
    o.ripple = RippleMode::kHarmonic;
  else
    throw InputError(r.path("ripple"), "expected stepped or harmonic, got \"" + ripple + "\"");
  if (o.ripple == RippleMode::kHarmonic && o.m1 != M1Mode::kRipple)
    throw InputError(r.path("ripple"), "harmonic needs \"m1\": \"ripple\" (mean_only has none)");
  if (const std::string e = o.IsValid(); !e.empty()) throw InputError(where, e);
  return o;
}

engine::PlantSurrogates load_plant_surrogates(const std::string& path, const engine::Pump& pump) {
  const engine::SurrogateFile f = engine::load_surrogates(path);
  engine::PlantSurrogates s(f);
  check_surrogates_for_pump(s, pump, path);
  return s;
}

}  // namespace vdvp::control

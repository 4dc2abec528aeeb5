#pragma once
// Reading a pump definition (engineering units, unit in the key) into the engine's typed structs,
// and writing the sub-models back. The engine core never sees JSON; this is the one place that
// does. Every error names the file and the key path.
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/adjustment.hpp"
#include "engine/oil.hpp"
#include "engine/port_plate.hpp"
#include "engine/pump.hpp"

namespace vdvp::engine {

// `where` names the file (or "inline pump") for messages; `base_dir` resolves relative paths
// such as an area CSV or a fitted spring file.
Pump parse_pump(const nlohmann::json& j, const std::string& where, const std::string& base_dir);
Pump load_pump(const std::string& path);

// {"model": "progressive", "a_N_per_mm", "b_N_per_mm", "c_per_rad", "d"} (6.7) or
// {"model": "linear", "k_N_per_mm"}.
SpringModel parse_spring(const nlohmann::json& j, const std::string& where);
nlohmann::json to_json(const SpringModel& s);
// {"pivot": {...} | null, "case_drain": {...}} (6.14-6.19).
LeakageModel parse_leakage(const nlohmann::json& j, const std::string& where);
nlohmann::json to_json(const LeakageModel& l);

// {"model":"hlp32"} or
// {"model":"constant","density_kg_m3":..,"bulk_modulus_bar":..,"viscosity_cP":..}.
// Unknown model, missing or unknown key, wrong type, non-positive value -> InputError naming
// where and the key.
std::shared_ptr<const OilModel> make_oil(const nlohmann::json& j, const std::string& where);
nlohmann::json to_json(const OilModel& oil);  // inverse of make_oil (for result provenance)

// {"suction":{"start_deg","end_deg","radial_width_mm","mean_radius_mm","max_area_mm2"},
//  "delivery":{...}, "relief_grooves":[{"port":"delivery"|"suction","tip_angle_deg",
//  "length_deg","area_mm2","ramp_deg"}], "vane_half_angle_deg"}. "relief_grooves" may be
// omitted (no grooves). Missing or unknown keys, wrong types and IsValid() failures throw
// InputError(where, ...) naming the key.
PortPlate parse_port_plate(const nlohmann::json& j, const std::string& where);
nlohmann::json to_json(const PortPlate& p);

}  // namespace vdvp::engine

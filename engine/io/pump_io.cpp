#include "engine/io/pump_io.hpp"

#include <cmath>
#include <filesystem>

#include "common/error.hpp"
#include "common/json.hpp"
#include "common/units.hpp"
#include "engine/io/area_csv.hpp"
#include "engine/io/input_ranges.hpp"
#include "engine/io/port_checks.hpp"

namespace vdvp::engine {

namespace {

using namespace units;

PumpGeometry parse_geometry(const JsonReader& r) {
  r.only({"l_mm", "L_mm", "R_mm", "r_mm", "vane_height_mm", "vane_width_mm", "vane_length_mm",
          "vane_density_kg_m3", "dc_spans_deg", "dead_volume_mm3", "beta_max_deg", "beta_min_deg",
          "note"});
  PumpGeometry g;
  g.l = mm_to_m(ranged_number(r, "l_mm", "pump.geometry.l_mm"));
  g.L = mm_to_m(ranged_number(r, "L_mm", "pump.geometry.L_mm"));
  g.R = mm_to_m(ranged_number(r, "R_mm", "pump.geometry.R_mm"));
  g.r = mm_to_m(ranged_number(r, "r_mm", "pump.geometry.r_mm"));
  g.H = mm_to_m(ranged_number(r, "vane_height_mm", "pump.geometry.vane_height_mm"));
  g.w = mm_to_m(ranged_number(r, "vane_width_mm", "pump.geometry.vane_width_mm"));
  g.l_v = mm_to_m(ranged_number(r, "vane_length_mm", "pump.geometry.vane_length_mm"));
  const double rho_v =
      ranged_number(r, "vane_density_kg_m3", "pump.geometry.vane_density_kg_m3", 7850);
  g.vane_mass = rho_v * g.w * g.H * g.l_v;
  g.dead_volume =
      mm3_to_m3(ranged_number(r, "dead_volume_mm3", "pump.geometry.dead_volume_mm3", 0));
  for (double span : r.numbers("dc_spans_deg")) {
    if (!(span > 0 && span < 360))
      throw InputError(r.path("dc_spans_deg"), "every span must be in (0, 360) deg");
    g.alpha.push_back(deg_to_rad(0.5 * span));
  }
  g.offset = centroid_offsets(g.alpha);
  g.beta_max = deg_to_rad(ranged_number(r, "beta_max_deg", "pump.geometry.beta_max_deg"));
  g.beta_min = deg_to_rad(ranged_number(r, "beta_min_deg", "pump.geometry.beta_min_deg", 0.0));
  if (const std::string e = g.IsValid(); !e.empty()) throw InputError(r.where(), e);
  return g;
}

// A sub-model given as a file path (e.g. the output of `vdvp fit spring`) is read from base_dir.
nlohmann::json inline_or_file(const nlohmann::json& v, const std::string& where,
                              const std::string& base_dir) {
  if (!v.is_string()) return v;
  std::filesystem::path f = v.get<std::string>();
  if (f.is_relative()) f = std::filesystem::path(base_dir) / f;
  return read_json_file(f.string(), "the file named by " + where);
}

void parse_adjustment(const JsonReader& r, AdjustmentSystem& a, const std::string& base_dir) {
  r.only({"stator_inertia_kg_m2", "damping_kg_m2_per_s", "spring_arm_mm", "spring_free_length_mm",
          "spring_length_at_zero_mm", "spring", "k_stop_Nm_per_rad", "tau_rc_m3", "tau_sc_m3",
          "control_chamber", "spring_chamber", "leakage", "note"});
  a.I_S = ranged_number(r, "stator_inertia_kg_m2", "pump.adjustment.stator_inertia_kg_m2");
  a.C_S = ranged_number(r, "damping_kg_m2_per_s", "pump.adjustment.damping_kg_m2_per_s");
  a.b_L = mm_to_m(ranged_number(r, "spring_arm_mm", "pump.adjustment.spring_arm_mm"));
  a.l_f =
      mm_to_m(ranged_number(r, "spring_free_length_mm", "pump.adjustment.spring_free_length_mm"));
  a.l_0 = mm_to_m(
      ranged_number(r, "spring_length_at_zero_mm", "pump.adjustment.spring_length_at_zero_mm"));
  if (!r.has("spring")) throw InputError(r.path("spring"), "missing required key");
  a.spring = parse_spring(inline_or_file(r.raw().at("spring"), r.path("spring"), base_dir),
                          r.path("spring"));
  a.k_stop = ranged_number(r, "k_stop_Nm_per_rad", "pump.adjustment.k_stop_Nm_per_rad", a.k_stop);
  a.tau_rc = ranged_number(r, "tau_rc_m3", "pump.adjustment.tau_rc_m3");
  a.tau_sc = ranged_number(r, "tau_sc_m3", "pump.adjustment.tau_sc_m3", a.tau_sc);
  const JsonReader cc = r.object("control_chamber");
  cc.only({"V0_cc", "dV_dbeta_cc_per_rad", "note"});
  a.V_D0 = cc_to_m3(ranged_number(cc, "V0_cc", "pump.adjustment.control_chamber.V0_cc"));
  a.dVD_dbeta = cc_to_m3(ranged_number(cc, "dV_dbeta_cc_per_rad",
                                       "pump.adjustment.control_chamber.dV_dbeta_cc_per_rad"));
  const JsonReader sc = r.object("spring_chamber");
  sc.only({"V0_cc", "dV_dbeta_cc_per_rad", "note"});
  a.V_SC0 = cc_to_m3(ranged_number(sc, "V0_cc", "pump.adjustment.spring_chamber.V0_cc"));
  a.dVSC_dbeta = cc_to_m3(ranged_number(sc, "dV_dbeta_cc_per_rad",
                                        "pump.adjustment.spring_chamber.dV_dbeta_cc_per_rad"));
  if (r.has("leakage"))
    a.leakage = parse_leakage(inline_or_file(r.raw().at("leakage"), r.path("leakage"), base_dir),
                              r.path("leakage"));
  if (const std::string e = a.IsValid(); !e.empty()) throw InputError(r.where(), e);
}

Kidney parse_kidney(const JsonReader& r) {
  r.only({"start_deg", "end_deg", "radial_width_mm", "mean_radius_mm", "max_area_mm2"});
  Kidney k;
  k.start_rad = r.number("start_deg") * kRadPerDeg;
  k.end_rad = r.number("end_deg") * kRadPerDeg;
  k.radial_width_m = r.number("radial_width_mm") / kMmPerM;
  k.mean_radius_m = r.number("mean_radius_mm") / kMmPerM;
  k.max_area_m2 = r.number("max_area_mm2") / kMm2PerM2;
  return k;
}

nlohmann::json kidney_json(const Kidney& k) {
  return {{"start_deg", k.start_rad / kRadPerDeg},
          {"end_deg", k.end_rad / kRadPerDeg},
          {"radial_width_mm", k.radial_width_m * kMmPerM},
          {"mean_radius_mm", k.mean_radius_m * kMmPerM},
          {"max_area_mm2", k.max_area_m2 * kMm2PerM2}};
}

double positive(const JsonReader& r, const char* key) {
  const double x = r.number(key);
  if (!(x > 0.0)) throw InputError(r.path(key), "must be > 0");
  return x;
}

// {"speed_rpm": [lo, hi], "p_out_bar": [lo, hi], ...}: any subset of the operating-point keys.
OperatingRange parse_operating_range(const JsonReader& r) {
  static const char* const kKeys[] = {"speed_rpm", "p_out_bar", "displacement_fraction",
                                      "temperature_C", "air_fraction"};
  r.only(
      {"speed_rpm", "p_out_bar", "displacement_fraction", "temperature_C", "air_fraction", "note"});
  OperatingRange o;
  for (const char* k : kKeys) {
    if (!r.has(k)) continue;
    const std::vector<double> v = r.numbers(k);
    if (v.size() != 2 || !(v[0] <= v[1]))
      throw InputError(r.path(k), "expected [lo, hi] with lo <= hi");
    o.limits.push_back({k, {v[0], v[1]}});
  }
  return o;
}

}  // namespace

Pump parse_pump(const nlohmann::json& j, const std::string& where, const std::string& base_dir) {
  JsonReader r(j, where);
  r.only({"name", "note", "notes", "geometry", "ports", "area_file", "oil", "flow", "lines",
          "adjustment", "operating_range"});
  Pump p;
  p.fingerprint = j.dump();
  p.name = r.string("name", "unnamed");
  p.geometry = parse_geometry(r.object("geometry"));
  if (r.has("ports") == r.has("area_file"))
    throw InputError(where,
                     "give exactly one of 'ports' (parametric port plate) or 'area_file' (CSV)");
  if (r.has("ports")) {
    p.ports = parse_port_plate(j.at("ports"), r.path("ports"));
    // A chamber open to both kidneys at once short-circuits delivery to suction (Q_A < 0).
    if (const std::string e = bridging_error(p.ports, p.geometry.alpha); !e.empty())
      throw InputError(r.path("geometry.dc_spans_deg"), e);
  } else {
    p.has_port_plate = false;
    std::filesystem::path f = r.string("area_file");
    if (f.is_relative()) f = std::filesystem::path(base_dir) / f;
    auto table = std::make_shared<AreaTable>(read_area_csv(f.string(), p.geometry.n_dc()));
    table->validate(f.string());
    p.area_file = table;
  }
  p.oil = make_oil(r.has("oil") ? j.at("oil") : nlohmann::json{{"model", "hlp32"}}, r.path("oil"));
  if (r.has("flow")) {
    const JsonReader f = r.object("flow");
    f.only({"discharge_coefficient", "tanh_scale_Pa", "p_floor_bar_abs", "floor_band_bar", "note"});
    p.flow.discharge_coefficient =
        ranged_number(f, "discharge_coefficient", "pump.flow.discharge_coefficient", 0.6);
    p.flow.tanh_scale = ranged_number(f, "tanh_scale_Pa", "pump.flow.tanh_scale_Pa", 1.0);
    p.flow.p_floor =
        bar_to_pa(ranged_number(f, "p_floor_bar_abs", "pump.flow.p_floor_bar_abs", 0.3));
    p.flow.floor_band =
        bar_to_pa(ranged_number(f, "floor_band_bar", "pump.flow.floor_band_bar", 0.02));
  }
  const JsonReader l = r.object("lines");
  l.only({"delivery_port_volume_cc", "suction_port_volume_cc", "A_load_mm2", "A_filter_mm2",
          "p_tank_bar_abs", "note"});
  p.lines.V_HP =
      cc_to_m3(ranged_number(l, "delivery_port_volume_cc", "pump.lines.delivery_port_volume_cc"));
  p.lines.V_LP =
      cc_to_m3(ranged_number(l, "suction_port_volume_cc", "pump.lines.suction_port_volume_cc"));
  p.lines.A_load = mm2_to_m2(ranged_number(l, "A_load_mm2", "pump.lines.A_load_mm2"));
  p.lines.A_filter = mm2_to_m2(ranged_number(l, "A_filter_mm2", "pump.lines.A_filter_mm2"));
  p.lines.p_tank = bar_to_pa(
      ranged_number(l, "p_tank_bar_abs", "pump.lines.p_tank_bar_abs", pa_to_bar(kAtmosphere)));
  parse_adjustment(r.object("adjustment"), p.adjustment, base_dir);
  if (r.has("operating_range"))
    p.operating_range = parse_operating_range(r.object("operating_range"));
  // (6.9), (6.11): both chamber volumes must stay positive over the whole stroke.
  const AdjustmentSystem& a = p.adjustment;
  for (double b : {p.geometry.beta_min, p.geometry.beta_max}) {
    if (a.V_D0 + a.dVD_dbeta * b <= 0)
      throw InputError(r.path("adjustment.control_chamber"),
                       "V0_cc + dV_dbeta_cc_per_rad * beta must stay > 0 over the stroke; it is " +
                           std::to_string(m3_to_cc(a.V_D0 + a.dVD_dbeta * b)) +
                           " cc at beta = " + std::to_string(rad_to_deg(b)) + " deg");
    if (a.V_SC0 + a.dVSC_dbeta * b <= 0)
      throw InputError(r.path("adjustment.spring_chamber"),
                       "V0_cc + dV_dbeta_cc_per_rad * beta must stay > 0 over the stroke; it is " +
                           std::to_string(m3_to_cc(a.V_SC0 + a.dVSC_dbeta * b)) +
                           " cc at beta = " + std::to_string(rad_to_deg(b)) + " deg");
  }
  return p;
}

Pump load_pump(const std::string& path) {
  return parse_pump(read_json_file(path, "pump file"), path,
                    std::filesystem::path(path).parent_path().string());
}

SpringModel parse_spring(const nlohmann::json& j, const std::string& where) {
  JsonReader r(j, where);
  SpringModel s;
  const std::string model = r.string("model");
  if (model == "progressive") {
    r.only({"model", "a_N_per_mm", "b_N_per_mm", "c_per_rad", "d", "note"});
    s.kind = SpringModel::Kind::kProgressive;
    s.a = n_per_mm_to_n_per_m(ranged_number(r, "a_N_per_mm", "pump.adjustment.spring.a_N_per_mm"));
    s.b = n_per_mm_to_n_per_m(ranged_number(r, "b_N_per_mm", "pump.adjustment.spring.b_N_per_mm"));
    s.c = ranged_number(r, "c_per_rad", "pump.adjustment.spring.c_per_rad");
    s.d = ranged_number(r, "d", "pump.adjustment.spring.d");
  } else if (model == "linear") {
    r.only({"model", "k_N_per_mm", "note"});
    s.kind = SpringModel::Kind::kLinear;
    s.k_linear =
        n_per_mm_to_n_per_m(ranged_number(r, "k_N_per_mm", "pump.adjustment.spring.k_N_per_mm"));
  } else {
    throw InputError(r.path("model"),
                     "expected \"progressive\" or \"linear\", got \"" + model + "\"");
  }
  if (const std::string e = s.IsValid(); !e.empty()) throw InputError(where, e);
  return s;
}

nlohmann::json to_json(const SpringModel& s) {
  if (s.kind == SpringModel::Kind::kLinear)
    return {{"model", "linear"}, {"k_N_per_mm", n_per_m_to_n_per_mm(s.k_linear)}};
  return {{"model", "progressive"},
          {"a_N_per_mm", n_per_m_to_n_per_mm(s.a)},
          {"b_N_per_mm", n_per_m_to_n_per_mm(s.b)},
          {"c_per_rad", s.c},
          {"d", s.d}};
}

LeakageModel parse_leakage(const nlohmann::json& j, const std::string& where) {
  JsonReader r(j, where);
  r.only({"pivot", "case_drain", "note"});
  LeakageModel l;
  if (r.has("pivot")) {
    if (r.raw().at("pivot").is_null()) {
      l.pivot_enabled = false;  // a solid pivot pin (Ch. 8): no control chamber leakage
    } else {
      JsonReader p = r.object("pivot");
      p.only({"c1_log10mu_cubic", "c2_mu_quadratic", "enabled", "note"});
      l.pivot_enabled = p.boolean("enabled", true);
      if (p.has("c1_log10mu_cubic")) {
        const auto v = p.numbers("c1_log10mu_cubic");
        if (v.size() != 4) throw InputError(p.path("c1_log10mu_cubic"), "expected 4 coefficients");
        for (int i = 0; i < 4; ++i) l.c1[i] = v[i];
      }
      if (p.has("c2_mu_quadratic")) {
        const auto v = p.numbers("c2_mu_quadratic");
        if (v.size() != 3) throw InputError(p.path("c2_mu_quadratic"), "expected 3 coefficients");
        for (int i = 0; i < 3; ++i) l.c2[i] = v[i];
      }
    }
  }
  if (r.has("case_drain")) {
    JsonReader c = r.object("case_drain");
    c.only({"c3", "c4", "note"});
    l.c3 = ranged_number(c, "c3", "pump.adjustment.leakage.case_drain.c3", l.c3);
    l.c4 = ranged_number(c, "c4", "pump.adjustment.leakage.case_drain.c4", l.c4);
  }
  return l;
}

nlohmann::json to_json(const LeakageModel& l) {
  nlohmann::json j;
  j["pivot"] = {{"enabled", l.pivot_enabled},
                {"c1_log10mu_cubic", {l.c1[0], l.c1[1], l.c1[2], l.c1[3]}},
                {"c2_mu_quadratic", {l.c2[0], l.c2[1], l.c2[2]}}};
  j["case_drain"] = {{"c3", l.c3}, {"c4", l.c4}};
  return j;
}

std::shared_ptr<const OilModel> make_oil(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object())
    throw InputError(where, "oil must be an object, got " + std::string(j.type_name()));
  const JsonReader r(j, where);
  const std::string model = r.string("model");
  if (model == "hlp32") {
    r.only({"model"});
    return std::make_shared<const Hlp32Oil>();
  }
  if (model == "constant") {
    r.only({"model", "density_kg_m3", "bulk_modulus_bar", "viscosity_cP"});
    const double rho = positive(r, "density_kg_m3");
    const double K = bar_to_pa(positive(r, "bulk_modulus_bar"));
    const double mu = cp_to_pa_s(positive(r, "viscosity_cP"));
    return std::make_shared<const ConstantOil>(rho, K, mu);
  }
  throw InputError(r.path("model"),
                   "unknown oil model \"" + model + "\" (expected \"hlp32\" or \"constant\")");
}

nlohmann::json to_json(const OilModel& oil) {
  if (oil.name() != "constant") return {{"model", oil.name()}};
  // Constant properties do not depend on (p, T); any state reads them back.
  return {{"model", "constant"},
          {"density_kg_m3", oil.density(1e5, 20.0)},
          {"bulk_modulus_bar", pa_to_bar(oil.bulk_modulus(1e5, 20.0))},
          {"viscosity_cP", pa_s_to_cp(oil.viscosity(1e5, 20.0))}};
}

PortPlate parse_port_plate(const nlohmann::json& j, const std::string& where) {
  const JsonReader r(j, where);
  r.only({"suction", "delivery", "relief_grooves", "vane_half_angle_deg"});
  PortPlate p;
  p.suction = parse_kidney(r.object("suction"));
  p.delivery = parse_kidney(r.object("delivery"));
  p.vane_half_angle_rad = r.number("vane_half_angle_deg") * kRadPerDeg;
  if (r.has("relief_grooves")) {
    for (const JsonReader& g : r.objects("relief_grooves")) {
      g.only({"port", "tip_angle_deg", "length_deg", "area_mm2", "ramp_deg"});
      const std::string port = g.string("port");
      if (port != "delivery" && port != "suction")
        throw InputError(g.path("port"),
                         "expected \"delivery\" or \"suction\", got \"" + port + "\"");
      ReliefGroove rg;
      rg.delivery = port == "delivery";
      rg.tip_angle_ref_rad = g.number("tip_angle_deg") * kRadPerDeg;
      rg.length_rad = g.number("length_deg") * kRadPerDeg;
      rg.area_m2 = g.number("area_mm2") / kMm2PerM2;
      rg.ramp_rad = g.number("ramp_deg") * kRadPerDeg;
      p.grooves.push_back(rg);
    }
  }
  if (std::string e = p.IsValid(); !e.empty()) throw InputError(where, e);
  // Values IsValid accepts but no port plate has: a 1e300 mm^2 groove only stalls the solver.
  for (const char* port : {"suction", "delivery"}) {
    const JsonReader k = r.object(port);
    for (const char* key :
         {"start_deg", "end_deg", "radial_width_mm", "mean_radius_mm", "max_area_mm2"})
      ranged_number(k, key, std::string("pump.ports.") + port + "." + key);
  }
  ranged_number(r, "vane_half_angle_deg", "pump.ports.vane_half_angle_deg");
  if (r.has("relief_grooves"))
    for (const JsonReader& g : r.objects("relief_grooves"))
      for (const char* key : {"tip_angle_deg", "length_deg", "area_mm2", "ramp_deg"})
        ranged_number(g, key, std::string("pump.ports.relief_grooves.*.") + key);
  return p;
}

nlohmann::json to_json(const PortPlate& p) {
  nlohmann::json grooves = nlohmann::json::array();
  for (const ReliefGroove& g : p.grooves)
    grooves.push_back({{"port", g.delivery ? "delivery" : "suction"},
                       {"tip_angle_deg", g.tip_angle_ref_rad / kRadPerDeg},
                       {"length_deg", g.length_rad / kRadPerDeg},
                       {"area_mm2", g.area_m2 * kMm2PerM2},
                       {"ramp_deg", g.ramp_rad / kRadPerDeg}});
  return {{"suction", kidney_json(p.suction)},
          {"delivery", kidney_json(p.delivery)},
          {"relief_grooves", grooves},
          {"vane_half_angle_deg", p.vane_half_angle_rad / kRadPerDeg}};
}

}  // namespace vdvp::engine

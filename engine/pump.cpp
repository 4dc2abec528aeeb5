#include "engine/pump.hpp"
#include "common/units.hpp"

#include <filesystem>
#include <numbers>

#include "common/json.hpp"
#include "common/error.hpp"

namespace vdvp::engine {

namespace {

PumpGeometry parse_geometry(const JsonReader& r) {
  r.only({"l_mm", "L_mm", "R_mm", "r_mm", "vane_height_mm", "vane_width_mm", "vane_length_mm",
          "vane_density_kg_m3", "dc_spans_deg", "dead_volume_mm3", "beta_max_deg", "beta_min_deg",
          "note"});
  PumpGeometry g;
  g.l = r.number_in("l_mm", 1, 1000) * units::kMPerMm;
  g.L = r.number_in("L_mm", 1, 1000) * units::kMPerMm;
  g.R = r.number_in("R_mm", 1, 1000) * units::kMPerMm;
  g.r = r.number_in("r_mm", 1, 1000) * units::kMPerMm;
  g.H = r.number_in("vane_height_mm", 0.1, 1000) * units::kMPerMm;
  g.w = r.number_in("vane_width_mm", 0.0, 100) * units::kMPerMm;
  g.l_v = r.number_in("vane_length_mm", 0.1, 1000) * units::kMPerMm;
  const double rho_v = r.number_in("vane_density_kg_m3", 0, 30000, 7850);
  g.vane_mass = rho_v * g.w * g.H * g.l_v;
  g.dead_volume = r.number_in("dead_volume_mm3", 0, 1e6, 0) * units::kM3PerMm3;
  for (double span : r.numbers("dc_spans_deg")) {
    if (!(span > 0 && span < 360)) throw InputError(r.path("dc_spans_deg"), "every span must be in (0, 360) deg");
    g.alpha.push_back(0.5 * span * units::kRadPerDeg);
  }
  g.offset = centroid_offsets(g.alpha);
  g.beta_max = r.number_in("beta_max_deg", 0.01, 45) * units::kRadPerDeg;
  g.beta_min = r.number_in("beta_min_deg", -45, 45, 0.0) * units::kRadPerDeg;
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
  a.I_S = r.number_in("stator_inertia_kg_m2", 1e-9, 10);
  a.C_S = r.number_in("damping_kg_m2_per_s", 0, 1e4);
  a.b_L = r.number_in("spring_arm_mm", 1, 1000) * units::kMPerMm;
  a.l_f = r.number_in("spring_free_length_mm", 1, 1000) * units::kMPerMm;
  a.l_0 = r.number_in("spring_length_at_zero_mm", 1, 1000) * units::kMPerMm;
  if (!r.has("spring")) throw InputError(r.path("spring"), "missing required key");
  a.spring = parse_spring(inline_or_file(r.raw().at("spring"), r.path("spring"), base_dir),
                          r.path("spring"));
  a.k_stop = r.number_in("k_stop_Nm_per_rad", 1, 1e12, a.k_stop);
  a.tau_rc = r.number_in("tau_rc_m3", -1, 1);
  a.tau_sc = r.number_in("tau_sc_m3", -1, 1, a.tau_sc);
  const JsonReader cc = r.object("control_chamber");
  cc.only({"V0_cc", "dV_dbeta_cc_per_rad", "note"});
  a.V_D0 = cc.number_in("V0_cc", 1e-3, 1e4) * units::kM3PerCc;
  a.dVD_dbeta = cc.number_in("dV_dbeta_cc_per_rad", -1e6, 1e6) * units::kM3PerCc;
  const JsonReader sc = r.object("spring_chamber");
  sc.only({"V0_cc", "dV_dbeta_cc_per_rad", "note"});
  a.V_SC0 = sc.number_in("V0_cc", 1e-3, 1e4) * units::kM3PerCc;
  a.dVSC_dbeta = sc.number_in("dV_dbeta_cc_per_rad", -1e6, 1e6) * units::kM3PerCc;
  if (r.has("leakage"))
    a.leakage = parse_leakage(inline_or_file(r.raw().at("leakage"), r.path("leakage"), base_dir),
                              r.path("leakage"));
  if (const std::string e = a.IsValid(); !e.empty()) throw InputError(r.where(), e);
}

}  // namespace

Pump parse_pump(const nlohmann::json& j, const std::string& where, const std::string& base_dir) {
  JsonReader r(j, where);
  r.only({"name", "note", "notes", "geometry", "ports", "area_file", "oil", "flow", "lines",
          "adjustment"});
  Pump p;
  p.source = j;
  p.name = r.string("name", "unnamed");
  p.geometry = parse_geometry(r.object("geometry"));
  if (r.has("ports") == r.has("area_file"))
    throw InputError(where, "give exactly one of 'ports' (parametric port plate) or 'area_file' (CSV)");
  if (r.has("ports")) {
    p.ports = parse_port_plate(j.at("ports"), r.path("ports"));
    if (const std::string e = p.ports.IsValid(); !e.empty()) throw InputError(r.path("ports"), e);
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
    p.flow.discharge_coefficient = f.number_in("discharge_coefficient", 0.01, 1.0, 0.6);
    p.flow.tanh_scale = f.number_in("tanh_scale_Pa", 1e-3, 1e5, 1.0);
    p.flow.p_floor = f.number_in("p_floor_bar_abs", 0.0, 1.0, 0.3) * units::kPaPerBar;
    p.flow.floor_band = f.number_in("floor_band_bar", 1e-4, 1.0, 0.02) * units::kPaPerBar;
  }
  const JsonReader l = r.object("lines");
  l.only({"delivery_port_volume_cc", "suction_port_volume_cc", "A_load_mm2", "A_filter_mm2",
          "p_tank_bar_abs", "note"});
  p.lines.V_HP = l.number_in("delivery_port_volume_cc", 1e-3, 1e5) * units::kM3PerCc;
  p.lines.V_LP = l.number_in("suction_port_volume_cc", 1e-3, 1e5) * units::kM3PerCc;
  p.lines.A_load = l.number_in("A_load_mm2", 1e-3, 1e6) * units::kM2PerMm2;
  p.lines.A_filter = l.number_in("A_filter_mm2", 1e-3, 1e6) * units::kM2PerMm2;
  p.lines.p_tank = l.number_in("p_tank_bar_abs", 0.1, 100, kAtmosphere / units::kPaPerBar) * units::kPaPerBar;
  parse_adjustment(r.object("adjustment"), p.adjustment, base_dir);
  // (6.9), (6.11): both chamber volumes must stay positive over the whole stroke.
  const AdjustmentSystem& a = p.adjustment;
  for (double b : {p.geometry.beta_min, p.geometry.beta_max}) {
    if (a.V_D0 + a.dVD_dbeta * b <= 0)
      throw InputError(r.path("adjustment.control_chamber"),
                       "V0_cc + dV_dbeta_cc_per_rad * beta must stay > 0 over the stroke; it is " +
                           std::to_string((a.V_D0 + a.dVD_dbeta * b) / units::kM3PerCc) + " cc at beta = " +
                           std::to_string(b / units::kRadPerDeg) + " deg");
    if (a.V_SC0 + a.dVSC_dbeta * b <= 0)
      throw InputError(r.path("adjustment.spring_chamber"),
                       "V0_cc + dV_dbeta_cc_per_rad * beta must stay > 0 over the stroke; it is " +
                           std::to_string((a.V_SC0 + a.dVSC_dbeta * b) / units::kM3PerCc) + " cc at beta = " +
                           std::to_string(b / units::kRadPerDeg) + " deg");
  }
  return p;
}

Pump load_pump(const std::string& path) {
  return parse_pump(read_json_file(path, "pump file"), path, std::filesystem::path(path).parent_path().string());
}

}  // namespace vdvp::engine

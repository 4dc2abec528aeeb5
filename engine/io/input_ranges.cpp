#include "engine/io/input_ranges.hpp"

#include <cmath>
#include <sstream>

#include "common/error.hpp"

namespace vdvp::engine {

const std::vector<InputRange>& input_ranges() {
  static const std::vector<InputRange> table = {
      // Operating point. 250 bar gauge is about the highest rating of any vane pump (industrial
      // vane pumps are rated to 210-280 bar; the reference lubrication pump runs at 5-18 bar).
      {"operating_point.speed_rpm", 100, 20000, false, "shaft speed of a vane pump"},
      {"operating_point.p_out_bar", -0.9, 250, false,
       "gauge outlet pressure; no vane pump is rated above about 250 bar"},
      {"operating_point.displacement_fraction", 0, 1, false, "fraction of beta_max"},
      {"operating_point.temperature_C", -40, 200, false, "oil temperature"},
      {"model.stator.p_D0_bar", -0.9, 250, false,
       "gauge control pressure; no vane pump is rated above about 250 bar"},
      // Geometry (Sec. 3.2-3.3): a pump between a few mm and a metre across.
      {"pump.geometry.l_mm", 1, 1000, false, "pivot to rotor centre"},
      {"pump.geometry.L_mm", 1, 1000, false, "pivot to stator centre"},
      {"pump.geometry.R_mm", 1, 1000, false, "stator bore radius"},
      {"pump.geometry.r_mm", 1, 1000, false, "rotor radius"},
      {"pump.geometry.vane_height_mm", 0.1, 1000, false, "axial vane height"},
      {"pump.geometry.vane_width_mm", 0, 100, false, "vane thickness"},
      {"pump.geometry.vane_length_mm", 0.1, 1000, false, "radial vane length"},
      {"pump.geometry.vane_density_kg_m3", 0, 30000, false, "vane material density"},
      {"pump.geometry.dead_volume_mm3", 0, 1e6, false, "dead volume per chamber"},
      {"pump.geometry.beta_max_deg", 0.01, 45, false, "largest stator angle"},
      {"pump.geometry.beta_min_deg", -45, 45, false, "smallest stator angle"},
      // Port plate (Sec. 3.6): areas of a plate at most a metre across, grooves narrower than
      // a port. A larger groove only makes the solver stall (1e300 mm^2 never finishes).
      {"pump.ports.*.start_deg", -720, 720, false, "port opening angle"},
      {"pump.ports.*.end_deg", -720, 720, false, "port closing angle"},
      {"pump.ports.*.radial_width_mm", 0.01, 1000, false, "radial width of the port"},
      {"pump.ports.*.mean_radius_mm", 0.1, 1000, false, "mean radius of the port"},
      {"pump.ports.*.max_area_mm2", 1e-3, 1e5, false, "throat area of the port"},
      {"pump.ports.vane_half_angle_deg", 0, 45, false, "half the angular thickness of a vane"},
      {"pump.ports.relief_grooves.*.tip_angle_deg", -720, 720, false, "groove tip angle"},
      {"pump.ports.relief_grooves.*.length_deg", 0.01, 359, false, "groove length"},
      {"pump.ports.relief_grooves.*.area_mm2", 1e-4, 1e3, false, "groove cross-section"},
      {"pump.ports.relief_grooves.*.ramp_deg", 1e-3, 90, false,
       "angle over which a vane uncovers the groove"},
      // Flow options (Sec. 3.5, 5.3).
      {"pump.flow.discharge_coefficient", 0.01, 1, false, "orifice discharge coefficient"},
      {"pump.flow.tanh_scale_Pa", 1e-3, 1e5, false, "pressure scale of the flow sign"},
      {"pump.flow.p_floor_bar_abs", 0, 1, false, "chamber pressure floor"},
      {"pump.flow.floor_band_bar", 1e-4, 1, false, "band of the pressure floor"},
      // Ports and lines (3.23-3.27).
      {"pump.lines.delivery_port_volume_cc", 1e-3, 1e5, false, "delivery port volume"},
      {"pump.lines.suction_port_volume_cc", 1e-3, 1e5, false, "suction port volume"},
      {"pump.lines.A_load_mm2", 1e-3, 1e5, false, "outlet orifice area"},
      {"pump.lines.A_filter_mm2", 1e-3, 1e5, false, "suction filter area"},
      {"pump.lines.p_tank_bar_abs", 0.1, 100, false, "tank pressure"},
      // Adjustment system (Ch. 6).
      {"pump.adjustment.stator_inertia_kg_m2", 1e-9, 10, false, "stator inertia"},
      {"pump.adjustment.damping_kg_m2_per_s", 0, 1e4, false, "stator damping"},
      {"pump.adjustment.spring_arm_mm", 1, 1000, false, "spring moment arm"},
      {"pump.adjustment.spring_free_length_mm", 1, 1000, false, "spring free length"},
      {"pump.adjustment.spring_length_at_zero_mm", 1, 1000, false, "spring length at beta = 0"},
      {"pump.adjustment.k_stop_Nm_per_rad", 1, 1e12, false, "stop stiffness"},
      {"pump.adjustment.tau_rc_m3", 1e-8, 1e-2, true,
       "control chamber moment per pressure (6.5); zero leaves the stator uncontrolled and the "
       "locked-stator holding pressure (8.2) undefined"},
      {"pump.adjustment.tau_sc_m3", -1e-2, 1e-2, false, "spring chamber moment per pressure"},
      {"pump.adjustment.control_chamber.V0_cc", 1e-3, 1e4, false, "control chamber volume"},
      {"pump.adjustment.control_chamber.dV_dbeta_cc_per_rad", -1e6, 1e6, false,
       "control chamber volume change"},
      {"pump.adjustment.spring_chamber.V0_cc", 1e-3, 1e4, false, "spring chamber volume"},
      {"pump.adjustment.spring_chamber.dV_dbeta_cc_per_rad", -1e6, 1e6, false,
       "spring chamber volume change"},
      {"pump.adjustment.spring.a_N_per_mm", 0.01, 1e4, false, "spring rate (6.7)"},
      {"pump.adjustment.spring.b_N_per_mm", 0, 1e4, false, "progressive spring rate (6.7)"},
      {"pump.adjustment.spring.c_per_rad", -1e4, 1e4, false, "spring shape (6.7)"},
      {"pump.adjustment.spring.d", -1e4, 1e4, false, "spring shape (6.7)"},
      {"pump.adjustment.spring.k_N_per_mm", 0.01, 1e4, false, "linear spring rate"},
      {"pump.adjustment.leakage.case_drain.c3", 1e-9, 1e9, false, "case drain leakage (6.17)"},
      {"pump.adjustment.leakage.case_drain.c4", 1e-9, 1e9, false, "case drain leakage (6.17)"},
  };
  return table;
}

const InputRange* find_input_range(std::string_view case_path) {
  // Numeric segments are array indices: compare them as '*'.
  std::string norm;
  size_t start = 0;
  while (start <= case_path.size()) {
    size_t dot = case_path.find('.', start);
    if (dot == std::string_view::npos) dot = case_path.size();
    const std::string_view seg = case_path.substr(start, dot - start);
    const bool index = !seg.empty() && seg.find_first_not_of("0123456789") == std::string::npos;
    if (!norm.empty()) norm += '.';
    norm += index ? std::string_view("*") : seg;
    start = dot + 1;
  }
  for (const InputRange& r : input_ranges()) {
    if (r.path == norm) return &r;
    // "pump.ports.*.x" also stands for "pump.ports.suction.x" and "pump.ports.delivery.x".
    const size_t star = r.path.find(".*.");
    if (star != std::string_view::npos && r.path.rfind("pump.ports.*.", 0) == 0) {
      for (const char* port : {"suction", "delivery"}) {
        if (norm ==
            std::string(r.path.substr(0, star + 1)) + port + std::string(r.path.substr(star + 2)))
          return &r;
      }
    }
  }
  return nullptr;
}

std::string range_error(const InputRange& range, double x) {
  const double v = range.magnitude ? std::fabs(x) : x;
  if (std::isfinite(x) && v >= range.lo && v <= range.hi) return "";
  std::ostringstream m;
  m << "value " << x << " is out of range: expected " << range.lo
    << (range.magnitude ? " <= |value| <= " : " <= value <= ") << range.hi << " (" << range.why
    << ")";
  return m.str();
}

double ranged_number(const JsonReader& r, const char* key, std::string_view case_path) {
  const InputRange* range = find_input_range(case_path);
  if (range == nullptr) throw std::logic_error("no input range for " + std::string(case_path));
  const double x = r.number(key);
  if (const std::string e = range_error(*range, x); !e.empty()) throw InputError(r.path(key), e);
  return x;
}

double ranged_number(const JsonReader& r, const char* key, std::string_view case_path,
                     double fallback) {
  return r.has(key) ? ranged_number(r, key, case_path) : fallback;
}

}  // namespace vdvp::engine

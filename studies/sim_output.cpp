#include "studies/sim_output.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <numbers>
#include <sstream>

#include "common/error.hpp"
#include "common/units.hpp"

namespace vdvp::studies {

void write_csv(const std::string& path, const std::vector<std::string>& cols,
               const std::vector<std::vector<double>>& rows) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot open for writing");
  for (size_t i = 0; i < cols.size(); ++i) out << (i ? "," : "") << cols[i];
  out << "\n" << std::setprecision(10);
  for (const auto& row : rows) {
    for (size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << row[i];
    out << "\n";
  }
  if (!out) throw std::runtime_error("writing " + path + " failed");
}

namespace {

// Shortest text that round-trips, for figures in messages.
std::string num(double v, int digits = 3) {
  std::ostringstream s;
  s << std::setprecision(digits) << v;
  return s.str();
}

double scalar(const std::vector<std::pair<std::string, double>>& s, const std::string& key) {
  for (const auto& [k, v] : s)
    if (k == key) return v;
  return std::nan("");
}

}  // namespace

std::vector<ValidityWarning> validity_warnings(const engine::Case& c,
                                               const engine::SimulationResult& r) {
  std::vector<ValidityWarning> w;
  const auto s = r.scalars(c);
  const double lpm = units::kM3sPerLpm;
  const double q_a = std::abs(r.q_a.mean), q_floor = r.q_floor_mean;
  // Sec. 5.3: the floor source creates fluid; above a trace it is no longer a numerical guard
  // but a starved suction the model cannot represent.
  if (q_floor > kFloorMakeupShare * q_a && q_floor > 1e-6 * lpm)
    w.push_back({"floor_makeup", "the 0.3 bar pressure floor created " + num(q_floor / lpm) +
                                     " L/min of fluid against Q_A " + num(r.q_a.mean / lpm) +
                                     " L/min (" + num(100 * q_floor / std::max(q_a, 1e-30)) +
                                     " %; limit " + num(100 * kFloorMakeupShare) +
                                     " %): the suction starves, Q_A and eta_V are not physical"});
  const bool wants_steady =
      c.stator.kind == engine::StatorMode::Kind::kLocked || !(c.run.duration_s > 0);
  if (wants_steady && !r.steady)
    w.push_back({"not_steady", "no periodic steady state after " +
                                   std::to_string(std::lround(r.revolutions)) +
                                   " revolutions (relative change " + num(r.last_change) +
                                   ", tolerance " + num(c.run.steady_tol) +
                                   "): the means are those of the last revolutions, not settled"});
  if (r.dc_floor_share > kCavitationShare)
    w.push_back(
        {"cavitation", "a displacement chamber sits at the " +
                           num((c.pump->flow.p_floor - engine::kAtmosphere) / units::kPaPerBar) +
                           " bar gauge pressure floor over " + num(100 * r.dc_floor_share) +
                           " % of the revolution (limit " + num(100 * kCavitationShare) + " %)"});
  const double p_out_g = r.p_a_mean - engine::kAtmosphere;
  const double peak_g = r.p_peak - engine::kAtmosphere;
  const double factor = peak_g / std::max(p_out_g, units::kPaPerBar);
  if (factor > kPeakPressureFactor)
    w.push_back({"peak_pressure", "delivery-side peak " + num(peak_g / units::kPaPerBar) +
                                      " bar gauge is " + num(factor) + "x the outlet pressure " +
                                      num(p_out_g / units::kPaPerBar) + " bar (limit " +
                                      num(kPeakPressureFactor) + "x, at least 1 bar)"});
  std::string bad;
  for (const auto& [k, v] : s)
    if (k.rfind("eta_", 0) == 0 && !(v > 0 && v <= 1))
      bad += (bad.empty() ? "" : ", ") + k + " = " + num(v, 4);
  if (!bad.empty()) {
    // eta_M = eta_T / eta_V (5.2-5.4) rises above 1 without any energy gain when the volumetric
    // loss is the compression of entrained air: compressing it takes less shaft work than
    // delivering the same volume at p_HP, and the model has no friction. eta_T <= 1 is the check.
    const double eta_t = scalar(s, "eta_t"), eta_v = scalar(s, "eta_v");
    std::string why;
    if (scalar(s, "eta_m") > 1 && eta_t > 0 && eta_t <= 1 && eta_v > 0 && eta_v <= 1 &&
        c.op.air_fraction > 0)
      why = " (eta_T " + num(eta_t, 4) +
            " <= 1: no energy is created; the volumetric loss (eta_V " + num(eta_v, 4) +
            ") includes compressing the " + num(100 * c.op.air_fraction) +
            " % entrained air, which costs less torque than the displacement it takes, and the "
            "model has no friction)";
    w.push_back({"efficiency_range", bad + " outside (0, 1]" + why});
  }
  for (const auto& [k, lim] : c.pump->operating_range.limits) {
    const double v = scalar(s, k);
    const double tol = 1e-9 * std::max({1.0, std::abs(lim[0]), std::abs(lim[1])});
    if (v < lim[0] - tol || v > lim[1] + tol)
      w.push_back({"operating_range", k + " = " + num(v, 6) + " is outside the pump's stated " +
                                          "range [" + num(lim[0], 6) + ", " + num(lim[1], 6) +
                                          "] (pump operating_range)"});
  }
  return w;
}

nlohmann::json warnings_json(const std::vector<ValidityWarning>& w) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& x : w) a.push_back({{"code", x.code}, {"message", x.message}});
  return a;
}

nlohmann::json summary_json(const engine::Case& c, const engine::SimulationResult& r) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : r.scalars(c)) j[k] = v;
  j["revolutions"] = r.revolutions;
  j["steady"] = r.steady;
  j["solver"] = {{"steps", r.solver.steps},
                 {"rhs_evals", r.solver.rhs_evals},
                 {"jac_evals", r.solver.jac_evals},
                 {"failures", r.solver.failures()}};
  j["table_build_s"] = r.table_build_s;
  j["steady_change"] = r.last_change;
  j["model_version"] = engine::kModelVersion;
  j["m1_sign_convention"] = "positive increases beta (Eq. 6.1)";
  j["warnings"] = warnings_json(validity_warnings(c, r));
  return j;
}

std::string summary_text(const engine::Case& c, const engine::SimulationResult& r) {
  std::ostringstream s;
  s << std::fixed;
  const auto scalars = r.scalars(c);
  auto get = [&](const char* key) {
    for (const auto& [k, v] : scalars)
      if (k == key) return v;
    return 0.0;
  };
  s << std::setprecision(1) << "pump " << c.pump->name << " at " << c.op.speed_rpm << " rpm, "
    << std::setprecision(2) << get("p_out_bar") << " bar, beta " << std::setprecision(3)
    << get("beta_deg") << " deg (" << std::setprecision(1) << 100 * get("displacement_fraction")
    << " % displacement), " << c.op.temperature_C << " degC, air " << 100 * c.op.air_fraction
    << " %\n";
  s << std::setprecision(3);
  s << "  displacement      " << get("displacement_cc_per_rev") << " cc/rev\n";
  s << "  Q_A mean          " << get("q_a_mean_lpm") << " L/min (theoretical "
    << get("q_theoretical_lpm") << ", kinematic " << get("q_kinematic_lpm") << ")\n";
  s << "  Q_A ripple        +/-" << get("q_a_amplitude_lpm") << " L/min at "
    << get("q_a_frequency_hz") << " Hz\n";
  s << "  M_1 mean          " << get("m1_mean_nm") << " N m (M_DC " << get("m_dc_mean_nm")
    << ", M_vo " << get("m_vo_mean_nm") << "; + increases beta)\n";
  s << "  M_1 amplitude     " << get("m1_amplitude_nm") << " N m at " << get("m1_frequency_hz")
    << " Hz\n";
  s << "  shaft torque      " << get("torque_mean_nm")
    << " N m (energy-consistent: 3.41 with the vane tip loads)\n";
  s << "  eta_V eta_M eta_T " << get("eta_v") << " " << get("eta_m") << " " << get("eta_t") << "\n";
  s << "  as printed (3.41) torque " << get("torque_text_nm") << " N m, eta_M " << get("eta_m_text")
    << ", eta_T " << get("eta_t_text") << " (for Table 2)\n";
  s << "  mass balance      " << std::scientific << std::setprecision(1)
    << get("mass_balance_error") << " (out + stored - in - make-up) / in\n"
    << std::fixed << std::setprecision(3);
  s << "  stator f_n        " << get("stator_natural_hz")
    << " Hz (Sec. 6.4 with the vane and oil inertia)\n";
  s << "  p_D to hold beta  " << get("p_d_mean_bar") << " bar\n";
  s << "  floor make-up     " << get("q_floor_lpm") << " L/min; DC at the floor "
    << 100 * get("dc_floor_share") << " % of the revolution; peak " << get("p_peak_bar")
    << " bar\n";
  s << "  revolutions " << r.revolutions << (r.steady ? " (steady)" : " (NOT steady)") << ", steps "
    << r.solver.steps << ", rhs " << r.solver.rhs_evals << ", jac " << r.solver.jac_evals
    << ", wall " << std::setprecision(3) << r.wall_time_s << " s\n";
  const auto warnings = validity_warnings(c, r);
  if (warnings.empty()) s << "  warnings          none\n";
  for (const auto& w : warnings) s << "  WARNING " << w.code << ": " << w.message << "\n";
  return s.str();
}

std::vector<std::string> sample_columns(int n_dc, bool with_time) {
  std::vector<std::string> c;
  if (with_time) c.push_back("t_s");
  c.push_back("phi_deg");
  for (int i = 1; i <= n_dc; ++i) c.push_back("p_dc" + std::to_string(i) + "_bar");
  for (int i = 1; i <= n_dc; ++i) c.push_back("q_rhp" + std::to_string(i) + "_lpm");
  for (int i = 1; i <= n_dc; ++i) c.push_back("q_rlp" + std::to_string(i) + "_lpm");
  for (const char* n : {"p_hp_bar", "p_lp_bar", "q_a_lpm", "p_a_bar", "m_dc_nm", "m_vo_nm",
                        "m_1_nm", "m_p_nm", "beta_deg", "p_d_bar"})
    c.push_back(n);
  return c;
}

std::vector<double> sample_row(const engine::Observables& o, double phi_deg, bool with_time) {
  // Pressures gauge in bar; flows into the DC positive (3.19-3.20).
  std::vector<double> r;
  if (with_time) r.push_back(o.t);
  r.push_back(phi_deg);
  for (double p : o.p_dc) r.push_back((p - engine::kAtmosphere) / units::kPaPerBar);
  for (double q : o.q_hp) r.push_back(q / units::kM3sPerLpm);
  for (double q : o.q_lp) r.push_back(q / units::kM3sPerLpm);
  r.push_back((o.p_hp - engine::kAtmosphere) / units::kPaPerBar);
  r.push_back((o.p_lp - engine::kAtmosphere) / units::kPaPerBar);
  r.push_back(o.q_a / units::kM3sPerLpm);
  r.push_back((o.p_a - engine::kAtmosphere) / units::kPaPerBar);
  r.push_back(o.m_dc);
  r.push_back(o.m_vo);
  r.push_back(o.m_1);
  r.push_back(o.m_p);
  r.push_back(o.beta * 180 / std::numbers::pi);
  r.push_back(o.p_d_gauge / units::kPaPerBar);
  return r;
}

void write_profile_csv(const std::string& path, const engine::SimulationResult& r, int n_dc) {
  std::vector<std::vector<double>> rows;
  for (size_t j = 0; j < r.last_revolution.size(); ++j)
    rows.push_back(sample_row(r.last_revolution[j], r.profile_phi_deg[j], false));
  write_csv(path, sample_columns(n_dc, false), rows);
}

void write_timeseries_csv(const std::string& path, const engine::SimulationResult& r, int n_dc,
                          double theta_max) {
  std::vector<std::vector<double>> rows;
  for (const auto& o : r.timeseries) {
    double a = std::fmod(o.phi - theta_max, 2 * std::numbers::pi);
    if (a < 0) a += 2 * std::numbers::pi;
    rows.push_back(sample_row(o, a * 180 / std::numbers::pi, true));
  }
  write_csv(path, sample_columns(n_dc, true), rows);
}

}  // namespace vdvp::studies

// vdvp geometry PUMP.json: the pump's kinematic summary (Sec. 3.2-3.4, 6.4) and, on request,
// every lookup table the full model reads, as CSV.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/commands.hpp"
#include "common/error.hpp"
#include "common/units.hpp"
#include "engine/area_table.hpp"
#include "engine/geometry_tables.hpp"
#include "engine/io/area_csv.hpp"
#include "engine/io/geometry_csv.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/pump.hpp"
#include "engine/pump_summary.hpp"
#include "engine/simulate.hpp"

namespace vdvp::cli {
namespace {

struct GeometryArgs {
  std::string pump_file, export_dir;
  bool json = false;
  double dphi_deg = engine::TableOptions{}.dphi_deg;
  int n_beta = engine::TableOptions{}.n_beta;
};

// The summary at the boundary: engineering units with the unit in the key.
nlohmann::json to_json(const engine::Pump& p, const std::string& file,
                       const engine::PumpSummary& s) {
  std::vector<double> volume_cc, span_deg;
  for (double v : s.dc_volume) volume_cc.push_back(units::m3_to_cc(v));
  for (double a : s.dc_span) span_deg.push_back(units::rad_to_deg(a));
  nlohmann::json j = nlohmann::json::object();
  j["pump"] = p.name;
  j["file"] = file;
  j["n_dc"] = p.geometry.n_dc();
  j["displacement_cc_per_rev"] = units::m3_to_cc(s.displacement);
  j["dc_displaced_volume_cc"] = volume_cc;
  j["dc_span_deg"] = span_deg;
  j["beta_min_deg"] = units::rad_to_deg(s.beta_min);
  j["beta_max_deg"] = units::rad_to_deg(s.beta_max);
  j["eccentricity_at_beta_max_mm"] = units::m_to_mm(s.e_max);
  j["min_tip_gap_mm"] = units::m_to_mm(s.min_gap);
  j["theta_at_beta_max_deg"] = units::rad_to_deg(s.theta_max);
  j["dead_volume_per_dc_mm3"] = units::m3_to_mm3(s.dead_volume);
  j["stator_natural_frequency_hz"] = {{"min", s.fn_min_hz}, {"max", s.fn_max_hz}};
  j["spring_compression_at_beta_max_mm"] = units::m_to_mm(s.spring_compression);
  // null when tau_rc = 0: no control pressure can hold the stator.
  j["p_d_hold_beta_zero_bar"] =
      s.p_d_hold_zero ? nlohmann::json(units::pa_to_bar(*s.p_d_hold_zero)) : nlohmann::json();
  return j;
}

std::string to_text(const engine::Pump& p, const std::string& file, const engine::PumpSummary& s) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(3);
  o << "pump " << p.name << " (" << file << "), " << p.geometry.n_dc()
    << " displacement chambers\n";
  o << "  displacement at beta_max   " << units::m3_to_cc(s.displacement) << " cc/rev\n";
  o << "  beta range                 " << units::rad_to_deg(s.beta_min) << " .. "
    << units::rad_to_deg(s.beta_max) << " deg\n";
  o << "  e at beta_max              " << units::m_to_mm(s.e_max) << " mm\n";
  o << "  theta at beta_max          " << units::rad_to_deg(s.theta_max)
    << " deg (ODC of the profile)\n";
  o << "  minimum tip gap R - r - e  " << units::m_to_mm(s.min_gap) << " mm\n";
  o << "  dead volume per DC         " << units::m3_to_mm3(s.dead_volume) << " mm^3\n";
  o << "  stator natural frequency   " << std::setprecision(2) << s.fn_min_hz << " .. "
    << s.fn_max_hz << " Hz over the beta range\n";
  o << std::setprecision(3);
  o << "  spring compression         " << units::m_to_mm(s.spring_compression)
    << " mm at beta_max\n";
  o << "  p_D holding beta = 0       ";
  if (s.p_d_hold_zero)
    o << units::pa_to_bar(*s.p_d_hold_zero) << " bar (against the spring alone)\n";
  else
    o << "none (tau_rc_m3 = 0)\n";
  o << "  DC  span_deg  displaced_cc\n";
  for (size_t i = 0; i < s.dc_volume.size(); ++i)
    o << "  " << std::setw(2) << i + 1 << "  " << std::setw(8) << units::rad_to_deg(s.dc_span[i])
      << "  " << std::setw(12) << std::setprecision(4) << units::m3_to_cc(s.dc_volume[i])
      << std::setprecision(3) << "\n";
  return o.str();
}

std::vector<std::string> export_tables(const engine::Pump& p, const engine::TableOptions& opt,
                                       const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw InputError(dir, "cannot create the --export-tables directory" +
                              (ec ? ": " + ec.message() : std::string()));
  std::vector<std::string> written;
  const engine::GeometryTables t(p.geometry, opt);
  for (int dc = 0; dc < t.n_dc(); ++dc) {
    const std::string f =
        (std::filesystem::path(dir) / ("geometry_dc" + std::to_string(dc + 1) + ".csv")).string();
    engine::write_geometry_csv(f, t, dc);
    written.push_back(f);
  }
  const std::string f = (std::filesystem::path(dir) / "areas.csv").string();
  engine::write_area_csv(f, *engine::build_area_table(p, opt));
  written.push_back(f);
  return written;
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<GeometryArgs>();
  sub.add_option("PUMP", a->pump_file,
                 "pump JSON (e.g. studies/pumps/reference.json): geometry in mm and deg, ports, "
                 "oil, lines, adjustment")
      ->required();
  sub.add_flag("--json", a->json,
               "print one JSON object: displacement_cc_per_rev, dc_displaced_volume_cc, "
               "dc_span_deg, beta_*_deg, *_mm, stator_natural_frequency_hz {min, max}, "
               "p_d_hold_beta_zero_bar (gauge)");
  sub.add_option("--export-tables", a->export_dir,
                 "write every lookup table as CSV into this directory (created if missing): "
                 "geometry_dc<i>.csv (phi_deg, beta_deg, volumes mm^3, lengths mm, derivatives "
                 "per rad) and areas.csv (dc, phi_deg, beta_deg, A_HP_mm2, A_LP_mm2); about "
                 "190 MB at the default resolution");
  sub.add_option("--dphi-deg", a->dphi_deg, "table step in shaft angle phi [deg]; must divide 360")
      ->capture_default_str();
  sub.add_option("--n-beta", a->n_beta,
                 "number of table intervals in stator angle beta from beta_min to beta_max [-]; "
                 "also the sampling of the natural-frequency and tip-gap extremes")
      ->capture_default_str();
  return [a]() {
    engine::TableOptions opt;
    opt.dphi_deg = a->dphi_deg;
    opt.n_beta = a->n_beta;
    if (const std::string e = opt.IsValid(); !e.empty()) throw InputError("--dphi-deg/--n-beta", e);
    const engine::Pump p = engine::load_pump(a->pump_file);
    const engine::PumpSummary s = engine::summarize(p, opt.n_beta);
    std::vector<std::string> written;
    if (!a->export_dir.empty()) written = export_tables(p, opt, a->export_dir);
    if (a->json) {
      nlohmann::json j = to_json(p, a->pump_file, s);
      if (!written.empty()) j["exported_files"] = written;
      std::cout << j.dump(2) << "\n";
    } else {
      std::cout << to_text(p, a->pump_file, s);
      if (!written.empty())
        std::cout << "  wrote " << written.size() << " tables to " << a->export_dir << "\n";
    }
    return 0;
  };
}

const Registrar reg{{"geometry", setup,
                     "print a pump's geometry summary (displacement, per-DC volumes, gaps, stator "
                     "frequency) and export its lookup tables as CSV"}};

}  // namespace
}  // namespace vdvp::cli

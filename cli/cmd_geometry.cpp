// vdvp geometry PUMP.json: the pump's kinematic summary (Sec. 3.2-3.4, 6.4) and, on request,
// every lookup table the full model reads, as CSV.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "cli/commands.hpp"
#include "engine/io/area_csv.hpp"
#include "engine/io/pump_io.hpp"
#include "common/units.hpp"
#include "engine/area_table.hpp"
#include "engine/geometry.hpp"
#include "engine/geometry_tables.hpp"
#include "engine/pump.hpp"
#include "engine/simulate.hpp"
#include "engine/stator.hpp"
#include "common/error.hpp"

namespace vdvp::cli {
namespace {


struct GeometryArgs {
  std::string pump_file, export_dir;
  bool json = false;
  double dphi_deg = engine::TableOptions{}.dphi_deg;
  int n_beta = engine::TableOptions{}.n_beta;
};

// CSV header of geometry_dc<i>.csv: one name per GeoQ column, in GeoQ order, with its unit and
// the factor from SI. Lengths in mm, volumes in mm^3, angles in rad (derivatives are per rad).
struct Column {
  const char* name;
  double scale;
};
constexpr Column kColumns[engine::kGeoCount] = {
    {"V_mm3", units::kMm3PerM3},
    {"dV_dphi_mm3_per_rad", units::kMm3PerM3},
    {"dV_dbeta_mm3_per_rad", units::kMm3PerM3},
    {"tau_dc_mm3", units::kMm3PerM3},
    {"psi_mm3", units::kMm3PerM3},
    {"r_o_mm", units::kMmPerM},
    {"dr_o_dphi_mm_per_rad", units::kMmPerM},
    {"dr_o_dbeta_mm_per_rad", units::kMmPerM},
    {"d2r_o_dphi2_mm_per_rad2", units::kMmPerM},
    {"d2r_o_dphi_dbeta_mm_per_rad2", units::kMmPerM},
    {"d2r_o_dbeta2_mm_per_rad2", units::kMmPerM},
    {"r_v_mm", units::kMmPerM},
    {"dr_v_dphi_mm_per_rad", units::kMmPerM},
    {"dr_v_dbeta_mm_per_rad", units::kMmPerM},
    {"d2r_v_dphi2_mm_per_rad2", units::kMmPerM},
    {"d2r_v_dphi_dbeta_mm_per_rad2", units::kMmPerM},
    {"d2r_v_dbeta2_mm_per_rad2", units::kMmPerM},
    {"gamma_o_mm", units::kMmPerM},
    {"gamma_v_mm", units::kMmPerM},
};
static_assert(engine::kGeoCount == 19, "a GeoQ column was added: name it in kColumns");

// Shortest round-trip text: the exported table reads back to the same doubles, and the default
// tables (7 x 720 x 101 rows) are written in about a second rather than many.
void append_number(std::string& s, double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x + 0.0);  // + 0.0: no "-0"
  s.append(buf, r.ptr);
}

void write_geometry_csv(const std::string& path, const engine::GeometryTables& t, int dc) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(path, "cannot open for writing");
  std::string s = "phi_deg,beta_deg";
  for (const Column& c : kColumns) s.append(",").append(c.name);
  s += "\n";
  for (int ib = t.first_row(); ib <= t.last_row(); ++ib) {
    const double beta_deg = t.beta_at(ib) * units::kDegPerRad;
    for (int ip = 0; ip < t.n_phi(); ++ip) {
      const double* e = t.entry(dc, ib, ip);
      append_number(s, ip * t.phi_step() * units::kDegPerRad);
      s += ',';
      append_number(s, beta_deg);
      for (int q = 0; q < engine::kGeoCount; ++q) {
        s += ',';
        append_number(s, e[q] * kColumns[q].scale);
      }
      s += '\n';
    }
    out << s;
    s.clear();
  }
  out.flush();
  if (!out) throw std::runtime_error("writing " + path + " failed");
}

struct Summary {
  double displacement_cc = 0;
  std::vector<double> dc_volume_cc, dc_span_deg;
  double beta_min_deg = 0, beta_max_deg = 0;
  double e_max_mm = 0, min_gap_mm = 0, theta_max_deg = 0, dead_volume_mm3 = 0;
  double fn_min_hz = 0, fn_max_hz = 0;
  double spring_compression_mm = 0;
  double p_d_hold_zero_bar = std::numeric_limits<double>::quiet_NaN();  // NaN: tau_rc = 0
};

Summary summarize(const engine::Pump& p, int n_beta) {
  const engine::PumpGeometry& g = p.geometry;
  const engine::AdjustmentSystem& a = p.adjustment;
  Summary s;
  s.displacement_cc = engine::displacement(g, g.beta_max) * units::kCcPerM3;
  for (double v : engine::displaced_volumes(g, g.beta_max)) s.dc_volume_cc.push_back(v * units::kCcPerM3);
  for (double al : g.alpha) s.dc_span_deg.push_back(2 * al * units::kDegPerRad);
  s.beta_min_deg = g.beta_min * units::kDegPerRad;
  s.beta_max_deg = g.beta_max * units::kDegPerRad;
  const engine::Eccentricity ec = engine::eccentricity(g, g.beta_max);
  s.e_max_mm = ec.e * units::kMmPerM;
  s.theta_max_deg = ec.theta * units::kDegPerRad;
  s.dead_volume_mm3 = g.dead_volume * units::kMm3PerM3;
  // The gap and the spring rate vary over the stroke: take extremes over the table's beta grid.
  s.min_gap_mm = std::numeric_limits<double>::infinity();
  s.fn_min_hz = std::numeric_limits<double>::infinity();
  s.fn_max_hz = -std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n_beta; ++i) {
    const double b = g.beta_min + (g.beta_max - g.beta_min) * i / n_beta;
    s.min_gap_mm = std::min(s.min_gap_mm, (g.R - g.r - engine::eccentricity(g, b).e) * units::kMmPerM);
    const double fn = engine::natural_frequency_hz(a, b);
    s.fn_min_hz = std::min(s.fn_min_hz, fn);
    s.fn_max_hz = std::max(s.fn_max_hz, fn);
  }
  s.spring_compression_mm = engine::spring_compression(a, g.beta_max) * units::kMmPerM;
  // (8.2) at beta = 0 with only the spring against the control chamber.
  if (a.tau_rc != 0)
    s.p_d_hold_zero_bar =
        units::pa_to_bar(engine::holding_pressure(a, engine::spring_moment(a, 0.0), 0.0));
  return s;
}

nlohmann::json to_json(const engine::Pump& p, const std::string& file, const Summary& s) {
  nlohmann::json j = nlohmann::json::object();
  j["pump"] = p.name;
  j["file"] = file;
  j["n_dc"] = p.geometry.n_dc();
  j["displacement_cc_per_rev"] = s.displacement_cc;
  j["dc_displaced_volume_cc"] = s.dc_volume_cc;
  j["dc_span_deg"] = s.dc_span_deg;
  j["beta_min_deg"] = s.beta_min_deg;
  j["beta_max_deg"] = s.beta_max_deg;
  j["eccentricity_at_beta_max_mm"] = s.e_max_mm;
  j["min_tip_gap_mm"] = s.min_gap_mm;
  j["theta_at_beta_max_deg"] = s.theta_max_deg;
  j["dead_volume_per_dc_mm3"] = s.dead_volume_mm3;
  j["stator_natural_frequency_hz"] = {{"min", s.fn_min_hz}, {"max", s.fn_max_hz}};
  j["spring_compression_at_beta_max_mm"] = s.spring_compression_mm;
  // null when tau_rc = 0: no control pressure can hold the stator.
  j["p_d_hold_beta_zero_bar"] =
      std::isfinite(s.p_d_hold_zero_bar) ? nlohmann::json(s.p_d_hold_zero_bar) : nlohmann::json();
  return j;
}

std::string to_text(const engine::Pump& p, const std::string& file, const Summary& s) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(3);
  o << "pump " << p.name << " (" << file << "), " << p.geometry.n_dc()
    << " displacement chambers\n";
  o << "  displacement at beta_max   " << s.displacement_cc << " cc/rev\n";
  o << "  beta range                 " << s.beta_min_deg << " .. " << s.beta_max_deg << " deg\n";
  o << "  e at beta_max              " << s.e_max_mm << " mm\n";
  o << "  theta at beta_max          " << s.theta_max_deg << " deg (ODC of the profile)\n";
  o << "  minimum tip gap R - r - e  " << s.min_gap_mm << " mm\n";
  o << "  dead volume per DC         " << s.dead_volume_mm3 << " mm^3\n";
  o << "  stator natural frequency   " << std::setprecision(2) << s.fn_min_hz << " .. "
    << s.fn_max_hz << " Hz over the beta range\n";
  o << std::setprecision(3);
  o << "  spring compression         " << s.spring_compression_mm << " mm at beta_max\n";
  o << "  p_D holding beta = 0       ";
  if (std::isfinite(s.p_d_hold_zero_bar))
    o << s.p_d_hold_zero_bar << " bar (against the spring alone)\n";
  else
    o << "none (tau_rc_m3 = 0)\n";
  o << "  DC  span_deg  displaced_cc\n";
  for (size_t i = 0; i < s.dc_volume_cc.size(); ++i)
    o << "  " << std::setw(2) << i + 1 << "  " << std::setw(8) << s.dc_span_deg[i] << "  "
      << std::setw(12) << std::setprecision(4) << s.dc_volume_cc[i] << std::setprecision(3) << "\n";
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
    write_geometry_csv(f, t, dc);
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
    const Summary s = summarize(p, opt.n_beta);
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

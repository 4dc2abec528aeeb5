#include "engine/io/geometry_csv.hpp"

#include <charconv>
#include <fstream>
#include <stdexcept>

#include "common/error.hpp"
#include "common/units.hpp"

namespace vdvp::engine {
namespace {

// CSV header of geometry_dc<i>.csv: one name per GeoQ column, in GeoQ order, with its unit and
// the factor from SI. Lengths in mm, volumes in mm^3, angles in rad (derivatives are per rad).
struct Column {
  const char* name;
  double scale;
};
constexpr Column kColumns[kGeoCount] = {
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
static_assert(kGeoCount == 19, "a GeoQ column was added: name it in kColumns");

// Shortest round-trip text: the exported table reads back to the same doubles, and the default
// tables (7 x 720 x 101 rows) are written in about a second rather than many.
void append_number(std::string& s, double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x + 0.0);  // + 0.0: no "-0"
  s.append(buf, r.ptr);
}

}  // namespace

void write_geometry_csv(const std::string& path, const GeometryTables& t, int dc) {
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
      for (int q = 0; q < kGeoCount; ++q) {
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

}  // namespace vdvp::engine

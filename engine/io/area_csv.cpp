#include "engine/io/area_csv.hpp"

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>

#include "common/csv.hpp"
#include "common/error.hpp"

namespace vdvp::engine {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kMm2PerM2 = 1e6;
constexpr const char* kHeader = "dc,phi_deg,beta_deg,A_HP_mm2,A_LP_mm2";
// Angles in a CSV are decimal text: grid points closer than this are the same point.
constexpr double kSameAngleDeg = 1e-6;

std::string fmt(double x) {
  char buf[32];
  // 15 significant digits: exact for the decimal values people type, readable for converted ones.
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 15);
  return std::string(buf, r.ptr);
}

struct Row {
  int line;
  int dc;  // 1-based
  double phi_deg, beta_deg, hp_mm2, lp_mm2;
};

// Area-file messages read "<file>: line <n>: <what>".
class AreaFile {
 public:
  explicit AreaFile(const std::string& path) : path_(path) {}
  [[noreturn]] void fail(int line, const std::string& what) const {
    throw InputError(path_, "line " + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(path_, what); }

  Row parse_row(const CsvRow& row) const {
    const auto& cells = row.fields;
    if (cells.size() != 5)
      fail(row.line, "expected 5 cells (" + std::string(kHeader) + "), found " +
                         std::to_string(cells.size()));
    Row r{row.line, 0, 0, 0, 0, 0};
    const std::string& dc = cells[0];
    const auto [p, ec] = std::from_chars(dc.data(), dc.data() + dc.size(), r.dc);
    if (ec != std::errc() || p != dc.data() + dc.size() || dc.empty())
      fail(row.line, "dc: expected an integer, got \"" + dc + "\"");
    r.phi_deg = number(cells[1], "phi_deg", row.line);
    r.beta_deg = number(cells[2], "beta_deg", row.line);
    r.hp_mm2 = number(cells[3], "A_HP_mm2", row.line);
    r.lp_mm2 = number(cells[4], "A_LP_mm2", row.line);
    return r;
  }

 private:
  double number(const std::string& cell, const char* column, int line) const {
    const auto x = parse_number(cell);
    if (!x || !std::isfinite(*x))
      fail(line, std::string(column) + ": expected a finite number, got \"" + cell + "\"");
    return *x;
  }

  std::string path_;
};

// Sorted distinct values, merging those within tol.
std::vector<double> distinct(std::vector<double> v, double tol) {
  std::sort(v.begin(), v.end());
  std::vector<double> out;
  for (double x : v)
    if (out.empty() || x - out.back() > tol) out.push_back(x);
  return out;
}

int find_index(const std::vector<double>& grid, double x, double tol) {
  const auto it = std::lower_bound(grid.begin(), grid.end(), x - tol);
  assert(it != grid.end() && std::abs(*it - x) <= tol);
  return static_cast<int>(it - grid.begin());
}

bool same_area(double a, double b) { return std::abs(a - b) <= 1e-9 * (1.0 + std::abs(a)); }

}  // namespace

AreaTable read_area_csv(const std::string& path, int expected_n_dc) {
  assert(expected_n_dc >= 1);
  // The cell count is checked below, in this format's words.
  const CsvTable table = read_csv_file(path, "area file", {.refuse_ragged = false});
  const AreaFile csv(path);
  std::string header;
  for (const std::string& h : table.header) header += (header.empty() ? "" : ",") + h;
  if (header != kHeader)
    csv.fail(table.header_line, "bad header \"" + header + "\", expected exactly " + kHeader);

  std::vector<Row> rows;
  for (const CsvRow& row : table.rows) {
    Row r = csv.parse_row(row);
    const int line = r.line;
    if (r.dc < 1 || r.dc > expected_n_dc)
      csv.fail(line, "dc " + std::to_string(r.dc) + " out of range 1.." +
                         std::to_string(expected_n_dc) + " (wrong dc count)");
    if (r.phi_deg < -kSameAngleDeg || r.phi_deg > 360.0 + kSameAngleDeg)
      csv.fail(line, "phi_deg " + fmt(r.phi_deg) + " outside [0, 360]");
    if (r.hp_mm2 < 0.0) csv.fail(line, "negative area A_HP_mm2 " + fmt(r.hp_mm2));
    if (r.lp_mm2 < 0.0) csv.fail(line, "negative area A_LP_mm2 " + fmt(r.lp_mm2));
    rows.push_back(r);
  }
  if (rows.empty()) csv.fail("no data rows");

  // DC count: every DC 1..expected must appear.
  std::vector<char> dc_seen(expected_n_dc, 0);
  for (const Row& r : rows) dc_seen[r.dc - 1] = 1;
  const int n_dc_found = static_cast<int>(std::count(dc_seen.begin(), dc_seen.end(), 1));
  if (n_dc_found != expected_n_dc)
    csv.fail("wrong dc count: found " + std::to_string(n_dc_found) + " distinct dc, expected " +
             std::to_string(expected_n_dc));

  // Beta levels.
  std::vector<double> betas;
  for (const Row& r : rows) betas.push_back(r.beta_deg);
  const std::vector<double> beta_deg = distinct(betas, kSameAngleDeg);

  // Phi grid: uniform from 0 with a step that closes the circle; 360 is the periodic copy of 0.
  auto is_360 = [](double phi) { return std::abs(phi - 360.0) <= kSameAngleDeg; };
  std::vector<double> phis;
  for (const Row& r : rows)
    if (!is_360(r.phi_deg)) phis.push_back(r.phi_deg);
  const std::vector<double> phi_deg = distinct(phis, kSameAngleDeg);
  auto first_line_with_phi = [&](double phi) {
    for (const Row& r : rows)
      if (std::abs(r.phi_deg - phi) <= kSameAngleDeg) return r.line;
    return 0;
  };
  const int n_phi = static_cast<int>(phi_deg.size());
  if (n_phi < 2) csv.fail("need at least 2 phi grid points in [0, 360)");
  if (std::abs(phi_deg[0]) > kSameAngleDeg)
    csv.fail(first_line_with_phi(phi_deg[0]),
             "phi grid must start at phi_deg 0 (missing phi), first is " + fmt(phi_deg[0]));
  const double step = phi_deg[1] - phi_deg[0];
  for (int k = 2; k < n_phi; ++k) {
    if (std::abs(phi_deg[k] - phi_deg[k - 1] - step) > kSameAngleDeg)
      csv.fail(first_line_with_phi(phi_deg[k]),
               "phi grid not uniform (missing or extra phi?): step " +
                   fmt(phi_deg[k] - phi_deg[k - 1]) + " deg before phi_deg " + fmt(phi_deg[k]) +
                   ", " + fmt(step) + " deg at the start");
  }
  if (std::abs(n_phi * step - 360.0) > n_phi * kSameAngleDeg)
    csv.fail(
        "phi grid not uniform over [0, 360) (missing phi at the end?): " + std::to_string(n_phi) +
        " points of step " + fmt(step) + " deg end at " + fmt(phi_deg.back()) + " deg");

  // Fill, catching duplicates; keep the 360 rows to check periodicity afterwards.
  AreaTable t(expected_n_dc, n_phi, [&] {
    std::vector<double> rad;
    for (double b : beta_deg) rad.push_back(b / kDegPerRad);
    return rad;
  }());
  const int n_lv = static_cast<int>(beta_deg.size());
  auto slot = [&](int dc, int lv, int i) {
    return (static_cast<size_t>(dc) * n_lv + lv) * n_phi + i;
  };
  std::vector<int> line_of(static_cast<size_t>(expected_n_dc) * n_lv * n_phi, 0);
  std::vector<int> line_of_360(static_cast<size_t>(expected_n_dc) * n_lv, 0);
  std::vector<const Row*> rows_360;
  for (const Row& r : rows) {
    const int dc = r.dc - 1;
    const int lv = find_index(beta_deg, r.beta_deg, kSameAngleDeg);
    if (is_360(r.phi_deg)) {
      int& first = line_of_360[static_cast<size_t>(dc) * n_lv + lv];
      if (first != 0)
        csv.fail(r.line, "duplicate row for dc " + std::to_string(r.dc) + ", beta_deg " +
                             fmt(r.beta_deg) + ", phi_deg 360 (first at line " +
                             std::to_string(first) + ")");
      first = r.line;
      rows_360.push_back(&r);
      continue;
    }
    const int i = find_index(phi_deg, r.phi_deg, kSameAngleDeg);
    int& first = line_of[slot(dc, lv, i)];
    if (first != 0)
      csv.fail(r.line, "duplicate row for dc " + std::to_string(r.dc) + ", beta_deg " +
                           fmt(r.beta_deg) + ", phi_deg " + fmt(r.phi_deg) + " (first at line " +
                           std::to_string(first) + ")");
    first = r.line;
    t.hp(dc, lv, i) = r.hp_mm2 / kMm2PerM2;
    t.lp(dc, lv, i) = r.lp_mm2 / kMm2PerM2;
  }
  for (int dc = 0; dc < expected_n_dc; ++dc)
    for (int lv = 0; lv < n_lv; ++lv)
      for (int i = 0; i < n_phi; ++i)
        if (line_of[slot(dc, lv, i)] == 0)
          csv.fail("missing row for dc " + std::to_string(dc + 1) + ", beta_deg " +
                   fmt(beta_deg[lv]) + ", phi_deg " + fmt(phi_deg[i]) +
                   " (every dc and beta level needs the same phi grid)");
  for (const Row* r : rows_360) {
    const int dc = r->dc - 1;
    const int lv = find_index(beta_deg, r->beta_deg, kSameAngleDeg);
    if (!same_area(r->hp_mm2, t.hp(dc, lv, 0) * kMm2PerM2) ||
        !same_area(r->lp_mm2, t.lp(dc, lv, 0) * kMm2PerM2))
      csv.fail(r->line, "not periodic: the row at phi_deg 360 differs from the row at 0 (line " +
                            std::to_string(line_of[slot(dc, lv, 0)]) + ")");
  }
  t.validate(path);
  return t;
}

void write_area_csv(const std::string& path, const AreaTable& t) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot open area file for writing");
  out << kHeader << '\n';
  const double step_deg = 360.0 / t.n_phi();
  for (int dc = 0; dc < t.n_dc(); ++dc)
    for (int lv = 0; lv < t.n_levels(); ++lv)
      for (int i = 0; i < t.n_phi(); ++i)
        out << dc + 1 << ',' << fmt(i * step_deg) << ',' << fmt(t.beta_levels()[lv] * kDegPerRad)
            << ',' << fmt(t.hp(dc, lv, i) * kMm2PerM2) << ',' << fmt(t.lp(dc, lv, i) * kMm2PerM2)
            << '\n';
  if (!out) throw InputError(path, "write failed");
}

}  // namespace vdvp::engine

#pragma once
// Per-DC lookup tables of the geometric quantities on a (phi, beta) grid (Sec. 3.3-3.4, 3.9-3.10),
// filled from the closed forms of geometry.hpp and read by bilinear interpolation in the ODE
// right-hand side. Rows are contiguous per (dc, beta) so one lookup touches 4 short blocks.
#include <array>
#include <string>
#include <vector>

#include "engine/geometry.hpp"

namespace vdvp::engine {

struct TableOptions {
  double dphi_deg = 0.5;  // Sec. 3.3 uses 0.5 deg
  int n_beta = 100;       // intervals from beta_min to beta_max (Sec. 3.3: 0.056 deg steps)
  std::string IsValid() const;
};

// Column order of one table entry.
enum GeoQ : int {
  kV, kVphi, kVbeta, kTau, kPsi,
  kRo, kRoPhi, kRoBeta, kRoPhiPhi, kRoPhiBeta, kRoBetaBeta,
  kRv, kRvPhi, kRvBeta, kRvPhiPhi, kRvPhiBeta, kRvBetaBeta,
  kGammaO, kGammaV,
  kGeoCount
};
using GeoRow = std::array<double, kGeoCount>;

GeoRow to_row(const DcGeometry& d);

class GeometryTables {
 public:
  // Builds the rows covering [beta_lo, beta_hi] only (a locked stator needs two rows); lookups
  // outside that window are clamped to it. Defaults cover the whole stroke.
  GeometryTables(const PumpGeometry& g, const TableOptions& o, double beta_lo = -1e300,
                 double beta_hi = 1e300);

  // Bilinear in (phi, beta); phi periodic, beta clamped to [beta_min, beta_max].
  void lookup(int dc, double phi, double beta, double* out) const;
  // Exact (closed-form) values, for checks.
  GeoRow exact(int dc, double phi, double beta) const;

  int n_dc() const { return n_dc_; }
  int n_phi() const { return n_phi_; }
  int n_beta() const { return n_beta_; }
  double phi_step() const { return dphi_; }
  double beta_step() const { return dbeta_; }
  double beta_at(int ib) const { return beta0_ + ib * dbeta_; }
  int first_row() const { return j_lo_; }
  int last_row() const { return j_hi_; }
  const double* entry(int dc, int ib, int iphi) const {
    return &data_[((static_cast<size_t>(dc) * n_rows_ + (ib - j_lo_)) * n_phi_ + iphi) * kGeoCount];
  }
  const PumpGeometry& geometry() const { return g_; }

 private:
  PumpGeometry g_;
  int n_dc_, n_phi_, n_beta_, j_lo_, j_hi_, n_rows_;
  double dphi_, inv_dphi_, beta0_, dbeta_, inv_dbeta_;
  std::vector<double> data_;
  bool fixed_ = false;  // built for one beta: lookups ignore beta (a locked stator)
  std::vector<double> fixed_row_;
};

}  // namespace vdvp::engine

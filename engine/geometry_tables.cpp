#include "engine/geometry_tables.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.hpp"

namespace vdvp::engine {

std::string TableOptions::IsValid() const {
  if (!(dphi_deg > 0 && dphi_deg <= 10)) return "tables.dphi_deg must be in (0, 10]";
  const double n = 360.0 / dphi_deg;
  if (std::abs(n - std::round(n)) > 1e-9) return "tables.dphi_deg must divide 360";
  if (n_beta < 2 || n_beta > 100000) return "tables.n_beta must be in [2, 100000]";
  return "";
}

GeoRow to_row(const DcGeometry& d) {
  return {d.V,         d.V_phi,      d.V_beta,      d.tau,      d.psi_t,
          d.ro,        d.ro_phi,     d.ro_beta,     d.ro_phiphi, d.ro_phibeta,
          d.ro_betabeta, d.rv,       d.rv_phi,      d.rv_beta,  d.rv_phiphi,
          d.rv_phibeta, d.rv_betabeta, d.gamma_o,   d.gamma_v};
}

GeometryTables::GeometryTables(const PumpGeometry& g, const TableOptions& o, double beta_lo,
                               double beta_hi)
    : g_(g) {
  if (const std::string e = o.IsValid(); !e.empty()) throw InputError("tables", e);
  if (const std::string e = g.IsValid(); !e.empty()) throw InputError("geometry", e);
  n_dc_ = g.n_dc();
  n_phi_ = static_cast<int>(std::lround(360.0 / o.dphi_deg));
  n_beta_ = o.n_beta;
  dphi_ = 2 * std::numbers::pi / n_phi_;
  inv_dphi_ = 1.0 / dphi_;
  beta0_ = g.beta_min;
  dbeta_ = (g.beta_max - g.beta_min) / n_beta_;
  inv_dbeta_ = 1.0 / dbeta_;
  const double ylo = std::clamp((beta_lo - beta0_) * inv_dbeta_, 0.0, double(n_beta_));
  const double yhi = std::clamp((beta_hi - beta0_) * inv_dbeta_, 0.0, double(n_beta_));
  j_lo_ = std::min(static_cast<int>(std::floor(ylo)), n_beta_ - 1);
  j_hi_ = std::max(static_cast<int>(std::ceil(yhi)), j_lo_ + 1);
  n_rows_ = j_hi_ - j_lo_ + 1;
  data_.resize(static_cast<size_t>(n_dc_) * n_rows_ * n_phi_ * kGeoCount);
  for (int dc = 0; dc < n_dc_; ++dc)
    for (int ib = j_lo_; ib <= j_hi_; ++ib)
      for (int ip = 0; ip < n_phi_; ++ip) {
        const GeoRow row = to_row(dc_geometry(g, g.alpha[dc], ip * dphi_, beta_at(ib)));
        double* dst = const_cast<double*>(entry(dc, ib, ip));
        for (int q = 0; q < kGeoCount; ++q) dst[q] = row[q];
      }
  // A single beta (locked stator): blend its two rows once, with the same weights lookup uses.
  if (beta_lo == beta_hi) {
    fixed_row_.resize(static_cast<size_t>(n_dc_) * n_phi_ * kGeoCount);
    std::vector<double> tmp(kGeoCount);
    for (int dc = 0; dc < n_dc_; ++dc)
      for (int ip = 0; ip < n_phi_; ++ip) {
        lookup(dc, ip * dphi_, beta_lo, tmp.data());
        std::copy(tmp.begin(), tmp.end(), &fixed_row_[(static_cast<size_t>(dc) * n_phi_ + ip) * kGeoCount]);
      }
    fixed_ = true;
  }
}

void GeometryTables::lookup(int dc, double phi, double beta, double* out) const {
  if (fixed_) {  // one blended row: interpolate in phi only
    double x = phi * inv_dphi_;
    x -= n_phi_ * std::floor(x / n_phi_);
    int i0 = static_cast<int>(x);
    if (i0 >= n_phi_) i0 = 0;
    const double fx = x - i0;
    const int i1 = (i0 + 1 == n_phi_) ? 0 : i0 + 1;
    const double* a = &fixed_row_[(static_cast<size_t>(dc) * n_phi_ + i0) * kGeoCount];
    const double* b = &fixed_row_[(static_cast<size_t>(dc) * n_phi_ + i1) * kGeoCount];
    for (int q = 0; q < kGeoCount; ++q) out[q] = a[q] + fx * (b[q] - a[q]);
    return;
  }
  double x = phi * inv_dphi_;
  x -= n_phi_ * std::floor(x / n_phi_);
  int i0 = static_cast<int>(x);
  if (i0 >= n_phi_) i0 = 0;  // x rounded up to exactly n_phi
  const double fx = x - i0;
  const int i1 = (i0 + 1 == n_phi_) ? 0 : i0 + 1;
  double y = (beta - beta0_) * inv_dbeta_;
  if (y < j_lo_) y = j_lo_;
  if (y > j_hi_) y = j_hi_;
  int j0 = static_cast<int>(y);
  if (j0 >= j_hi_) j0 = j_hi_ - 1;
  const double fy = y - j0;
  const double* a = entry(dc, j0, i0);
  const double* b = entry(dc, j0, i1);
  const double* c = entry(dc, j0 + 1, i0);
  const double* d = entry(dc, j0 + 1, i1);
  const double w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
  for (int q = 0; q < kGeoCount; ++q) out[q] = w00 * a[q] + w10 * b[q] + w01 * c[q] + w11 * d[q];
}

GeoRow GeometryTables::exact(int dc, double phi, double beta) const {
  return to_row(dc_geometry(g_, g_.alpha[dc], phi, beta));
}

}  // namespace vdvp::engine

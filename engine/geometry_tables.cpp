#include "engine/geometry_tables.hpp"

#include <algorithm>
#include <chrono>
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

// clang-format off
GeoRow to_row(const DcGeometry& d) {
  return {d.V,         d.V_phi,      d.V_beta,      d.tau,      d.psi_t,
          d.ro,        d.ro_phi,     d.ro_beta,     d.ro_phiphi, d.ro_phibeta,
          d.ro_betabeta, d.rv,       d.rv_phi,      d.rv_beta,  d.rv_phiphi,
          d.rv_phibeta, d.rv_betabeta, d.gamma_o,   d.gamma_v};
}
// clang-format on

GeometryRows::GeometryRows(const PumpGeometry& g, const TableOptions& o) : g_(g), o_(o) {
  if (const std::string e = o.IsValid(); !e.empty()) throw InputError("tables", e);
  if (const std::string e = g.IsValid(); !e.empty()) throw InputError("geometry", e);
  n_dc_ = g.n_dc();
  n_phi_ = static_cast<int>(std::lround(360.0 / o.dphi_deg));
  n_beta_ = o.n_beta;
  dphi_ = 2 * std::numbers::pi / n_phi_;
  beta0_ = g.beta_min;
  dbeta_ = (g.beta_max - g.beta_min) / n_beta_;
  row_size_ = static_cast<size_t>(n_dc_) * n_phi_ * kGeoCount;
  ptr_ = std::make_unique<std::atomic<const double*>[]>(n_beta_ + 1);
  once_ = std::make_unique<std::once_flag[]>(n_beta_ + 1);
  data_ = std::make_unique<std::unique_ptr<double[]>[]>(n_beta_ + 1);
  for (int ib = 0; ib <= n_beta_; ++ib) ptr_[ib].store(nullptr, std::memory_order_relaxed);
}

const double* GeometryRows::build(int ib) const {
  std::call_once(once_[ib], [&] {
    const auto t0 = std::chrono::steady_clock::now();
    // Uninitialised storage: every value is written below (no zero-fill of the whole table).
    std::unique_ptr<double[]> buf(new double[row_size_]);
    const double beta = beta_at(ib);
    for (int dc = 0; dc < n_dc_; ++dc)
      for (int ip = 0; ip < n_phi_; ++ip) {
        const GeoRow r = to_row(dc_geometry(g_, g_.alpha[dc], ip * dphi_, beta));
        std::copy(r.begin(), r.end(), &buf[(static_cast<size_t>(dc) * n_phi_ + ip) * kGeoCount]);
      }
    // The once_flag makes this the only writer of slot ib; data_ owns what ptr_ publishes.
    data_[ib] = std::move(buf);
    ptr_[ib].store(data_[ib].get(), std::memory_order_release);
    built_.fetch_add(1);
    build_ns_.fetch_add(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0)
            .count());
  });
  return ptr_[ib].load(std::memory_order_acquire);
}

GeometryTables::GeometryTables(const PumpGeometry& g, const TableOptions& o, double beta_lo,
                               double beta_hi)
    : rows_(std::make_shared<const GeometryRows>(g, o)) {
  init(beta_lo, beta_hi);
}

GeometryTables::GeometryTables(std::shared_ptr<const GeometryRows> rows, double beta_lo,
                               double beta_hi)
    : rows_(std::move(rows)) {
  init(beta_lo, beta_hi);
}

void GeometryTables::init(double beta_lo, double beta_hi) {
  const GeometryRows& r = *rows_;
  const int n_beta = r.n_beta();
  n_phi_ = r.n_phi();
  inv_dphi_ = 1.0 / r.phi_step();
  beta0_ = r.beta_at(0);
  inv_dbeta_ = 1.0 / r.beta_step();
  const double ylo = std::clamp((beta_lo - beta0_) * inv_dbeta_, 0.0, double(n_beta));
  const double yhi = std::clamp((beta_hi - beta0_) * inv_dbeta_, 0.0, double(n_beta));
  j_lo_ = std::min(static_cast<int>(std::floor(ylo)), n_beta - 1);
  j_hi_ = std::max(static_cast<int>(std::ceil(yhi)), j_lo_ + 1);
  // A single beta (locked stator): blend its two rows once, with the same weights lookup uses.
  if (beta_lo == beta_hi) {
    const int n_dc = r.n_dc();
    fixed_row_.resize(static_cast<size_t>(n_dc) * n_phi_ * kGeoCount);
    for (int dc = 0; dc < n_dc; ++dc)
      for (int ip = 0; ip < n_phi_; ++ip)
        lookup(dc, ip * r.phi_step(), beta_lo,
               &fixed_row_[(static_cast<size_t>(dc) * n_phi_ + ip) * kGeoCount]);
    fixed_ = true;
  }
}

void GeometryTables::lookup(int dc, double phi, double beta, double* out) const {
  double x = phi * inv_dphi_;
  x -= n_phi_ * std::floor(x / n_phi_);
  int i0 = static_cast<int>(x);
  if (i0 >= n_phi_) i0 = 0;  // x rounded up to exactly n_phi
  const double fx = x - i0;
  const int i1 = (i0 + 1 == n_phi_) ? 0 : i0 + 1;
  const size_t o0 = (static_cast<size_t>(dc) * n_phi_ + i0) * kGeoCount;
  const size_t o1 = (static_cast<size_t>(dc) * n_phi_ + i1) * kGeoCount;
  if (fixed_) {  // one blended row: interpolate in phi only
    const double* a = &fixed_row_[o0];
    const double* b = &fixed_row_[o1];
    for (int q = 0; q < kGeoCount; ++q) out[q] = a[q] + fx * (b[q] - a[q]);
    return;
  }
  double y = (beta - beta0_) * inv_dbeta_;
  if (y < j_lo_) y = j_lo_;
  if (y > j_hi_) y = j_hi_;
  int j0 = static_cast<int>(y);
  if (j0 >= j_hi_) j0 = j_hi_ - 1;
  const double fy = y - j0;
  const double* r0 = rows_->row(j0);
  const double* r1 = rows_->row(j0 + 1);
  const double* a = r0 + o0;
  const double* b = r0 + o1;
  const double* c = r1 + o0;
  const double* d = r1 + o1;
  const double w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
  for (int q = 0; q < kGeoCount; ++q) out[q] = w00 * a[q] + w10 * b[q] + w01 * c[q] + w11 * d[q];
}

GeoRow GeometryTables::exact(int dc, double phi, double beta) const {
  const PumpGeometry& g = rows_->geometry();
  return to_row(dc_geometry(g, g.alpha[dc], phi, beta));
}

}  // namespace vdvp::engine

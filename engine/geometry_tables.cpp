#include "engine/geometry_tables.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <new>
#include <numbers>

#include "common/error.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace vdvp::engine {

std::string TableOptions::IsValid() const {
  if (!(dphi_deg > 0 && dphi_deg <= 10)) return "tables.dphi_deg must be in (0, 10]";
  const double n = 360.0 / dphi_deg;
  if (std::abs(n - std::round(n)) > 1e-9) return "tables.dphi_deg must divide 360";
  if (n_beta < 2 || n_beta > 100000) return "tables.n_beta must be in [2, 100000]";
  return "";
}

// The tables copy DcGeometry as it is: its fields must be the GeoRow columns in order.
#define VDVP_COLUMN(field, q) static_assert(offsetof(DcGeometry, field) == q * sizeof(double));
VDVP_COLUMN(V, kV)
VDVP_COLUMN(V_phi, kVphi)
VDVP_COLUMN(V_beta, kVbeta)
VDVP_COLUMN(tau, kTau)
VDVP_COLUMN(psi_t, kPsi)
VDVP_COLUMN(ro, kRo)
VDVP_COLUMN(ro_phi, kRoPhi)
VDVP_COLUMN(ro_beta, kRoBeta)
VDVP_COLUMN(ro_phiphi, kRoPhiPhi)
VDVP_COLUMN(ro_phibeta, kRoPhiBeta)
VDVP_COLUMN(ro_betabeta, kRoBetaBeta)
VDVP_COLUMN(rv, kRv)
VDVP_COLUMN(rv_phi, kRvPhi)
VDVP_COLUMN(rv_beta, kRvBeta)
VDVP_COLUMN(rv_phiphi, kRvPhiPhi)
VDVP_COLUMN(rv_phibeta, kRvPhiBeta)
VDVP_COLUMN(rv_betabeta, kRvBetaBeta)
VDVP_COLUMN(gamma_o, kGammaO)
VDVP_COLUMN(gamma_v, kGammaV)
#undef VDVP_COLUMN
static_assert(sizeof(DcGeometry) == kGeoCount * sizeof(double));

// clang-format off
GeoRow to_row(const DcGeometry& d) {
  return {d.V,         d.V_phi,      d.V_beta,      d.tau,      d.psi_t,
          d.ro,        d.ro_phi,     d.ro_beta,     d.ro_phiphi, d.ro_phibeta,
          d.ro_betabeta, d.rv,       d.rv_phi,      d.rv_beta,  d.rv_phiphi,
          d.rv_phibeta, d.rv_betabeta, d.gamma_o,   d.gamma_v};
}
// clang-format on

GeometryRows::Row::Row(size_t n, const DcRowBuilder::AtBeta& b)
    : at(b), ptr(new std::atomic<const double*>[n]) {
  for (size_t i = 0; i < n; ++i) ptr[i].store(nullptr, std::memory_order_relaxed);
}

GeometryRows::GeometryRows(const PumpGeometry& g, const TableOptions& o) : g_(g), o_(o) {
  if (const std::string e = o.IsValid(); !e.empty()) throw InputError("tables", e);
  if (const std::string e = g.IsValid(); !e.empty()) throw InputError("geometry", e);
  n_dc_ = g.n_dc();
  n_phi_ = static_cast<int>(std::lround(360.0 / o.dphi_deg));
  n_blk_ = (n_phi_ + kBlock - 1) / kBlock;
  n_beta_ = o.n_beta;
  dphi_ = 2 * std::numbers::pi / n_phi_;
  beta0_ = g.beta_min;
  dbeta_ = (g.beta_max - g.beta_min) / n_beta_;
  cos_.resize(n_phi_ + 1);
  sin_.resize(n_phi_ + 1);
  for (int ip = 0; ip < n_phi_; ++ip) {
    cos_[ip] = std::cos(ip * dphi_);
    sin_[ip] = std::sin(ip * dphi_);
  }
  for (int dc = 0; dc < n_dc_; ++dc) builders_.emplace_back(g_, g_.alpha[dc]);
  cos_[n_phi_] = cos_[0];  // the last block's closing entry is index 0, bit for bit
  sin_[n_phi_] = sin_[0];
  index_ = std::make_unique<std::atomic<const std::atomic<const double*>*>[]>(n_beta_ + 1);
  row_once_ = std::make_unique<std::once_flag[]>(n_beta_ + 1);
  rows_ = std::make_unique<std::unique_ptr<Row>[]>(n_beta_ + 1);
  const size_t slots = static_cast<size_t>(n_dc_) * n_blk_;
  none_ = std::make_unique<std::atomic<const double*>[]>(slots);
  for (size_t i = 0; i < slots; ++i) none_[i].store(nullptr, std::memory_order_relaxed);
  for (int ib = 0; ib <= n_beta_; ++ib) index_[ib].store(none_.get(), std::memory_order_relaxed);
}

GeometryRows::Row& GeometryRows::row_blocks(int ib) const {
  std::call_once(row_once_[ib], [&] {
    // The row_once_ flag makes this the only writer of slot ib; rows_ owns what index_ publishes.
    rows_[ib] = std::make_unique<Row>(static_cast<size_t>(n_dc_) * n_blk_,
                                      DcRowBuilder::at_beta(g_, beta_at(ib)));
    index_[ib].store(rows_[ib]->ptr.get(), std::memory_order_release);
  });
  return *rows_[ib];
}

const double* GeometryRows::build(int ib, int dc, int k) const {
  Row& row = row_blocks(ib);
  const size_t slot = static_cast<size_t>(dc) * n_blk_ + k;
  std::lock_guard lock(row.mu);
  if (const double* p = row.ptr[slot].load(std::memory_order_acquire)) return p;  // built meanwhile
  const auto t0 = std::chrono::steady_clock::now();
  const int first = k * kBlock, n = std::min(kBlock, n_phi_ - first) + 1;
  DcGeometry d[kBlock + 1];
  builders_[dc].build(row.at, n, &cos_[first], &sin_[first], d);
  // Uninitialised storage: the n entries are written here, the rest (a short last block) is never
  // read. DcGeometry is the GeoRow layout (static_asserts above).
  double* buf = allocate_block();
  std::memcpy(buf, d, n * sizeof(DcGeometry));
  // The mutex makes this the only writer of the slot; chunks_ owns what ptr publishes.
  row.ptr[slot].store(buf, std::memory_order_release);
  if (row.built++ == 0) rows_built_.fetch_add(1);
  blocks_built_.fetch_add(1);
  build_ns_.fetch_add(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0)
          .count());
  return buf;
}

void GeometryRows::Free::operator()(double* p) const { std::free(p); }

double* GeometryRows::allocate_block() const {
  constexpr size_t kChunkBytes = size_t{2} << 20, kChunk = kChunkBytes / sizeof(double);
  const size_t n = static_cast<size_t>(kBlock + 1) * kGeoCount;
  static_assert(kChunk >= (kBlock + 1) * kGeoCount);
  std::lock_guard lock(chunk_mu_);
  if (chunks_.empty() || chunk_used_ + n > kChunk) {
    void* p = std::aligned_alloc(kChunkBytes, kChunkBytes);
    if (p == nullptr) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(p, kChunkBytes, MADV_HUGEPAGE);  // a hint: without it, 4 KB pages as before
#endif
    chunks_.emplace_back(static_cast<double*>(p));
    chunk_used_ = 0;
  }
  double* b = chunks_.back().get() + chunk_used_;
  chunk_used_ += n;
  return b;
}

void GeometryRows::build_row(int ib) const {
  for (int dc = 0; dc < n_dc_; ++dc)
    for (int k = 0; k < n_blk_; ++k) block(ib, dc, k);
}

bool GeometryRows::has_block(int ib, int dc, int k) const {
  return index_[ib].load(std::memory_order_acquire)[dc * n_blk_ + k].load(
             std::memory_order_acquire) != nullptr;
}

bool GeometryRows::has_row(int ib) const {
  if (index_[ib].load(std::memory_order_acquire) == none_.get()) return false;
  std::lock_guard lock(rows_[ib]->mu);
  return rows_[ib]->built > 0;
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

namespace {
// V across a phi cell from its values and slopes dV/dphi at both ends (cubic Hermite): C1 in phi,
// where the linear interpolant's slope jumps at every node. The pressures follow from mass over
// V (DisplacementChambers), so a kink in V every 0.5 deg is a kink in every flow, and CVODE
// took five times the steps to cross them.
double hermite_volume(const double* a, const double* b, double t, double h) {
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * a[kV] + (3 * t2 - 2 * t3) * b[kV] +
         h * ((t3 - 2 * t2 + t) * a[kVphi] + (t3 - t2) * b[kVphi]);
}
}  // namespace

// Inlined into both callers: they run per DC on every right-hand side.
[[gnu::always_inline]] inline GeometryTables::Cell GeometryTables::locate(int dc, double phi,
                                                                          double beta) const {
  double x = phi * inv_dphi_;
  x -= n_phi_ * std::floor(x / n_phi_);
  int i0 = static_cast<int>(x);
  if (i0 >= n_phi_) i0 = 0;  // x rounded up to exactly n_phi
  const double fx = x - i0;
  if (fixed_) {  // one blended row: phi only
    const int i1 = (i0 + 1 == n_phi_) ? 0 : i0 + 1;
    return {&fixed_row_[(static_cast<size_t>(dc) * n_phi_ + i0) * kGeoCount],
            &fixed_row_[(static_cast<size_t>(dc) * n_phi_ + i1) * kGeoCount],
            nullptr,
            nullptr,
            fx,
            0.0};
  }
  double y = (beta - beta0_) * inv_dbeta_;
  if (y < j_lo_) y = j_lo_;
  if (y > j_hi_) y = j_hi_;
  int j0 = static_cast<int>(y);
  if (j0 >= j_hi_) j0 = j_hi_ - 1;
  // Both cell corners i0, i0 + 1 are in i0's block (it holds the next block's first entry too).
  const int k = i0 / GeometryRows::kBlock, o = (i0 - k * GeometryRows::kBlock) * kGeoCount;
  const double* a = rows_->block(j0, dc, k) + o;
  const double* c = rows_->block(j0 + 1, dc, k) + o;
  return {a, a + kGeoCount, c, c + kGeoCount, fx, y - j0};
}

void GeometryTables::lookup(int dc, double phi, double beta, double* out) const {
  const Cell q = locate(dc, phi, beta);
  const double h = rows_->phi_step(), fx = q.fx, fy = q.fy;
  if (q.c == nullptr) {  // one blended row: interpolate in phi only
    for (int k = 0; k < kGeoCount; ++k) out[k] = q.a[k] + fx * (q.b[k] - q.a[k]);
    out[kV] = hermite_volume(q.a, q.b, fx, h);
    return;
  }
  const double w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
  for (int k = 0; k < kGeoCount; ++k)
    out[k] = w00 * q.a[k] + w10 * q.b[k] + w01 * q.c[k] + w11 * q.d[k];
  out[kV] = (1 - fy) * hermite_volume(q.a, q.b, fx, h) + fy * hermite_volume(q.c, q.d, fx, h);
}

double GeometryTables::volume(int dc, double phi, double beta) const {
  const Cell q = locate(dc, phi, beta);
  const double h = rows_->phi_step();
  if (q.c == nullptr) return hermite_volume(q.a, q.b, q.fx, h);
  return (1 - q.fy) * hermite_volume(q.a, q.b, q.fx, h) + q.fy * hermite_volume(q.c, q.d, q.fx, h);
}

GeoRow GeometryTables::exact(int dc, double phi, double beta) const {
  const PumpGeometry& g = rows_->geometry();
  return to_row(dc_geometry(g, g.alpha[dc], phi, beta));
}

}  // namespace vdvp::engine

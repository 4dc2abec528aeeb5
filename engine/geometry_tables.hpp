#pragma once
// Per-DC lookup tables of the geometric quantities on a (phi, beta) grid (Sec. 3.3-3.4, 3.9-3.10),
// filled from the closed forms of geometry.hpp and read by bilinear interpolation in the ODE
// right-hand side. Stored per beta row (all DCs of one beta together), each row built once on
// first use, so a free stator pays only for the rows its trajectory visits and cases of one pump
// share rows (engine/table_cache.hpp).
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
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
// clang-format off
enum GeoQ : int {
  kV, kVphi, kVbeta, kTau, kPsi,
  kRo, kRoPhi, kRoBeta, kRoPhiPhi, kRoPhiBeta, kRoBetaBeta,
  kRv, kRvPhi, kRvBeta, kRvPhiPhi, kRvPhiBeta, kRvBetaBeta,
  kGammaO, kGammaV,
  kGeoCount
};
// clang-format on
using GeoRow = std::array<double, kGeoCount>;

GeoRow to_row(const DcGeometry& d);

// The n_beta + 1 beta rows of one pump geometry and table options. Row ib holds, for every DC and
// phi grid point, the closed-form values at beta_at(ib); it is computed on the first row(ib) call,
// exactly once even when threads ask for it together, and never changes after: a row's content
// depends only on (geometry, options, ib), so sharing it is bit-identical to building it per case.
// Memory: row_bytes() per built row, at most (n_beta + 1) rows.
class GeometryRows {
 public:
  // Throws InputError("tables"/"geometry", ...) for invalid options or geometry.
  GeometryRows(const PumpGeometry& g, const TableOptions& o);
  GeometryRows(const GeometryRows&) = delete;
  GeometryRows& operator=(const GeometryRows&) = delete;

  // Row ib in [0, n_beta]: n_dc blocks of n_phi entries of kGeoCount values.
  const double* row(int ib) const {
    const double* p = ptr_[ib].load(std::memory_order_acquire);
    return p != nullptr ? p : build(ib);
  }
  bool has_row(int ib) const { return ptr_[ib].load(std::memory_order_acquire) != nullptr; }

  int n_dc() const { return n_dc_; }
  int n_phi() const { return n_phi_; }
  int n_beta() const { return n_beta_; }
  double phi_step() const { return dphi_; }
  double beta_step() const { return dbeta_; }
  double beta_at(int ib) const { return beta0_ + ib * dbeta_; }
  const PumpGeometry& geometry() const { return g_; }
  const TableOptions& options() const { return o_; }

  int rows_built() const { return built_.load(); }
  double build_s() const { return 1e-9 * static_cast<double>(build_ns_.load()); }
  size_t row_bytes() const { return row_size_ * sizeof(double); }
  size_t bytes() const { return static_cast<size_t>(rows_built()) * row_bytes(); }

 private:
  const double* build(int ib) const;

  PumpGeometry g_;
  TableOptions o_;
  int n_dc_, n_phi_, n_beta_;
  double dphi_, beta0_, dbeta_;
  size_t row_size_;  // doubles per row
  std::unique_ptr<std::atomic<const double*>[]> ptr_;
  std::unique_ptr<std::once_flag[]> once_;
  std::unique_ptr<std::unique_ptr<double[]>[]> data_;  // written once per row, under once_
  mutable std::atomic<int> built_{0};
  mutable std::atomic<int64_t> build_ns_{0};
};

class GeometryTables {
 public:
  // Covers [beta_lo, beta_hi] only (a locked stator needs two rows); lookups outside that window
  // are clamped to it. Defaults cover the whole stroke. Rows come from its own GeometryRows.
  GeometryTables(const PumpGeometry& g, const TableOptions& o, double beta_lo = -1e300,
                 double beta_hi = 1e300);
  // The same window on shared rows (engine/table_cache.hpp).
  explicit GeometryTables(std::shared_ptr<const GeometryRows> rows, double beta_lo = -1e300,
                          double beta_hi = 1e300);

  // Bilinear in (phi, beta); phi periodic, beta clamped to [beta_min, beta_max]. A row not built
  // yet is built here (thread-safe).
  void lookup(int dc, double phi, double beta, double* out) const;
  // Exact (closed-form) values, for checks.
  GeoRow exact(int dc, double phi, double beta) const;

  int n_dc() const { return rows_->n_dc(); }
  int n_phi() const { return rows_->n_phi(); }
  int n_beta() const { return rows_->n_beta(); }
  double phi_step() const { return rows_->phi_step(); }
  double beta_step() const { return rows_->beta_step(); }
  double beta_at(int ib) const { return rows_->beta_at(ib); }
  int first_row() const { return j_lo_; }
  int last_row() const { return j_hi_; }
  const double* entry(int dc, int ib, int iphi) const {
    return rows_->row(ib) + (static_cast<size_t>(dc) * n_phi_ + iphi) * kGeoCount;
  }
  const PumpGeometry& geometry() const { return rows_->geometry(); }
  const std::shared_ptr<const GeometryRows>& rows() const { return rows_; }

 private:
  void init(double beta_lo, double beta_hi);

  std::shared_ptr<const GeometryRows> rows_;
  int n_phi_, j_lo_, j_hi_;
  double inv_dphi_, beta0_, inv_dbeta_;
  bool fixed_ = false;  // built for one beta: lookups ignore beta (a locked stator)
  std::vector<double> fixed_row_;
};

}  // namespace vdvp::engine

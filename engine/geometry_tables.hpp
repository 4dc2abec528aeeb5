#pragma once
// Per-DC lookup tables of the geometric quantities on a (phi, beta) grid (Sec. 3.3-3.4, 3.9-3.10),
// filled from the closed forms of geometry.hpp and read by bilinear interpolation in the ODE
// right-hand side. Stored per beta row in blocks of phi cells, each block built once on first use,
// so a free stator pays only for the parts of the rows its trajectory visits and cases of one pump
// share them (engine/table_cache.hpp).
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
// phi grid point, the closed-form values at beta_at(ib) (DcRowBuilder). A row is stored in
// blocks of kBlock phi cells per DC, each computed on its first block() call, exactly once even
// when threads ask for it together, and never changed after: an entry depends only on (geometry,
// options, ib, dc, phi index), so sharing blocks is bit-identical to building them per case, and a
// stator crossing a row in a few shaft degrees pays for the few blocks it reads only.
// Block k holds the entries of phi indices k kBlock ... k kBlock + cells, the last one being the
// next block's first (index 0 for the last block): a bilinear cell never straddles two blocks.
// Memory: block_bytes() per built block, row_bytes() per fully built row.
class GeometryRows {
 public:
  static constexpr int kBlock = 16;  // phi cells per block (8 deg at 0.5 deg)

  // Throws InputError("tables"/"geometry", ...) for invalid options or geometry.
  GeometryRows(const PumpGeometry& g, const TableOptions& o);
  GeometryRows(const GeometryRows&) = delete;
  GeometryRows& operator=(const GeometryRows&) = delete;

  // Block k in [0, n_blocks()) of DC dc in row ib in [0, n_beta]: up to kBlock + 1 entries of
  // kGeoCount values. Lock-free once built.
  const double* block(int ib, int dc, int k) const {
    const double* p =
        index_[ib].load(std::memory_order_acquire)[dc * n_blk_ + k].load(std::memory_order_acquire);
    return p != nullptr ? p : build(ib, dc, k);
  }
  // Entry (dc, ib, iphi), building its block if needed.
  const double* entry(int dc, int ib, int iphi) const {
    return block(ib, dc, iphi / kBlock) + (iphi % kBlock) * kGeoCount;
  }
  // Every block of row ib.
  void build_row(int ib) const;
  bool has_block(int ib, int dc, int k) const;
  bool has_row(int ib) const;  // some block of row ib is built

  int n_dc() const { return n_dc_; }
  int n_phi() const { return n_phi_; }
  int n_beta() const { return n_beta_; }
  int n_blocks() const { return n_blk_; }  // per DC and row
  double phi_step() const { return dphi_; }
  double beta_step() const { return dbeta_; }
  double beta_at(int ib) const { return beta0_ + ib * dbeta_; }
  const PumpGeometry& geometry() const { return g_; }
  const TableOptions& options() const { return o_; }

  int rows_built() const { return rows_built_.load(); }  // rows with at least one block built
  int64_t blocks_built() const { return blocks_built_.load(); }
  double build_s() const { return 1e-9 * static_cast<double>(build_ns_.load()); }
  size_t block_bytes() const {
    return static_cast<size_t>(kBlock + 1) * kGeoCount * sizeof(double);
  }
  size_t row_bytes() const { return static_cast<size_t>(n_dc_) * n_blk_ * block_bytes(); }
  size_t bytes() const { return static_cast<size_t>(blocks_built()) * block_bytes(); }

 private:
  // The blocks of one row, allocated when its first block is built.
  struct Row {
    Row(size_t n, const DcRowBuilder::AtBeta& b);
    DcRowBuilder::AtBeta at;                            // the row's beta terms, formed once
    std::unique_ptr<std::atomic<const double*>[]> ptr;  // into chunks_, set once, under mu
    // Not a once_flag per block: glibc's pthread_once makes a futex syscall on every completion.
    std::mutex mu;
    int built = 0;  // under mu
  };
  struct Free {
    void operator()(double* p) const;
  };
  const double* build(int ib, int dc, int k) const;
  Row& row_blocks(int ib) const;
  double* allocate_block() const;

  PumpGeometry g_;
  TableOptions o_;
  int n_dc_, n_phi_, n_beta_, n_blk_;
  double dphi_, beta0_, dbeta_;
  std::vector<double> cos_, sin_;       // of the phi grid, n_phi + 1 (the last is index 0 again)
  std::vector<DcRowBuilder> builders_;  // one per DC
  // Row::ptr once published, before that none_ (all null): one test on the hot path, not two.
  std::unique_ptr<std::atomic<const std::atomic<const double*>*>[]> index_;
  std::unique_ptr<std::atomic<const double*>[]> none_;
  std::unique_ptr<std::once_flag[]> row_once_;
  std::unique_ptr<std::unique_ptr<Row>[]> rows_;  // written once per row, under row_once_
  // Block storage: 2 MB chunks asked for as transparent huge pages where the system offers them
  // (one page fault per chunk instead of one per 4 KB page: faulting fresh pages took about as
  // long as computing the blocks in a first build), carved in build order, freed with the rows.
  mutable std::mutex chunk_mu_;
  mutable std::vector<std::unique_ptr<double, Free>> chunks_;
  mutable size_t chunk_used_ = 0;  // doubles handed out from the last chunk
  mutable std::atomic<int> rows_built_{0};
  mutable std::atomic<int64_t> blocks_built_{0};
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

  // Bilinear in (phi, beta); phi periodic, beta clamped to [beta_min, beta_max]. A block not
  // built yet is built here (thread-safe).
  void lookup(int dc, double phi, double beta, double* out) const;
  // lookup()'s V alone.
  double volume(int dc, double phi, double beta) const;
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
  const double* entry(int dc, int ib, int iphi) const { return rows_->entry(dc, ib, iphi); }
  const PumpGeometry& geometry() const { return rows_->geometry(); }
  const std::shared_ptr<const GeometryRows>& rows() const { return rows_; }

 private:
  void init(double beta_lo, double beta_hi);
  // The cell (dc, phi, beta) falls in: its phi-corners a, b in the lower beta row and c, d in the
  // upper one (c, d null for a fixed table), and the position (fx, fy) in it.
  struct Cell {
    const double *a, *b, *c, *d;
    double fx, fy;
  };
  Cell locate(int dc, double phi, double beta) const;

  std::shared_ptr<const GeometryRows> rows_;
  int n_phi_, j_lo_, j_hi_;
  double inv_dphi_, beta0_, inv_dbeta_;
  bool fixed_ = false;  // built for one beta: lookups ignore beta (a locked stator)
  std::vector<double> fixed_row_;
};

}  // namespace vdvp::engine

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <thread>
#include <vector>

#include "common/error.hpp"
#include "engine/geometry_tables.hpp"
#include "tests/engine/fixtures.hpp"

namespace vdvp::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

using testing::reference_geometry;

// The tables converge at second order in phi (bilinear), V at fourth (cubic Hermite from V and
// dV/dphi): halving the phi step quarters the worst error, and divides V's by 16.
TEST(GeometryTables, InterpolationErrorIsSecondOrderAndFourthForTheVolume) {
  const PumpGeometry g = reference_geometry();
  const double beta = 0.6 * g.beta_max;
  std::vector<double> err, err_v;
  for (double d : {2.0, 1.0, 0.5}) {
    TableOptions o;
    o.dphi_deg = d;
    const GeometryTables t(g, o);
    double worst = 0, worst_v = 0;
    for (double phi = 0.013; phi < 2 * std::numbers::pi; phi += 0.0371) {
      double out[kGeoCount];
      t.lookup(0, phi, beta, out);
      const GeoRow ex = t.exact(0, phi, beta);
      worst_v = std::max(worst_v, std::abs(out[kV] - ex[kV]) / ex[kV]);
      worst = std::max(worst, std::abs(out[kVphi] - ex[kVphi]) / std::abs(ex[kV]));
    }
    err.push_back(worst);
    err_v.push_back(worst_v);
  }
  EXPECT_NEAR(err[0] / err[1], 4.0, 1.0);
  EXPECT_NEAR(err[1] / err[2], 4.0, 1.0);
  EXPECT_NEAR(err_v[0] / err_v[1], 16.0, 4.0);
  EXPECT_NEAR(err_v[1] / err_v[2], 16.0, 4.0);
  EXPECT_LT(err_v[2], 1e-7);
}

// A table built for one beta (locked stator) blends its two rows once; it must agree with the
// general two-row lookup.
TEST(GeometryTables, FixedBetaTableMatchesGeneralLookup) {
  const PumpGeometry g = reference_geometry();
  const TableOptions o;
  const double beta = 0.4321 * g.beta_max;
  const GeometryTables full(g, o), fixed(g, o, beta, beta);
  for (int dc = 0; dc < g.n_dc(); ++dc)
    for (double phi = 0.0; phi < 2 * std::numbers::pi; phi += 0.0517) {
      double a[kGeoCount], b[kGeoCount];
      full.lookup(dc, phi, beta, a);
      fixed.lookup(dc, phi, beta, b);
      for (int q = 0; q < kGeoCount; ++q)
        EXPECT_NEAR(a[q], b[q], 1e-12 * (std::abs(a[q]) + 1e-9)) << "dc " << dc << " q " << q;
    }
}

TEST(GeometryTables, PeriodicInPhi) {
  const GeometryTables t(reference_geometry(), TableOptions{});
  double a[kGeoCount], b[kGeoCount];
  t.lookup(2, 0.3, 0.05, a);
  t.lookup(2, 0.3 + 2 * std::numbers::pi, 0.05, b);
  for (int q = 0; q < kGeoCount; ++q) EXPECT_NEAR(a[q], b[q], 1e-12 * (std::abs(a[q]) + 1e-9));
}

// Each DC's quantity q over the whole phi row at beta, largest magnitude (the scale of the row
// builder's round-off, tests/engine/test_geometry.cpp).
double row_scale(const PumpGeometry& g, int dc, double beta, int q) {
  double m = 0;
  for (int ip = 0; ip < 720; ++ip)
    m = std::max(m, std::abs(to_row(dc_geometry(g, g.alpha[dc], ip * 0.5 * kDeg, beta))[q]));
  return m;
}

// Blocks are computed on first use only, and hold the row builder's values at the grid points:
// bit for bit what DcRowBuilder gives, the closed form of dc_geometry to round-off.
TEST(GeometryTables, BlocksAreBuiltOnFirstUseFromTheClosedForm) {
  const PumpGeometry g = reference_geometry();
  const TableOptions o;
  auto rows = std::make_shared<const GeometryRows>(g, o);
  EXPECT_EQ(rows->rows_built(), 0);
  EXPECT_EQ(rows->blocks_built(), 0);
  EXPECT_EQ(rows->bytes(), 0u);
  const GeometryTables t(rows);  // the whole stroke, nothing built yet
  EXPECT_EQ(rows->rows_built(), 0);
  const int k = 37;
  double out[kGeoCount];
  const double phi = 1.234;  // cell 141 of 720: block 4 of each row
  t.lookup(3, phi, rows->beta_at(k) + 0.25 * rows->beta_step(), out);
  EXPECT_EQ(rows->rows_built(), 2);
  EXPECT_EQ(rows->blocks_built(), 2);  // one block in each of the two rows, of one DC
  EXPECT_TRUE(rows->has_row(k));
  EXPECT_TRUE(rows->has_row(k + 1));
  EXPECT_FALSE(rows->has_row(k + 2));
  const int blk = static_cast<int>(phi / rows->phi_step()) / GeometryRows::kBlock;
  EXPECT_TRUE(rows->has_block(k, 3, blk));
  EXPECT_TRUE(rows->has_block(k + 1, 3, blk));
  EXPECT_FALSE(rows->has_block(k, 3, blk + 1));
  EXPECT_FALSE(rows->has_block(k, 2, blk));
  EXPECT_EQ(rows->bytes(), 2 * rows->block_bytes());
  EXPECT_EQ(rows->row_bytes(), rows->n_dc() * rows->n_blocks() * rows->block_bytes());
  std::vector<double> c(rows->n_phi()), s(rows->n_phi());
  for (int ip = 0; ip < rows->n_phi(); ++ip) {
    c[ip] = std::cos(ip * rows->phi_step());
    s[ip] = std::sin(ip * rows->phi_step());
  }
  for (int dc : {0, 6})
    for (int ip : {0, 17, rows->n_phi() - 1}) {
      DcGeometry d;
      DcRowBuilder(g, g.alpha[dc]).build(rows->beta_at(k), 1, &c[ip], &s[ip], &d);
      const GeoRow built = to_row(d);
      const GeoRow ex =
          to_row(dc_geometry(g, g.alpha[dc], ip * rows->phi_step(), rows->beta_at(k)));
      const double* e = t.entry(dc, k, ip);
      for (int q = 0; q < kGeoCount; ++q) {
        EXPECT_EQ(e[q], built[q]) << "dc " << dc << " q " << q;
        EXPECT_NEAR(e[q], ex[q], 1e-12 * row_scale(g, dc, rows->beta_at(k), q))
            << "dc " << dc << " q " << q;
      }
    }
  // The blocks of phi indices 0, 17 and the last, of DCs 0 and 6 in row k.
  const int read = 0 == 17 / GeometryRows::kBlock ? 2 : 3;
  EXPECT_EQ(rows->blocks_built(), 2 + 2 * read);
  t.lookup(3, 4.0, rows->beta_at(k) + 0.75 * rows->beta_step(), out);
  EXPECT_EQ(rows->rows_built(), 2);  // same rows again: nothing new
  rows->build_row(k);
  EXPECT_EQ(rows->bytes(), (rows->n_dc() * rows->n_blocks() + 2) * rows->block_bytes());
}

// A block ends with the next block's first entry (the last block with entry 0), the same bits:
// the bilinear cell from a block's last point to the next one reads one block only.
TEST(GeometryTables, BlocksOverlapByOneEntry) {
  const PumpGeometry g = reference_geometry();
  auto rows = std::make_shared<const GeometryRows>(g, TableOptions{});
  const int B = GeometryRows::kBlock, last = rows->n_blocks() - 1;
  ASSERT_EQ(rows->n_phi() % B, 720 % B);
  for (int dc : {1, 5}) {
    const double* b0 = rows->block(20, dc, 0);
    const double* b1 = rows->block(20, dc, 1);
    const double* bl = rows->block(20, dc, last);
    const int cells_last = rows->n_phi() - last * B;
    for (int q = 0; q < kGeoCount; ++q) {
      EXPECT_EQ(b0[B * kGeoCount + q], b1[q]) << "q " << q;
      EXPECT_EQ(bl[cells_last * kGeoCount + q], b0[q]) << "q " << q;
    }
  }
  // A lookup in the last cell of block 0 builds block 0 only, in each of its two rows.
  const GeometryTables t(rows);
  double out[kGeoCount];
  const int before = static_cast<int>(rows->blocks_built());
  t.lookup(2, (B - 0.5) * rows->phi_step(), rows->beta_at(60) + 0.5 * rows->beta_step(), out);
  EXPECT_EQ(rows->blocks_built(), before + 2);
  EXPECT_TRUE(rows->has_block(60, 2, 0));
  EXPECT_FALSE(rows->has_block(60, 2, 1));
  // And it is the midpoint of entries B - 1 and B (from block 1) of the two rows; V's Hermite
  // midpoint adds h (V'_a - V'_b) / 8.
  for (int q = 0; q < kGeoCount; ++q) {
    auto mid_of = [&](int ib) {
      const double* a = t.entry(2, ib, B - 1);
      const double* b = t.entry(2, ib, B);
      double m = 0.5 * (a[q] + b[q]);
      if (q == kV) m += rows->phi_step() * (a[kVphi] - b[kVphi]) / 8;
      return m;
    };
    const double mid = 0.5 * (mid_of(60) + mid_of(61));
    EXPECT_NEAR(out[q], mid, 1e-14 * (std::abs(mid) + 1e-9)) << "q " << q;
  }
}

// A table on shared rows is the table built on its own rows, bit for bit (locked and free).
TEST(GeometryTables, SharedRowsGiveIdenticalLookups) {
  const PumpGeometry g = reference_geometry();
  const TableOptions o;
  auto rows = std::make_shared<const GeometryRows>(g, o);
  const GeometryTables warm(rows);  // fills some rows first, so the views below reuse them
  double tmp[kGeoCount];
  for (double b = 0; b <= g.beta_max; b += 0.1 * g.beta_max) warm.lookup(1, 0.5, b, tmp);
  for (double beta : {0.0, 0.4321 * g.beta_max, 0.5 * g.beta_max, g.beta_max}) {
    const GeometryTables own(g, o, beta, beta), shared(rows, beta, beta);
    const GeometryTables own_full(g, o), shared_full(rows);
    for (int dc = 0; dc < g.n_dc(); ++dc)
      for (double phi = 0.0; phi < 2 * std::numbers::pi; phi += 0.0517) {
        double a[kGeoCount], b[kGeoCount], c[kGeoCount], d[kGeoCount];
        own.lookup(dc, phi, beta, a);
        shared.lookup(dc, phi, beta, b);
        own_full.lookup(dc, phi, beta + 0.01 * kDeg, c);
        shared_full.lookup(dc, phi, beta + 0.01 * kDeg, d);
        for (int q = 0; q < kGeoCount; ++q) {
          EXPECT_EQ(a[q], b[q]) << "beta " << beta << " dc " << dc << " q " << q;
          EXPECT_EQ(c[q], d[q]) << "beta " << beta << " dc " << dc << " q " << q;
        }
      }
  }
}

// Threads asking for the same block at once: it is computed once and all see the same values.
TEST(GeometryTables, ConcurrentFirstUseBuildsABlockOnce) {
  auto rows = std::make_shared<const GeometryRows>(reference_geometry(), TableOptions{});
  std::vector<const double*> seen(8, nullptr);
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i) threads.emplace_back([&, i] { seen[i] = rows->block(50, 3, 7); });
  for (auto& th : threads) th.join();
  EXPECT_EQ(rows->rows_built(), 1);
  EXPECT_EQ(rows->blocks_built(), 1);
  for (const double* p : seen) EXPECT_EQ(p, seen[0]);
}

// Threads building different blocks of one new row, and whole rows, at once: every block once.
TEST(GeometryTables, ConcurrentBlocksOfOneRow) {
  auto rows = std::make_shared<const GeometryRows>(reference_geometry(), TableOptions{});
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i)
    threads.emplace_back([&, i] {
      for (int k = 0; k < rows->n_blocks(); ++k) rows->block(40, i % rows->n_dc(), k);
      rows->build_row(41);
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(rows->rows_built(), 2);
  EXPECT_EQ(rows->blocks_built(), 2 * rows->n_dc() * rows->n_blocks());
  const GeometryRows alone(reference_geometry(), TableOptions{});
  for (int dc = 0; dc < rows->n_dc(); ++dc)
    for (int ip : {0, 100, 719})
      for (int q = 0; q < kGeoCount; ++q) {
        EXPECT_EQ(rows->entry(dc, 40, ip)[q], alone.entry(dc, 40, ip)[q]);
        EXPECT_EQ(rows->entry(dc, 41, ip)[q], alone.entry(dc, 41, ip)[q]);
      }
}

TEST(GeometryTables, InvalidOptionsAreBadInput) {
  TableOptions o;
  o.dphi_deg = 0.7;
  EXPECT_THROW({ const GeometryRows r(reference_geometry(), o); }, InputError);
}

}  // namespace
}  // namespace vdvp::engine

#include <gtest/gtest.h>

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

// Bilinear tables converge at second order: halving the phi step quarters the worst error.
TEST(GeometryTables, InterpolationErrorIsSecondOrder) {
  const PumpGeometry g = reference_geometry();
  const double beta = 0.6 * g.beta_max;
  std::vector<double> err;
  for (double d : {2.0, 1.0, 0.5}) {
    TableOptions o;
    o.dphi_deg = d;
    const GeometryTables t(g, o);
    double worst = 0;
    for (double phi = 0.013; phi < 2 * std::numbers::pi; phi += 0.0371) {
      double out[kGeoCount];
      t.lookup(0, phi, beta, out);
      const GeoRow ex = t.exact(0, phi, beta);
      worst = std::max(worst, std::abs(out[kV] - ex[kV]) / ex[kV]);
    }
    err.push_back(worst);
  }
  EXPECT_NEAR(err[0] / err[1], 4.0, 1.0);
  EXPECT_NEAR(err[1] / err[2], 4.0, 1.0);
  EXPECT_LT(err[2], 1e-4);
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

// Rows are computed on first use only, and hold the closed form at the grid points exactly.
TEST(GeometryTables, RowsAreBuiltOnFirstUseFromTheClosedForm) {
  const PumpGeometry g = reference_geometry();
  const TableOptions o;
  auto rows = std::make_shared<const GeometryRows>(g, o);
  EXPECT_EQ(rows->rows_built(), 0);
  EXPECT_EQ(rows->bytes(), 0u);
  const GeometryTables t(rows);  // the whole stroke, nothing built yet
  EXPECT_EQ(rows->rows_built(), 0);
  const int k = 37;
  double out[kGeoCount];
  t.lookup(3, 1.234, rows->beta_at(k) + 0.25 * rows->beta_step(), out);
  EXPECT_EQ(rows->rows_built(), 2);
  EXPECT_TRUE(rows->has_row(k));
  EXPECT_TRUE(rows->has_row(k + 1));
  EXPECT_FALSE(rows->has_row(k + 2));
  EXPECT_EQ(rows->bytes(), 2 * rows->row_bytes());
  for (int dc : {0, 6})
    for (int ip : {0, 17, rows->n_phi() - 1}) {
      const GeoRow ex =
          to_row(dc_geometry(g, g.alpha[dc], ip * rows->phi_step(), rows->beta_at(k)));
      const double* e = t.entry(dc, k, ip);
      for (int q = 0; q < kGeoCount; ++q) EXPECT_EQ(e[q], ex[q]) << "dc " << dc << " q " << q;
    }
  t.lookup(3, 4.0, rows->beta_at(k) + 0.75 * rows->beta_step(), out);
  EXPECT_EQ(rows->rows_built(), 2);  // same rows again: nothing new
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

// Threads asking for the same row at once: it is computed once and all see the same values.
TEST(GeometryTables, ConcurrentFirstUseBuildsARowOnce) {
  auto rows = std::make_shared<const GeometryRows>(reference_geometry(), TableOptions{});
  std::vector<const double*> seen(8, nullptr);
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i) threads.emplace_back([&, i] { seen[i] = rows->row(50); });
  for (auto& th : threads) th.join();
  EXPECT_EQ(rows->rows_built(), 1);
  for (const double* p : seen) EXPECT_EQ(p, seen[0]);
}

TEST(GeometryTables, InvalidOptionsAreBadInput) {
  TableOptions o;
  o.dphi_deg = 0.7;
  EXPECT_THROW({ const GeometryRows r(reference_geometry(), o); }, InputError);
}

}  // namespace
}  // namespace vdvp::engine

#include "engine/geometry_tables.hpp"

#include <gtest/gtest.h>

#include "tests/engine/fixtures.hpp"

#include <cmath>
#include <numbers>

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

}  // namespace
}  // namespace vdvp::engine

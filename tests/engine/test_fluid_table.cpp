// The tabulated chamber fluid (engine/fluid_table.hpp) against CaseFluid::point, which it
// replaces in the chamber right-hand side.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/fluid_table.hpp"
#include "engine/io/case_io.hpp"
#include "tests/engine/fixtures.hpp"

namespace vdvp::engine {
namespace {

Case table2_with(double air, double T_C) {
  nlohmann::json j = testing::table2_json();
  j["operating_point"]["air_fraction"] = air;
  j["operating_point"]["temperature_C"] = T_C;
  return parse_case(j, "test", VDVP_SOURCE_DIR);
}

// Over the chambers' range, log-uniform: K and rho_hat to 3e-11 relative (the solver holds
// pressures to 1e-5, its 100x tighter reference to 1e-7), K_dp (the slope of
// the interpolated K) to 1e-6 of its size, at the DOE's air contents and temperatures.
TEST(FluidTable, MatchesThePointEvaluationAcrossThePressureRange) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> lg(std::log(1.1e3), std::log(2.5e8));
  for (double air : {0.0, 0.01, 0.03, 0.3})
    for (double T : {20.0, 50.0, 110.0}) {
      const Case c = table2_with(air, T);
      const CaseFluid f = case_fluid(c);
      const FluidTable table(f);
      double eK = 0, eR = 0, eKdp = 0;
      for (int i = 0; i < 20000; ++i) {
        const double p = std::exp(lg(rng));
        const CaseFluid::Point x = f.point(p), y = table.at(p);
        eK = std::max(eK, std::abs(y.K - x.K) / x.K);
        eR = std::max(eR, std::abs(y.rho_hat - x.rho_hat) / x.rho_hat);
        eKdp = std::max(eKdp, std::abs(y.K_dp - x.K_dp) / std::max(std::abs(x.K_dp), 1.0));
      }
      EXPECT_LT(eK, 3e-11) << air << " " << T;
      EXPECT_LT(eR, 3e-11) << air << " " << T;
      EXPECT_LT(eKdp, 1e-6) << air << " " << T;
    }
}

// The chambers' states are masses: their pressures come from from_density(), the inverse of
// at(). Back to the pressure within round-off of rho_hat (a 1e-16 change of rho_hat moves p by
// 1e-16 K), with at()'s K; whatever cell the search starts from, bit for bit.
TEST(FluidTable, FromDensityInvertsTheTable) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> lg(std::log(1.1e3), std::log(2.6e8));
  for (double air : {0.0, 0.03, 0.3})
    for (double T : {20.0, 110.0}) {
      const FluidTable table(case_fluid(table2_with(air, T)));
      int hint = 0;
      double ep = 0, eK = 0;
      for (int i = 0; i < 20000; ++i) {
        const double p = std::exp(lg(rng));
        const CaseFluid::Point x = table.at(p);
        const FluidTable::Inverse y = table.from_density(x.rho_hat, hint);
        int cold = 0, far = 2000;
        const FluidTable::Inverse y0 = table.from_density(x.rho_hat, cold);
        const FluidTable::Inverse y1 = table.from_density(x.rho_hat, far);
        ASSERT_EQ(y.p, y0.p);
        ASSERT_EQ(y.p, y1.p);
        ASSERT_EQ(y.K, y1.K);
        ep = std::max(ep, std::abs(y.p - p) / (1e-12 * p + 1e-15 * x.K));
        eK = std::max(eK, std::abs(y.K - x.K) / x.K);
      }
      EXPECT_LT(ep, 1.0) << air << " " << T;  // 1e-12 p, or 10 ulps of rho_hat
      EXPECT_LT(eK, 1e-12) << air << " " << T;
    }
}

// Outside the table (below 1 kPa, where point() holds K, and above 2^28 Pa) the inverse is
// point()'s by Newton's method; a density no pressure has is NaN.
TEST(FluidTable, FromDensityOutsideTheTableInvertsThePointEvaluation) {
  for (double air : {0.0, 0.03}) {
    const CaseFluid f = case_fluid(table2_with(air, 50.0));
    const FluidTable table(f);
    int hint = 0;
    for (double p : {300.0, 1000.0, 1010.0, 3e8, 1.2e9}) {
      const FluidTable::Inverse y = table.from_density(f.point(p).rho_hat, hint);
      EXPECT_NEAR(y.p, p, 1e-12 * p + 1e-15 * f.point(p).K) << air << " " << p;
      EXPECT_NEAR(y.K, f.point(p).K, 1e-12 * f.point(p).K) << air << " " << p;
    }
    EXPECT_TRUE(std::isnan(table.from_density(0.0, hint).p));
    EXPECT_TRUE(std::isnan(table.from_density(-1.0, hint).p));
    EXPECT_TRUE(std::isnan(table.from_density(NAN, hint).p));
  }
}

// rho_hat is the density whose tangent modulus is K (d ln rho_hat / dp = 1 / K): the mass the
// chambers store follows the pressure they integrate. Central differences of the table's
// rho_hat against its own K, inside cells and across cell and octave boundaries.
TEST(FluidTable, DensityAndModulusStayConsistent) {
  const CaseFluid f = case_fluid(table2_with(0.03, 50));
  const FluidTable table(f);
  for (double p : {1.2e3, 3e4, 1e5, 1.01325e5, 131072.0, 5.2e5, 18e5, 1048576.0, 1e7, 2e8}) {
    const double d = 1e-4 * p;
    const double dlnR =
        (std::log(table.at(p + d).rho_hat) - std::log(table.at(p - d).rho_hat)) / (2 * d);
    EXPECT_NEAR(dlnR * table.at(p).K, 1.0, 1e-7) << p;
  }
}

// At its nodes (2^e (1 + j/128)) the table returns the point evaluation; outside its range
// (below 1024 Pa, from 2^28 Pa) it is point().
TEST(FluidTable, NodesAndOutsideTheRangeAreThePointEvaluation) {
  const CaseFluid f = case_fluid(table2_with(0.03, 50));
  const FluidTable table(f);
  for (double p : {1024.0, 1e3, 500.0, 65536.0, 3.0 * 65536 / 2, 0x1p27 * (1 + 5.0 / 64), 3e8}) {
    const CaseFluid::Point x = f.point(p), y = table.at(p);
    EXPECT_NEAR(y.K, x.K, 1e-15 * x.K) << p;
    EXPECT_NEAR(y.rho_hat, x.rho_hat, 1e-15 * x.rho_hat) << p;
  }
  const CaseFluid::Point below = table.at(800.0), exact = f.point(800.0);
  EXPECT_EQ(below.K, exact.K);
  EXPECT_EQ(below.rho_hat, exact.rho_hat);
  EXPECT_EQ(below.K_dp, exact.K_dp);
}

}  // namespace
}  // namespace vdvp::engine

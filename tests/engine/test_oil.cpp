#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/oil.hpp"

namespace vdvp::engine {
namespace {

constexpr double kBar = 1e5;

// DESIGN.md quotes 858 kg/m^3, 29.7 cSt, 1.41 GPa at 40 degC, 1 bar. Hand evaluation of the
// correlation: rho_T = 858.117, B = 1035.55 bar, rho = 858.178, K = 14141 bar, mu = 25.51 mPa s.
TEST(Hlp32Oil, KnownValuesAt40C1Bar) {
  const Hlp32Oil oil;
  const double p = 1.0 * kBar, T = 40.0;
  EXPECT_NEAR(oil.density(p, T), 858.18, 0.05);
  EXPECT_NEAR(oil.bulk_modulus(p, T), 1.4141e9, 0.001e9);
  EXPECT_NEAR(oil.viscosity(p, T) / oil.density(p, T) * 1e6, 29.72, 0.05);  // cSt
  EXPECT_NEAR(oil.viscosity(p, T), 25.51e-3, 0.02e-3);
  EXPECT_EQ(oil.name(), "hlp32");
}

// The Tait form at p = 0 gives rho_T exactly; K(p=0) = B/a1.
TEST(Hlp32Oil, ClosedFormAtZeroPressure) {
  const Hlp32Oil oil;
  const double T_K = 40.0 + 273.15;
  EXPECT_NEAR(oil.density(0.0, 40.0), 1047.03 * (1 - 5.761668e-4 * T_K), 1e-9);
  EXPECT_NEAR(oil.bulk_modulus(0.0, 40.0), 1e5 * (1965.02 - 2.96813 * T_K) / 0.0732965, 1.0);
}

// Tangent modulus: K = rho / (drho/dp), checked against a central difference of density.
TEST(Hlp32Oil, BulkModulusIsTangentOfDensity) {
  const Hlp32Oil oil;
  for (double T : {0.0, 40.0, 100.0}) {
    for (double p : {1.0 * kBar, 50.0 * kBar, 300.0 * kBar, 900.0 * kBar}) {
      const double h = 1e3;
      const double drho = (oil.density(p + h, T) - oil.density(p - h, T)) / (2 * h);
      EXPECT_NEAR(oil.bulk_modulus(p, T), oil.density(p, T) / drho, 1e-6 * oil.bulk_modulus(p, T))
          << "p=" << p << " T=" << T;
    }
  }
}

// The right-hand side's one-logarithm evaluation is the same model as the separate functions.
TEST(Hlp32Oil, StateAndIsothermMatchTheSeparateFunctions) {
  const Hlp32Oil oil;
  for (double T : {0.0, 40.0, 130.0}) {
    const TaitIsotherm iso = *oil.tait_isotherm(T);
    for (double p : {0.9 * kBar, 5.0 * kBar, 200.0 * kBar, 1000.0 * kBar}) {
      const OilModel::State s = oil.state(p, T);
      const TaitIsotherm::Point t = iso.at(p);
      EXPECT_NEAR(s.K, oil.bulk_modulus(p, T), 1e-13 * s.K);
      EXPECT_NEAR(s.K_dp, oil.bulk_modulus_dp(p, T), 1e-12 * std::abs(s.K_dp));
      EXPECT_NEAR(s.rho_hat, std::exp(oil.log_density(p, T)), 1e-13 * s.rho_hat);
      EXPECT_EQ(t.K, s.K);
      EXPECT_EQ(t.rho, s.rho_hat);
    }
  }
  EXPECT_FALSE(ConstantOil(850, 1.5e9, 0.03).tait_isotherm(40.0).has_value());
}

TEST(Hlp32Oil, BulkModulusDpMatchesFiniteDifference) {
  const Hlp32Oil oil;
  for (double T : {0.0, 40.0, 130.0}) {
    for (double p : {0.9 * kBar, 5.0 * kBar, 200.0 * kBar, 1000.0 * kBar}) {
      const double h = 1e4;
      const double fd = (oil.bulk_modulus(p + h, T) - oil.bulk_modulus(p - h, T)) / (2 * h);
      EXPECT_NEAR(oil.bulk_modulus_dp(p, T), fd, 1e-6 * std::abs(fd)) << "p=" << p << " T=" << T;
    }
  }
  // Typical mineral-oil value: dK/dp about 1/a1 - 1 = 12.6 at low pressure.
  EXPECT_NEAR(oil.bulk_modulus_dp(1 * kBar, 40.0), 1 / 0.0732965 - 1, 0.01);
}

TEST(Hlp32Oil, MonotonicTrends) {
  const Hlp32Oil oil;
  for (double T = 0; T < 130; T += 10) {
    for (double p = 1 * kBar; p < 1000 * kBar; p += 50 * kBar) {
      EXPECT_GT(oil.bulk_modulus(p + 10 * kBar, T), oil.bulk_modulus(p, T));  // stiffer with p
      EXPECT_LT(oil.bulk_modulus(p, T + 10), oil.bulk_modulus(p, T));         // softer with T
      // Thinner with T, except where both sit on the published exponent cap (cold, ~1000 bar).
      const double cap = 1.702e-2 * std::exp(4.0);
      if (oil.viscosity(p, T) < cap) {
        EXPECT_LT(oil.viscosity(p, T + 10), oil.viscosity(p, T));
      }
      EXPECT_LE(oil.viscosity(p, T + 10), oil.viscosity(p, T));
      EXPECT_GT(oil.density(p + 10 * kBar, T), oil.density(p, T));
      EXPECT_LT(oil.density(p, T + 10), oil.density(p, T));
    }
  }
}

TEST(Hlp32Oil, ViscosityPressureExponentAndCap) {
  const Hlp32Oil oil;
  // Barus law: d ln(mu)/dp = alpha(T); alpha(40) = 2.278e-8 - 1.477e-10*40 + 5.127e-13*1600.
  const double alpha40 = 2.278e-8 - 1.477e-10 * 40 + 5.127e-13 * 1600;
  const double p1 = 1 * kBar, p2 = 201 * kBar;
  EXPECT_NEAR(std::log(oil.viscosity(p2, 40) / oil.viscosity(p1, 40)) / (p2 - p1), alpha40, 1e-12);
  // The published exponent cap: mu never exceeds 1.702e-2*e^4.
  EXPECT_NEAR(oil.viscosity(1000 * kBar, 0.0), 1.702e-2 * std::exp(4.0), 1e-12);
}

TEST(Hlp32Oil, RangeCheck) {
  const Hlp32Oil oil;
  EXPECT_NO_THROW(oil.check_range(0.9 * kBar, 0.0, "case.json"));
  EXPECT_NO_THROW(oil.check_range(1000 * kBar, 130.0, "case.json"));
  EXPECT_THROW(oil.check_range(0.5 * kBar, 40.0, "case.json"), InputError);
  EXPECT_THROW(oil.check_range(1001 * kBar, 40.0, "case.json"), InputError);
  EXPECT_THROW(oil.check_range(5 * kBar, -1.0, "case.json"), InputError);
  EXPECT_THROW(oil.check_range(5 * kBar, 131.0, "case.json"), InputError);
  EXPECT_THROW(oil.check_range(NAN, 40.0, "case.json"), InputError);
  try {
    oil.check_range(5 * kBar, 150.0, "case.json");
    ADD_FAILURE() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("case.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("temperature"), std::string::npos);
  }
}

TEST(MixtureBulkModulus, LimitsOfEq321) {
  const double K = 1.4e9;
  // r_air -> 0: the pure oil.
  EXPECT_DOUBLE_EQ(mixture_bulk_modulus(K, 5 * kBar, 0.0), K);
  EXPECT_NEAR(mixture_bulk_modulus(K, 5 * kBar, 1e-12), K, 1e-6 * K);
  // r_air*K >> p: the air dominates, K_mix ~ p/r_air.
  const double p = 2 * kBar, r = 0.01;  // r*K = 1.4e7 >> 2e5
  EXPECT_NEAR(mixture_bulk_modulus(K, p, r), p / r, 0.02 * p / r);
  // Monotonic: more air, softer.
  EXPECT_LT(mixture_bulk_modulus(K, p, 0.02), mixture_bulk_modulus(K, p, 0.01));
}

TEST(MixtureBulkModulus, DerivativeMatchesFiniteDifference) {
  const Hlp32Oil oil;
  const double T = 60.0;
  for (double r : {0.0, 1e-4, 0.01, 0.1}) {
    for (double p : {0.5 * kBar, 5 * kBar, 100 * kBar}) {
      auto kmix = [&](double pp) { return mixture_bulk_modulus(oil.bulk_modulus(pp, T), pp, r); };
      const double h = 1e-3 * p;
      const double fd = (kmix(p + h) - kmix(p - h)) / (2 * h);
      const double an =
          mixture_bulk_modulus_dp(oil.bulk_modulus(p, T), oil.bulk_modulus_dp(p, T), p, r);
      EXPECT_NEAR(an, fd, 1e-5 * std::abs(fd)) << "p=" << p << " r=" << r;
    }
  }
}

TEST(MixtureDensity, Eq322) {
  EXPECT_DOUBLE_EQ(mixture_density(860.0, 0.0), 860.0);
  EXPECT_NEAR(mixture_density(860.0, 0.1), 0.9 * 860.0 + 0.1 * 1.2922, 1e-12);
  EXPECT_NEAR(kAirDensitySTP, 101325.0 * 0.0289647 / (8.314462 * 273.15), 1e-4);
}

TEST(MakeOil, Hlp32AndConstant) {
  auto hlp = make_oil(nlohmann::json{{"model", "hlp32"}}, "pump.json");
  EXPECT_EQ(hlp->name(), "hlp32");
  auto c = make_oil(nlohmann::json::parse(R"({"model":"constant","density_kg_m3":850,
      "bulk_modulus_bar":15000,"viscosity_cP":30})"),
                    "pump.json");
  EXPECT_DOUBLE_EQ(c->density(3e5, 80), 850.0);
  EXPECT_DOUBLE_EQ(c->bulk_modulus(3e5, 80), 1.5e9);
  EXPECT_DOUBLE_EQ(c->bulk_modulus_dp(3e5, 80), 0.0);
  EXPECT_DOUBLE_EQ(c->viscosity(3e5, 80), 0.030);
  EXPECT_NO_THROW(c->check_range(1e3, 200.0, "x"));
  EXPECT_THROW(c->check_range(0.0, 20.0, "x"), InputError);
  // Round trip.
  auto c2 = make_oil(to_json(*c), "round-trip");
  EXPECT_DOUBLE_EQ(c2->bulk_modulus(1e5, 20), 1.5e9);
  EXPECT_EQ(to_json(*hlp), nlohmann::json({{"model", "hlp32"}}));
}

// Each bad input throws InputError whose message names the file and the key.
TEST(MakeOil, BadInputNamesKey) {
  auto expect_error = [](const char* text, const char* key) {
    try {
      make_oil(nlohmann::json::parse(text), "pump.json");
      ADD_FAILURE() << "no error for " << text;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("pump.json"), std::string::npos) << msg;
      EXPECT_NE(msg.find(key), std::string::npos) << msg;
    }
  };
  expect_error(R"({"model":"iso46"})", "iso46");
  expect_error(R"({})", "model");
  expect_error(R"({"model":3})", "model");
  expect_error(R"([1,2])", "oil");
  expect_error(R"({"model":"hlp32","temperature_C":40})", "temperature_C");
  expect_error(R"({"model":"constant","bulk_modulus_bar":1,"viscosity_cP":1})", "density_kg_m3");
  expect_error(R"({"model":"constant","density_kg_m3":"850","bulk_modulus_bar":1,
      "viscosity_cP":1})",
               "density_kg_m3");
  expect_error(R"({"model":"constant","density_kg_m3":850,"bulk_modulus_bar":-1,
      "viscosity_cP":1})",
               "bulk_modulus_bar");
  expect_error(R"({"model":"constant","density_kg_m3":850,"bulk_modulus_bar":1,
      "viscosity_cp":1})",
               "viscosity_cp");
}

}  // namespace
}  // namespace vdvp::engine

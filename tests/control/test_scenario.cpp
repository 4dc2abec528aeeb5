// Scenarios (control/scenario): the Walther extension of the oil against its anchors and the
// base model, what apply_scenario changes and what it leaves, the refusals naming the key, the
// worst-case grid and the seeded Monte Carlo sampler.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "common/error.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/io/system_io.hpp"
#include "control/scenario.hpp"
#include "engine/stator.hpp"

namespace vdvp::control {
namespace {

const std::string kDir = std::string(VDVP_SOURCE_DIR) + "/studies/";
constexpr double kP = 1.01325e5;

DutySystem system20() { return load_duty_system(kDir + "control/pi-20hz.json"); }
DutyCycle cycle(const DutySystem& s) {
  CycleReadOptions ro;
  ro.range = range_from_surrogates(*s.surrogates, s.surrogate_source);
  return read_duty_cycle(kDir + "cycles/transmission.csv", ro);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Walther, LineThroughItsAnchors) {
  const WaltherLine w = WaltherLine::through(40, 30.0, 100, 5.5);
  EXPECT_NEAR(w.nu_cSt(40), 30.0, 1e-9);
  EXPECT_NEAR(w.nu_cSt(100), 5.5, 1e-9);
  EXPECT_GT(w.nu_cSt(0), w.nu_cSt(40));  // monotone
  // The typical ATF of [6] (L1382): 180 cP at 3 degC and 5 cP at 107 degC.
  const WaltherLine atf = WaltherLine::typical_atf();
  const engine::Hlp32Oil h;
  EXPECT_NEAR(atf.nu_cSt(3) * h.density(kP, 3) * 1e-6, 180e-3, 1e-9);
  EXPECT_NEAR(atf.nu_cSt(107) * h.density(kP, 107) * 1e-6, 5e-3, 1e-12);
  std::printf("typical ATF Walther line: B = %.3f, -40 degC %.0f cSt, 150 degC %.2f cSt\n", atf.B,
              atf.nu_cSt(-40), atf.nu_cSt(150));
}

TEST(ExtendedOil, BaseInsideContinuousAtTheEndsAtfSlopeOutside) {
  auto base = std::make_shared<const engine::Hlp32Oil>();
  const ExtendedOil x(base);
  for (double T : {0.0, 20.0, 50.0, 100.0, 130.0})
    for (double p : {1e5, 50e5, 500e5}) {
      EXPECT_EQ(x.viscosity(p, T), base->viscosity(p, T)) << T;
      EXPECT_EQ(x.density(p, T), base->density(p, T));
      EXPECT_EQ(x.bulk_modulus(p, T), base->bulk_modulus(p, T));
    }
  // Continuous at both range ends, at every pressure.
  for (double p : {1e5, 50e5, 500e5}) {
    EXPECT_NEAR(x.viscosity(p, -1e-9), base->viscosity(p, 0), 1e-8 * base->viscosity(p, 0));
    EXPECT_NEAR(x.viscosity(p, 130 + 1e-9), base->viscosity(p, 130),
                1e-8 * base->viscosity(p, 130));
  }
  // Outside: the ATF's Walther slope (d loglog(nu + 0.7) / d log T_K = -B).
  const double B = WaltherLine::typical_atf().B;
  auto slope = [&](double T1, double T2) {
    auto y = [&](double T) {
      const double nu = x.viscosity(kP, T) / x.density(kP, T) * 1e6;
      return std::log10(std::log10(nu + 0.7));
    };
    return (y(T2) - y(T1)) / (std::log10(T2 + 273.15) - std::log10(T1 + 273.15));
  };
  EXPECT_NEAR(slope(-40, -20), -B, 0.02 * B);  // the density's change is the remainder
  EXPECT_NEAR(slope(135, 150), -B, 0.02 * B);
  // Monotone in temperature over the whole envelope.
  double prev = INFINITY;
  for (double T = -40; T <= 150; T += 5) {
    const double mu = x.viscosity(kP, T);
    EXPECT_LT(mu, prev) << T;
    prev = mu;
  }
  std::printf(
      "extended oil at 1 bar: -40 degC %.0f cSt (%.2f Pa s, %.0f kg/m^3, K %.2f GPa), "
      "0 degC %.0f cSt, 150 degC %.2f cSt (%.0f kg/m^3, K %.2f GPa)\n",
      x.viscosity(kP, -40) / x.density(kP, -40) * 1e6, x.viscosity(kP, -40), x.density(kP, -40),
      x.bulk_modulus(kP, -40) / 1e9, x.viscosity(kP, 0) / x.density(kP, 0) * 1e6,
      x.viscosity(kP, 150) / x.density(kP, 150) * 1e6, x.density(kP, 150),
      x.bulk_modulus(kP, 150) / 1e9);
  EXPECT_NO_THROW(x.check_range(kP, -40, "t"));
  EXPECT_NO_THROW(x.check_range(kP, 150, "t"));
  EXPECT_THROW(x.check_range(kP, -40.5, "t"), InputError);
  EXPECT_THROW(x.check_range(kP, 151, "t"), InputError);
  EXPECT_THROW(base->check_range(kP, -40, "t"), InputError);  // why the extension exists
}

// The pivot leakage (6.14-6.16) is stated for 5-180 cP; beyond 180 cP (below ~0 degC) its
// polynomials extrapolate. Over the extended range the leak still falls with viscosity and stays
// positive, so a cold scenario is a tighter chamber, not a wild one.
TEST(ExtendedOil, PivotLeakageStaysSaneInTheCold) {
  const DutySystem s = system20();
  const ExtendedOil x(std::make_shared<const engine::Hlp32Oil>());
  double prev = INFINITY;
  for (double T = 130; T >= -40; T -= 10) {
    const double q = s.pump->adjustment.leakage.pivot_flow(5e5, x.viscosity(kP, T));
    EXPECT_GT(q, 0) << T;
    EXPECT_LT(q, prev) << T;
    prev = q;
  }
}

TEST(Scenario, NominalChangesNothingButTheName) {
  const DutySystem s = system20();
  DutyCycle c = cycle(s);
  Scenario n;
  n.name = "nominal";
  const DutySystem r = apply_scenario(s, n, &c);
  EXPECT_EQ(r.pump->adjustment.spring.a, s.pump->adjustment.spring.a);
  EXPECT_EQ(r.pump->adjustment.tau_rc, s.pump->adjustment.tau_rc);
  EXPECT_EQ(r.pump->adjustment.V_D0, s.pump->adjustment.V_D0);
  EXPECT_EQ(r.pump->oil, s.pump->oil);
  EXPECT_EQ(c.meta.temperature_C, 50);
  EXPECT_EQ(c.meta.air_fraction, 0.03);
  EXPECT_NE(r.pump.get(), s.pump.get()) << "a copy: the input's pump is shared with others";
}

TEST(Scenario, AppliesEachFactorWhereItBelongs) {
  const DutySystem s = system20();
  DutyCycle c = cycle(s);
  Scenario sc;
  sc.name = "cold-corner";
  sc.temperature_C = -40;
  sc.air_fraction = 0.09;
  sc.spring_rate_factor = 0.83;
  sc.tau_rc_factor = 1.05;
  sc.v_d0_factor = 0.9;
  const engine::AdjustmentSystem a0 = s.pump->adjustment;
  const DutySystem r = apply_scenario(s, sc, &c);
  const engine::AdjustmentSystem& a = r.pump->adjustment;
  for (double beta : {0.0, 0.03, 0.09})
    EXPECT_NEAR(a.spring.rate(beta), 0.83 * a0.spring.rate(beta), 1e-9 * a0.spring.rate(beta));
  EXPECT_DOUBLE_EQ(a.tau_rc, 1.05 * a0.tau_rc);
  EXPECT_DOUBLE_EQ(a.dVD_dbeta, 1.05 * a0.dVD_dbeta);
  EXPECT_DOUBLE_EQ(a.V_D0, 0.9 * a0.V_D0);
  EXPECT_EQ(c.meta.temperature_C, -40);
  EXPECT_EQ(c.meta.air_fraction, 0.09);
  EXPECT_EQ(r.pump->oil->name(), "hlp32+walther");
  // The input is untouched.
  EXPECT_EQ(s.pump->adjustment.V_D0, a0.V_D0);
  EXPECT_EQ(s.pump->oil->name(), "hlp32");
  // The surrogates (fitted at the DOE's 50 degC, 3 %) are the same coefficients.
  ASSERT_TRUE(r.surrogates);
  EXPECT_EQ(r.surrogates->q_a_model().coefficients(), s.surrogates->q_a_model().coefficients());
  EXPECT_EQ(r.surrogates->m1_mean_model().coefficients(),
            s.surrogates->m1_mean_model().coefficients());
  // The holding pressure at a displacement moves with spring and tau_RC as (8.2) says.
  const double beta = 0.05, m1 = -2.0;
  const double p0 = engine::holding_pressure(a0, engine::spring_moment(a0, beta), m1);
  const double p1 = engine::holding_pressure(a, engine::spring_moment(a, beta), m1);
  EXPECT_NEAR(p1, -(m1 + 0.83 * engine::spring_moment(a0, beta)) / (1.05 * a0.tau_rc),
              1e-9 * std::abs(p0));
}

TEST(Scenario, RefusalsNameTheKey) {
  const DutySystem s = system20();
  DutyCycle c = cycle(s);
  auto msg = [&](Scenario sc, DutyCycle* cp) {
    return error_of([&] { apply_scenario(s, sc, cp); });
  };
  Scenario a;
  a.temperature_C = -45;
  EXPECT_NE(msg(a, &c).find("temperature_C"), std::string::npos) << msg(a, &c);
  Scenario b;
  b.air_fraction = 0.3;
  EXPECT_NE(msg(b, &c).find("air_fraction"), std::string::npos);
  Scenario k;
  k.spring_rate_factor = 1.6;
  EXPECT_NE(msg(k, &c).find("spring_rate_factor"), std::string::npos);
  Scenario t;
  t.tau_rc_factor = 0.4;
  EXPECT_NE(msg(t, &c).find("tau_rc_factor"), std::string::npos);
  Scenario v;
  v.v_d0_factor = 2.5;
  EXPECT_NE(msg(v, &c).find("v_d0_factor"), std::string::npos);
  // A small V_D0 with a large tau_RC leaves no chamber at beta_max (6.9).
  Scenario vt;
  vt.v_d0_factor = 0.6;
  vt.tau_rc_factor = 1.0;
  EXPECT_NE(msg(vt, &c).find("v_d0_factor"), std::string::npos) << msg(vt, &c);
  // The oil state needs the cycle.
  Scenario cold;
  cold.temperature_C = -40;
  EXPECT_NE(msg(cold, nullptr).find("temperature_C"), std::string::npos);
  Scenario k2;
  k2.spring_rate_factor = 1.1;
  EXPECT_EQ(msg(k2, nullptr), "") << "the pump's factors need no cycle";
}

TEST(ScenarioGrid, WorstCaseCornersAreTheProduct) {
  const std::vector<Scenario> g = scenario_grid(worst_case_axes());
  ASSERT_EQ(g.size(), 32u);
  std::set<std::string> names;
  for (const Scenario& s : g) names.insert(s.name);
  EXPECT_EQ(names.size(), 32u);
  EXPECT_EQ(g.front().name, "T-40_air0.03_k0.83_tau0.95_vd0.9");
  EXPECT_EQ(g.back().temperature_C, 150);
  EXPECT_EQ(g.back().v_d0_factor, 1.1);
  EXPECT_EQ(scenario_grid({}).size(), 1u);
  EXPECT_EQ(scenario_grid({}).front().name, "nominal");
  ScenarioAxes one;
  one.spring_rate_factor = {0.83};
  EXPECT_EQ(scenario_grid(one).front().name, "k0.83");
  // Every corner applies to the shipped system and cycle.
  const DutySystem s = system20();
  for (const Scenario& sc : g) {
    DutyCycle c = cycle(s);
    EXPECT_NO_THROW(apply_scenario(s, sc, &c)) << sc.name;
  }
}

TEST(MonteCarlo, SeededIndependentOfCountAndWithinRanges) {
  ScenarioSet set;
  set.monte_carlo_samples = 2000;
  set.seed = 42;
  const std::vector<Scenario> a = monte_carlo_scenarios(set);
  ASSERT_EQ(a.size(), 2000u);
  const std::vector<Scenario> b = monte_carlo_scenarios(set);
  set.monte_carlo_samples = 10;
  const std::vector<Scenario> c = monte_carlo_scenarios(set);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(c[k].temperature_C, a[k].temperature_C);
    EXPECT_EQ(c[k].spring_rate_factor, a[k].spring_rate_factor);
    EXPECT_EQ(c[k].v_d0_factor, a[k].v_d0_factor);
    EXPECT_EQ(monte_carlo_scenario(set.ranges, 42, k).air_fraction, a[k].air_fraction);
  }
  EXPECT_EQ(a[1999].tau_rc_factor, b[1999].tau_rc_factor);
  EXPECT_EQ(a[7].name, "mc-0007");
  set.seed = 43;
  EXPECT_NE(monte_carlo_scenarios(set)[0].temperature_C, a[0].temperature_C);
  // Ranges and moments: uniform temperature mean 55 (sd 190/sqrt 12 = 54.8), spring mean 1 and
  // sd ~ 0.17 / 3 (truncated at 3 sigma: 0.986 of it).
  double st = 0, sk = 0, sk2 = 0;
  for (const Scenario& s : a) {
    EXPECT_GE(s.temperature_C, -40);
    EXPECT_LE(s.temperature_C, 150);
    EXPECT_GE(s.air_fraction, 0.03);
    EXPECT_LE(s.air_fraction, 0.09);
    EXPECT_GE(s.spring_rate_factor, 0.83);
    EXPECT_LE(s.spring_rate_factor, 1.17);
    EXPECT_GE(s.tau_rc_factor, 0.95);
    EXPECT_LE(s.v_d0_factor, 1.1);
    st += s.temperature_C;
    sk += s.spring_rate_factor;
    sk2 += (s.spring_rate_factor - 1) * (s.spring_rate_factor - 1);
  }
  const double n = static_cast<double>(a.size());
  EXPECT_NEAR(st / n, 55, 4 * 54.8 / std::sqrt(n));
  EXPECT_NEAR(sk / n, 1.0, 4 * 0.0567 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sk2 / n), 0.986 * 0.17 / 3, 0.004);
}

TEST(MonteCarlo, BadRangesNameTheKey) {
  ScenarioSet set;
  set.monte_carlo_samples = 3;
  set.ranges.t_lo = 100;
  set.ranges.t_hi = 0;
  EXPECT_NE(error_of([&] { monte_carlo_scenarios(set); }).find("temperature_C"), std::string::npos);
  set.ranges = {};
  set.ranges.t_lo = -60;  // ordered but outside the oil model
  EXPECT_NE(error_of([&] { monte_carlo_scenarios(set); }).find("temperature_C"), std::string::npos);
  set.ranges = {};
  set.ranges.spring_spread = 0.7;
  EXPECT_NE(error_of([&] { monte_carlo_scenarios(set); }).find("spring_rate_spread"),
            std::string::npos);
}

}  // namespace
}  // namespace vdvp::control

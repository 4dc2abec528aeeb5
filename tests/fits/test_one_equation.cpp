// No physics equation written twice: the fits' spring law and stator moment are the engine's
// (engine/spring.cpp, engine/stator.cpp), bit for bit. scripts/check-physics-once.sh (ctest
// PhysicsWrittenOnce) checks the sources for copies; this checks the values.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/spring.hpp"
#include "engine/stator.hpp"
#include "fits/spring.hpp"
#include "fits/stator_step.hpp"
#include "fits/synthetic.hpp"

namespace vdvp::fits {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::vector<double> random_theta(SpringKind kind, std::mt19937_64& g) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (kind == SpringKind::linear) return {1e4 + 4e4 * u(g)};
  return {2e4 + 3e4 * u(g), -5e3 + 1e4 * u(g), 10.0 + 90.0 * u(g), -6.0 + 12.0 * u(g)};
}

TEST(OneEquation, SpringRateIsTheEngineLawBitForBit) {
  std::mt19937_64 g(67);
  std::uniform_real_distribution<double> beta(-0.05, 0.15);
  for (SpringKind kind : {SpringKind::progressive, SpringKind::linear}) {
    const auto ek = engine_kind(kind);
    EXPECT_EQ(spring_num_params(kind), engine::SpringModel::num_params(ek));
    for (int i = 0; i < 2000; ++i) {
      const auto th = random_theta(kind, g);
      const auto s = engine::SpringModel::from_params(ek, th.data());
      const double b = beta(g);
      EXPECT_EQ(spring_rate(kind, th.data(), b), s.rate(b));
      EXPECT_EQ(spring_rate_dbeta(kind, th.data(), b), s.rate_dbeta(b));
      double df[engine::SpringModel::kMaxParams], de[engine::SpringModel::kMaxParams];
      spring_rate_dtheta(kind, th.data(), b, df);
      s.rate_dparams(b, de);
      for (int j = 0; j < s.num_params(); ++j) EXPECT_EQ(df[j], de[j]) << j;
    }
  }
}

TEST(OneEquation, StatorMomentIsTheEngineEquationBitForBitInEveryZone) {
  std::mt19937_64 g(61);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int seen[4] = {0, 0, 0, 0};
  for (SpringKind kind : {SpringKind::progressive, SpringKind::linear}) {
    for (int i = 0; i < 4000; ++i) {
      engine::AdjustmentSystem a;
      a.I_S = 5e-4 + 1e-3 * u(g);
      a.C_S = 1.0 + 10.0 * u(g);
      a.b_L = 0.05 + 0.05 * u(g);
      a.l_0 = 0.02 + 0.02 * u(g);
      a.l_f = a.l_0 + 0.005 + 0.02 * u(g);
      a.k_stop = 1e4 + 1e6 * u(g);
      a.tau_rc = -(0.5e-4 + 1e-4 * u(g));
      const double bmin = -0.01 * u(g), bmax = (4.0 + 4.0 * u(g)) * kDeg;
      const StatorParams s = stator_params_from(a, bmin, bmax);
      const auto th = random_theta(kind, g);
      // beta over the travel and beyond both stops: every branch of (6.2).
      const double beta = bmin - 0.01 + (bmax - bmin + 0.02) * u(g);
      const double omega = -3.0 + 6.0 * u(g), p = 8e5 * u(g), m1 = -5.0 + 10.0 * u(g);
      double df[engine::SpringModel::kMaxParams], de[engine::SpringModel::kMaxParams];
      const auto mf = stator_moment(s, kind, th.data(), beta, omega, p, m1, df);

      engine::AdjustmentSystem e = a;
      e.spring = engine::SpringModel::from_params(engine_kind(kind), th.data());
      const engine::StatorRange r{bmin, bmax};
      const auto me = engine::stator_moment(e, r, beta, omega, {m1, p, 0.0}, de);
      ++seen[static_cast<int>(engine::stop_zone(r, beta))];
      EXPECT_EQ(mf.M, me.M);
      EXPECT_EQ(mf.dM_dbeta, me.dM_dbeta);
      EXPECT_EQ(mf.dM_dbeta_dot, me.dM_dbeta_dot);
      EXPECT_EQ(mf.dM_dC_S, me.dM_dC_S);
      EXPECT_EQ(mf.dM_dm1, me.dM_dm1);
      EXPECT_EQ(mf.dM_dp_d, me.dM_dp_d);
      for (int j = 0; j < e.spring.num_params(); ++j) EXPECT_EQ(df[j], de[j]) << j;
    }
  }
  for (int z = 0; z < 4; ++z) EXPECT_GT(seen[z], 100) << "zone " << z;
}

// The step fit's integrator starts from the static balance of engine::stator_moment.
TEST(OneEquation, StepSimulationStartsOnTheEngineEquilibrium) {
  const StatorParams s;
  StepProgram pr;
  pr.levels_bar = {2.0, 3.0};
  pr.hold_s = 0.01;
  const auto th = eq67_theta();
  const auto rec = synthetic_step_record(s, SpringKind::progressive, th, pr, 1);
  const auto sim = simulate_stator(s, SpringKind::progressive, th.data(), rec, {}, false, false);
  engine::AdjustmentSystem e = s.adjustment;
  e.spring = engine::SpringModel::from_params(engine::SpringModel::Kind::kProgressive, th.data());
  const engine::StatorLoad load{rec.m1_const, rec.p_D[0], 0.0};
  EXPECT_GT(engine::stator_moment(e, s, sim.beta[0] - 1e-12, 0.0, load).M, 0.0);
  EXPECT_LT(engine::stator_moment(e, s, sim.beta[0] + 1e-12, 0.0, load).M, 0.0);
}

}  // namespace
}  // namespace vdvp::fits

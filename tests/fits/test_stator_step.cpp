#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "engine/adjustment.hpp"
#include "engine/stator.hpp"
#include "fits/stator_step.hpp"
#include "fits/synthetic.hpp"
#include "common/error.hpp"
#include "tests/support.hpp"

namespace vdvp::fits {
namespace {

constexpr double kDeg = M_PI / 180.0;
const std::vector<double> kEq67 = {34.5e3, 3.5e3, 60.0, 4.08};

// Plateaus whose equilibria cover the travel, from the stop at beta_max (1 bar) to the stop
// at beta_min (5 bar), up and down.
StepProgram program(double noise_deg) {
  StepProgram p;
  p.levels_bar = {1.0, 1.8, 2.2, 2.6, 3.0, 3.4, 3.8, 4.2, 4.6, 5.0, 4.0, 3.2, 2.4, 1.6, 1.0};
  p.noise_deg = noise_deg;
  return p;
}

TEST(StatorStep, MomentMatchesEngineAndFiniteDifferences) {
  // Same parameters on both sides, taken from the engine's adjustment system.
  engine::AdjustmentSystem a;
  a.spring.kind = engine::SpringModel::Kind::kProgressive;
  const std::vector<double> th = {a.spring.a, a.spring.b, a.spring.c, a.spring.d};
  const StatorParams s = stator_params_from(a, 0.0, 5.6 * kDeg);
  const double p = 3.1e5, m1 = 2.0;
  for (double beta : {-0.002, 0.0, 0.03, 0.096, 0.0975, 0.099}) {
    for (double omega : {-1.5, 0.0, 0.7}) {
      double dth[4];
      const auto m = stator_moment(s, SpringKind::progressive, th.data(), beta, omega, p, m1, dth);
      const double engine_M = engine::spring_moment(a, beta) - a.C_S * omega + m1 + a.tau_rc * p +
                              engine::stop_moment(a, {s.beta_min, s.beta_max}, engine::stop_zone({s.beta_min, s.beta_max}, beta), beta, omega);
      EXPECT_NEAR(m.M, engine_M, 1e-9 * (1.0 + std::abs(engine_M))) << beta << " " << omega;
      const double hb = 1e-8, hw = 1e-6;
      auto M = [&](double b, double w) {
        return stator_moment(s, SpringKind::progressive, th.data(), b, w, p, m1, nullptr).M;
      };
      if (std::abs(beta - s.beta_max) > 1e-6 && std::abs(beta - 0.97 * s.beta_max) > 1e-6 &&
          std::abs(beta - s.beta_min) > 1e-6) {
        EXPECT_NEAR(m.dM_dbeta, (M(beta + hb, omega) - M(beta - hb, omega)) / (2 * hb),
                    1e-4 * (1.0 + std::abs(m.dM_dbeta)));
      }
      EXPECT_NEAR(m.dM_dbeta_dot, (M(beta, omega + hw) - M(beta, omega - hw)) / (2 * hw), 1e-6);
    }
  }
}

TEST(StatorStep, Bdf2AgreesWithCvode) {
  const StatorParams s;
  const auto rec = synthetic_step_record(s, SpringKind::progressive, kEq67, program(0.0), 1);
  const auto sim = simulate_stator(s, SpringKind::progressive, kEq67.data(), rec, {}, false, false);
  double worst = 0.0;
  for (size_t i = 0; i < rec.t.size(); ++i)
    worst = std::max(worst, std::abs(sim.beta[i] - rec.beta[i]));
  EXPECT_LT(worst / kDeg, 1e-3);  // a tenth of the 0.01 deg LVDT noise used below
  // The record spans the travel: both stops are reached.
  EXPECT_GT(*std::max_element(rec.beta.begin(), rec.beta.end()), s.beta_max);
  EXPECT_LT(*std::min_element(rec.beta.begin(), rec.beta.end()), 0.01 * kDeg);
}

TEST(StatorStep, SensitivitiesMatchFiniteDifferences) {
  const StatorParams s;
  StepProgram pr = program(0.0);
  pr.levels_bar = {2.0, 3.5, 1.5};
  pr.hold_s = 0.05;
  const auto rec = synthetic_step_record(s, SpringKind::progressive, kEq67, pr, 1);
  std::vector<double> th = kEq67;
  th.push_back(s.adjustment.C_S);
  const auto sim = simulate_stator(s, SpringKind::progressive, th.data(), rec, {}, true, true);
  for (int j = 0; j < 5; ++j) {
    std::vector<double> tp = th, tm = th;
    const double h = 1e-6 * std::abs(th[j]);
    tp[j] += h;
    tm[j] -= h;
    const auto sp = simulate_stator(s, SpringKind::progressive, tp.data(), rec, {}, false, true);
    const auto sm = simulate_stator(s, SpringKind::progressive, tm.data(), rec, {}, false, true);
    double worst = 0.0, scale = 0.0;
    for (size_t i = 0; i < rec.t.size(); i += 7) {
      const double fd = (sp.beta[i] - sm.beta[i]) / (2 * h);
      worst = std::max(worst, std::abs(sim.dbeta_dtheta[i * 5 + j] - fd));
      scale = std::max(scale, std::abs(fd));
    }
    EXPECT_LT(worst, 1e-5 * scale) << "parameter " << j;
  }
}

// One 1.8 s record at 2 kHz, LVDT noise sigma = 0.01 deg, M_1 = 2 N m. Stated tolerances:
// each parameter within 4 standard errors, a and b within 0.15 N/mm, c within 2 1/rad, d
// within 0.1; residual RMSE within 10 % of the noise.
TEST(StatorStep, NoisyStepResponsesRecoverEq67) {
  const StatorParams s;
  const auto rec = synthetic_step_record(s, SpringKind::progressive, kEq67, program(0.01), 7);
  std::vector<double> qb, qk;
  quasi_static_points({rec}, s, &qb, &qk);
  ASSERT_GE(qb.size(), 8u);
  for (size_t i = 0; i < qb.size(); ++i)
    EXPECT_NEAR(qk[i] / spring_rate(SpringKind::progressive, kEq67.data(), qb[i]), 1.0, 0.02);

  const auto c = fit_spring_steps({rec}, s);
  const auto& p = c.progressive;
  ASSERT_TRUE(p.ok) << p.status;
  ASSERT_TRUE(p.std_errors_valid);
  for (int j = 0; j < 4; ++j)
    EXPECT_LT(std::abs(p.params[j] - kEq67[j]), 4.0 * p.std_errors[j]) << p.names[j];
  EXPECT_NEAR(p.params[0] * 1e-3, 34.5, 0.15);
  EXPECT_NEAR(p.params[1] * 1e-3, 3.5, 0.15);
  EXPECT_NEAR(p.params[2], 60.0, 2.0);
  EXPECT_NEAR(p.params[3], 4.08, 0.1);
  EXPECT_NEAR(p.rmse / kDeg, 0.01, 0.001);
  EXPECT_EQ(c.preferred, "progressive");
  EXPECT_GT(c.linear.rmse, 5 * p.rmse);  // no constant rate fits the whole travel
}

TEST(StatorStep, RecordTableAndBadInput) {
  const StatorParams s;
  StepProgram pr = program(0.0);
  pr.levels_bar = {2.0, 3.0};
  pr.hold_s = 0.01;
  const auto rec = synthetic_step_record(s, SpringKind::progressive, kEq67, pr, 1);
  Dataset d = step_record_table(rec);
  d.source = "steps.csv";
  const auto back = step_record_from(d, 0.0);
  EXPECT_EQ(back.t.size(), rec.t.size());
  EXPECT_NEAR(back.beta[5], rec.beta[5], 1e-15);
  EXPECT_EQ(back.m1.size(), rec.t.size());  // the m1_nm column is used

  using test_support::error_of;
  Dataset bad = d;
  bad.columns[0][7] = bad.columns[0][6];
  EXPECT_NE(error_of([&] { step_record_from(bad, 0.0); }).find("time must increase strictly"),
            std::string::npos);
  bad = d;
  for (auto& b : bad.columns[2]) b *= kDeg;
  EXPECT_NE(error_of([&] { step_record_from(bad, 0.0); }).find("looks like radians"),
            std::string::npos);
  bad = d;
  for (auto& p : bad.columns[1]) p *= 1e5;
  EXPECT_NE(error_of([&] { step_record_from(bad, 0.0); }).find("looks like Pa"), std::string::npos);
  EXPECT_NE(error_of([&] {
              step_record_from(d.subset({0, 1, 2}), 0.0);
            }).find("needs >= 10"),
            std::string::npos);
  StatorParams broken;
  broken.beta_max = -1.0;
  EXPECT_NE(error_of([&] { fit_spring_steps({rec}, broken); }).find("beta_max"), std::string::npos);
}

}  // namespace
}  // namespace vdvp::fits

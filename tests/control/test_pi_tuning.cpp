// The PI tuning procedure (control/pi_tuning): the closed-form optimum of a first-order-plus-
// integrator loop, the worst case over several loops, local optimality and the target on a PI
// loop, and the shipped design system: the tuned gains meet the margins at every operating point
// of the transmission cycle, the text's 5 / 10 do not.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "common/error.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/io/system_io.hpp"
#include "control/pi_tuning.hpp"
#include "solvers/lti.hpp"

namespace vdvp::control {
namespace {

const std::string kSrc = std::string(VDVP_SOURCE_DIR) + "/studies/";

// K / (s (tau s + 1)).
TuningLoop integrator_lag(double K, double tau, const std::string& label = "fopi") {
  return {label, solvers::TransferFunction({K}, {tau, 1.0, 0.0}), 0, 0, "test"};
}

// P only on K/(s(tau s + 1)): the phase margin is 90 - atan(w_c tau), so PM >= 45 deg holds up
// to w_c = 1/tau, where |L| = kp K / (w_c sqrt 2) = 1: kp = sqrt 2 / (K tau). The gain margin is
// infinite (arg L > -180 deg), and the closed loop's bandwidth grows with kp, so that is the
// least response time.
TEST(PiTuning, ProportionalOptimumOfAnIntegratorWithLagIsClosedForm) {
  const double K = 50, tau = 0.01;
  PiTuningOptions o;
  o.target_rise_s = 0;
  o.ki_max = 0;
  o.zooms = 16;
  const PiTuning t = tune_pi({integrator_lag(K, tau)}, o);
  ASSERT_TRUE(t.feasible);
  EXPECT_EQ(t.ki, 0.0);
  EXPECT_NEAR(t.kp, std::sqrt(2.0) / (K * tau), 1e-4 * t.kp);
  ASSERT_EQ(t.loops.size(), 1u);
  EXPECT_NEAR(t.loops[0].phase_margin_deg, 45.0, 1e-2);
  EXPECT_NEAR(t.loops[0].crossover_hz, 1.0 / (tau * 2 * M_PI), 1e-3 / tau);
  EXPECT_TRUE(std::isinf(t.loops[0].gain_margin_db));
  // The closed loop is w_n^2 / (s^2 + s/tau + w_n^2) with w_n^2 = kp K / tau: its -3 dB
  // bandwidth (|T| = g = 10^(-3/20), as solvers::bandwidth) in closed form, x = (w/w_n)^2 solving
  // (1 - x)^2 + 4 z^2 x = 1/g^2, and 7.13-7.14 from it.
  const double wn = std::sqrt(t.kp * K / tau), z = 1 / (2 * tau * wn);
  const double g2 = std::pow(10.0, -3.0 / 10), bq = 4 * z * z - 2;
  const double wbw = wn * std::sqrt((-bq + std::sqrt(bq * bq - 4 * (1 - 1 / g2))) / 2);
  EXPECT_NEAR(t.rise_time_s, std::log(9.0) / wbw, 1e-6 * t.rise_time_s);
}

// Robust: the loop with the larger gain binds, and the margins hold on both.
TEST(PiTuning, WorstCaseOverLoopsIsTheStiffestLoop) {
  const double tau = 0.01;
  PiTuningOptions o;
  o.target_rise_s = 0;
  o.ki_max = 0;
  o.zooms = 16;
  const PiTuning t =
      tune_pi({integrator_lag(50, tau, "soft"), integrator_lag(100, tau, "stiff")}, o);
  ASSERT_TRUE(t.feasible);
  EXPECT_NEAR(t.kp, std::sqrt(2.0) / (100 * tau), 1e-4 * t.kp);
  EXPECT_EQ(t.binding, "stiff test");
  for (const LoopAssessment& a : t.loops) {
    EXPECT_TRUE(a.meets) << a.label;
    EXPECT_GE(a.phase_margin_deg, 45.0 - 1e-6) << a.label;
  }
  // The slower loop sets the worst response time.
  EXPECT_DOUBLE_EQ(t.rise_time_s, std::max(t.loops[0].rise_time_s, t.loops[1].rise_time_s));
  EXPECT_GT(t.loops[0].rise_time_s, t.loops[1].rise_time_s);
}

// A PI on an integrator with two lags (finite gain margin): the tuned gains meet both margins,
// and no neighbouring gains are faster while still meeting them (a local optimum on the
// constraint boundary).
TEST(PiTuning, PiGainsAreLocallyOptimalOnTheMarginBoundary) {
  const TuningLoop l{
      "two lags",
      solvers::TransferFunction({200.0}, solvers::poly_multiply({0.02, 1.0, 0.0}, {0.005, 1.0})), 0,
      0, "test"};
  PiTuningOptions o;
  o.target_rise_s = 0;
  o.zooms = 14;
  const PiTuning t = tune_pi({l}, o);
  ASSERT_TRUE(t.feasible);
  EXPECT_GT(t.ki, 0.0);
  const LoopAssessment& a = t.loops[0];
  EXPECT_TRUE(std::isfinite(a.gain_margin_db));
  // On the boundary: one margin at its minimum.
  EXPECT_LT(std::min(a.gain_margin_db - 6.0, a.phase_margin_deg - 45.0), 0.05);
  for (double fp : {0.98, 1.0, 1.02})
    for (double fi : {0.9, 1.0, 1.1}) {
      if (fp == 1.0 && fi == 1.0) continue;
      const LoopAssessment b = assess_pi(l, t.kp * fp, t.ki * fi, o);
      if (b.meets) EXPECT_GE(b.rise_time_s, a.rise_time_s * (1 - 1e-4)) << fp << " " << fi;
    }
  // A reachable target buys margin: the response at the target, more slack than the fastest.
  PiTuningOptions slow = o;
  slow.target_rise_s = 2 * t.rise_time_s;
  const PiTuning u = tune_pi({l}, slow);
  ASSERT_TRUE(u.feasible);
  EXPECT_TRUE(u.target_met);
  EXPECT_LE(u.rise_time_s, slow.target_rise_s * (1 + 1e-6));
  const LoopAssessment& c = u.loops[0];
  EXPECT_GT(std::min((c.gain_margin_db - 6) / 6, (c.phase_margin_deg - 45) / 45),
            std::min((a.gain_margin_db - 6) / 6, (a.phase_margin_deg - 45) / 45) + 0.05);
}

TEST(PiTuning, NothingFeasibleIsReportedNotHidden) {
  // A pure delay-like plant no PI can hold with 45 deg at the box's smallest gains: the least
  // violating point is returned with feasible = false.
  const TuningLoop l{"unstable", solvers::TransferFunction({1.0}, {1.0, -5.0}), 0, 0, "test"};
  PiTuningOptions o;
  o.kp_max = 1e-2;  // too little gain to stabilise the pole at +5 rad/s
  o.kp_min = 1e-3;
  const PiTuning t = tune_pi({l}, o);
  EXPECT_FALSE(t.feasible);
  EXPECT_FALSE(t.target_met);
  EXPECT_FALSE(t.loops[0].meets);
  EXPECT_THROW(tune_pi({}, o), InputError);
  PiTuningOptions bad = o;
  bad.kp_min = 0;
  EXPECT_THROW(tune_pi({l}, bad), InputError);
}

// The text's 8.21 + 8.22 + 8.7 plant: its printed form at one frequency.
TEST(PiTuning, TextPlantIsTheProductOf821And822And87) {
  const DutySystem s = load_duty_system(kSrc + "control/pi-20hz-text.json");
  const PiLoopPoint pt = pi_loop_point(s, 2000, 10);
  const solvers::TransferFunction g = text_plant(s, 2000, 10, {});
  const engine::AdjustmentSystem& a = s.pump->adjustment;
  const solvers::TransferFunction gv = small_signal_tf(s.valve);
  const std::complex<double> jw(0.0, 2 * M_PI * 15);
  double kbar = 0;
  for (int i = 0; i < 200; ++i)
    kbar +=
        a.spring.rate(s.pump->geometry.beta_min +
                      (s.pump->geometry.beta_max - s.pump->geometry.beta_min) * (i + 0.5) / 200) /
        200;
  const std::complex<double> stator = (1 / a.dVD_dbeta) * (jw + a.C_S / a.I_S) /
                                      (jw * jw + a.C_S / a.I_S * jw + a.b_L * a.b_L * kbar / a.I_S);
  const double kq = -s.valve.area * std::sqrt(2 * 3e5 / pt.rho);
  const std::complex<double> ratio = g(jw) / (gv(jw) * stator * kq);
  // The remaining factor is dp_A/dbeta (> 0) in bar/rad, real.
  EXPECT_GT(ratio.real(), 0.0);
  EXPECT_LT(std::abs(ratio.imag()), 1e-9 * ratio.real());
}

// The shipped design valve on the transmission cycle: the procedure's gains meet the margins at
// every operating point of the cycle's events; the text's 8.20 gains do not.
TEST(PiTuning, TunedGainsMeetTheMarginsOnTheCalibratedPlantAndTheTextsDoNot) {
  const DutySystem s = load_duty_system(kSrc + "control/pi-20hz-text.json");
  CycleReadOptions ro;
  ro.range = range_from_surrogates(*s.surrogates, s.surrogate_source);
  const DutyCycle c = read_duty_cycle(kSrc + "cycles/transmission.csv", ro);
  PiTuningOptions o;
  const PiTuning t = tune_system_pi(s, c, TuningModel::kLinearised, o);
  ASSERT_TRUE(t.feasible);
  ASSERT_GT(t.loops.size(), 10u);
  bool text_misses = false;
  std::vector<SkippedPoint> sk;
  const std::vector<TuningLoop> loops =
      pi_tuning_loops(s, cycle_tuning_points(c), TuningModel::kLinearised, &sk);
  ASSERT_EQ(loops.size(), t.loops.size());
  for (std::size_t i = 0; i < loops.size(); ++i) {
    EXPECT_TRUE(t.loops[i].meets) << t.loops[i].label << " " << t.loops[i].edge;
    EXPECT_GE(t.loops[i].gain_margin_db, 6.0 - 1e-6);
    EXPECT_GE(t.loops[i].phase_margin_deg, 45.0 - 1e-6);
    // The same through control/pi_loop's own margins with the tuned gains.
    const LoopAssessment text = assess_pi(loops[i], 5.0, 10.0, o);
    if (!text.meets) text_misses = true;
  }
  EXPECT_TRUE(text_misses);
  DutySystem tuned = s;
  tuned.pi.kp = t.kp;
  tuned.pi.ki = t.ki;
  const PiLoopMargins m = pi_loop_margins(tuned, 2000, 10, pi_loop_options(c, 18.0));
  EXPECT_GE(m.gain_margin_db, 6.0 - 1e-6);
  EXPECT_GE(m.phase_margin_deg, 45.0 - 1e-6);
  EXPECT_TRUE(m.closed_loop_stable);
  std::printf(
      "pi-20hz on transmission: kp %.4g, ki %.4g, predicted rise %.1f ms, %zu loops, %zu "
      "skipped, %d evaluations\n",
      t.kp, t.ki, 1e3 * t.rise_time_s, t.loops.size(), t.skipped.size(), t.evaluations);
}

}  // namespace
}  // namespace vdvp::control

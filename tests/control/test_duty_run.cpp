// Acceptance runs of control::run_duty (issue 9): the Sec. 8.3.2 experiment (PI on the Moog D633
// with the 8.23 load holds a constant reference through 1000 <-> 3000 rpm ramps at 500 rpm/s),
// and the simplified plant against the full model on the same windows and controller.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/duty_run.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/io/system_io.hpp"

namespace vdvp::control {
namespace {

const std::string kDir = std::string(VDVP_SOURCE_DIR) + "/studies/";

DutyCycle read_cycle(const DutySystem& s, const std::string& csv) {
  CycleReadOptions ro;
  ro.range = range_from_surrogates(*s.surrogates, s.surrogate_source);
  return read_duty_cycle(kDir + "cycles/" + csv, ro);
}

const std::vector<double>& column(const DutyTrace& t, const std::string& name) {
  const auto it = std::find(t.names.begin(), t.names.end(), name);
  EXPECT_NE(it, t.names.end()) << name;
  return t.columns.at(static_cast<std::size_t>(it - t.names.begin()));
}

// Mean of a trace column over [a, b) (the trace is sampled uniformly).
double mean_over(const DutyTrace& tr, const std::string& name, double a, double b) {
  const std::vector<double>& t = column(tr, "t_s");
  const std::vector<double>& v = column(tr, name);
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= a && t[i] < b) sum += v[i], ++n;
  EXPECT_GT(n, 0) << name << " over [" << a << ", " << b << ")";
  return n > 0 ? sum / n : std::nan("");
}

TEST(DutyRun, ShippedSpeedSweepCycleIsTheExperiment) {
  // The experiment's law as printed (pi-moog.json carries the gains retuned by the text's
  // procedure for the calibrated chamber, control/pi_tuning.hpp).
  const DutySystem s = load_duty_system(kDir + "control/pi-moog-text.json");
  EXPECT_EQ(s.controller, ControllerKind::kPi);
  EXPECT_EQ(s.valve_name, "moog-d633");
  EXPECT_DOUBLE_EQ(s.pi.kp, 5.0);  // 8.20
  EXPECT_DOUBLE_EQ(s.pi.ki, 10.0);
  const DutyCycle c = read_cycle(s, "speed-sweep.csv");
  EXPECT_EQ(c.meta.provenance, Provenance::kSynthetic);
  // The 8.23 load throughout: p = 0.01 Q^2 + 0.11 Q (bar, L/min).
  const double a = 0.01 * units::kPaPerBar / (units::kM3sPerLpm * units::kM3sPerLpm);
  const double b = 0.11 * units::kPaPerBar / units::kM3sPerLpm;
  for (double v : c.values[static_cast<int>(Column::kLoadA)]) EXPECT_NEAR(v, a, 1e-9 * a);
  for (double v : c.values[static_cast<int>(Column::kLoadB)]) EXPECT_NEAR(v, b, 1e-9 * b);
  // 1000 <-> 3000 rpm ramps at 500 rpm/s under a constant 6 bar (1-12 s).
  EXPECT_NEAR(units::rad_per_s_to_rpm(c.value(Column::kSpeed, 2.0)), 1000, 1e-6);
  EXPECT_NEAR(units::rad_per_s_to_rpm(c.value(Column::kSpeed, 6.0)), 3000, 1e-6);
  EXPECT_NEAR(units::rad_per_s_to_rpm(c.value(Column::kSpeed, 4.0)), 2000, 1e-6);
  EXPECT_NEAR(units::rad_per_s_to_rpm(c.value(Column::kSpeed, 9.0)), 2000, 1e-6);
  for (double t = 0; t <= 16.0; t += 0.05) EXPECT_DOUBLE_EQ(c.value(Column::kPRef, t), 6e5) << t;
}

// Sec. 8.3.2 (L1824): p_A within 1 bar of the reference at low speed and about 1.5 bar at high
// speed through the speed ramps, with the PI of 8.20 and with the gains the text's procedure
// gives for the calibrated chamber. Bands of the cycle: 1 bar up to 2000 rpm, 1.5 bar above
// (control-notes Sec. 3), on p_A low-passed at 20 Hz as every metric is.
class MoogSpeedRamps : public ::testing::TestWithParam<const char*> {};
TEST_P(MoogSpeedRamps, PiOnTheMoogValveHoldsTheReferenceThroughSpeedRamps) {
  const DutySystem s = load_duty_system(kDir + "control/" + GetParam());
  const DutyCycle c = read_cycle(s, "speed-sweep.csv");
  DutyRunOptions o;
  o.t_from = 1.0;
  o.t_to = 12.0;
  const DutyRunResult r = run_duty(s, c, o);
  const CycleMetrics& m = r.metrics;
  std::printf(
      "%s 1-12 s: max error %.3f bar, rms %.3f bar, outside band %.4f s, "
      "spool within 20 %% %.3f, %.1fx real time\n",
      GetParam(), m.max_error_Pa / 1e5, m.rms_error_Pa / 1e5, m.time_outside_band_s,
      m.spool_within.at(0), r.real_time_factor);
  EXPECT_EQ(m.time_outside_band_s, 0.0);
  ASSERT_EQ(m.events.size(), 2u);  // the two ramps
  for (const EventMetrics& e : m.events) {
    EXPECT_EQ(e.kind, EventKind::kSpeedTransient);
    EXPECT_LE(e.max_error_Pa, 1.5e5) << e.label;
  }
  // At low speed (up to 2000 rpm) within 1 bar, sample by sample of the filtered error: the
  // band check above covers it; here the raw trace at the slow ends of the ramps, 50 ms means.
  for (double t : {1.5, 2.5, 10.5, 11.5})
    EXPECT_NEAR(mean_over(r.trace, "p_a_bar", t, t + 0.05), 6.0, 1.0) << t;
  for (double t : {5.0, 6.5, 7.5})
    EXPECT_NEAR(mean_over(r.trace, "p_a_bar", t, t + 0.05), 6.0, 1.5) << t;
  EXPECT_EQ(r.outside_box_s, 0.0);
}
INSTANTIATE_TEST_SUITE_P(DutyRun, MoogSpeedRamps,
                         ::testing::Values("pi-moog-text.json", "pi-moog.json"));

// The simplified plant (8.13-8.16) against the full model (Ch. 3, 6) with the same system (its
// plant options, the pivot among them, hold for both plants) on a window of a cycle; prints the
// 50 ms means of beta and p_A of both.
//
// "After transients" (the acceptance's 3 % on 50 ms means): every 50 ms window that starts at
// least 300 ms after the run's start (both plants start from the surrogates' rest state, which
// is not the full model's: the first 50 ms differ by 3 % in beta) and at least 200 ms after a
// reference step (the baseline's 10-90 % rise is 190 ms).
struct Comparison {
  double max_beta = 0, max_p = 0;  // largest |simplified / full - 1| of the 50 ms means
};
Comparison compare_plants(const std::string& system, const std::string& cycle, double t0, double t1,
                          double compare_from) {
  const DutySystem s = load_duty_system(kDir + "control/" + system);
  const DutyCycle c = read_cycle(s, cycle);
  DutyRunOptions o;
  o.t_from = t0;
  o.t_to = t1;
  const DutyRunResult simple = run_duty(s, c, o);
  o.plant = PlantKind::kFull;
  const DutyRunResult full = run_duty(s, c, o);
  std::printf("%s [%.2f, %.2f] s: full plant %.3fx real time, simplified %.1fx\n", system.c_str(),
              t0, t1, full.real_time_factor, simple.real_time_factor);
  Comparison r;
  for (double t = t0; t < t1 - 0.049; t += 0.05) {
    const double bs = mean_over(simple.trace, "beta_deg", t, t + 0.05),
                 bf = mean_over(full.trace, "beta_deg", t, t + 0.05);
    const double ps = mean_over(simple.trace, "p_a_bar", t, t + 0.05),
                 pf = mean_over(full.trace, "p_a_bar", t, t + 0.05);
    std::printf(
        "  [%.2f, %.2f) s: beta %.3f / %.3f deg (%+.2f %%), p_A %.3f / %.3f bar (%+.2f %%)\n", t,
        t + 0.05, bs, bf, 100 * (bs / bf - 1), ps, pf, 100 * (ps / pf - 1));
    if (t < compare_from - 1e-9) continue;
    r.max_beta = std::max(r.max_beta, std::fabs(bs / bf - 1));
    r.max_p = std::max(r.max_p, std::fabs(ps / pf - 1));
  }
  return r;
}

// Through a speed ramp under a constant reference (1000 rpm, then the 1000 -> 3000 rpm ramp at
// 500 rpm/s from 2 s, 6 bar; PI on the Moog valve, solid pivot on both plants): every 50 ms mean
// of beta and p_A over 1.8-2.5 s within 3 %, the run starting at 1.5 s. Measured 1.9 % (beta)
// and 1.9 % (p_A); with the full plant's grooved pivot (before it took the system's) 2.3 % and
// 1.7 % from a start at 1.8 s, where the solid pivot's first window differs by 3.1 %.
TEST(DutyRun, SimplifiedPlantTracksTheFullModelThroughASpeedRamp) {
  const Comparison c = compare_plants("pi-moog.json", "speed-sweep.csv", 1.5, 2.5, 1.8);
  EXPECT_LT(c.max_beta, 0.03);
  EXPECT_LT(c.max_p, 0.03);
}

// Through the Fig. 73-like reference step of the shipped cycle (6 -> 10 bar at 17 s, 2000 rpm)
// with the baseline block, which settles (grooved pivot on both plants, as baseline.json sets):
// every 50 ms mean from 17.2 s to 18 s within 3 % (measured 1.1 % beta, 1.0 % p_A; through the
// rise itself, from 16.8 s, the same).
TEST(DutyRun, SimplifiedPlantTracksTheFullModelThroughAReferenceStep) {
  const Comparison c = compare_plants("baseline.json", "transmission.csv", 16.8, 18.0, 17.2);
  EXPECT_LT(c.max_beta, 0.03);
  EXPECT_LT(c.max_p, 0.03);
}

// After a reference step of the PI on the Moog valve (16.9-17.6 s of the speed sweep: 12 -> 6 bar
// at 17 s). With the text's gains (pi-moog-text.json) the 50 ms criterion did not hold here and
// could not: both plants limit-cycled after the steps of 16 s and 17 s (p_A about +-1.2 bar,
// the spool between its stops), so a 50 ms mean sampled the phase of a 50-70 ms cycle (up to
// 5.8 % in beta and 7.8 % in p_A apart). With the gains of the text's tuning procedure for this
// chamber (pi-moog.json, control/pi_tuning.hpp) the loop settles, and every 50 ms mean from
// 200 ms after the step is within 3 % (measured at most 0.6 % in beta, 0.5 % in p_A), as are the
// means over the 0.5 s after the step (+0.3 % beta, -0.1 % p_A).
TEST(DutyRun, SimplifiedPlantTracksTheFullModelAfterAReferenceStep) {
  const DutySystem s = load_duty_system(kDir + "control/pi-moog.json");
  const DutyCycle c = read_cycle(s, "speed-sweep.csv");
  DutyRunOptions o;
  o.t_from = 16.9;
  o.t_to = 17.6;
  const DutyRunResult simple = run_duty(s, c, o);
  o.plant = PlantKind::kFull;
  const DutyRunResult full = run_duty(s, c, o);
  for (const char* k : {"beta_deg", "p_a_bar"}) {
    const double ms = mean_over(simple.trace, k, 17.1, 17.6),
                 mf = mean_over(full.trace, k, 17.1, 17.6);
    std::printf("%s over [17.1, 17.6) s: simplified %.3f, full %.3f (%+.2f %%)\n", k, ms, mf,
                100 * (ms / mf - 1));
    EXPECT_NEAR(ms / mf, 1.0, 0.03) << k;
  }
  for (double t = 16.9; t < 17.549; t += 0.05) {
    const double bs = mean_over(simple.trace, "beta_deg", t, t + 0.05),
                 bf = mean_over(full.trace, "beta_deg", t, t + 0.05),
                 ps = mean_over(simple.trace, "p_a_bar", t, t + 0.05),
                 pf = mean_over(full.trace, "p_a_bar", t, t + 0.05);
    std::printf("  [%.2f, %.2f) s: beta %.3f / %.3f deg, p_A %.3f / %.3f bar\n", t, t + 0.05, bs,
                bf, ps, pf);
    if (t < 17.2 - 1e-9) continue;  // after transients: 200 ms after the step
    EXPECT_NEAR(bs / bf, 1.0, 0.03) << t;
    EXPECT_NEAR(ps / pf, 1.0, 0.03) << t;
  }
}

// Through the Fig. 73-like reference step of the shipped cycle (6 -> 10 bar at 17 s, 2000 rpm)
// with the PI on the 20 Hz design valve (the tuned gains of pi-20hz.json, solid pivot on both
// plants): every 50 ms mean from 17.4 s (after its ~220 ms rise) to 18 s within 3 %.
TEST(DutyRun, SimplifiedPlantTracksTheFullModelThroughAPiReferenceStep) {
  const Comparison c = compare_plants("pi-20hz.json", "transmission.csv", 16.8, 18.0, 17.4);
  EXPECT_LT(c.max_beta, 0.03);
  EXPECT_LT(c.max_p, 0.03);
}

// A controller that goes unstable (issue 9 item 10): the PI of 8.20 with K_p = 500 instead of 5 on
// the Moog valve from the start of the 1000 -> 3000 rpm ramp (2-3.5 s of the speed sweep). The
// saturating valve bounds it (a limit cycle, the spool between its stops), so nothing leaves its
// range; the sustained-oscillation metric fails the run. The shipped gains are quiet on the same
// window (a run started inside the ramp, e.g. at 5 s, kicks them into a limit cycle too: the
// loop is stable only in the small, studies/control/README.md).
TEST(DutyRun, AnUnstablePiFailsOnItsSustainedOscillation) {
  DutySystem s = load_duty_system(kDir + "control/pi-moog.json");
  const DutyCycle c = read_cycle(s, "speed-sweep.csv");
  DutyRunOptions o;
  o.t_from = 2.0;
  o.t_to = 3.5;
  o.fail_on_oscillation = true;
  const DutyRunResult ok = run_duty(s, c, o);
  s.pi.kp = 500;
  o.fail_on_oscillation = false;
  const DutyRunResult bad = run_duty(s, c, o);
  std::printf("oscillation peak over 0.5 s: kp %.3g %.4f bar, kp 500 %.3f bar (limit %.2f bar)\n",
              load_duty_system(kDir + "control/pi-moog.json").pi.kp,
              ok.metrics.oscillation_peak_rms_Pa / 1e5, bad.metrics.oscillation_peak_rms_Pa / 1e5,
              s.oscillation_limit_Pa / 1e5);
  EXPECT_LT(ok.metrics.oscillation_peak_rms_Pa, 0.1 * s.oscillation_limit_Pa);
  // Measured: 0.008 and 0.65 bar (the kp = 500 cycle grows with the speed: 0.28 bar at 1000 rpm,
  // 1.4 bar near 3000 rpm).
  EXPECT_GT(bad.metrics.oscillation_peak_rms_Pa, 1.2 * s.oscillation_limit_Pa);
  EXPECT_GE(bad.metrics.oscillation_peak_from_s, 2.0);
  EXPECT_LE(bad.metrics.oscillation_peak_to_s, 3.5);
  o.fail_on_oscillation = true;
  try {
    run_duty(s, c, o);
    ADD_FAILURE() << "no SolverError";
  } catch (const SolverError& e) {
    const std::string m = e.what();
    for (const char* k :
         {"pi-moog.json", "sustained oscillation", "oscillation_rms_bar", " s, above the limit",
          "over t = ", "beta ", "p_A ", "x_v ", "on its stops"})
      EXPECT_NE(m.find(k), std::string::npos) << k << " in: " << m;
  }
}

}  // namespace
}  // namespace vdvp::control

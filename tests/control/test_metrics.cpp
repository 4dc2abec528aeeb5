// Duty-cycle metrics on constructed signals with analytic answers: a first-order step with dead
// time (delay to 10 % = t_d + tau ln(10/9), rise = tau ln 9, settling = t_d + tau ln 20), a
// second-order step (overshoot exp(-zeta pi / sqrt(1 - zeta^2))), the zero-phase filter (a
// filtered step is antisymmetric about the step, a sine at the cut-off keeps its phase and
// halves), spool shares of a sine ((2/pi) asin(c/A)), and the cycle's error statistics.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "common/units.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/metrics.hpp"
#include "tests/support.hpp"

namespace vdvp::control {
namespace {

using units::bar_to_pa;
constexpr double kPi = units::kPi;

// A cycle with p_ref held at the given (t, bar) steps, constant speed and load, and a
// p_ref_step event from each step to the next (the last to t_end).
DutyCycle step_cycle(const std::vector<std::pair<double, double>>& steps, double t_end,
                     double warmup = 0) {
  DutyCycle d;
  d.meta.warmup_s = warmup;
  for (size_t i = 0; i < steps.size(); ++i) {
    d.t.push_back(steps[i].first);
    d.values[static_cast<int>(Column::kPRef)].push_back(bar_to_pa(steps[i].second));
  }
  d.t.push_back(t_end);
  d.values[static_cast<int>(Column::kPRef)].push_back(bar_to_pa(steps.back().second));
  const size_t n = d.t.size();
  d.values[static_cast<int>(Column::kSpeed)].assign(n, units::rpm_to_rad_per_s(1500));
  d.values[static_cast<int>(Column::kLoadA)].assign(n, 1e11);
  d.values[static_cast<int>(Column::kLoadB)].assign(n, 1e8);
  d.interpolation[static_cast<int>(Column::kSpeed)] = Interpolation::kLinear;
  d.interpolation[static_cast<int>(Column::kPRef)] = Interpolation::kHold;
  d.interpolation[static_cast<int>(Column::kLoadA)] = Interpolation::kHold;
  d.interpolation[static_cast<int>(Column::kLoadB)] = Interpolation::kHold;
  for (size_t i = 1; i < steps.size(); ++i) {
    CycleEvent e;
    e.t_start_s = steps[i].first;
    e.t_end_s = i + 1 < steps.size() ? steps[i + 1].first : t_end;
    e.kind = EventKind::kPRefStep;
    e.direction = steps[i].second > steps[i - 1].second ? Direction::kUp : Direction::kDown;
    d.events.push_back(e);
  }
  return d;
}

CycleTrace sample(double t0, double t1, double dt, const std::function<double(double)>& p_bar) {
  CycleTrace tr;
  for (double t = t0; t <= t1 + 1e-12; t += dt) {
    tr.t.push_back(t);
    tr.p_a.push_back(bar_to_pa(p_bar(t)));
  }
  return tr;
}

MetricsOptions unfiltered() {
  MetricsOptions o;
  o.filter_hz = 0;
  return o;
}

TEST(Metrics, FirstOrderStepWithDeadTime) {
  const double tau = 0.08, td = 0.04, ts = 1.0;
  const DutyCycle d = step_cycle({{0, 6}, {ts, 10}}, 3.0);
  // A slightly irregular sample spacing, to exercise the resampling.
  CycleTrace tr;
  auto p = [&](double t) {
    const double s = t - ts - td;
    return bar_to_pa(6 + (s > 0 ? 4 * (1 - std::exp(-s / tau)) : 0));
  };
  for (double t = 0; t < 3.0 - 1e-9; t += (tr.t.size() % 2 ? 0.0007 : 0.0004)) {
    tr.t.push_back(t);
    tr.p_a.push_back(p(t));
  }
  tr.t.push_back(3.0);
  tr.p_a.push_back(p(3.0));
  const CycleMetrics m = compute_metrics(d, tr, unfiltered());
  ASSERT_EQ(m.events.size(), 1u);
  const EventMetrics& e = m.events[0];
  ASSERT_TRUE(e.delay_s && e.rise_time_s && e.settling_s && e.overshoot_Pa);
  EXPECT_NEAR(*e.delay_s, td + tau * std::log(10.0 / 9.0), 2e-5);
  EXPECT_NEAR(*e.rise_time_s, tau * std::log(9.0), 2e-5);
  EXPECT_NEAR(*e.settling_s, td + tau * std::log(20.0), 2e-5);
  EXPECT_NEAR(*e.overshoot_Pa, 0.0, 1.0);
  EXPECT_NEAR(e.y0_Pa, 6e5, 1e-6);
  EXPECT_NEAR(e.y_final_Pa, 10e5, 1.0);
  EXPECT_NEAR(e.max_error_Pa, 4e5, 1.0);
  ASSERT_TRUE(m.response_time_median_s);
  EXPECT_DOUBLE_EQ(*m.response_time_median_s, *e.rise_time_s);
  // The 7.13-7.14 reading: a first-order system of bandwidth 1.84 Hz rises in 190 ms.
  const double tau_bw = 1 / (2 * kPi * 1.84);
  const CycleMetrics b = compute_metrics(
      d,
      sample(0, 3, 1e-3,
             [&](double t) { return t > ts ? 6 + 4 * (1 - std::exp(-(t - ts) / tau_bw)) : 6.0; }),
      unfiltered());
  EXPECT_NEAR(*b.events[0].rise_time_s, 0.190, 0.001);
  EXPECT_NEAR(*b.events[0].delay_s, tau_bw * std::log(10.0 / 9.0), 2e-5);
}

TEST(Metrics, ZeroPhaseFilterAddsNoDelay) {
  // The same step through the 20 Hz zero-phase filter: crossings move by far less than the
  // ~20 ms group delay a causal 4th-order Butterworth at 20 Hz would add.
  const double tau = 0.1, td = 0.04, ts = 1.0;
  const DutyCycle d = step_cycle({{0, 6}, {ts, 10}}, 3.0);
  const CycleTrace tr = sample(0, 3, 2e-4, [&](double t) {
    const double s = t - ts - td;
    // With ripple at 7/rev of 1500 rpm (175 Hz): the filter removes it.
    return 6 + (s > 0 ? 4 * (1 - std::exp(-s / tau)) : 0) + 0.3 * std::sin(2 * kPi * 175 * t);
  });
  const CycleMetrics m = compute_metrics(d, tr);
  const EventMetrics& e = m.events[0];
  ASSERT_TRUE(e.delay_s && e.rise_time_s);
  EXPECT_NEAR(*e.delay_s, td + tau * std::log(10.0 / 9.0), 3e-3);
  EXPECT_NEAR(*e.rise_time_s, tau * std::log(9.0), 3e-3);
  EXPECT_LT(*e.overshoot_Pa, 0.02e5);  // the ripple is gone
}

TEST(Metrics, SecondOrderOvershootAndDownStep) {
  const double zeta = 0.3, wn = 2 * kPi * 5, ts = 1.0;
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  auto y = [&](double s) {  // unit step response
    return s <= 0
               ? 0.0
               : 1 - std::exp(-zeta * wn * s) *
                         (std::cos(wd * s) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * s));
  };
  const double os = std::exp(-zeta * kPi / std::sqrt(1 - zeta * zeta));
  // Up 6 -> 10 bar at 1 s, down 10 -> 7 bar at 4 s.
  const DutyCycle d = step_cycle({{0, 6}, {ts, 10}, {4.0, 7}}, 7.0);
  const CycleTrace tr =
      sample(0, 7, 5e-4, [&](double t) { return 6 + 4 * y(t - ts) - 3 * y(t - 4.0); });
  const CycleMetrics m = compute_metrics(d, tr, unfiltered());
  ASSERT_EQ(m.events.size(), 2u);
  EXPECT_NEAR(*m.events[0].overshoot_Pa, 4e5 * os, 4e5 * 1e-3);
  EXPECT_NEAR(*m.events[1].overshoot_Pa, 3e5 * os, 3e5 * 1e-3);  // below 7 bar for the down step
  // Both steps have the same normalised response: the same rise and delay.
  EXPECT_NEAR(*m.events[0].rise_time_s, *m.events[1].rise_time_s, 1e-4);
  EXPECT_NEAR(*m.events[0].delay_s, *m.events[1].delay_s, 1e-4);
  // Settling into +-5 %: the envelope exp(-zeta wn t) bounds it from above.
  EXPECT_LT(*m.events[0].settling_s,
            std::log(1 / (0.05 * std::sqrt(1 - zeta * zeta))) / (zeta * wn));
  EXPECT_GT(*m.events[0].settling_s, 0.5 * std::log(1 / 0.05) / (zeta * wn));
}

TEST(Metrics, MedianOverTheReferenceSteps) {
  // Three up/down steps with tau = 0.05, 0.2, 0.1 s: the median rise is ln 9 * 0.1 s.
  const DutyCycle d = step_cycle({{0, 6}, {1, 10}, {3, 6}, {5, 10}}, 7.0);
  const double taus[] = {0.05, 0.2, 0.1};
  const CycleTrace tr = sample(0, 7, 5e-4, [&](double t) {
    double p = 6;
    const double at[] = {1, 3, 5}, dp[] = {4, -4, 4};
    for (int k = 0; k < 3; ++k)
      if (t > at[k]) p += dp[k] * (1 - std::exp(-(t - at[k]) / taus[k]));
    return p;
  });
  const CycleMetrics m = compute_metrics(d, tr, unfiltered());
  ASSERT_EQ(m.events.size(), 3u);
  ASSERT_TRUE(m.response_time_median_s);
  EXPECT_NEAR(*m.response_time_median_s, 0.1 * std::log(9.0), 1e-4);
}

TEST(Metrics, FilteredStepIsSymmetric) {
  const size_t n = 4000, K = 2000;
  const double dt = 1e-3;
  std::vector<double> x(n);
  for (size_t i = 0; i < n; ++i) x[i] = i < K ? 0.0 : 1.0;
  const std::vector<double> y = zero_phase_lowpass(x, dt, 20);
  // Forward-backward: the impulse response is even, so y is antisymmetric about K - 1/2.
  double worst = 0;
  for (size_t j = 1; j < 500; ++j) worst = std::max(worst, std::abs(y[K - 1 + j] + y[K - j] - 1));
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR(y[K - 1] + y[K], 1.0, 1e-9);
  EXPECT_GT(y[K] - y[K - 1], 0.01);  // the edge is smoothed, not gone
  EXPECT_LT(y[K] - y[K - 1], 0.5);
  EXPECT_NEAR(y.front(), 0.0, 1e-9);
  EXPECT_NEAR(y.back(), 1.0, 1e-9);
  // A sine at the cut-off: |H|^2 = 1/2 in amplitude, and no phase shift.
  std::vector<double> s(n);
  for (size_t i = 0; i < n; ++i) s[i] = std::sin(2 * kPi * 20 * static_cast<double>(i) * dt);
  const std::vector<double> f = zero_phase_lowpass(s, dt, 20);
  for (size_t i = 1500; i < 2500; ++i) EXPECT_NEAR(f[i], 0.5 * s[i], 2e-3) << i;
  // Far below the cut-off nothing changes; far above it is gone.
  for (size_t i = 0; i < n; ++i) s[i] = std::sin(2 * kPi * 2 * static_cast<double>(i) * dt);
  const std::vector<double> lo = zero_phase_lowpass(s, dt, 20);
  for (size_t i = 1500; i < 2500; ++i) EXPECT_NEAR(lo[i], s[i], 1e-4);
  for (size_t i = 0; i < n; ++i) s[i] = std::sin(2 * kPi * 200 * static_cast<double>(i) * dt);
  const std::vector<double> hi = zero_phase_lowpass(s, dt, 20);
  for (size_t i = 1500; i < 2500; ++i) EXPECT_LT(std::abs(hi[i]), 1e-6);
}

TEST(Metrics, SpoolSharesOfASine) {
  std::vector<double> t, x, x4;
  const double f = 3.0;
  for (int i = 0; i <= 30000; ++i) {  // 10 periods, 3000 samples each
    t.push_back(i / 9000.0);
    x.push_back(std::sin(2 * kPi * f * t.back()));
    x4.push_back(0.4 * x.back());
  }
  EXPECT_NEAR(share_within(t, x, 0.2), 2 / kPi * std::asin(0.2), 1e-6);
  EXPECT_NEAR(share_within(t, x, 0.5), 1.0 / 3.0, 1e-6);
  EXPECT_NEAR(share_within(t, x4, 0.2), 1.0 / 3.0, 1e-6);
  EXPECT_DOUBLE_EQ(share_within(t, x4, 0.5), 1.0);
  // From a later start: whole periods only, so the same share.
  EXPECT_NEAR(share_within(t, x, 0.5, 1.0 / 3.0), 1.0 / 3.0, 1e-6);
  // Through compute_metrics: outside the warm-up only.
  DutyCycle d = step_cycle({{0, 6}}, 10.0 / 3.0, 1.0 / 3.0);
  CycleTrace tr;
  tr.t = t;
  tr.p_a.assign(t.size(), 6e5);
  tr.x_v = x;
  for (size_t i = 0; i < t.size(); ++i)
    if (t[i] < 1.0 / 3.0) tr.x_v[i] = 0;  // would count as inside both bands
  const CycleMetrics m = compute_metrics(d, tr);
  ASSERT_EQ(m.spool_within.size(), 2u);
  EXPECT_NEAR(m.spool_within[0], 2 / kPi * std::asin(0.2), 1e-6);
  EXPECT_NEAR(m.spool_within[1], 1.0 / 3.0, 1e-6);
  const nlohmann::json j = metrics_to_json(m);
  EXPECT_NEAR(j.at("spool_within_20").get<double>(), 2 / kPi * std::asin(0.2), 1e-6);
  EXPECT_NEAR(j.at("spool_within_50").get<double>(), 1.0 / 3.0, 1e-6);
}

TEST(Metrics, CycleErrorsOutsideTheWarmUp) {
  // p_A sits 0.3 bar under a 6 bar reference from 1 s on (2 bar under before); warm-up 2 s.
  DutyCycle d = step_cycle({{0, 6}}, 10.0, 2.0);
  d.limits.below_ref_margin_Pa = 0.2e5;
  d.limits.p_floor_Pa = 5.8e5;
  d.limits.tracking_bands = {{units::rpm_to_rad_per_s(5500), 0.25e5}};
  const CycleTrace tr = sample(0, 10, 1e-3, [](double t) { return t < 1 ? 4.0 : 5.7; });
  const CycleMetrics m = compute_metrics(d, tr);
  EXPECT_NEAR(m.rms_error_Pa, 0.3e5, 1e-3);
  EXPECT_NEAR(m.max_error_Pa, 0.3e5, 1e-3);
  EXPECT_NEAR(m.time_below_ref_s, 8.0, 2e-3);
  EXPECT_NEAR(m.time_below_floor_s, 8.0, 2e-3);
  EXPECT_NEAR(m.time_outside_band_s, 8.0, 2e-3);
  EXPECT_NEAR(m.evaluated_s, 8.0, 2e-3);
  d.limits.below_ref_margin_Pa = 0.5e5;
  d.limits.tracking_bands = {{units::rpm_to_rad_per_s(5500), 0.5e5}};
  const CycleMetrics w = compute_metrics(d, tr);
  EXPECT_EQ(w.time_below_ref_s, 0.0);
  EXPECT_EQ(w.time_outside_band_s, 0.0);
  EXPECT_TRUE(w.spool_within.empty());
  EXPECT_FALSE(w.response_time_median_s);
  const nlohmann::json j = metrics_to_json(w);
  for (const char* k : {"events", "response_time_median_s", "rms_error_bar", "max_error_bar",
                        "spool_within_20", "spool_within_50"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(j.at("spool_within_20").is_null());
  EXPECT_TRUE(j.at("response_time_median_s").is_null());
  EXPECT_NEAR(j.at("rms_error_bar").get<double>(), 0.3, 1e-8);
}

TEST(Metrics, EventJsonAndTargets) {
  const double tau = 0.08;
  DutyCycle d = step_cycle({{0, 6}, {1, 10}}, 3.0);
  d.events[0].label = "fig 73";
  d.events[0].targets.rise_time_s = 0.2;
  d.events[0].targets.error_band_Pa = 0.4e5;
  const CycleTrace tr = sample(
      0, 3, 1e-3, [&](double t) { return t > 1 ? 6 + 4 * (1 - std::exp(-(t - 1) / tau)) : 6.0; });
  CycleMetrics m = compute_metrics(d, tr, unfiltered());
  EXPECT_TRUE(m.events[0].meets_targets);  // 176 ms rise; 0.33 bar off at 0.2 s, then less
  d.events[0].targets.rise_time_s = 0.15;
  m = compute_metrics(d, tr, unfiltered());
  EXPECT_FALSE(m.events[0].meets_targets);
  const nlohmann::json j = metrics_to_json(m);
  const auto& e = j.at("events").at(0);
  EXPECT_EQ(e.at("kind"), "p_ref_step");
  EXPECT_EQ(e.at("label"), "fig 73");
  EXPECT_DOUBLE_EQ(e.at("t_s").get<double>(), 1.0);
  EXPECT_NEAR(e.at("rise_time_s").get<double>(), tau * std::log(9.0), 1e-4);
  EXPECT_NEAR(e.at("delay_s").get<double>(), tau * std::log(10.0 / 9.0), 1e-4);
  EXPECT_NEAR(e.at("overshoot_bar").get<double>(), 0.0, 1e-6);
  EXPECT_TRUE(e.at("settling_s").is_number());
  // A response that never moves has no rise (null), and a trace short of the events is refused.
  const CycleMetrics flat = compute_metrics(d, sample(0, 3, 1e-3, [](double) { return 6.0; }));
  EXPECT_FALSE(flat.events[0].rise_time_s);
  EXPECT_TRUE(metrics_to_json(flat).at("events").at(0).at("rise_time_s").is_null());
  const std::string msg = test_support::error_of(
      [&] { compute_metrics(d, sample(0, 2, 1e-3, [](double) { return 6.0; })); });
  EXPECT_NE(msg.find("trace"), std::string::npos) << msg;
}

TEST(Metrics, ShippedCycleThroughAFirstOrderLag) {
  // p_A follows p_ref through a 40 ms dead time and a 60 ms lag (exact discretisation on 1 ms):
  // every reference step of the shipped cycle then rises in ln 9 tau and is delayed by
  // t_d + tau ln(10/9), through the 20 Hz zero-phase filter, so the event windows are long
  // enough and the median is the lag's.
  const DutyCycle d =
      read_duty_cycle(std::string(VDVP_SOURCE_DIR) + "/studies/cycles/transmission.csv");
  const double tau = 0.06, td = 0.04, dt = 1e-3;
  CycleTrace tr;
  double p = d.value(Column::kPRef, 0);
  const double w = std::exp(-dt / tau);
  for (int k = 0; k <= 60000; ++k) {
    const double t = k * dt;
    tr.t.push_back(t);
    tr.p_a.push_back(p);
    // Over [t, t + dt] the delayed reference is constant (steps fall on the ms grid).
    p = d.value(Column::kPRef, t - td + 1e-9) + (p - d.value(Column::kPRef, t - td + 1e-9)) * w;
  }
  const CycleMetrics m = compute_metrics(d, tr);
  int steps = 0;
  for (const EventMetrics& e : m.events) {
    if (e.kind != EventKind::kPRefStep) continue;
    ++steps;
    ASSERT_TRUE(e.rise_time_s && e.delay_s && e.settling_s) << e.label;
    EXPECT_NEAR(*e.rise_time_s, tau * std::log(9.0), 3e-3) << e.label;
    EXPECT_NEAR(*e.delay_s, td + tau * std::log(10.0 / 9.0), 3e-3) << e.label;
    EXPECT_NEAR(*e.settling_s, td + tau * std::log(20.0), 5e-3) << e.label;
    // The filter rings slightly on the lag's corner: at most 0.2 % of the step.
    EXPECT_LT(*e.overshoot_Pa, 2e-3 * std::abs(e.y_final_Pa - e.y0_Pa)) << e.label;
  }
  EXPECT_EQ(steps, 12);
  ASSERT_TRUE(m.response_time_median_s);
  EXPECT_NEAR(*m.response_time_median_s, tau * std::log(9.0), 2e-3);
  // The tracking error comes from the steps only: the largest is the 13 bar step to 18 bar.
  EXPECT_NEAR(m.max_error_Pa, 13e5, 0.2e5);
  EXPECT_GT(m.rms_error_Pa, 0.1e5);
  EXPECT_LT(m.rms_error_Pa, 1.5e5);
  EXPECT_EQ(m.time_below_floor_s, 0.0);
}

// The sustained-oscillation metric on a constant reference: a sine of amplitude A at f through the
// zero-phase band-pass keeps A |H_lp(f)|^2 |H_hp(f)|^2 (each pass squares the magnitude of the
// pre-warped Butterworth: |H_lp|^2 = 1 / (1 + (tan(pi f dt) / tan(pi f_hi dt))^8), |H_hp|^2 with
// the ratio inverted), so its RMS is A / sqrt(2) times that, over the cycle and over every window.
double band_gain(double f, double dt, double lo, double hi) {
  const double w = std::tan(kPi * f * dt);
  const double lp = 1 / (1 + std::pow(w / std::tan(kPi * hi * dt), 8));
  const double hp = 1 / (1 + std::pow(std::tan(kPi * lo * dt) / w, 8));
  return lp * hp;
}

TEST(Metrics, OscillationOfASineIsItsAnalyticRms) {
  const double A = 0.4;  // bar
  const MetricsOptions o;
  for (double f : {10.0, 30.0, 100.0, 300.0}) {
    // 4 s, a whole number of periods from t = 0 (the odd reflection at both ends is then exact).
    // No warm-up: every 0.5 s window is then whole (a partly counted one would hold a fraction
    // of a period: at 10 Hz the window at 0.29-0.79 s with a 0.5 s warm-up reads 1.3 % high).
    const DutyCycle c = step_cycle({{0.0, 6.0}}, 4.0, 0.0);
    const CycleTrace tr =
        sample(0, 4.0, 1e-3, [&](double t) { return 6 + A * std::sin(2 * kPi * f * t); });
    const CycleMetrics m = compute_metrics(c, tr, o);
    const double want = A / std::sqrt(2.0) * band_gain(f, o.dt_s, 10, 100);
    EXPECT_NEAR(m.oscillation_rms_Pa / 1e5, want, 2e-3 * A) << f;
    EXPECT_NEAR(m.oscillation_peak_rms_Pa / 1e5, want, 4e-3 * A) << f;
    EXPECT_NEAR(m.oscillation_counted_s, 4.0, 2e-3);
    EXPECT_NEAR(m.oscillation_peak_to_s - m.oscillation_peak_from_s, 0.5, 2e-3);
  }
  // Mid-band the gain is 1 to 3e-4; at the edges 1/2 (-6 dB).
  EXPECT_NEAR(band_gain(30, 1e-3, 10, 100), 1.0, 3e-4);
  EXPECT_NEAR(band_gain(10, 1e-3, 10, 100), 0.5, 1e-4);
  // A burst: 1 s of the sine inside a quiet 6 s run. The cycle's RMS dilutes it, the 0.5 s peak
  // finds it and its window lies inside the burst.
  const DutyCycle c = step_cycle({{0.0, 6.0}}, 6.0, 0.0);
  const CycleTrace tr = sample(0, 6.0, 1e-3, [&](double t) {
    return 6 + (t >= 3 && t < 4 ? A * std::sin(2 * kPi * 30 * t) : 0.0);
  });
  const CycleMetrics m = compute_metrics(c, tr, o);
  EXPECT_NEAR(m.oscillation_peak_rms_Pa / 1e5, A / std::sqrt(2.0), 0.02 * A);
  EXPECT_NEAR(m.oscillation_rms_Pa / 1e5, A / std::sqrt(2.0) / std::sqrt(6.0), 0.02 * A);
  EXPECT_GE(m.oscillation_peak_from_s, 2.95);
  EXPECT_LE(m.oscillation_peak_to_s, 4.05);
  const nlohmann::json j = metrics_to_json(m);
  EXPECT_NEAR(j.at("oscillation_peak_rms_bar").get<double>(), m.oscillation_peak_rms_Pa / 1e5,
              1e-12);
  EXPECT_NEAR(j.at("oscillation_rms_bar").get<double>(), m.oscillation_rms_Pa / 1e5, 1e-12);
  ASSERT_EQ(j.at("oscillation_peak_window_s").size(), 2u);
  // Inside the warm-up window it does not count.
  const CycleMetrics w = compute_metrics(step_cycle({{0.0, 6.0}}, 6.0, 4.5), tr, o);
  EXPECT_LT(w.oscillation_peak_rms_Pa, 1e-3 * A * 1e5);
  EXPECT_NEAR(w.oscillation_counted_s, 1.5, 2e-3);
}

// A reference step is no oscillation: its response (a 20 ms first-order rise of 4 bar) has energy
// in the band, which the guard around the cycle's jumps keeps out; without the guard it counts.
TEST(Metrics, OscillationGuardsTheStepsOfTheCycle) {
  const DutyCycle c = step_cycle({{0.0, 6.0}, {2.0, 10.0}}, 4.0, 0.0);
  const CycleTrace tr = sample(
      0, 4.0, 1e-3, [](double t) { return t < 2 ? 6.0 : 10.0 - 4.0 * std::exp(-(t - 2) / 0.02); });
  MetricsOptions o;
  const CycleMetrics m = compute_metrics(c, tr, o);
  // What is left is the filter's pre-ringing before the guard (0.046 bar at 1.9 s): measured
  // 0.0094 bar against 0.142 bar without the guard.
  EXPECT_LT(m.oscillation_peak_rms_Pa, 0.02e5);
  EXPECT_NEAR(m.oscillation_counted_s, 4.0 - 0.6, 2e-3);  // [1.9, 2.5] s left out
  o.oscillation_guard_before_s = o.oscillation_guard_after_s = 0;
  const CycleMetrics raw = compute_metrics(c, tr, o);
  EXPECT_GT(raw.oscillation_peak_rms_Pa, 0.1e5);
  EXPECT_LT(m.oscillation_peak_rms_Pa, 0.1 * raw.oscillation_peak_rms_Pa);
  EXPECT_GT(raw.oscillation_peak_to_s, 2.0);
  EXPECT_LT(raw.oscillation_peak_from_s, 2.0);
}

// The pump's ripple is no oscillation of the loop: at 700 rpm the 7/rev ripple (81.7 Hz) lies in
// the band; the average over one ripple period removes it (and its harmonics), while a 15 Hz
// oscillation passes with the average's sinc gain sin(pi f T) / (pi f T), T = 1/81.7 Hz.
TEST(Metrics, OscillationIgnoresThePumpRipple) {
  DutyCycle c = step_cycle({{0.0, 6.0}}, 3.0, 0.0);
  const double w = units::rpm_to_rad_per_s(700), f_r = 7 * w / (2 * kPi);
  c.values[static_cast<int>(Column::kSpeed)].assign(c.t.size(), w);
  MetricsOptions o;
  const auto ripple = [&](double t) {
    return 6 + 1.0 * std::sin(2 * kPi * f_r * t) + 0.3 * std::sin(4 * kPi * f_r * t + 1);
  };
  const CycleTrace tr = sample(0, 3.0, 1e-3, ripple);
  EXPECT_GT(compute_metrics(c, tr, o).oscillation_peak_rms_Pa, 0.3e5);  // 0.71 |H(81.7)|^2
  o.ripple_per_rev = 7;
  EXPECT_LT(compute_metrics(c, tr, o).oscillation_peak_rms_Pa, 0.002e5);  // 12 samples a period
  const double A = 0.5, f = 15, x = kPi * f / f_r;
  const CycleTrace tr2 =
      sample(0, 3.0, 1e-3, [&](double t) { return ripple(t) + A * std::sin(2 * kPi * f * t); });
  EXPECT_NEAR(compute_metrics(c, tr2, o).oscillation_peak_rms_Pa / 1e5,
              A / std::sqrt(2.0) * band_gain(f, 1e-3, 10, 100) * std::sin(x) / x, 0.02 * A);
}

TEST(Metrics, MovingAverageKeepsALineAndRemovesAPeriod) {
  std::vector<double> x(1001), period(1001, 0.02);
  for (size_t k = 0; k < x.size(); ++k) x[k] = 3 + 2e-3 * static_cast<double>(k);
  const std::vector<double> y = moving_average(x, 1e-3, period);
  for (size_t k = 10; k + 10 < x.size(); ++k) EXPECT_NEAR(y[k], x[k], 1e-12) << k;
  // Near the ends the window is shifted inside: the mean of a line is its value at the centre.
  EXPECT_NEAR(y[0], 3 + 2e-3 * 10, 1e-12);
  EXPECT_NEAR(y[1000], 3 + 2e-3 * 990, 1e-12);
  for (size_t k = 0; k < x.size(); ++k)
    x[k] = std::sin(2 * kPi * 50 * 1e-3 * static_cast<double>(k));
  const std::vector<double> z = moving_average(x, 1e-3, period);
  for (size_t k = 0; k < x.size(); ++k) EXPECT_NEAR(z[k], 0.0, 1e-12) << k;
}

}  // namespace
}  // namespace vdvp::control

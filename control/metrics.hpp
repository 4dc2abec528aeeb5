#pragma once
// Duty-cycle metrics (issue 9 item 8; control-notes.md Sec. 3 "Response time"). p_A is first
// resampled on a uniform grid and low-passed without phase: a 4th-order Butterworth (bilinear,
// pre-warped) run forward and backward, so the ripple (7/rev, hundreds of Hz) goes and no delay
// is added. The forward-backward pass squares the magnitude: 8th-order roll-off, -6 dB at the
// cut-off (20 Hz by default). The ends are padded by odd reflection and each section starts in
// its steady state, as scipy's filtfilt does.
//
// Per event (window [t_start, t_end] of the cycle's events table): with y0 the filtered p_A at
// the step and y_f its mean over the last 20 % of the window (the settled value, not the
// reference, so a steady error does not make the rise undefined), the delay is the time to 10 %
// of y_f - y0, the rise time 10 -> 90 %, the overshoot [Pa] the largest excursion beyond y_f in
// the step's direction, the settling time the last time |p - y_f| leaves a +-5 % band of the step.
// Crossings are interpolated linearly between grid points. Flow steps and speed transients
// report the largest |p_A - p_ref| in their window instead.
// Per cycle, outside the warm-up window: RMS and maximum of p_ref - p_A (filtered), the time p_A
// lies more than the limits' margin below p_ref, the time below the pressure floor, the time
// outside the tracking band after the reference steps have had steady_after_s to settle, and the
// spool statistics of Fig. 93 (share of time with |x_v| <= 0.2 and <= 0.5, exact for the
// piecewise-linear trace). The response time of the cycle is the median 10-90 % rise over its
// reference-step events.
//
// Sustained oscillation (control-notes Sec. 4, "RMS of p_A band-passed 10-100 Hz"): p_A on the
// same grid, first averaged over one pump ripple period (a centred moving average over
// 1/(z n) at the cycle's speed n, z the vane count: exact zeros at the z/rev ripple and its
// harmonics, which at idle (700 rpm: 82 Hz) would otherwise sit in the band; the full model's
// flow ripple is 1-3 bar), then band-passed zero-phase: the 4th-order Butterworth low-pass at the
// upper edge and a 4th-order Butterworth high-pass at the lower edge, each forward and backward
// (-6 dB at both edges). A reference or load step has energy in the band by itself (its response
// rises in 10-200 ms), so samples from guard_before_s before to guard_after_s after every jump of
// a held column are not counted. Reported: the RMS over the counted samples outside the warm-up
// window and the largest RMS over a sliding window (window_s long, at least half of it counted),
// with where that window lies.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "control/duty_cycle.hpp"

namespace vdvp::control {

// A simulated (or measured) run. t strictly increasing [s]; p_a [Pa gauge] per sample; x_v the
// normalised spool position (-1..1) per sample, or empty when the system has no such valve.
struct CycleTrace {
  std::vector<double> t, p_a, x_v;
};

struct MetricsOptions {
  double filter_hz = 20;  // cut-off of the zero-phase low-pass; 0: no filter
  double dt_s = 1e-3;     // uniform grid for the filter and the crossings
  double settle_fraction = 0.05;
  double final_fraction = 0.2;  // share of the event window that gives the settled value
  double steady_after_s = 0.5;  // after a reference step, the band applies from then on
  std::vector<double> spool_bands = {0.2, 0.5};
  // Sustained oscillation (the header comment).
  double oscillation_lo_hz = 10, oscillation_hi_hz = 100;
  double oscillation_window_s = 0.5;
  double oscillation_guard_before_s = 0.1, oscillation_guard_after_s = 0.5;
  int ripple_per_rev = 0;  // the pump's vane count; 0: no ripple average
};

struct EventMetrics {
  double t_s = 0;  // event start
  EventKind kind = EventKind::kPRefStep;
  std::string label;
  // Defined for reference steps (nullopt when the response never crosses the level).
  std::optional<double> delay_s, rise_time_s, overshoot_Pa, settling_s;
  double max_error_Pa = 0;  // largest |p_ref - p_A| in the window
  double y0_Pa = 0, y_final_Pa = 0;
  bool meets_targets = true;  // every target the event states (unset = met)
};

struct CycleMetrics {
  std::vector<EventMetrics> events;
  std::optional<double> response_time_median_s;  // median rise time over the p_ref steps
  double rms_error_Pa = 0, max_error_Pa = 0;
  double time_below_ref_s = 0;     // p_A < p_ref - margin
  double time_below_floor_s = 0;   // p_A < p_floor
  double time_outside_band_s = 0;  // |p_A - p_ref| > band(speed), steady windows only
  double evaluated_s = 0;          // the length of the window the cycle metrics cover
  // Share of time with |x_v| within each option's spool band; empty without a spool trace.
  std::vector<double> spool_within;
  // Sustained oscillation: RMS of the band-passed p_A over the counted samples, and the largest
  // over a sliding window [oscillation_peak_from_s, oscillation_peak_to_s]. Zero (and the window
  // empty) when nothing is counted.
  double oscillation_rms_Pa = 0, oscillation_peak_rms_Pa = 0;
  double oscillation_peak_from_s = 0, oscillation_peak_to_s = 0;
  double oscillation_counted_s = 0;  // the time the RMS covers
};

// The zero-phase low-pass on a uniform series (sample spacing dt): 4th-order Butterworth at
// f_c [Hz], forward and backward. Exposed for tests and plots.
std::vector<double> zero_phase_lowpass(const std::vector<double>& x, double dt, double f_c);
// The zero-phase band-pass of the oscillation metric: the low-pass above at f_hi, then a
// 4th-order Butterworth high-pass at f_lo, forward and backward (odd-reflection padding as above).
std::vector<double> zero_phase_bandpass(const std::vector<double>& x, double dt, double f_lo,
                                        double f_hi);
// The centred moving average of a uniform series over a window of period(k) seconds at sample k
// (near the ends shifted to lie inside the series), from the trapezoid integral of the piecewise-linear series.
std::vector<double> moving_average(const std::vector<double>& x, double dt,
                                   const std::vector<double>& period);

// Share of time a piecewise-linear trace spends with |x| <= band.
double share_within(const std::vector<double>& t, const std::vector<double>& x, double band,
                    double t_from = -1e300);

// The metrics of a run over a cycle. InputError (naming "trace") when the trace is too short,
// not increasing, does not cover the cycle's events, or has x_v of another length.
CycleMetrics compute_metrics(const DutyCycle& cycle, const CycleTrace& trace,
                             const MetricsOptions& options = {});

// The keys (bar, s): events [{t_s, kind, label, delay_s, rise_time_s, overshoot_bar,
// settling_s, max_error_bar, meets_targets}], response_time_median_s, rms_error_bar,
// max_error_bar, time_below_ref_s, time_below_floor_s, time_outside_band_s, spool_within_20,
// spool_within_50 (null without a spool), oscillation_rms_bar, oscillation_peak_rms_bar,
// oscillation_peak_window_s ([from, to]); undefined values are null. real_time_factor is the
// runner's to add.
nlohmann::json metrics_to_json(const CycleMetrics& m, const MetricsOptions& options = {});

}  // namespace vdvp::control

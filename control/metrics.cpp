#include "control/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "common/error.hpp"
#include "common/units.hpp"

namespace vdvp::control {

namespace {

// One second-order section, transposed direct form II.
struct Biquad {
  double b0, b1, b2, a1, a2;
  double dc = 1;  // DC gain: 1 low-pass, 0 high-pass
  double z1 = 0, z2 = 0;
  void settle(double x) {  // the steady state for a constant input x: y = dc x
    z1 = (dc - b0) * x;
    z2 = (b2 - a2 * dc) * x;
  }
  double step(double x) {
    const double y = b0 * x + z1;
    z1 = b1 * x - a1 * y + z2;
    z2 = b2 * x - a2 * y;
    return y;
  }
};

// 4th-order Butterworth low-pass as two sections: analog (s^2 + 2 cos(phi_k) s + 1), phi_k =
// pi/8, 3pi/8, mapped by the bilinear transform pre-warped to f_c.
std::vector<Biquad> butterworth4(double dt, double fc) {
  const double K = std::tan(units::kPi * fc * dt);
  std::vector<Biquad> s;
  for (double phi : {units::kPi / 8, 3 * units::kPi / 8}) {
    const double a = 2 * std::cos(phi);
    const double d0 = 1 + a * K + K * K;
    const double b = K * K / d0;
    s.push_back({b, 2 * b, b, (2 * K * K - 2) / d0, (1 - a * K + K * K) / d0});
  }
  return s;
}

// 4th-order Butterworth high-pass: the same prototype with s -> 1/s, i.e. s^2 / (s^2 + 2 cos(phi_k)
// s + 1), bilinear and pre-warped to f_c (the denominator of the low-pass, numerator (1 - z^-1)^2).
std::vector<Biquad> butterworth4_highpass(double dt, double fc) {
  const double K = std::tan(units::kPi * fc * dt);
  std::vector<Biquad> s;
  for (double phi : {units::kPi / 8, 3 * units::kPi / 8}) {
    const double a = 2 * std::cos(phi);
    const double d0 = 1 + a * K + K * K;
    const double b = 1 / d0;
    s.push_back({b, -2 * b, b, (2 * K * K - 2) / d0, (1 - a * K + K * K) / d0, 0.0});
  }
  return s;
}

void run(std::vector<Biquad>& secs, std::vector<double>& x, bool backward) {
  const size_t n = x.size();
  for (auto& q : secs) {
    q.settle(backward ? x[n - 1] : x[0]);
    if (backward)
      for (size_t i = n; i-- > 0;) x[i] = q.step(x[i]);
    else
      for (size_t i = 0; i < n; ++i) x[i] = q.step(x[i]);
  }
}

// Linear interpolation on a strictly increasing grid (held outside).
double interp(const std::vector<double>& t, const std::vector<double>& v, double ts) {
  if (ts <= t.front()) return v.front();
  if (ts >= t.back()) return v.back();
  const size_t i = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), ts) - t.begin()) - 1;
  return v[i] + (ts - t[i]) / (t[i + 1] - t[i]) * (v[i + 1] - v[i]);
}

// First time after index `from` at which u rises through `level` (interpolated).
std::optional<double> first_crossing(const std::vector<double>& t, const std::vector<double>& u,
                                     size_t from, size_t to, double level) {
  if (from <= to && u[from] >= level) return t[from];
  for (size_t k = from + 1; k <= to; ++k)
    if (u[k] >= level) return t[k - 1] + (level - u[k - 1]) / (u[k] - u[k - 1]) * (t[k] - t[k - 1]);
  return std::nullopt;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Grid {
  std::vector<double> t, pf, pref;
  size_t index_at(double ts) const {  // first grid point at or after ts
    const double dt = t[1] - t[0];
    const double k = std::ceil((ts - t[0]) / dt - 1e-9);
    return static_cast<size_t>(std::clamp(k, 0.0, static_cast<double>(t.size() - 1)));
  }
};

// r0, r1: the reference just before and after the event's start.
EventMetrics step_metrics(const Grid& g, const CycleEvent& ev, const MetricsOptions& o, double r0,
                          double r1) {
  EventMetrics m;
  const size_t i0 = g.index_at(ev.t_start_s), i1 = g.index_at(ev.t_end_s);
  const double t0 = ev.t_start_s;
  m.y0_Pa = interp(g.t, g.pf, t0);
  const double t_final = ev.t_end_s - o.final_fraction * (ev.t_end_s - ev.t_start_s);
  const size_t ifin = g.index_at(t_final);
  double sum = 0;
  for (size_t k = ifin; k <= i1; ++k) sum += g.pf[k];
  m.y_final_Pa = sum / static_cast<double>(i1 - ifin + 1);
  for (size_t k = i0; k <= i1; ++k)
    m.max_error_Pa = std::max(m.max_error_Pa, std::abs(g.pref[k] - g.pf[k]));
  if (ev.kind != EventKind::kPRefStep) return m;

  const double span = m.y_final_Pa - m.y0_Pa;
  // A response too small or the wrong way (against the reference step) has no rise.
  if (std::abs(span) < 1e-3 * std::abs(r1 - r0) || span * (r1 - r0) <= 0) return m;
  std::vector<double> u(g.t.size());
  for (size_t k = i0; k <= i1; ++k) u[k] = (g.pf[k] - m.y0_Pa) / span;
  const auto t10 = first_crossing(g.t, u, i0, i1, 0.1);
  if (t10) {
    m.delay_s = *t10 - t0;
    const size_t k10 = g.index_at(*t10);
    const auto t90 = first_crossing(g.t, u, k10 > i0 ? k10 - 1 : i0, i1, 0.9);
    if (t90) m.rise_time_s = *t90 - *t10;
  }
  double os = 0;
  for (size_t k = i0; k <= i1; ++k) os = std::max(os, (u[k] - 1) * std::abs(span));
  m.overshoot_Pa = os;
  // Settling: the last time |u - 1| drops back inside the band.
  const double band = o.settle_fraction;
  size_t last_out = i0;
  bool out_any = false;
  for (size_t k = i0; k <= i1; ++k)
    if (std::abs(u[k] - 1) > band) {
      last_out = k;
      out_any = true;
    }
  if (!out_any) {
    m.settling_s = 0.0;
  } else if (last_out < i1) {
    const double a = std::abs(u[last_out] - 1), b = std::abs(u[last_out + 1] - 1);
    const double w = (a - band) / (a - b);
    m.settling_s = g.t[last_out] + w * (g.t[last_out + 1] - g.t[last_out]) - t0;
  }
  return m;
}

bool meets(const EventMetrics& m, const CycleEvent& ev, const Grid& g) {
  const EventTargets& T = ev.targets;
  auto le = [](const std::optional<double>& v, const std::optional<double>& lim) {
    return !lim || (v && *v <= *lim);
  };
  bool ok = le(m.rise_time_s, T.rise_time_s) && le(m.delay_s, T.delay_s) &&
            le(m.overshoot_Pa, T.overshoot_Pa);
  if (T.error_band_Pa) {
    // After the response has had its target time (or, for disturbances, at once).
    double from = ev.t_start_s;
    if (ev.kind == EventKind::kPRefStep) from += T.rise_time_s.value_or(0) + T.delay_s.value_or(0);
    for (size_t k = g.index_at(from); k <= g.index_at(ev.t_end_s); ++k)
      if (std::abs(g.pref[k] - g.pf[k]) > *T.error_band_Pa) ok = false;
  }
  return ok;
}

}  // namespace

namespace {

// Forward-backward through `secs` with odd reflection at both ends, three periods of f_pad long
// (or the whole series).
std::vector<double> zero_phase(const std::vector<double>& x, double dt, double f_pad,
                               std::vector<Biquad> secs) {
  const size_t n = x.size();
  const size_t pad = std::min(n - 1, std::max<size_t>(15, static_cast<size_t>(3.0 / (f_pad * dt))));
  std::vector<double> e;
  e.reserve(n + 2 * pad);
  for (size_t i = pad; i >= 1; --i) e.push_back(2 * x[0] - x[i]);
  e.insert(e.end(), x.begin(), x.end());
  for (size_t i = 1; i <= pad; ++i) e.push_back(2 * x[n - 1] - x[n - 1 - i]);
  run(secs, e, false);
  run(secs, e, true);
  return std::vector<double>(e.begin() + static_cast<long>(pad),
                             e.begin() + static_cast<long>(pad + n));
}

// The sustained-oscillation figures of the header comment on the raw p (grid g_t).
void oscillation(const DutyCycle& cycle, const std::vector<double>& t, std::vector<double> p,
                 const MetricsOptions& o, double t_from, CycleMetrics& m);

}  // namespace

std::vector<double> zero_phase_lowpass(const std::vector<double>& x, double dt, double fc) {
  if (x.size() < 2 || fc <= 0) return x;
  return zero_phase(x, dt, fc, butterworth4(dt, fc));
}

std::vector<double> zero_phase_bandpass(const std::vector<double>& x, double dt, double f_lo,
                                        double f_hi) {
  if (x.size() < 2) return x;
  return zero_phase(zero_phase_lowpass(x, dt, f_hi), dt, f_lo, butterworth4_highpass(dt, f_lo));
}

std::vector<double> moving_average(const std::vector<double>& x, double dt,
                                   const std::vector<double>& period) {
  const size_t n = x.size();
  if (n < 2) return x;
  std::vector<double> S(n, 0.0);  // trapezoid integral from the first sample
  for (size_t k = 1; k < n; ++k) S[k] = S[k - 1] + 0.5 * (x[k - 1] + x[k]) * dt;
  const double t_end = static_cast<double>(n - 1) * dt;
  auto integral = [&](double t) {  // exact for the piecewise-linear series
    if (t <= 0) return 0.0;
    if (t >= t_end) return S[n - 1];
    const size_t k = std::min(n - 2, static_cast<size_t>(t / dt));
    const double s = t - static_cast<double>(k) * dt;
    const double slope = (x[k + 1] - x[k]) / dt;
    return S[k] + x[k] * s + 0.5 * slope * s * s;
  };
  std::vector<double> y(n);
  for (size_t k = 0; k < n; ++k) {
    // Centred; near the ends the whole window shifted inside the series (a shortened window
    // would let the ripple through there).
    const double t = static_cast<double>(k) * dt, w = std::min(period[k], t_end);
    const double a = std::clamp(t - 0.5 * w, 0.0, t_end - w), b = a + w;
    y[k] = b > a ? (integral(b) - integral(a)) / (b - a) : x[k];
  }
  return y;
}

double share_within(const std::vector<double>& t, const std::vector<double>& x, double c,
                    double t_from) {
  double in = 0, total = 0;
  for (size_t i = 0; i + 1 < t.size(); ++i) {
    double ta = t[i], tb = t[i + 1], a = x[i], b = x[i + 1];
    if (tb <= t_from) continue;
    if (ta < t_from) {  // clip the segment at t_from
      a += (t_from - ta) / (tb - ta) * (b - a);
      ta = t_from;
    }
    const double len = tb - ta;
    total += len;
    if (a == b) {
      if (std::abs(a) <= c) in += len;
      continue;
    }
    // x(s) = a + s (b - a), s in [0, 1]: the part with -c <= x <= c.
    double s1 = (-c - a) / (b - a), s2 = (c - a) / (b - a);
    if (s1 > s2) std::swap(s1, s2);
    const double lo = std::max(0.0, s1), hi = std::min(1.0, s2);
    if (hi > lo) in += (hi - lo) * len;
  }
  return total > 0 ? in / total : 0.0;
}

CycleMetrics compute_metrics(const DutyCycle& cycle, const CycleTrace& tr,
                             const MetricsOptions& o) {
  if (tr.t.size() < 2 || tr.p_a.size() != tr.t.size())
    throw InputError("trace", "needs at least two samples of t and p_a of equal length");
  if (!tr.x_v.empty() && tr.x_v.size() != tr.t.size())
    throw InputError("trace", "x_v has " + std::to_string(tr.x_v.size()) + " samples, t has " +
                                  std::to_string(tr.t.size()));
  for (size_t i = 1; i < tr.t.size(); ++i)
    if (!(tr.t[i] > tr.t[i - 1]))
      throw InputError("trace", "time not increasing at sample " + std::to_string(i));
  if (!(o.dt_s > 0)) throw InputError("metrics options", "dt_s must be positive");

  Grid g;
  const double ta = tr.t.front(), tb = tr.t.back();
  const size_t n = static_cast<size_t>(std::floor((tb - ta) / o.dt_s + 1e-9)) + 1;
  if (n < 2) throw InputError("trace", "shorter than one grid step");
  g.t.resize(n);
  std::vector<double> p(n);
  for (size_t k = 0; k < n; ++k) {
    g.t[k] = ta + static_cast<double>(k) * o.dt_s;
    p[k] = interp(tr.t, tr.p_a, g.t[k]);
  }
  g.pf = zero_phase_lowpass(p, o.dt_s, o.filter_hz);
  g.pref.resize(n);
  for (size_t k = 0; k < n; ++k) g.pref[k] = cycle.value(Column::kPRef, g.t[k]);

  CycleMetrics m;
  std::vector<double> rises;
  for (const CycleEvent& ev : cycle.events) {
    if (ev.t_start_s < ta || ev.t_end_s > tb + 1e-9)
      throw InputError("trace", "covers " + std::to_string(ta) + "-" + std::to_string(tb) +
                                    " s, not the event window " + std::to_string(ev.t_start_s) +
                                    "-" + std::to_string(ev.t_end_s) + " s");
    const double before = ev.t_start_s - 1e-9 * std::max(1.0, std::abs(ev.t_start_s));
    EventMetrics em = step_metrics(g, ev, o, cycle.value(Column::kPRef, before),
                                   cycle.value(Column::kPRef, ev.t_start_s));
    em.t_s = ev.t_start_s;
    em.kind = ev.kind;
    em.label = ev.label;
    em.meets_targets = meets(em, ev, g);
    if (ev.kind == EventKind::kPRefStep && em.rise_time_s) rises.push_back(*em.rise_time_s);
    m.events.push_back(std::move(em));
  }
  if (!rises.empty()) m.response_time_median_s = median(rises);

  const double t_from = cycle.t_begin() + cycle.meta.warmup_s;
  const auto steps = cycle.step_times(Column::kPRef);
  double se = 0;
  size_t count = 0;
  for (size_t k = 0; k < n; ++k) {
    const double t = g.t[k];
    if (t < t_from) continue;
    const double e = g.pref[k] - g.pf[k];
    se += e * e;
    ++count;
    m.max_error_Pa = std::max(m.max_error_Pa, std::abs(e));
    if (e > cycle.limits.below_ref_margin_Pa) m.time_below_ref_s += o.dt_s;
    if (g.pf[k] < cycle.limits.p_floor_Pa) m.time_below_floor_s += o.dt_s;
    const auto it = std::upper_bound(steps.begin(), steps.end(), t);
    const bool settling = it != steps.begin() && t - *(it - 1) < o.steady_after_s;
    if (!settling && std::abs(e) > cycle.limits.band_at(cycle.value(Column::kSpeed, t)))
      m.time_outside_band_s += o.dt_s;
  }
  if (count > 0) m.rms_error_Pa = std::sqrt(se / static_cast<double>(count));
  m.evaluated_s = static_cast<double>(count) * o.dt_s;
  oscillation(cycle, g.t, p, o, t_from, m);
  if (!tr.x_v.empty())
    for (double band : o.spool_bands)
      m.spool_within.push_back(share_within(tr.t, tr.x_v, band, t_from));
  return m;
}

namespace {

void oscillation(const DutyCycle& cycle, const std::vector<double>& t, std::vector<double> p,
                 const MetricsOptions& o, double t_from, CycleMetrics& m) {
  const size_t n = t.size();
  if (!(o.oscillation_lo_hz > 0 && o.oscillation_hi_hz > o.oscillation_lo_hz))
    throw InputError("metrics options", "the oscillation band needs 0 < lo < hi");
  if (o.ripple_per_rev > 0) {
    std::vector<double> period(n);
    for (size_t k = 0; k < n; ++k)  // one ripple period, floored at 1 rad/s of shaft speed
      period[k] =
          2 * units::kPi / (o.ripple_per_rev * std::max(1.0, cycle.value(Column::kSpeed, t[k])));
    p = moving_average(p, o.dt_s, period);
  }
  const std::vector<double> y =
      zero_phase_bandpass(p, o.dt_s, o.oscillation_lo_hz, o.oscillation_hi_hz);
  // Counted: after the warm-up, not within the guard around a jump of a held column.
  const std::vector<double> jumps = cycle.step_times();
  std::vector<double> sq(n + 1, 0.0), cnt(n + 1, 0.0);  // prefix sums of y^2 and of counted
  for (size_t k = 0; k < n; ++k) {
    bool counted = t[k] >= t_from;
    const auto it =
        std::lower_bound(jumps.begin(), jumps.end(), t[k] - o.oscillation_guard_after_s);
    if (it != jumps.end() && *it <= t[k] + o.oscillation_guard_before_s) counted = false;
    sq[k + 1] = sq[k] + (counted ? y[k] * y[k] : 0.0);
    cnt[k + 1] = cnt[k] + (counted ? 1.0 : 0.0);
  }
  m.oscillation_counted_s = cnt[n] * o.dt_s;
  if (cnt[n] > 0) m.oscillation_rms_Pa = std::sqrt(sq[n] / cnt[n]);
  const size_t w =
      std::max<size_t>(1, static_cast<size_t>(std::lround(o.oscillation_window_s / o.dt_s)));
  for (size_t k = 0; k + w <= n; ++k) {
    const double c = cnt[k + w] - cnt[k];
    if (c < 0.5 * static_cast<double>(w) || c <= 0) continue;
    const double r = std::sqrt((sq[k + w] - sq[k]) / c);
    if (r > m.oscillation_peak_rms_Pa) {
      m.oscillation_peak_rms_Pa = r;
      m.oscillation_peak_from_s = t[k];
      m.oscillation_peak_to_s = t[k + w - 1];
    }
  }
}

}  // namespace

nlohmann::json metrics_to_json(const CycleMetrics& m, const MetricsOptions& o) {
  auto opt = [](const std::optional<double>& v, double scale = 1.0) -> nlohmann::json {
    return v ? nlohmann::json(*v * scale) : nlohmann::json(nullptr);
  };
  const double bar = 1.0 / units::kPaPerBar;
  nlohmann::json ev = nlohmann::json::array();
  for (const EventMetrics& e : m.events)
    ev.push_back({{"t_s", e.t_s},
                  {"kind", event_kind_name(e.kind)},
                  {"label", e.label},
                  {"delay_s", opt(e.delay_s)},
                  {"rise_time_s", opt(e.rise_time_s)},
                  {"overshoot_bar", opt(e.overshoot_Pa, bar)},
                  {"settling_s", opt(e.settling_s)},
                  {"max_error_bar", e.max_error_Pa * bar},
                  {"meets_targets", e.meets_targets}});
  nlohmann::json j = {
      {"events", ev},
      {"response_time_median_s", opt(m.response_time_median_s)},
      {"rms_error_bar", m.rms_error_Pa * bar},
      {"max_error_bar", m.max_error_Pa * bar},
      {"time_below_ref_s", m.time_below_ref_s},
      {"time_below_floor_s", m.time_below_floor_s},
      {"time_outside_band_s", m.time_outside_band_s},
      {"oscillation_rms_bar", m.oscillation_rms_Pa * bar},
      {"oscillation_peak_rms_bar", m.oscillation_peak_rms_Pa * bar},
      {"oscillation_peak_window_s",
       m.oscillation_peak_rms_Pa > 0
           ? nlohmann::json::array({m.oscillation_peak_from_s, m.oscillation_peak_to_s})
           : nlohmann::json(nullptr)},
      {"oscillation_counted_s", m.oscillation_counted_s}};
  for (size_t i = 0; i < o.spool_bands.size(); ++i) {
    const std::string key =
        "spool_within_" + std::to_string(static_cast<int>(std::lround(o.spool_bands[i] * 100)));
    j[key] =
        i < m.spool_within.size() ? nlohmann::json(m.spool_within[i]) : nlohmann::json(nullptr);
  }
  return j;
}

}  // namespace vdvp::control

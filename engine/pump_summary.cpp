#include "engine/pump_summary.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/error.hpp"
#include "engine/geometry.hpp"
#include "engine/stator.hpp"

namespace vdvp::engine {

double stator_natural_frequency_hz(const Pump& p, double rho, double beta) {
  const double i_s = p.adjustment.I_S, i_vo = rotor_added_inertia(p.geometry, rho, beta);
  return natural_frequency_hz(p.adjustment, beta) * std::sqrt(i_s / (i_s + i_vo));
}

PumpSummary summarize(const Pump& p, int n_beta) {
  if (n_beta < 1) throw InputError("n_beta", "must be >= 1, got " + std::to_string(n_beta));
  const PumpGeometry& g = p.geometry;
  const AdjustmentSystem& a = p.adjustment;
  PumpSummary s;
  s.displacement = displacement(g, g.beta_max);
  s.dc_volume = displaced_volumes(g, g.beta_max);
  for (double al : g.alpha) s.dc_span.push_back(2 * al);
  s.beta_min = g.beta_min;
  s.beta_max = g.beta_max;
  const Eccentricity ec = eccentricity(g, g.beta_max);
  s.e_max = ec.e;
  s.theta_max = ec.theta;
  s.dead_volume = g.dead_volume;
  s.min_gap = std::numeric_limits<double>::infinity();
  s.fn_min_hz = std::numeric_limits<double>::infinity();
  s.fn_max_hz = -std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n_beta; ++i) {
    const double b = g.beta_min + (g.beta_max - g.beta_min) * i / n_beta;
    s.min_gap = std::min(s.min_gap, g.R - g.r - eccentricity(g, b).e);
    const double fn = natural_frequency_hz(a, b);  // Sec. 6.4
    s.fn_min_hz = std::min(s.fn_min_hz, fn);
    s.fn_max_hz = std::max(s.fn_max_hz, fn);
  }
  s.spring_compression = spring_compression(a, g.beta_max);
  if (a.tau_rc != 0) s.p_d_hold_zero = holding_pressure(a, spring_moment(a, 0.0), 0.0);  // (8.2)
  return s;
}

}  // namespace vdvp::engine

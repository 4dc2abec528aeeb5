#pragma once
// A pump's kinematic summary (Sec. 3.2-3.4, 6.4, 8.2) in SI: what `vdvp geometry` prints.
#include <optional>
#include <vector>

#include "engine/pump.hpp"

namespace vdvp::engine {

struct PumpSummary {
  double displacement = 0;              // per revolution at beta_max (3.17-3.18) [m^3]
  std::vector<double> dc_volume;        // displaced volume per DC at beta_max [m^3]
  std::vector<double> dc_span;          // 2 alpha_i per DC [rad]
  double beta_min = 0, beta_max = 0;    // [rad]
  double e_max = 0;                     // eccentricity at beta_max [m]
  double theta_max = 0;                 // angle of the eccentricity at beta_max [rad]
  double min_gap = 0;                   // smallest R - r - e over the beta range [m]
  double dead_volume = 0;               // per DC [m^3]
  double fn_min_hz = 0, fn_max_hz = 0;  // stator natural frequency over the beta range [Hz]
  double spring_compression = 0;        // at beta_max [m]
  // (8.2) at beta = 0 with only the spring against the control chamber [Pa gauge]; empty
  // when tau_RC = 0 (no control pressure can hold the stator).
  std::optional<double> p_d_hold_zero;
};

// The stator's natural frequency at beta with the rotating group's inertia (Sec. 6.4, Eq. 8.21:
// sqrt(b_L^2 k(beta) / (I_S + I_vo)) / 2 pi, I_vo = rotor_added_inertia, oil density rho) [Hz].
double stator_natural_frequency_hz(const Pump& p, double rho, double beta);

// The gap and the natural frequency vary over the stroke: their extremes are taken over
// n_beta + 1 evenly spaced beta values from beta_min to beta_max (n_beta >= 1).
PumpSummary summarize(const Pump& p, int n_beta);

}  // namespace vdvp::engine

#pragma once
// LTI analysis on solvers/transfer_function.hpp (no pump knowledge): frequency response with an
// exact pure delay e^{-sT}, -3 dB bandwidth, gain and phase margins at every crossover,
// resonance peaks, poles and zeros, the Pade approximant of a delay (for pole-zero maps only)
// and the step response, exact for the rational part, with the delay as a time shift.
//
// Frequencies are angular (rad/s) throughout; the caller converts to Hz at its boundary.
// Searches run over a FrequencyRange; the default one spans three decades below the smallest
// and two above the largest non-zero pole or zero magnitude (or 1e-3/T .. 1e2/T for a pure
// delay). A crossing is bracketed on a logarithmic grid (200 points per decade plus points
// around every lightly damped root) and then refined by Brent's method to ~1e-13 relative.
#include <Eigen/Dense>
#include <complex>
#include <optional>
#include <vector>

#include "solvers/transfer_function.hpp"

namespace vdvp::solvers {

// Roots of a real polynomial in DESCENDING powers (leading exact zeros are dropped), as the
// eigenvalues of the companion matrix of the frequency-scaled monic polynomial, each polished
// by Newton steps on the original. Sorted by real part, then imaginary part. Throws
// InputError for the zero polynomial.
std::vector<std::complex<double>> polynomial_roots(const std::vector<double>& coeffs_desc);
std::vector<std::complex<double>> poles(const TransferFunction& g);
std::vector<std::complex<double>> zeros(const TransferFunction& g);

// The (n, n) Pade approximant of e^{-sT}: an all-pass with n right-half-plane zeros. For
// pole-zero maps only; frequency and step responses treat the delay exactly.
TransferFunction pade_delay(double delay_s, int order);

struct FrequencyRange {
  double omega_min = 0.0;  // rad/s; 0 = automatic (see the header comment)
  double omega_max = 0.0;
};

// H(jw) = G(jw) e^{-jwT}.
class FrequencyResponse {
 public:
  explicit FrequencyResponse(const TransferFunction& g, double delay_s = 0.0);

  std::complex<double> at(double omega) const;
  double magnitude(double omega) const;  // the delay leaves it unchanged
  // Unwrapped phase, continuous in omega (every root's factor tracked on its own branch, the
  // delay as -wT), on the branch whose low-frequency limit lies in [-pi, pi).
  double phase_rad(double omega) const;
  double phase_deg(double omega) const;
  // d ln|H(jw)| / dw, exact from the polynomial derivatives.
  double log_magnitude_slope(double omega) const;
  // H(0) (signed); +-inf with a pole at the origin.
  double dc_gain() const;

  const std::vector<std::complex<double>>& poles() const { return poles_; }
  const std::vector<std::complex<double>>& zeros() const { return zeros_; }
  double delay_s() const { return delay_; }
  // The range with its automatic ends filled in.
  FrequencyRange resolve(FrequencyRange r) const;
  // The bracketing grid over a range (increasing, log-spaced plus the root-local points).
  std::vector<double> grid(FrequencyRange r) const;

 private:
  std::vector<double> num_, den_;  // descending, leading zeros dropped
  double delay_ = 0.0;
  std::vector<std::complex<double>> poles_, zeros_;
  double branch_offset_ = 0.0;  // arg(k) + 2 pi m, fixing the low-frequency branch
  double continuous_phase(double omega) const;
};

// The first omega at which |H(jw)| falls to |H(0)| * 10^(-drop_db/20): 3 dB as MATLAB's
// bandwidth(); pass 10 log10(2) = 3.0103 for the half-power point. Empty when the magnitude
// never falls that far inside the range (or is already below at its start). InputError when
// H(0) is zero or infinite.
std::optional<double> bandwidth(const FrequencyResponse& h, double drop_db = 3.0,
                                FrequencyRange range = {});

// Every omega inside the range where |H(jw)| = level, increasing.
std::vector<double> magnitude_crossings(const FrequencyResponse& h, double level,
                                        FrequencyRange range = {});

// The intervals inside the range where |H(jw)| >= level (an interval open at a range end is
// cut there).
struct Band {
  double omega_lo = 0.0, omega_hi = 0.0;
};
std::vector<Band> bands_above(const FrequencyResponse& h, double level, FrequencyRange range = {});

// Loop margins of L(s) = h under unity negative feedback, every crossover inside the range.
struct GainCrossover {
  double omega = 0.0;             // |L(jw)| = 1
  double phase_margin_deg = 0.0;  // 180 + arg L, wrapped to (-180, 180]
};
struct PhaseCrossover {
  double omega = 0.0;        // arg L = (2k+1) 180 deg
  double gain_margin = 0.0;  // 1 / |L(jw)| (absolute, not dB)
  double phase_deg = 0.0;    // the unwrapped phase there (-180, -540, ...)
};
struct Margins {
  std::vector<GainCrossover> gain_crossovers;    // increasing omega
  std::vector<PhaseCrossover> phase_crossovers;  // increasing omega
  // The critical ones: the smallest phase margin and the smallest gain margin; empty means
  // infinite (no crossover of that kind in the range).
  std::optional<GainCrossover> min_phase_margin() const;
  std::optional<PhaseCrossover> min_gain_margin() const;
};
Margins margins(const FrequencyResponse& loop, FrequencyRange range = {});

// Interior local maxima of |H(jw)| (w > 0, zeros of d|H|/dw falling through zero), increasing
// omega; resonance() is the highest of them. A DC maximum is not a resonance.
struct Peak {
  double omega = 0.0;
  double magnitude = 0.0;
};
std::vector<Peak> resonance_peaks(const FrequencyResponse& h, FrequencyRange range = {});
std::optional<Peak> resonance(const FrequencyResponse& h, FrequencyRange range = {});

// Unit-step response of G(s) e^{-sT} from rest: y(t) = 0 for t < T, then the rational part's
// response at t - T, evaluated exactly from the (balanced) state-space realisation with the
// matrix exponential of [[A, B], [0, 0]].
class StepResponse {
 public:
  explicit StepResponse(const TransferFunction& g, double delay_s = 0.0);
  double at(double t_s) const;
  // y at t_k = k dt, k = 0..n-1: one exponential of the step, then the exact recursion.
  std::vector<double> sample(double dt_s, int n) const;
  double final_value() const;  // G(0); InputError unless every pole is in the open LHP
  // A horizon by which the response has settled: T + 20 / min |Re p|.
  double horizon_s() const;
  // A sampling step that resolves the fastest mode: min(horizon / 4000, 0.2 / max |p|).
  double resolution_s() const;
  double delay_s() const { return delay_; }

 private:
  Eigen::MatrixXd a_;  // balanced realisation
  Eigen::VectorXd b_, c_;
  double d_ = 0.0, delay_ = 0.0, dc_ = 0.0;
  double slowest_ = 0.0, fastest_ = 0.0;  // min and max |Re p|, max |p|
  bool stable_ = false;
  Eigen::VectorXd state_at(double tau) const;  // x(tau) from rest under a unit step
};

// Time between the first passages through lo and hi of the final value (10-90 % by default),
// bracketed on a grid over the horizon and refined by Brent on the exact response.
// InputError for an unstable system or a response that never gets there.
double rise_time(const StepResponse& s, double lo = 0.1, double hi = 0.9);

}  // namespace vdvp::solvers

#pragma once
// Linear analysis of the baseline valve block (Sec. 7.4): the block broken at the output of G1
// with the flow gain K1 applied gives G_sys = [G_A, G_CMD] (7.10) from p_A [bar] and CMD [V]
// to the effective flow gain Q* [L/min]:
//   G_A   = K1 G1 (G_f - K_A G3f G3A G2)   (7.11), depends on the gains only through P = K2 K3A
//   G_CMD = K1 K_A G1 G3f G3B e^{-0.03 s}  (7.12)
// at any gain setting. The text's gains are secant values (p_B / p_A of the static map); the
// tangent (incremental, dK/dp included) linearisation is the option. Units as the block: bar,
// L/min, V; frequencies reported in Hz.
#include <complex>
#include <optional>
#include <vector>

#include "control/baseline_params.hpp"
#include "control/baseline_schedules.hpp"
#include "solvers/lti.hpp"
#include "solvers/transfer_function.hpp"

namespace vdvp::control {

// The six transfer functions of Ch. 7 with unit static gain (the scheduled gains multiply
// their inputs); G3B without its delay.
struct BaselineTfs {
  solvers::TransferFunction g2, g3a, g3b, g3f, gf, g1;
};
// Coefficients exactly as printed in 7.2-7.5, 7.7, 7.8: what Sec. 7.4 evaluated.
BaselineTfs printed_tfs();
// The same built from the (f, zeta) pairs of BaselineParams (7.1); agrees with the printed
// coefficients to their 4-6 printed digits at the defaults.
BaselineTfs tfs_from(const BaselineParams& p);

// The K2, K3A, K3B schedules (and their pump-off set) of the shipped reconstruction
// (studies/control/baseline-schedules.csv), built from their defining functions on the same
// nodes, for an analysis without the file. K_O, which needs the pump, is left empty: the
// linear analysis does not use it.
BaselineSchedules reconstructed_gain_schedules();

// The gains the linearisation sees: K2 [-], K3A [-], K3B [bar/V].
struct LinearGains {
  double k2 = 1.0, k3a = 1.0, k3b = 1.0;
  double p_gain() const { return k2 * k3a; }  // P of 7.11
};

enum class Linearisation {
  kSecant,   // K2 = p_B/p_A, K3A = (K3A p_B)/p_B at the operating point: the text's
  kTangent,  // d(K2 p_A)/dp_A and d(K3A p_B)/dp_B: the incremental gains
};

// The gains at the operating point p_A [bar abs] (p_B = K2(p_A) p_A). Tangent: the K3B(p_B)
// CMD product also has a p_B slope, which would add a delayed path to G_A that 7.11 has no
// place for; it is zero for the shipped (constant) K3B and an InputError otherwise.
LinearGains operating_gains(const BaselineSchedules& s, double p_a_bar, Linearisation mode);

// Smallest and largest P over [lo, hi] bar abs (the schedules' operating range, 5-18 bar),
// sampled every 0.01 bar: the secant one is BaselineSchedules::gain_range.
GainRange gain_product_range(const BaselineSchedules& s, Linearisation mode,
                             double lo_bar = kOperatingPMinBar, double hi_bar = kOperatingPMaxBar);
// The largest K3B over the same range (the critical one for the G_CMD gain margin) [bar/V].
double max_k3b(const BaselineSchedules& s, double lo_bar = kOperatingPMinBar,
               double hi_bar = kOperatingPMaxBar);

struct BaselineLinear {
  solvers::TransferFunction g_a;    // 7.11 [(L/min)/bar]
  solvers::TransferFunction g_cmd;  // 7.12 without the delay [(L/min)/V]
  double g_cmd_delay_s = 0.0;       // the e^{-sT} of G3B on CMD
  LinearGains gains;
};
// K_A, K1 and the delay from p (defaults 2.819, 0.114 (L/min)/bar, 30 ms).
BaselineLinear linearise(const LinearGains& g, const BaselineParams& p = {},
                         const BaselineTfs& tfs = printed_tfs());
// G_A at the gain product P alone (K2 = P, K3A = 1).
solvers::TransferFunction g_a(double p_gain, const BaselineParams& p = {},
                              const BaselineTfs& tfs = printed_tfs());

// --- Sec. 7.4 figures ---

struct GCmdAnalysis {
  double dc_gain = 0.0;           // G_CMD(0) = K1 K_A K3B [(L/min)/V], also its largest magnitude
  double bandwidth_hz = 0.0;      // -3 dB (half power) from the DC gain (L1612)
  double rise_time_s = 0.0;       // t_r = ln 9 / (2 pi f_BW) (7.13-7.14)
  double step_rise_time_s = 0.0;  // 10-90 % of the exact step response, delay included
  std::optional<double> gain_margin, gain_margin_hz;        // the smallest, at its crossover
  std::optional<double> phase_margin_deg, phase_margin_hz;  // empty: no gain crossover (infinite)
  std::optional<double> resonance_hz, resonance_magnitude;  // highest interior peak (G1's 70 Hz)
};
GCmdAnalysis analyse_g_cmd(const BaselineLinear& lin);

struct GaCrossover {
  double hz = 0.0, phase_margin_deg = 0.0;
};
struct GaPhaseCrossover {
  double hz = 0.0, gain_margin = 0.0;
};
struct GaAnalysis {
  double p_gain = 0.0;
  double dc_gain = 0.0;  // K1 (1 - K_A P) [(L/min)/bar]
  // Where |G_A| >= 2 |G_A(0)|: the band holding the resonance peak (L1599), and every band.
  std::optional<std::pair<double, double>> band_2x_hz;
  std::vector<std::pair<double, double>> bands_2x_hz;
  std::vector<GaCrossover> crossovers;             // |G_A| = 1, each with its phase margin
  std::vector<GaPhaseCrossover> phase_crossovers;  // arg G_A = (2k+1) 180 deg
  std::vector<std::complex<double>> rhp_zeros;     // Re > 0 [rad/s]; exist iff P > 1/K_A
  std::vector<double> rhp_zeros_hz;                // |z| / 2 pi
  std::optional<double> resonance_hz, resonance_magnitude;
};
GaAnalysis analyse_g_a(const BaselineLinear& lin);

}  // namespace vdvp::control

#pragma once
// Synthetic data sets for the fits, drawn from common/random.hpp's generators: the same seed
// gives the same stream on every platform and library, which std::normal_distribution does not
// promise.
#include <cstdint>
#include <vector>

#include "common/random.hpp"
#include "fits/dataset.hpp"
#include "fits/leakage.hpp"
#include "fits/spring.hpp"
#include "fits/stator_step.hpp"

namespace vdvp::fits {

// The stream the shipped synthetic data were drawn from (common/random.hpp).
using Prng = SplitMix64Stream;

// (beta_deg, k_N_per_mm) points of a spring law at n beta values evenly spread over
// [beta_min, beta_max] (rad), with N(0, noise_N_per_mm) added to k.
Dataset synthetic_spring_points(SpringKind kind, const std::vector<double>& theta, int n,
                                double beta_min, double beta_max, double noise_N_per_mm,
                                uint64_t seed);

struct StepProgram {
  std::vector<double> levels_bar;  // control pressure plateaus, in order
  double hold_s = 0.12;            // duration of each plateau
  double lag_s = 2e-3;             // first-order lag of the pressure between plateaus
  double sample_s = 5e-4;          // 2 kHz, as on the rig (Sec. 6.1)
  double m1_Nm = 2.0;              // constant internal moment M_1
  double noise_deg = 0.0;          // N(0, noise) added to the recorded beta
};

// The plateau program of the shipped record (fits/data/stator_steps_synthetic.csv): 1 -> 5 -> 1
// bar, so that the equilibria cover the travel from stop to stop.
StepProgram shipped_step_program();
// The spring law of Eq. 6.7 in SI: a, b [N/m], c [1/rad], d.
inline std::vector<double> eq67_theta() { return {34.5e3, 3.5e3, 60.0, 4.08}; }

// A stator step-response record simulated with CVODE (tight tolerances, independent of the
// BDF2 integrator the fit uses), starting from the static equilibrium.
StepRecord synthetic_step_record(const StatorParams& s, SpringKind kind,
                                 const std::vector<double>& theta, const StepProgram& program,
                                 uint64_t seed);
// The record as a table (t_s, p_D_bar, beta_deg, m1_nm).
Dataset step_record_table(const StepRecord& r);

// Where leakage "CFD" points are placed (viscosities 5-180 cP as Sec. 6.5 states).
struct LeakageDesign {
  std::vector<double> mu_cP = {5, 10, 20, 46, 90, 130, 180};
  std::vector<double> dp_pivot_bar = {0.5, 1, 2, 3, 4, 5, 6, 7, 8, 10};
  std::vector<double> dp_case_drain_bar = {0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0};
  double noise_rel = 0.003;  // Q * (1 + noise_rel N(0, 1)): mesh-level scatter of CFD flows
};
// Points (path, dp_bar, q_lpm, mu_cP) from Eq. 6.14-6.19 with coefficients `c`.
Dataset synthetic_leakage(const LeakageCoefficients& c, const LeakageDesign& design, uint64_t seed);

}  // namespace vdvp::fits

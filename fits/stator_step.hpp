#pragma once
// Simulation-based identification of the spring rate from stator step responses (Sec. 6.1):
// records of t, control pressure p_D and beta, as measured on the rig. The stator equation of
// motion (6.1) with the end stops (6.2), p_SC = 0 and M_1 given (constant or a column) is
// integrated for candidate spring parameters and the simulated beta(t) fitted to the record.
//
// The stator is stiff (C_S / I_S ~ 7400 1/s against a ~30 ms spring pole), so it is
// integrated with variable-step BDF2 written for this 2-state system, with Newton on the exact
// 2x2 Jacobian and forward sensitivities of the discrete scheme (exact derivatives of the
// simulated samples with respect to the parameters, for Ipopt's Jacobian).
#include <numbers>
#include <string>
#include <vector>

#include "engine/adjustment.hpp"
#include "engine/stator.hpp"
#include "fits/dataset.hpp"
#include "fits/spring.hpp"
#include "solvers/ipopt_nls.hpp"

namespace vdvp::fits {

// The stator of Eq. (6.1)-(6.2) as the fit sees it: the engine's adjustment system (I_S, C_S,
// b_L, l_f, l_0, tau_RC, k_stop) and the travel between the stops. The adjustment system's own
// spring is not used: the fitted theta replaces it. Defaults: the reference pump.
struct StatorParams : engine::StatorRange {
  StatorParams() : engine::StatorRange{0.0, 5.6 * std::numbers::pi / 180.0} {}
  engine::AdjustmentSystem adjustment;
  std::string IsValid() const;
};
StatorParams stator_params_from(const engine::AdjustmentSystem& a, double beta_min,
                                double beta_max);
// The adjustment system with its spring replaced by the law `kind` at theta (SI).
engine::AdjustmentSystem with_spring(const StatorParams& s, SpringKind kind, const double* theta);

// Moment on the stator (6.1) with p_SC = 0, positive when it increases beta, and its partial
// derivatives: engine::stator_moment (the one place the equation is written) with the spring
// of `kind` at theta (SI); dM_dtheta, when given, receives dM/dtheta.
using StatorMoment = engine::StatorMoment;
StatorMoment stator_moment(const StatorParams& s, SpringKind kind, const double* theta, double beta,
                           double omega, double p_D_Pa, double m1_Nm, double* dM_dtheta);

struct StepRecord {
  std::string source;
  std::vector<double> t;     // s, strictly increasing
  std::vector<double> p_D;   // control pressure, gauge [Pa]
  std::vector<double> beta;  // measured [rad]
  std::vector<double> m1;    // internal moment M_1 per sample [N m]; empty = m1_const
  double m1_const = 0.0;
};
// From a table with t_s, p_D_bar, beta_deg and optionally m1_nm (range-checked). Throws
// InputError naming file and line for non-increasing time or too few samples.
StepRecord step_record_from(const Dataset& d, double m1_const_Nm);

struct StatorSimOptions {
  int substeps = 4;                  // BDF2 steps per record sample interval
  bool start_at_equilibrium = true;  // else beta(0) = first sample, omega(0) = 0
};

struct StatorSimulation {
  std::vector<double> beta, omega;  // at the record's times
  // d beta_i / d theta_j, row-major samples x parameters (spring params, then C_S if fitted).
  std::vector<double> dbeta_dtheta;
  long steps = 0;
  long newton_iterations = 0;
};

// Throws SolverError when Newton fails even on a strongly reduced step.
StatorSimulation simulate_stator(const StatorParams& s, SpringKind kind, const double* theta,
                                 const StepRecord& rec, const StatorSimOptions& o,
                                 bool sensitivities, bool fit_damping);

struct StepFitOptions {
  StatorSimOptions sim;
  bool fit_damping = false;     // also identify C_S
  std::vector<double> initial;  // SI start for the progressive law; empty = from the records
  solvers::NlsOptions nls;
};

// Fits the progressive law and the constant rate to all records together and compares them.
// Residuals are beta in rad. Starting values come from the quasi-static plateaus of the
// records (the spring balances M_1 + tau_RC p_D there), fitted as points.
SpringComparison fit_spring_steps(const std::vector<StepRecord>& records, const StatorParams& s,
                                  const StepFitOptions& o = {});

// Parity / residual CSV: per record and sample t_s, p_D_bar, measured beta_deg and the
// simulated beta of both fitted models.
void write_steps_parity_csv(const std::vector<StepRecord>& records, const StatorParams& s,
                            const SpringComparison& c, const StepFitOptions& o,
                            const std::string& path);

// Rate points implied by the quiet ends of constant-p_D plateaus (used for starting values;
// public for inspection): beta [rad] and k [N/m].
void quasi_static_points(const std::vector<StepRecord>& records, const StatorParams& s,
                         std::vector<double>* beta, std::vector<double>* k);

}  // namespace vdvp::fits

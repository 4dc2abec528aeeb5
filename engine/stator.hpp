#pragma once
// The stator's equation of motion (6.1) with the end stops (6.2) and the spring law (6.7): the
// one place these equations are written. The full model's stator component, the spring and
// step fits (fits/stator_step) and `vdvp geometry` all call these functions. Moments on the
// stator are positive when they increase beta, as in (6.1); pressures are gauge.
#include "engine/adjustment.hpp"

namespace vdvp::engine {

// The stator's travel between its end stops [rad].
struct StatorRange {
  double beta_min = 0.0, beta_max = 0.0;
};

// Branches of the end-stop moment M_st (6.2) as printed.
enum class StopZone { kFree, kDamped, kAboveMax, kBelowMin };
StopZone stop_zone(const StatorRange& r, double beta);

// l_f - (b_L sin beta + l_0) of (6.1): the spring's compression [m].
double spring_compression(const AdjustmentSystem& a, double beta);
// k(beta) b_L (l_f - (b_L sin beta + l_0)) of (6.1) [N m] and its beta-derivative.
double spring_moment(const AdjustmentSystem& a, double beta);
double spring_moment_dbeta(const AdjustmentSystem& a, double beta);
// M_st of (6.2) in the given zone.
double stop_moment(const AdjustmentSystem& a, const StatorRange& r, StopZone z, double beta,
                   double beta_dot);

// What drives the stator besides its spring, damping and stops.
struct StatorLoad {
  double m_1 = 0;   // internal moment of the pumping group, M_DC + M_vo (3.82) [N m]
  double p_d = 0;   // control chamber pressure, gauge [Pa]
  double p_sc = 0;  // spring chamber pressure, gauge [Pa]
};

// The total moment of (6.1) with (6.2) and its partial derivatives.
struct StatorMoment {
  double M = 0;
  double dM_dbeta = 0, dM_dbeta_dot = 0, dM_dC_S = 0;
  double dM_dm1 = 1, dM_dp_d = 0, dM_dp_sc = 0;
};
// M = k b_L (l_f - (b_L sin beta + l_0)) - C_S beta' + M_1 + tau_RC p_D + tau_SC p_SC + M_st.
// dM_dspring, when given, receives dM/dtheta for the spring law's parameters
// (SpringModel::num_params()). The zone is fixed by the caller (a Newton solve stays on one
// branch) or taken from beta.
StatorMoment stator_moment(const AdjustmentSystem& a, const StatorRange& r, StopZone z, double beta,
                           double beta_dot, const StatorLoad& load, double* dM_dspring = nullptr);
StatorMoment stator_moment(const AdjustmentSystem& a, const StatorRange& r, double beta,
                           double beta_dot, const StatorLoad& load, double* dM_dspring = nullptr);

// (8.2) with beta' = 0 and p_SC = 0: the control pressure [Pa gauge] that holds the stator
// where its spring moment is m_spring, against the internal moment m_1. tau_RC must be != 0.
inline double holding_pressure(const AdjustmentSystem& a, double m_spring, double m_1) {
  return -(m_1 + m_spring) / a.tau_rc;
}

// sqrt(b_L^2 k(beta) / I_S) of Sec. 6.4 / Eq. 8.21 [Hz].
double natural_frequency_hz(const AdjustmentSystem& a, double beta);

}  // namespace vdvp::engine

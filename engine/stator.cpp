#include "engine/stator.hpp"

#include <cmath>
#include <numbers>

namespace vdvp::engine {

StopZone stop_zone(const StatorRange& r, double beta) {
  if (beta > r.beta_max) return StopZone::kAboveMax;
  if (beta > 0.97 * r.beta_max) return StopZone::kDamped;
  if (beta < r.beta_min) return StopZone::kBelowMin;
  return StopZone::kFree;
}

double spring_compression(const AdjustmentSystem& a, double beta) {
  return a.l_f - (a.b_L * std::sin(beta) + a.l_0);  // (6.1): spring length b_L sin beta + l_0
}

double spring_moment(const AdjustmentSystem& a, double beta) {
  return a.spring.rate(beta) * a.b_L * spring_compression(a, beta);
}

double spring_moment_dbeta(const AdjustmentSystem& a, double beta) {
  return a.spring.rate_dbeta(beta) * a.b_L * spring_compression(a, beta) -
         a.spring.rate(beta) * a.b_L * a.b_L * std::cos(beta);
}

double stop_moment(const AdjustmentSystem& a, const StatorRange& r, StopZone z, double beta,
                   double beta_dot) {
  switch (z) {  // (6.2)
    case StopZone::kAboveMax:
      return a.k_stop * (r.beta_max - beta) - 3 * a.C_S * beta_dot;
    case StopZone::kDamped:
      return -0.8 * a.C_S * beta_dot;
    case StopZone::kBelowMin:
      return a.k_stop * (r.beta_min - beta);
    case StopZone::kFree:
      break;
  }
  return 0.0;
}

StatorMoment stator_moment(const AdjustmentSystem& a, const StatorRange& r, StopZone z, double beta,
                           double beta_dot, const StatorLoad& load, double* dM_dspring) {
  StatorMoment m;
  const double comp = spring_compression(a, beta);
  // (6.1)
  m.M = a.spring.rate(beta) * a.b_L * comp - a.C_S * beta_dot + load.m_1 + a.tau_rc * load.p_d +
        a.tau_sc * load.p_sc + stop_moment(a, r, z, beta, beta_dot);
  m.dM_dbeta = spring_moment_dbeta(a, beta);
  m.dM_dbeta_dot = -a.C_S;
  m.dM_dC_S = -beta_dot;
  m.dM_dp_d = a.tau_rc;
  m.dM_dp_sc = a.tau_sc;
  switch (z) {
    case StopZone::kAboveMax:
      m.dM_dbeta -= a.k_stop;
      m.dM_dbeta_dot -= 3 * a.C_S;
      m.dM_dC_S -= 3 * beta_dot;
      break;
    case StopZone::kDamped:
      m.dM_dbeta_dot -= 0.8 * a.C_S;
      m.dM_dC_S -= 0.8 * beta_dot;
      break;
    case StopZone::kBelowMin:
      m.dM_dbeta -= a.k_stop;
      break;
    case StopZone::kFree:
      break;
  }
  if (dM_dspring != nullptr) {
    double dk[SpringModel::kMaxParams];
    a.spring.rate_dparams(beta, dk);
    for (int j = 0; j < a.spring.num_params(); ++j) dM_dspring[j] = dk[j] * a.b_L * comp;
  }
  return m;
}

StatorMoment stator_moment(const AdjustmentSystem& a, const StatorRange& r, double beta,
                           double beta_dot, const StatorLoad& load, double* dM_dspring) {
  return stator_moment(a, r, stop_zone(r, beta), beta, beta_dot, load, dM_dspring);
}

double natural_frequency_hz(const AdjustmentSystem& a, double beta) {
  return std::sqrt(a.b_L * a.b_L * a.spring.rate(beta) / a.I_S) / (2 * std::numbers::pi);
}

}  // namespace vdvp::engine

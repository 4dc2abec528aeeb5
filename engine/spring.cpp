#include "engine/spring.hpp"

#include <cmath>

namespace vdvp::engine {

double SpringModel::rate(double beta) const {
  if (kind == Kind::kLinear) return k_linear;
  return a - b * std::tanh(c * beta - d);  // (6.7)
}

double SpringModel::rate_dbeta(double beta) const {
  if (kind == Kind::kLinear) return 0.0;
  const double t = std::tanh(c * beta - d);
  return -b * c * (1 - t * t);
}

std::string SpringModel::IsValid() const {
  if (kind == Kind::kLinear) return k_linear > 0 ? "" : "spring.k_N_per_mm must be > 0";
  if (!(a > 0)) return "spring.a_N_per_mm must be > 0";
  if (!(b >= 0 && b < a)) return "spring.b_N_per_mm must be in [0, a) so the rate stays positive";
  if (!std::isfinite(c) || !std::isfinite(d)) return "spring.c_per_rad and spring.d must be finite";
  return "";
}

SpringModel SpringModel::from_params(Kind k, const double* theta) {
  SpringModel s;
  s.kind = k;
  if (k == Kind::kLinear) {
    s.k_linear = theta[0];
  } else {
    s.a = theta[0];
    s.b = theta[1];
    s.c = theta[2];
    s.d = theta[3];
  }
  return s;
}

void SpringModel::params(double* theta) const {
  if (kind == Kind::kLinear) {
    theta[0] = k_linear;
    return;
  }
  theta[0] = a;
  theta[1] = b;
  theta[2] = c;
  theta[3] = d;
}

void SpringModel::rate_dparams(double beta, double* out) const {
  if (kind == Kind::kLinear) {
    out[0] = 1.0;
    return;
  }
  const double t = std::tanh(c * beta - d), s = 1.0 - t * t;
  out[0] = 1.0;
  out[1] = -t;
  out[2] = -b * s * beta;
  out[3] = b * s;
}

}  // namespace vdvp::engine

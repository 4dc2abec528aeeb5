#pragma once
// The bias spring's rate (Sec. 6.3): the progressive law (6.7) or a constant rate. The one place
// the law is written: the engine's stator, the spring and step fits and `vdvp geometry` call it.
#include <string>

namespace vdvp::engine {

struct SpringModel {
  enum class Kind { kProgressive, kLinear };
  Kind kind = Kind::kProgressive;
  // Progressive rate (6.7): k = a - b tanh(c beta - d), beta in rad, k in N/m.
  double a = 34.5e3, b = 3.5e3, c = 60.0, d = 4.08;
  double k_linear = 28.59e3;  // Sec. 6.3 data-sheet rate, for the linear option

  double rate(double beta) const;
  double rate_dbeta(double beta) const;
  std::string IsValid() const;

  // The law's parameters as a vector theta, SI: linear [k N/m]; progressive [a N/m, b N/m,
  // c 1/rad, d -]. The fits identify theta; the engine reads the fields.
  static constexpr int kMaxParams = 4;
  static int num_params(Kind k) { return k == Kind::kLinear ? 1 : 4; }
  int num_params() const { return num_params(kind); }
  static SpringModel from_params(Kind k, const double* theta);
  void params(double* theta) const;
  // d k / d theta at beta, into out[num_params()].
  void rate_dparams(double beta, double* out) const;
};

}  // namespace vdvp::engine

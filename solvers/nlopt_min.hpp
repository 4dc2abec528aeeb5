#pragma once
// Bounded minimisation min f(x), lower <= x <= upper, through NLopt's C API (the C++ wrapper
// throws on results that are usually fine, such as roundoff-limited). Small on purpose: valve
// sizing needs one objective, bounds, an algorithm name and honest status reporting.
#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace vdvp::solvers {

struct MinProblem {
  int num_params = 0;
  // f(x); when grad is non-null (gradient-based algorithms) also fill grad[num_params].
  std::function<double(const double* x, double* grad)> objective;
  std::vector<double> x0;
  std::vector<double> lower;  // empty = unbounded; +-inf allowed per entry
  std::vector<double> upper;
  // Inequality constraints g_i(x) <= 0 (derivative-free: no gradient), for the algorithms that
  // take them (LN_COBYLA, GN_ISRES, GN_ORIG_DIRECT, AUGLAG, ...); others refuse them.
  std::vector<std::function<double(const double* x)>> inequality;
  double constraint_tol = 1e-8;
  // "" when valid, else what is wrong.
  std::string IsValid() const;
};

struct MinOptions {
  // NLopt's algorithm name without the prefix: LD_LBFGS, LD_SLSQP, LD_MMA, LN_BOBYQA, LN_SBPLX,
  // LN_COBYLA, LN_NELDERMEAD, GN_DIRECT_L, ... (global GN_* need finite bounds).
  std::string algorithm = "LD_LBFGS";
  double xtol_rel = 1e-10;
  double ftol_rel = 1e-14;
  double ftol_abs = 0.0;
  int max_evaluations = 20000;
  double max_time_s = 0.0;           // 0 = no limit
  std::vector<double> initial_step;  // derivative-free initial step per parameter; empty = NLopt's
  // The subsidiary algorithm of AUGLAG / AUGLAG_EQ / G_MLSL* (e.g. "LN_BOBYQA"); "" = none.
  std::string local_algorithm;
  double stopval = -HUGE_VAL;  // stop once f <= stopval (with constraints met)
};

enum class MinStatus { converged, roundoff_limited, max_evaluations, max_time, failed };
const char* to_string(MinStatus s);

struct MinResult {
  MinStatus status = MinStatus::failed;
  std::string message;  // NLopt's result code
  std::vector<double> x;
  double f = 0.0;
  int evaluations = 0;
  // NLopt documents a roundoff-limited result as usually useful: accept it.
  bool ok() const {
    return status == MinStatus::converged || status == MinStatus::roundoff_limited;
  }
};

// Throws std::invalid_argument for a malformed problem or an unknown algorithm name and
// rethrows any exception the objective threw. Non-convergence is a status.
MinResult minimize_bounded(const MinProblem& problem, const MinOptions& options = {});

}  // namespace vdvp::solvers

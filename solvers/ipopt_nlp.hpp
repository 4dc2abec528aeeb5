#pragma once
// A general constrained NLP  min f(x)  s.t.  g_lo <= g(x) <= g_hi,  x_lo <= x <= x_hi, solved by
// Ipopt (interior point, TNLP interface) with a sparse constraint Jacobian given as (row, col)
// triplets and either the exact Hessian of the Lagrangian (lower triangle, triplets) or Ipopt's
// limited-memory quasi-Newton. No scaling is applied here: give variables and constraints of
// order one (the caller knows the units). ipopt_nls.hpp is the least-squares special case.
#include <functional>
#include <string>
#include <vector>

namespace vdvp::solvers {

struct NlpProblem {
  int n = 0, m = 0;                    // variables, constraints
  std::vector<double> x0, x_lo, x_hi;  // +-inf allowed in the bounds
  std::vector<double> g_lo, g_hi;      // equality: g_lo == g_hi
  // Callbacks return false when x cannot be evaluated (Ipopt then cuts the step).
  std::function<bool(const double* x, double* f)> objective;
  std::function<bool(const double* x, double* grad)> gradient;  // grad[n]
  std::function<bool(const double* x, double* g)> constraints;  // g[m]
  // Jacobian sparsity: dg_rows[k], dg_cols[k] of entry k; values in that order.
  std::vector<int> jac_rows, jac_cols;
  std::function<bool(const double* x, double* values)> jacobian;
  // Optional exact Hessian of sigma f + sum lambda_i g_i, lower triangle (row >= col) triplets.
  // Without it Ipopt's limited-memory BFGS is used.
  std::vector<int> hess_rows, hess_cols;
  std::function<bool(const double* x, double sigma, const double* lambda, double* values)> hessian;

  // "" when valid, else what is wrong (sizes, bounds, x0 outside its bounds, sparsity indices).
  std::string IsValid() const;
};

struct NlpOptions {
  double tol = 1e-8;  // Ipopt's scaled NLP error tolerance
  double constr_viol_tol = 1e-8;
  int max_iter = 500;
  int print_level = 0;
  bool force_limited_memory = false;  // ignore an exact Hessian (for comparisons)
};

enum class NlpStatus { converged, acceptable, infeasible, max_iterations, failed };
const char* to_string(NlpStatus s);

struct NlpResult {
  NlpStatus status = NlpStatus::failed;
  std::string message;  // Ipopt's return code in words
  int iterations = 0;
  double f = 0;
  std::vector<double> x, g, lambda;  // solution, constraints there, their multipliers
  bool ok() const { return status == NlpStatus::converged || status == NlpStatus::acceptable; }
};

// std::invalid_argument for a malformed problem; rethrows what a callback threw. Non-convergence
// and local infeasibility are statuses.
NlpResult solve_nlp(const NlpProblem& p, const NlpOptions& o = {});

}  // namespace vdvp::solvers

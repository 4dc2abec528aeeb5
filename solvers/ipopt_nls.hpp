#pragma once
// Bounded nonlinear least squares min 0.5 ||r(x)||^2, lower <= x <= upper, solved by Ipopt
// (interior point, TNLP interface). The caller gives residuals and, ideally, an analytic
// Jacobian; the Hessian is Gauss-Newton J^T J (plus sum r_i d2r_i when the caller provides it,
// "exact"), or Ipopt's limited-memory quasi-Newton. After the solve the result carries the
// classical covariance estimate sigma^2 (J^T J)^-1 with sigma^2 = RSS / (m - n).
#include <Eigen/Dense>
#include <functional>
#include <string>
#include <vector>

namespace vdvp::solvers {

struct NlsProblem {
  int num_params = 0;
  int num_residuals = 0;
  // r(x) into r[num_residuals]. Return false when x cannot be evaluated (Ipopt then backtracks).
  std::function<bool(const double* x, double* r)> residuals;
  // J(i, j) = dr_i/dx_j, row-major num_residuals x num_params. Empty: forward differences.
  std::function<bool(const double* x, double* jac)> jacobian;
  // Optional: sum_i w_i d2r_i/dx2 into h (num_params^2, row-major, symmetric). Used only with
  // HessianMode::exact; without it exact falls back to Gauss-Newton.
  std::function<bool(const double* x, const double* w, double* h)> residual_hessian;
  std::vector<double> x0;
  std::vector<double> lower;  // empty = unbounded; +-inf allowed per entry
  std::vector<double> upper;
  // Typical magnitude per parameter: Ipopt works on x / typical, so parameters of very
  // different size (N/m next to a dimensionless offset) are equally well resolved.
  // Empty: max(|x0|, 1e-3 * max |x0|, tiny).
  std::vector<double> typical;
  std::vector<std::string> names;  // for messages; may be empty

  // "" when valid, else what is wrong (sizes, x0 outside bounds, missing callback).
  std::string IsValid() const;
};

enum class HessianMode { gauss_newton, exact, limited_memory };

struct NlsOptions {
  HessianMode hessian = HessianMode::gauss_newton;
  double tol = 1e-10;  // Ipopt's scaled NLP error tolerance
  int max_iter = 300;
  int print_level = 0;               // Ipopt's 0..12
  double fd_relative_step = 1.5e-8;  // forward-difference step relative to max(|x|, typical)
};

enum class NlsStatus { converged, acceptable, max_iterations, failed };
const char* to_string(NlsStatus s);

struct NlsResult {
  NlsStatus status = NlsStatus::failed;
  std::string message;  // Ipopt's return code in words
  int iterations = 0;
  Eigen::VectorXd x;
  Eigen::VectorXd residuals;
  Eigen::MatrixXd jacobian;  // at x
  double rss = 0.0;
  int dof = 0;                 // m - n
  double sigma2 = 0.0;         // RSS / dof (0 when dof <= 0)
  Eigen::MatrixXd covariance;  // sigma2 (J^T J)^-1, valid only when covariance_valid
  Eigen::VectorXd std_errors;  // sqrt(diag(covariance)); NaN where undefined
  bool covariance_valid = false;
  std::vector<bool> at_bound;  // parameter ended on (within 1e-6 typical of) a bound
  bool ok() const { return status == NlsStatus::converged || status == NlsStatus::acceptable; }
};

// Throws std::invalid_argument when the problem is malformed (IsValid() non-empty) and rethrows
// any exception a callback threw. Non-convergence is a status, not an exception.
NlsResult solve_nls(const NlsProblem& problem, const NlsOptions& options = {});

// Covariance and standard errors from a Jacobian and residuals (used by solve_nls; public so a
// caller with its own solver computes them the same way). Returns false when J^T J is singular
// or m <= n.
bool nls_covariance(const Eigen::MatrixXd& jacobian, const Eigen::VectorXd& residuals,
                    Eigen::MatrixXd* covariance, Eigen::VectorXd* std_errors, double* sigma2);

}  // namespace vdvp::solvers

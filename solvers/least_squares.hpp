#pragma once
// Rank-revealing linear least squares min ||A x - b||_2 (Eigen column-pivoted Householder QR).
// Besides the solution it reports what a regression needs to judge itself: the numerical rank,
// which columns were judged dependent, a 2-norm condition estimate and the hat-matrix diagonal
// (leverages h_ii, for PRESS / leave-one-out residuals e_i / (1 - h_ii)).
#include <Eigen/Dense>
#include <vector>

namespace vdvp::solvers {

struct LinearLsqOptions {
  // Relative threshold on |R_kk| / |R_00| below which a pivot counts as zero. 0 = Eigen's
  // default (machine epsilon times the larger dimension), which is right for exact data.
  double rank_tolerance = 0.0;
  bool compute_leverage = true;
};

struct LinearLsqResult {
  Eigen::VectorXd x;          // minimum-norm solution when rank deficient
  Eigen::VectorXd residuals;  // b - A x
  double rss = 0.0;           // residual sum of squares
  int rows = 0;
  int cols = 0;
  int rank = 0;
  // Columns (of A) left out of the leading independent set by the pivoting, in pivot order.
  // Empty when full column rank.
  std::vector<int> dependent_columns;
  // sigma_max / sigma_min of the independent part of A (inf when rank is 0).
  double condition = 0.0;
  // h_ii, the diagonal of A (A^T A)^+ A^T, one per row; empty unless requested.
  Eigen::VectorXd leverage;

  bool full_rank() const { return rank == cols; }
};

// Throws std::invalid_argument when A and b disagree in size. Never throws on rank deficiency:
// that is a result the caller reports in its own terms (which variables are collinear).
LinearLsqResult solve_linear_lsq(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                 const LinearLsqOptions& options = {});

}  // namespace vdvp::solvers

#include "solvers/least_squares.hpp"

#include <limits>
#include <stdexcept>
#include <string>

namespace vdvp::solvers {

LinearLsqResult solve_linear_lsq(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                 const LinearLsqOptions& options) {
  if (A.rows() != b.size())
    throw std::invalid_argument("solve_linear_lsq: A has " + std::to_string(A.rows()) +
                                " rows but b has " + std::to_string(b.size()));
  LinearLsqResult out;
  out.rows = static_cast<int>(A.rows());
  out.cols = static_cast<int>(A.cols());
  out.x = Eigen::VectorXd::Zero(A.cols());
  out.residuals = b;
  out.rss = b.squaredNorm();
  out.condition = std::numeric_limits<double>::infinity();
  if (A.rows() == 0 || A.cols() == 0) {
    for (int j = 0; j < out.cols; ++j) out.dependent_columns.push_back(j);
    if (options.compute_leverage) out.leverage = Eigen::VectorXd::Zero(A.rows());
    return out;
  }

  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (options.rank_tolerance > 0.0) qr.setThreshold(options.rank_tolerance);
  out.rank = static_cast<int>(qr.rank());
  const auto& perm = qr.colsPermutation().indices();
  for (int k = out.rank; k < out.cols; ++k) out.dependent_columns.push_back(perm(k));

  if (out.rank > 0) {
    // The pivot ratio |R_00/R_rr| only bounds the condition number loosely; R11 is small
    // (coefficients, not data points), so take its singular values.
    const Eigen::MatrixXd r11 =
        qr.matrixR().topLeftCorner(out.rank, out.rank).template triangularView<Eigen::Upper>();
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(r11);
    const auto& s = svd.singularValues();
    out.condition =
        s(s.size() - 1) > 0.0 ? s(0) / s(s.size() - 1) : std::numeric_limits<double>::infinity();
  }

  if (out.full_rank()) {
    out.x = qr.solve(b);
  } else {
    // Minimum-norm solution: the dependent directions get zero weight instead of arbitrary ones.
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(A);
    if (options.rank_tolerance > 0.0) cod.setThreshold(options.rank_tolerance);
    out.x = cod.solve(b);
  }
  out.residuals = b - A * out.x;
  out.rss = out.residuals.squaredNorm();

  if (options.compute_leverage) {
    // H = Q1 Q1^T with Q1 the first `rank` columns of Q, so h_ii = ||Q1(i, :)||^2.
    const Eigen::MatrixXd q1 = qr.householderQ() * Eigen::MatrixXd::Identity(A.rows(), out.rank);
    out.leverage = q1.rowwise().squaredNorm();
  }
  return out;
}

}  // namespace vdvp::solvers

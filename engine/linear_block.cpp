#include "engine/linear_block.hpp"

#include <cmath>

namespace vdvp::engine {

LinearBlock::LinearBlock(std::string name, const solvers::TransferFunction& tf, std::string in_unit,
                         std::string out_unit, double atol, double initial_u)
    : Component(std::move(name)), ss_(tf.realise()), u0_(initial_u) {
  const double dc = tf.dc_gain();
  const double scale = std::isfinite(dc) && dc != 0.0 ? std::abs(dc) : 1.0;
  for (int k = 0; k < ss_.order(); ++k)
    add_state({.name = "x" + std::to_string(k), .unit = in_unit, .atol = atol / scale});
  add_input({.name = "u", .unit = std::move(in_unit), .feedthrough = ss_.D != 0.0});
  add_output({.name = "y", .unit = std::move(out_unit)});
}

Eigen::VectorXd LinearBlock::steady_state(double u) const {
  const int n = ss_.order();
  if (n == 0) return {};
  Eigen::FullPivLU<Eigen::MatrixXd> lu(ss_.A);
  if (!lu.isInvertible()) return Eigen::VectorXd::Zero(n);
  return lu.solve(-ss_.B * u);
}

void LinearBlock::initial_state(double* x) const {
  const Eigen::VectorXd x0 = steady_state(u0_);
  for (int k = 0; k < ss_.order(); ++k) x[k] = x0(k);
}

bool LinearBlock::evaluate_outputs(const Context& c, Scratch*, double* y) const {
  const int n = ss_.order();
  double v = ss_.D != 0.0 ? ss_.D * c.u[0] : 0.0;
  for (int k = 0; k < n; ++k) v += ss_.C(k) * c.x[k];
  y[0] = v;
  return std::isfinite(v);
}

bool LinearBlock::derivatives(const Context& c, Scratch*, double* xdot) const {
  const int n = ss_.order();
  for (int i = 0; i < n; ++i) {
    double v = ss_.B(i) * c.u[0];
    for (int k = 0; k < n; ++k) v += ss_.A(i, k) * c.x[k];
    xdot[i] = v;
  }
  return true;
}

bool LinearBlock::jacobian(const Context&, Scratch*, JacobianBlocks& J) const {
  const int n = ss_.order();
  if (n > 0) {
    J.fx = ss_.A;
    J.fu.col(0) = ss_.B;
    J.gx.row(0) = ss_.C;
  }
  J.gu(0, 0) = ss_.D;
  J.u_known[0] = 1;
  return true;
}

}  // namespace vdvp::engine

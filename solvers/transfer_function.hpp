#pragma once
// Rational transfer functions H(s) = num(s) / den(s) with real coefficients, the algebra block
// diagrams need (series, parallel, feedback) and a state-space realisation so a transfer function
// can run inside a composed simulation (engine/linear_block.hpp). Frequency-domain analysis
// (margins, bandwidth, roots) is in solvers/lti.hpp.
#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

namespace vdvp::solvers {

// Coefficients in descending powers of s: {a_n, ..., a_1, a_0}.
using Polynomial = std::vector<double>;

Polynomial poly_multiply(const Polynomial& a, const Polynomial& b);
Polynomial poly_add(const Polynomial& a, const Polynomial& b);
std::complex<double> poly_evaluate(const Polynomial& p, std::complex<double> s);

// x' = A x + B u, y = C x + D u (single input, single output).
struct StateSpace {
  Eigen::MatrixXd A;
  Eigen::VectorXd B;
  Eigen::RowVectorXd C;
  double D = 0.0;
  int order() const { return static_cast<int>(A.rows()); }
};

class TransferFunction {
 public:
  TransferFunction() : num_{0.0}, den_{1.0} {}
  // Leading zeros are dropped; InputError (where) for an empty or zero denominator, non-finite
  // coefficients, or a numerator of higher degree than the denominator (improper).
  TransferFunction(Polynomial num, Polynomial den, const std::string& where = "transfer function");
  static TransferFunction gain(double k);
  // K wn^2 / (s^2 + 2 zeta wn s + wn^2) with wn = 2 pi f_hz (7.1).
  static TransferFunction second_order(double f_hz, double zeta, double k = 1.0);
  // K wc / (s + wc) with wc = 2 pi f_hz.
  static TransferFunction first_order(double f_hz, double k = 1.0);
  // kp + ki / s.
  static TransferFunction pi(double kp, double ki);

  const Polynomial& num() const { return num_; }
  const Polynomial& den() const { return den_; }
  int order() const { return static_cast<int>(den_.size()) - 1; }
  // Monic form: the denominator's leading coefficient is 1.
  TransferFunction normalised() const;
  std::complex<double> operator()(std::complex<double> s) const;
  // H(0); infinite for a pole at the origin.
  double dc_gain() const;

  TransferFunction operator*(const TransferFunction& o) const;  // series
  TransferFunction operator+(const TransferFunction& o) const;  // parallel
  TransferFunction operator-(const TransferFunction& o) const;
  TransferFunction operator*(double k) const;
  // Negative feedback of this forward path through `h`: G / (1 + G H).
  TransferFunction feedback(const TransferFunction& h = gain(1.0)) const;

  // Controllable canonical realisation with the states scaled to the output's size; order()
  // states.
  StateSpace realise() const;

 private:
  Polynomial num_, den_;
};

}  // namespace vdvp::solvers

#include "solvers/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.hpp"

namespace vdvp::solvers {

namespace {

Polynomial trimmed(Polynomial p) {
  std::size_t k = 0;
  while (k + 1 < p.size() && p[k] == 0.0) ++k;
  p.erase(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(k));
  return p;
}

}  // namespace

Polynomial poly_multiply(const Polynomial& a, const Polynomial& b) {
  if (a.empty() || b.empty()) return {};
  Polynomial r(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) r[i + j] += a[i] * b[j];
  return r;
}

Polynomial poly_add(const Polynomial& a, const Polynomial& b) {
  const std::size_t n = std::max(a.size(), b.size());
  Polynomial r(n, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) r[n - a.size() + i] += a[i];
  for (std::size_t i = 0; i < b.size(); ++i) r[n - b.size() + i] += b[i];
  return r;
}

std::complex<double> poly_evaluate(const Polynomial& p, std::complex<double> s) {
  std::complex<double> v = 0.0;
  for (double c : p) v = v * s + c;  // Horner
  return v;
}

TransferFunction::TransferFunction(Polynomial num, Polynomial den, const std::string& where)
    : num_(trimmed(std::move(num))), den_(trimmed(std::move(den))) {
  for (const Polynomial* p : {&num_, &den_})
    for (double c : *p)
      if (!std::isfinite(c)) throw InputError(where, "a coefficient is not finite");
  if (num_.empty()) num_ = {0.0};
  if (den_.empty() || (den_.size() == 1 && den_[0] == 0.0))
    throw InputError(where, "the denominator is zero");
  if (!(num_.size() == 1 && num_[0] == 0.0) && num_.size() > den_.size())
    throw InputError(where, "the numerator's degree exceeds the denominator's (improper)");
}

TransferFunction TransferFunction::gain(double k) { return TransferFunction({k}, {1.0}); }

TransferFunction TransferFunction::second_order(double f_hz, double zeta, double k) {
  const double wn = 2 * std::numbers::pi * f_hz;
  return TransferFunction({k * wn * wn}, {1.0, 2 * zeta * wn, wn * wn}, "second-order block");
}

TransferFunction TransferFunction::first_order(double f_hz, double k) {
  const double wc = 2 * std::numbers::pi * f_hz;
  return TransferFunction({k * wc}, {1.0, wc}, "first-order block");
}

TransferFunction TransferFunction::pi(double kp, double ki) {
  return TransferFunction({kp, ki}, {1.0, 0.0}, "PI block");
}

TransferFunction TransferFunction::normalised() const {
  const double a = den_.front();
  Polynomial n = num_, d = den_;
  for (double& c : n) c /= a;
  for (double& c : d) c /= a;
  return TransferFunction(std::move(n), std::move(d));
}

std::complex<double> TransferFunction::operator()(std::complex<double> s) const {
  return poly_evaluate(num_, s) / poly_evaluate(den_, s);
}

double TransferFunction::dc_gain() const {
  const double d = den_.back(), n = num_.back();
  if (d == 0.0) return n == 0.0 ? std::nan("") : std::copysign(INFINITY, n);
  return n / d;
}

TransferFunction TransferFunction::operator*(const TransferFunction& o) const {
  return TransferFunction(poly_multiply(num_, o.num_), poly_multiply(den_, o.den_));
}

TransferFunction TransferFunction::operator+(const TransferFunction& o) const {
  return TransferFunction(poly_add(poly_multiply(num_, o.den_), poly_multiply(o.num_, den_)),
                          poly_multiply(den_, o.den_));
}

TransferFunction TransferFunction::operator-(const TransferFunction& o) const {
  return *this + o * -1.0;
}

TransferFunction TransferFunction::operator*(double k) const {
  Polynomial n = num_;
  for (double& c : n) c *= k;
  return TransferFunction(std::move(n), den_);
}

TransferFunction TransferFunction::feedback(const TransferFunction& h) const {
  // G/(1+GH) = Ng Dh / (Dg Dh + Ng Nh)
  return TransferFunction(poly_multiply(num_, h.den_),
                          poly_add(poly_multiply(den_, h.den_), poly_multiply(num_, h.num_)),
                          "feedback loop");
}

StateSpace TransferFunction::realise() const {
  const TransferFunction m = normalised();
  const int n = m.order();
  // Pad the numerator to n + 1 coefficients, then split off the direct term D = b_n.
  Polynomial b(static_cast<std::size_t>(n + 1) - m.num_.size(), 0.0);
  b.insert(b.end(), m.num_.begin(), m.num_.end());
  StateSpace ss;
  ss.D = b[0];
  ss.A = Eigen::MatrixXd::Zero(n, n);
  ss.B = Eigen::VectorXd::Zero(n);
  ss.C = Eigen::RowVectorXd::Zero(n);
  if (n == 0) return ss;
  // States x_i = s^i X with X = U / den: x_i' = x_{i+1}, x_{n-1}' = u - sum a_{n-k} x_k.
  for (int i = 0; i + 1 < n; ++i) ss.A(i, i + 1) = 1.0;
  for (int k = 0; k < n; ++k) {
    const double a_k = m.den_[static_cast<std::size_t>(n - k)];  // coefficient of s^k
    ss.A(n - 1, k) = -a_k;
    ss.C(k) = b[static_cast<std::size_t>(n - k)] - a_k * ss.D;
  }
  ss.B(n - 1) = 1.0;
  // Scale x_k by w0^k (w0 ~ the poles' magnitude) so the states are of comparable size: the
  // plain form's s^k X spans many decades for a block at hundreds of Hz, which upsets the
  // integrator's absolute tolerances.
  double w0 = 0.0;
  for (int k = 0; k < n; ++k) {
    const double a_k = std::abs(m.den_[static_cast<std::size_t>(n - k)]);
    if (a_k > 0) w0 = std::max(w0, std::pow(a_k, 1.0 / (n - k)));
  }
  if (w0 > 0) {
    Eigen::VectorXd t(n);
    for (int k = 0; k < n; ++k) t(k) = std::pow(w0, k);
    ss.A = t.cwiseInverse().asDiagonal() * ss.A * t.asDiagonal();
    ss.B = t.cwiseInverse().asDiagonal() * ss.B;
    ss.C = ss.C * t.asDiagonal();
  }
  // And all of them by the output map's size, so a state is of the output's size.
  const double c = ss.C.cwiseAbs().maxCoeff();
  if (c > 0) {
    ss.B *= c;
    ss.C /= c;
  }
  return ss;
}

}  // namespace vdvp::solvers

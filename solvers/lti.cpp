#include "solvers/lti.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "common/error.hpp"

namespace vdvp::solvers {
namespace {

using cplx = std::complex<double>;
constexpr double kPi = std::numbers::pi;

std::vector<double> trim_leading(const std::vector<double>& c) {
  size_t i = 0;
  while (i < c.size() && c[i] == 0.0) ++i;
  return {c.begin() + static_cast<std::ptrdiff_t>(i), c.end()};
}

cplx horner(const std::vector<double>& c, cplx s) {
  cplx v = 0.0;
  for (double a : c) v = v * s + a;
  return v;
}

// p(s) and p'(s) together.
std::pair<cplx, cplx> horner_d(const std::vector<double>& c, cplx s) {
  cplx v = 0.0, d = 0.0;
  for (double a : c) {
    d = d * s + v;
    v = v * s + a;
  }
  return {v, d};
}

// Brent's method on [a, b] with f(a) f(b) <= 0.
double brent(const std::function<double(double)>& f, double a, double b, double fa, double fb) {
  if (fa == 0.0) return a;
  if (fb == 0.0) return b;
  double c = a, fc = fa, d = b - a, e = d;
  for (int it = 0; it < 200; ++it) {
    if ((fb > 0) == (fc > 0)) {
      c = a;
      fc = fa;
      d = e = b - a;
    }
    if (std::abs(fc) < std::abs(fb)) {
      a = b;
      b = c;
      c = a;
      fa = fb;
      fb = fc;
      fc = fa;
    }
    const double tol = 2.0 * std::numeric_limits<double>::epsilon() * std::abs(b) + 1e-300;
    const double m = 0.5 * (c - b);
    if (std::abs(m) <= tol || fb == 0.0) return b;
    if (std::abs(e) >= tol && std::abs(fa) > std::abs(fb)) {
      double p, q, r;
      const double s = fb / fa;
      if (a == c) {
        p = 2.0 * m * s;
        q = 1.0 - s;
      } else {
        q = fa / fc;
        r = fb / fc;
        p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0));
        q = (q - 1.0) * (r - 1.0) * (s - 1.0);
      }
      if (p > 0)
        q = -q;
      else
        p = -p;
      if (2.0 * p < std::min(3.0 * m * q - std::abs(tol * q), std::abs(e * q))) {
        e = d;
        d = p / q;
      } else {
        d = m;
        e = m;
      }
    } else {
      d = m;
      e = m;
    }
    a = b;
    fa = fb;
    b += std::abs(d) > tol ? d : (m > 0 ? tol : -tol);
    fb = f(b);
  }
  return b;
}

// Every crossing of f through `level` between consecutive grid points (and exact hits on
// them), refined by Brent.
std::vector<double> crossings(const std::vector<double>& grid, const std::vector<double>& values,
                              const std::function<double(double)>& f, double level) {
  std::vector<double> out;
  const auto g = [&](double w) { return f(w) - level; };
  if (!grid.empty() && values[0] == level) out.push_back(grid[0]);
  for (size_t i = 0; i + 1 < grid.size(); ++i) {
    const double a = values[i] - level, b = values[i + 1] - level;
    if (b == 0.0)
      out.push_back(grid[i + 1]);
    else if ((a < 0) != (b < 0) && a != 0.0)
      out.push_back(brent(g, grid[i], grid[i + 1], a, b));
  }
  return out;
}

// Factor arg(jw - r) on a branch continuous in w >= 0 (roots on the axis excepted).
double factor_phase(double w, cplx r) {
  if (r.real() <= 0.0) return std::atan2(w - r.imag(), -r.real());
  return kPi - std::atan2(w - r.imag(), r.real());
}

// Parlett-Reinsch balancing by powers of two: D^-1 A D with row and column norms alike.
Eigen::VectorXd balance(Eigen::MatrixXd& a) {
  const Eigen::Index n = a.rows();
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n);
  bool converged = false;
  for (int sweep = 0; sweep < 100 && !converged; ++sweep) {
    converged = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = 0.0, r = 0.0;
      for (Eigen::Index j = 0; j < n; ++j)
        if (j != i) {
          c += std::abs(a(j, i));
          r += std::abs(a(i, j));
        }
      if (c == 0.0 || r == 0.0) continue;
      double f = 1.0;
      const double s = c + r;
      while (c < r / 2.0) {
        c *= 2.0;
        r /= 2.0;
        f *= 2.0;
      }
      while (c >= r * 2.0) {
        c /= 2.0;
        r *= 2.0;
        f /= 2.0;
      }
      if ((c + r) < 0.95 * s) {
        converged = false;
        d(i) *= f;
        a.row(i) /= f;
        a.col(i) *= f;
      }
    }
  }
  return d;
}

double wrap180(double deg) {
  double x = std::fmod(deg + 180.0, 360.0);
  if (x <= 0.0) x += 360.0;
  return x - 180.0;
}

}  // namespace

std::vector<cplx> polynomial_roots(const std::vector<double>& coeffs_desc) {
  std::vector<double> c = trim_leading(coeffs_desc);
  if (c.empty()) throw InputError("polynomial_roots", "the zero polynomial has no defined roots");
  std::vector<cplx> roots;
  while (c.size() > 1 && c.back() == 0.0) {  // exact roots at the origin
    roots.emplace_back(0.0, 0.0);
    c.pop_back();
  }
  const int n = static_cast<int>(c.size()) - 1;
  if (n > 0) {
    // s = sigma x makes the monic polynomial's constant +-1: roots of order one in x.
    const double sigma = std::pow(std::abs(c[n] / c[0]), 1.0 / n);
    Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(n, n);
    double scale = 1.0;
    for (int k = 1; k <= n; ++k) {
      scale *= sigma;
      comp(0, k - 1) = -c[k] / (c[0] * scale);
    }
    for (int i = 1; i < n; ++i) comp(i, i - 1) = 1.0;
    balance(comp);
    const Eigen::EigenSolver<Eigen::MatrixXd> es(comp, false);
    if (es.info() != Eigen::Success)
      throw SolverError("polynomial_roots: companion-matrix eigenvalues did not converge");
    for (int i = 0; i < n; ++i) {
      cplx z = es.eigenvalues()(i) * sigma;
      // Newton polish on the original coefficients, kept only while the residual falls.
      double res = std::abs(horner(c, z));
      for (int it = 0; it < 5 && res > 0.0; ++it) {
        const auto [v, dv] = horner_d(c, z);
        if (dv == 0.0) break;
        const cplx zn = z - v / dv;
        const double rn = std::abs(horner(c, zn));
        if (!(rn < res)) break;
        z = zn;
        res = rn;
      }
      if (es.eigenvalues()(i).imag() == 0.0) z = z.real();
      roots.push_back(z);
    }
  }
  std::sort(roots.begin(), roots.end(), [](cplx a, cplx b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return roots;
}

std::vector<cplx> poles(const TransferFunction& g) { return polynomial_roots(g.den()); }
std::vector<cplx> zeros(const TransferFunction& g) {
  if (trim_leading(g.num()).empty()) return {};
  return polynomial_roots(g.num());
}

TransferFunction pade_delay(double delay_s, int order) {
  if (!(delay_s >= 0.0) || order < 0)
    throw InputError("pade_delay", "needs a delay >= 0 and an order >= 0");
  // Ascending coefficients c_k (sT)^k, c_k = (2n-k)! n! / ((2n)! k! (n-k)!); the numerator
  // takes (-sT)^k.
  std::vector<double> num(order + 1), den(order + 1);
  double ck = 1.0, tk = 1.0;
  for (int k = 0; k <= order; ++k) {
    den[order - k] = ck * tk;
    num[order - k] = (k % 2 ? -1.0 : 1.0) * ck * tk;
    ck *= static_cast<double>(order - k) / ((2.0 * order - k) * (k + 1.0));
    tk *= delay_s;
  }
  return TransferFunction(num, den);
}

// ---------------------------------------------------------------------------------------------

FrequencyResponse::FrequencyResponse(const TransferFunction& g, double delay_s)
    : num_(trim_leading(g.num())), den_(trim_leading(g.den())), delay_(delay_s) {
  if (den_.empty()) throw InputError("FrequencyResponse", "the denominator is zero");
  if (!(delay_s >= 0.0) || !std::isfinite(delay_s))
    throw InputError("FrequencyResponse", "the delay must be finite and >= 0");
  poles_ = polynomial_roots(den_);
  if (!num_.empty()) zeros_ = polynomial_roots(num_);
  // Fix the branch: the continuous phase's low-frequency limit in [-pi, pi).
  branch_offset_ = (num_.empty() || num_[0] / den_[0] > 0) ? 0.0 : kPi;
  double low = branch_offset_;
  // A root at the origin contributes its w -> 0+ limit, pi/2.
  const auto low_limit = [](cplx r) { return r == 0.0 ? kPi / 2 : factor_phase(0.0, r); };
  for (const cplx& z : zeros_) low += low_limit(z);
  for (const cplx& p : poles_) low -= low_limit(p);
  branch_offset_ -= 2.0 * kPi * std::floor((low + kPi) / (2.0 * kPi));
}

cplx FrequencyResponse::at(double omega) const {
  const cplx s(0.0, omega);
  return horner(num_, s) / horner(den_, s) * std::exp(cplx(0.0, -omega * delay_));
}

double FrequencyResponse::magnitude(double omega) const {
  const cplx s(0.0, omega);
  return std::abs(horner(num_, s) / horner(den_, s));
}

double FrequencyResponse::continuous_phase(double omega) const {
  double ph = branch_offset_ - omega * delay_;
  for (const cplx& z : zeros_) ph += factor_phase(omega, z);
  for (const cplx& p : poles_) ph -= factor_phase(omega, p);
  return ph;
}

double FrequencyResponse::phase_rad(double omega) const {
  // The exact principal value from the polynomials, moved to the tracked branch.
  const cplx s(0.0, omega);
  const double principal = std::arg(horner(num_, s) / horner(den_, s)) - omega * delay_;
  const double tracked = continuous_phase(omega);
  return principal + 2.0 * kPi * std::round((tracked - principal) / (2.0 * kPi));
}

double FrequencyResponse::phase_deg(double omega) const { return phase_rad(omega) * 180.0 / kPi; }

double FrequencyResponse::log_magnitude_slope(double omega) const {
  // d/dw ln|H(jw)| = Re(d/dw ln H(jw)) = -Im(N'/N - D'/D) at s = jw.
  const cplx s(0.0, omega);
  const auto [n, dn] = horner_d(num_, s);
  const auto [d, dd] = horner_d(den_, s);
  return -(dn / n - dd / d).imag();
}

double FrequencyResponse::dc_gain() const {
  const double n = num_.empty() ? 0.0 : num_.back(), d = den_.back();
  if (d == 0.0)
    return n >= 0.0 ? std::numeric_limits<double>::infinity()
                    : -std::numeric_limits<double>::infinity();
  return n / d;
}

FrequencyRange FrequencyResponse::resolve(FrequencyRange r) const {
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (const auto* roots : {&poles_, &zeros_})
    for (const cplx& z : *roots)
      if (std::abs(z) > 0.0) {
        lo = std::min(lo, std::abs(z));
        hi = std::max(hi, std::abs(z));
      }
  if (hi == 0.0) lo = hi = delay_ > 0.0 ? 1.0 / delay_ : 1.0;
  if (r.omega_min <= 0.0) r.omega_min = 1e-3 * lo;
  if (r.omega_max <= 0.0) r.omega_max = 1e2 * hi;
  if (!(r.omega_max > r.omega_min))
    throw InputError("FrequencyRange", "omega_max must exceed omega_min");
  return r;
}

std::vector<double> FrequencyResponse::grid(FrequencyRange r) const {
  r = resolve(r);
  std::vector<double> w;
  const double decades = std::log10(r.omega_max / r.omega_min);
  const int n = std::max(2, static_cast<int>(std::ceil(200.0 * decades)) + 1);
  for (int i = 0; i < n; ++i) w.push_back(r.omega_min * std::pow(10.0, decades * i / (n - 1)));
  // Around each lightly damped root the response changes over |Re r|, finer than the grid.
  for (const auto* roots : {&poles_, &zeros_})
    for (const cplx& z : *roots) {
      if (z.imag() <= 0.0) continue;
      for (double k : {-3.0, -2.0, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0, 2.0, 3.0}) {
        const double x = z.imag() + k * std::abs(z.real());
        if (x > r.omega_min && x < r.omega_max) w.push_back(x);
      }
    }
  std::sort(w.begin(), w.end());
  w.erase(std::unique(w.begin(), w.end()), w.end());
  return w;
}

// ---------------------------------------------------------------------------------------------

std::optional<double> bandwidth(const FrequencyResponse& h, double drop_db, FrequencyRange range) {
  const double dc = std::abs(h.dc_gain());
  if (!(dc > 0.0) || !std::isfinite(dc))
    throw InputError("bandwidth", "needs a finite, non-zero DC gain");
  const double level = std::log(dc) - drop_db * std::log(10.0) / 20.0;
  const std::vector<double> w = h.grid(range);
  const auto f = [&](double x) { return std::log(h.magnitude(x)); };
  double prev = f(w[0]);
  if (prev <= level) return std::nullopt;  // already below at the range's start
  for (size_t i = 1; i < w.size(); ++i) {
    const double v = f(w[i]);
    if (v <= level)
      return brent([&](double x) { return f(x) - level; }, w[i - 1], w[i], prev - level, v - level);
    prev = v;
  }
  return std::nullopt;
}

std::vector<double> magnitude_crossings(const FrequencyResponse& h, double level,
                                        FrequencyRange range) {
  if (!(level > 0.0)) throw InputError("magnitude_crossings", "the level must be > 0");
  const std::vector<double> w = h.grid(range);
  const auto f = [&](double x) { return std::log(h.magnitude(x)); };
  std::vector<double> v(w.size());
  for (size_t i = 0; i < w.size(); ++i) v[i] = f(w[i]);
  return crossings(w, v, f, std::log(level));
}

std::vector<Band> bands_above(const FrequencyResponse& h, double level, FrequencyRange range) {
  const FrequencyRange r = h.resolve(range);
  const std::vector<double> x = magnitude_crossings(h, level, r);
  std::vector<Band> out;
  bool above = h.magnitude(r.omega_min) >= level;
  double start = r.omega_min;
  for (double w : x) {
    // Which side the magnitude is on just past the crossing.
    const bool next = h.magnitude(w * (1.0 + 1e-9)) >= level;
    if (above && !next) out.push_back({start, w});
    if (!above && next) start = w;
    above = next;
  }
  if (above) out.push_back({start, r.omega_max});
  return out;
}

std::optional<GainCrossover> Margins::min_phase_margin() const {
  if (gain_crossovers.empty()) return std::nullopt;
  return *std::min_element(
      gain_crossovers.begin(), gain_crossovers.end(),
      [](const auto& a, const auto& b) { return a.phase_margin_deg < b.phase_margin_deg; });
}

std::optional<PhaseCrossover> Margins::min_gain_margin() const {
  if (phase_crossovers.empty()) return std::nullopt;
  return *std::min_element(
      phase_crossovers.begin(), phase_crossovers.end(),
      [](const auto& a, const auto& b) { return a.gain_margin < b.gain_margin; });
}

Margins margins(const FrequencyResponse& loop, FrequencyRange range) {
  const std::vector<double> w = loop.grid(range);
  Margins m;
  const auto logmag = [&](double x) { return std::log(loop.magnitude(x)); };
  const auto phase = [&](double x) { return loop.phase_rad(x); };
  std::vector<double> lm(w.size()), ph(w.size());
  for (size_t i = 0; i < w.size(); ++i) {
    lm[i] = logmag(w[i]);
    ph[i] = phase(w[i]);
  }
  for (double x : crossings(w, lm, logmag, 0.0))
    m.gain_crossovers.push_back({x, wrap180(180.0 + loop.phase_deg(x))});
  // Every odd multiple of pi the phase passes between two grid points (a delay can pass
  // several per interval; the phase is monotone there).
  const auto add_phase_crossover = [&](double x) {
    m.phase_crossovers.push_back({x, 1.0 / loop.magnitude(x), loop.phase_deg(x)});
  };
  const auto odd_level = [](double k) { return (2.0 * k + 1.0) * kPi; };
  for (size_t i = 0; i + 1 < w.size(); ++i) {
    const double a = std::min(ph[i], ph[i + 1]), b = std::max(ph[i], ph[i + 1]);
    for (double k = std::floor((a / kPi - 1.0) / 2.0); odd_level(k) <= b; k += 1.0) {
      const double lev = odd_level(k);
      if (lev <= a) continue;  // levels in (a, b]: an exact hit on a grid point counts once
      add_phase_crossover(brent([&](double x) { return phase(x) - lev; }, w[i], w[i + 1],
                                ph[i] - lev, ph[i + 1] - lev));
    }
  }
  std::sort(m.phase_crossovers.begin(), m.phase_crossovers.end(),
            [](const auto& p, const auto& q) { return p.omega < q.omega; });
  m.phase_crossovers.erase(
      std::unique(m.phase_crossovers.begin(), m.phase_crossovers.end(),
                  [](const auto& p, const auto& q) { return p.omega == q.omega; }),
      m.phase_crossovers.end());
  return m;
}

std::vector<Peak> resonance_peaks(const FrequencyResponse& h, FrequencyRange range) {
  const std::vector<double> w = h.grid(range);
  const auto slope = [&](double x) { return h.log_magnitude_slope(x); };
  std::vector<Peak> out;
  double prev = slope(w[0]);
  for (size_t i = 1; i < w.size(); ++i) {
    const double v = slope(w[i]);
    if (prev > 0.0 && v <= 0.0) {
      const double x = brent(slope, w[i - 1], w[i], prev, v);
      out.push_back({x, h.magnitude(x)});
    }
    prev = v;
  }
  return out;
}

std::optional<Peak> resonance(const FrequencyResponse& h, FrequencyRange range) {
  const std::vector<Peak> p = resonance_peaks(h, range);
  if (p.empty()) return std::nullopt;
  return *std::max_element(p.begin(), p.end(),
                           [](const Peak& a, const Peak& b) { return a.magnitude < b.magnitude; });
}

// ---------------------------------------------------------------------------------------------

StepResponse::StepResponse(const TransferFunction& g, double delay_s) : delay_(delay_s) {
  if (!(delay_s >= 0.0) || !std::isfinite(delay_s))
    throw InputError("StepResponse", "the delay must be finite and >= 0");
  const StateSpace ss = g.realise();
  a_ = ss.A;
  b_ = ss.B;
  c_ = ss.C.transpose();
  d_ = ss.D;
  const Eigen::VectorXd scale = balance(a_);
  b_ = b_.cwiseQuotient(scale);
  c_ = c_.cwiseProduct(scale);
  const std::vector<cplx> p = poles(g);
  stable_ = true;
  slowest_ = std::numeric_limits<double>::infinity();
  fastest_ = 0.0;
  for (const cplx& z : p) {
    stable_ = stable_ && z.real() < 0.0;
    slowest_ = std::min(slowest_, std::abs(z.real()));
    fastest_ = std::max(fastest_, std::abs(z));
  }
  const FrequencyResponse fr(g);
  dc_ = fr.dc_gain();
}

Eigen::VectorXd StepResponse::state_at(double tau) const {
  const Eigen::Index n = a_.rows();
  if (n == 0 || tau <= 0.0) return Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + 1, n + 1);
  m.topLeftCorner(n, n) = a_ * tau;
  m.topRightCorner(n, 1) = b_ * tau;
  const Eigen::MatrixXd e = m.exp();
  return e.topRightCorner(n, 1);
}

double StepResponse::at(double t_s) const {
  const double tau = t_s - delay_;
  if (tau < 0.0) return 0.0;
  return c_.dot(state_at(tau)) + d_;
}

std::vector<double> StepResponse::sample(double dt_s, int n) const {
  if (!(dt_s > 0.0) || n < 0) throw InputError("StepResponse::sample", "needs dt > 0, n >= 0");
  std::vector<double> y(static_cast<size_t>(n), 0.0);
  const Eigen::Index ns = a_.rows();
  // First sample at or after the delay, then x_{k+1} = Phi x_k + Gamma (exact for a step).
  int k0 = static_cast<int>(std::ceil(delay_ / dt_s - 1e-12));
  while (k0 < n && k0 * dt_s < delay_) ++k0;
  if (k0 >= n) return y;
  Eigen::VectorXd x = state_at(k0 * dt_s - delay_);
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(ns + 1, ns + 1);
  m.topLeftCorner(ns, ns) = a_ * dt_s;
  m.topRightCorner(ns, 1) = b_ * dt_s;
  const Eigen::MatrixXd e = m.exp();
  const Eigen::MatrixXd phi = e.topLeftCorner(ns, ns);
  const Eigen::VectorXd gamma = e.topRightCorner(ns, 1);
  for (int k = k0; k < n; ++k) {
    y[static_cast<size_t>(k)] = c_.dot(x) + d_;
    x = phi * x + gamma;
  }
  return y;
}

double StepResponse::final_value() const {
  if (!stable_) throw InputError("StepResponse", "no final value: a pole is not in the open LHP");
  return dc_;
}

double StepResponse::horizon_s() const {
  if (!stable_) throw InputError("StepResponse", "no horizon: a pole is not in the open LHP");
  if (a_.rows() == 0) return delay_ > 0.0 ? 2.0 * delay_ : 1.0;
  return delay_ + 20.0 / slowest_;
}

double StepResponse::resolution_s() const {
  const double h = horizon_s();
  return fastest_ > 0.0 ? std::min(h / 4000.0, 0.2 / fastest_) : h / 4000.0;
}

double rise_time(const StepResponse& s, double lo, double hi) {
  if (!(lo < hi)) throw InputError("rise_time", "needs lo < hi");
  const double yf = s.final_value();
  if (yf == 0.0) throw InputError("rise_time", "the final value is zero");
  const double dt = s.resolution_s();
  const int n = std::min(2'000'000, static_cast<int>(std::ceil(s.horizon_s() / dt)) + 1);
  const std::vector<double> y = s.sample(dt, n);
  // Normalised response y / y_f, so a negative final value rises too.
  const auto first_passage = [&](double frac) {
    if (y[0] / yf >= frac) return 0.0;  // a direct feed-through already there at t = 0
    for (int k = 1; k < n; ++k) {
      const double a = y[k - 1] / yf - frac, b = y[k] / yf - frac;
      if (a < 0.0 && b >= 0.0)
        return brent([&](double t) { return s.at(t) / yf - frac; }, (k - 1) * dt, k * dt, a, b);
    }
    throw InputError("rise_time", "the response never reaches the fraction " +
                                      std::to_string(frac) + " of its final value");
  };
  return first_passage(hi) - first_passage(lo);
}

}  // namespace vdvp::solvers

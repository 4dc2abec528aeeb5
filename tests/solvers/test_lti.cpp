// LTI tools against closed forms: polynomial roots, first/second-order bandwidth and resonance,
// margins of loops with known crossovers (with and without a delay), the Pade delay's phase
// error, and step responses against the analytic solutions.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "solvers/lti.hpp"

namespace vdvp::solvers {
namespace {

using cplx = std::complex<double>;
constexpr double kPi = std::numbers::pi;

TransferFunction tf(std::vector<double> num, std::vector<double> den) {
  return TransferFunction(std::move(num), std::move(den));
}

// K w^2 / (s^2 + 2 zeta w s + w^2)
TransferFunction second(double w, double zeta, double k = 1.0) {
  return tf({k * w * w}, {1.0, 2.0 * zeta * w, w * w});
}

void expect_roots(const std::vector<cplx>& got, const std::vector<cplx>& want, double tol) {
  ASSERT_EQ(got.size(), want.size());
  for (const cplx& w : want) {
    double best = 1e300;
    for (const cplx& g : got) best = std::min(best, std::abs(g - w));
    EXPECT_LT(best, tol * std::max(1.0, std::abs(w))) << w;
  }
}

TEST(Lti, RootsOfKnownPolynomials) {
  expect_roots(polynomial_roots({1, -6, 11, -6}), {1.0, 2.0, 3.0}, 1e-13);
  expect_roots(polynomial_roots({1, 2, 5}), {cplx(-1, 2), cplx(-1, -2)}, 1e-14);
  // Leading exact zeros are dropped; trailing ones are exact roots at the origin.
  expect_roots(polynomial_roots({0, 0, 2, -2, 0, 0}), {1.0, 0.0, 0.0}, 1e-15);
  EXPECT_EQ(polynomial_roots({0, 3}).size(), 0u);
  EXPECT_THROW(polynomial_roots({0, 0}), InputError);
  // Widely scaled coefficients: 70 Hz, zeta 0.05 times a 150 Hz pole (the shape of Eq. 7.8).
  const double wn = 2 * kPi * 70, wp = 2 * kPi * 150, z = 0.05;
  const double wd = wn * std::sqrt(1 - z * z);
  expect_roots(polynomial_roots({1, 2 * z * wn + wp, wn * wn + 2 * z * wn * wp, wn * wn * wp}),
               {cplx(-z * wn, wd), cplx(-z * wn, -wd), -wp}, 1e-13);
  // Real roots come back real, sorted by real part.
  const auto r = polynomial_roots({1, -6, 11, -6});
  EXPECT_EQ(r[0].imag(), 0.0);
  EXPECT_LT(r[0].real(), r[1].real());
  // A product of ten spread roots (1e-2 .. 1e7): each to ~1e-10 relative.
  std::vector<double> c = {1.0};
  std::vector<cplx> want;
  for (int i = 0; i < 10; ++i) {
    const double root = -std::pow(10.0, -2.0 + 0.9 * i);
    want.push_back(root);
    std::vector<double> next(c.size() + 1, 0.0);
    for (size_t k = 0; k < c.size(); ++k) {
      next[k] += c[k];
      next[k + 1] -= root * c[k];
    }
    c = next;
  }
  expect_roots(polynomial_roots(c), want, 1e-10);
}

TEST(Lti, PolesAndZerosOfATransferFunction) {
  const TransferFunction g = tf({2, -4}, {1, 3, 2});  // 2(s - 2)/((s + 1)(s + 2))
  expect_roots(zeros(g), {2.0}, 1e-15);
  expect_roots(poles(g), {-1.0, -2.0}, 1e-15);
}

TEST(Lti, FirstOrderBandwidthAndPhase) {
  const double w0 = 37.0;
  const FrequencyResponse h(tf({w0}, {1, w0}));
  // Half power exactly at w0; 3 dB at w0 sqrt(10^0.3 - 1).
  EXPECT_NEAR(*bandwidth(h, 10 * std::log10(2.0)) / w0, 1.0, 1e-12);
  EXPECT_NEAR(*bandwidth(h) / w0, std::sqrt(std::pow(10.0, 0.3) - 1.0), 1e-12);
  EXPECT_NEAR(h.phase_deg(w0), -45.0, 1e-12);
  EXPECT_NEAR(h.dc_gain(), 1.0, 1e-15);
  // A first-order system has no interior resonance.
  EXPECT_FALSE(resonance(h).has_value());
}

TEST(Lti, SecondOrderBandwidthAndResonance) {
  for (double zeta : {0.05, 0.3, 0.7, 1.5}) {
    const double wn = 2 * kPi * 20;
    const FrequencyResponse h(second(wn, zeta, 3.0));
    const double z2 = zeta * zeta;
    const double wbw = wn * std::sqrt(1 - 2 * z2 + std::sqrt(4 * z2 * z2 - 4 * z2 + 2));
    EXPECT_NEAR(*bandwidth(h, 10 * std::log10(2.0)) / wbw, 1.0, 1e-11) << zeta;
    const auto peak = resonance(h);
    if (zeta < 1 / std::sqrt(2.0)) {
      ASSERT_TRUE(peak.has_value()) << zeta;
      EXPECT_NEAR(peak->omega / (wn * std::sqrt(1 - 2 * z2)), 1.0, 1e-10) << zeta;
      EXPECT_NEAR(peak->magnitude, 3.0 / (2 * zeta * std::sqrt(1 - z2)), 1e-10) << zeta;
    } else {
      EXPECT_FALSE(peak.has_value()) << zeta;
    }
  }
}

TEST(Lti, BandAboveALevelOfALightlyDampedPair) {
  // |H| >= 2 for H = 1/(x^2 + 0.1 x + 1), x = s/wn: (1 - y)^2 + 0.01 y <= 1/4, y = (w/wn)^2,
  // between the roots of y^2 - 1.99 y + 0.75.
  const double wn = 100.0;
  const FrequencyResponse h(second(wn, 0.05));
  const double d = std::sqrt(1.99 * 1.99 - 3.0);
  const auto bands = bands_above(h, 2.0);
  ASSERT_EQ(bands.size(), 1u);
  EXPECT_NEAR(bands[0].omega_lo, wn * std::sqrt((1.99 - d) / 2), 1e-9);
  EXPECT_NEAR(bands[0].omega_hi, wn * std::sqrt((1.99 + d) / 2), 1e-9);
  // The whole range when the level is below the response everywhere in it.
  const auto low = bands_above(FrequencyResponse(tf({1}, {1})), 0.5, {1.0, 10.0});
  ASSERT_EQ(low.size(), 1u);
  EXPECT_EQ(low[0].omega_lo, 1.0);
  EXPECT_EQ(low[0].omega_hi, 10.0);
}

TEST(Lti, MarginsOfAThirdOrderLoop) {
  // L = K / (s (s + 1)(s + 2)): phase crossover at sqrt(2) with GM = 6/K; the gain crossover
  // solves x^3 + 5x^2 + 4x - K^2 = 0 (x = w^2), PM = 90 - atan(w) - atan(w/2).
  const double k = 2.0;
  const FrequencyResponse l(tf({k}, {1, 3, 2, 0}));
  const Margins m = margins(l);
  ASSERT_EQ(m.phase_crossovers.size(), 1u);
  EXPECT_NEAR(m.phase_crossovers[0].omega, std::sqrt(2.0), 1e-11);
  EXPECT_NEAR(m.phase_crossovers[0].gain_margin, 6.0 / k, 1e-11);
  EXPECT_NEAR(m.phase_crossovers[0].phase_deg, -180.0, 1e-9);
  ASSERT_EQ(m.gain_crossovers.size(), 1u);
  const double wc = m.gain_crossovers[0].omega, x = wc * wc;
  EXPECT_NEAR(x * x * x + 5 * x * x + 4 * x, k * k, 1e-11);
  EXPECT_NEAR(m.gain_crossovers[0].phase_margin_deg,
              90.0 - (std::atan(wc) + std::atan(wc / 2)) * 180 / kPi, 1e-9);
  // An integrator's low-frequency phase is -90 (the branch fixed at w -> 0+).
  EXPECT_NEAR(l.phase_deg(1e-6), -90.0, 1e-3);
}

TEST(Lti, MarginsWithAPureDelayAtEveryCrossover) {
  // L = K e^{-sT} / s: |L| = 1 at w = K with PM = 90 - K T (deg); phase crossovers where
  // w T = pi/2 + 2 pi n, GM_n = w_n / K.
  const double k = 5.0, t = 0.03;
  const FrequencyResponse l(tf({k}, {1, 0}), t);
  const Margins m = margins(l, {0.1, 2000.0});
  ASSERT_EQ(m.gain_crossovers.size(), 1u);
  EXPECT_NEAR(m.gain_crossovers[0].omega, k, 1e-12);
  EXPECT_NEAR(m.gain_crossovers[0].phase_margin_deg, 90.0 - k * t * 180 / kPi, 1e-9);
  // All of them up to 2000 rad/s: w_n = (pi/2 + 2 pi n) / T < 2000 gives n = 0..9.
  ASSERT_EQ(m.phase_crossovers.size(), 10u);
  for (size_t n = 0; n < m.phase_crossovers.size(); ++n) {
    const double wn = (kPi / 2 + 2 * kPi * n) / t;
    EXPECT_NEAR(m.phase_crossovers[n].omega / wn, 1.0, 1e-12) << n;
    EXPECT_NEAR(m.phase_crossovers[n].gain_margin, wn / k, 1e-9 * wn / k) << n;
    EXPECT_NEAR(m.phase_crossovers[n].phase_deg, -180.0 - 360.0 * n, 1e-8) << n;
  }
  EXPECT_NEAR(m.min_gain_margin()->omega, (kPi / 2) / t, 1e-9);
  // The delay turns the phase without touching the magnitude.
  EXPECT_NEAR(l.magnitude(1000.0), k / 1000.0, 1e-15);
  EXPECT_NEAR(l.phase_deg(1000.0), -90.0 - 1000.0 * t * 180 / kPi, 1e-9);
}

TEST(Lti, TwoGainCrossoversOfAResonantLoop) {
  // L = 0.5 wn^2 / (s^2 + 0.1 wn s + wn^2): |L| = 1 at the roots y of y^2 - 1.99y + 0.75, each
  // with PM = 180 - atan2(0.1 x, 1 - x^2). No phase crossover (the phase stays above -180).
  const double wn = 50.0;
  const FrequencyResponse l(second(wn, 0.05, 0.5));
  const Margins m = margins(l);
  ASSERT_EQ(m.gain_crossovers.size(), 2u);
  EXPECT_TRUE(m.phase_crossovers.empty());
  EXPECT_FALSE(m.min_gain_margin().has_value());
  const double d = std::sqrt(1.99 * 1.99 - 3.0);
  const double x[2] = {std::sqrt((1.99 - d) / 2), std::sqrt((1.99 + d) / 2)};
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(m.gain_crossovers[i].omega, wn * x[i], 1e-9);
    EXPECT_NEAR(m.gain_crossovers[i].phase_margin_deg,
                180.0 - std::atan2(0.1 * x[i], 1 - x[i] * x[i]) * 180 / kPi, 1e-8);
  }
  EXPECT_NEAR(m.min_phase_margin()->omega, wn * x[1], 1e-9);
}

TEST(Lti, PhaseOfANonMinimumPhaseZeroAndNegativeGain) {
  // (1 - s) / (1 + s): phase -2 atan(w), continuous down to -180 at high frequency.
  const FrequencyResponse h(tf({-1, 1}, {1, 1}));
  for (double w : {0.1, 1.0, 10.0, 1e3}) EXPECT_NEAR(h.phase_rad(w), -2 * std::atan(w), 1e-12) << w;
  // A negative DC gain starts on the -180 branch.
  const FrequencyResponse neg(tf({-1}, {1, 1}));
  EXPECT_NEAR(neg.phase_deg(1e-6), -180.0, 1e-3);
  EXPECT_NEAR(neg.phase_deg(1.0), -225.0, 1e-10);
}

TEST(Lti, PadeDelayIsAllPassWithTheKnownPhaseError) {
  const double t = 0.03;
  // First order: (1 - sT/2)/(1 + sT/2), phase -2 atan(wT/2).
  const TransferFunction p1 = pade_delay(t, 1);
  const FrequencyResponse h1(p1);
  for (double w : {1.0, 30.0, 100.0})
    EXPECT_NEAR(h1.phase_rad(w), -2 * std::atan(w * t / 2), 1e-12);
  // Second order: 1 -+ sT/2 + (sT)^2/12.
  const TransferFunction p2 = pade_delay(t, 2);
  const FrequencyResponse h2(p2);
  const std::vector<cplx> z2 = zeros(p2);
  const double a = t * t / 12, b = t / 2;  // zeros of a s^2 - b s + 1
  expect_roots(z2,
               {cplx(b / (2 * a), std::sqrt(4 * a - b * b) / (2 * a)),
                cplx(b / (2 * a), -std::sqrt(4 * a - b * b) / (2 * a))},
               1e-12);
  // All-pass at every order, and the phase error at wT = 1 shrinks more than 20x per order
  // (n = 1: 1 - 2 atan(1/2) = 0.0727 rad; about 4e-8 at n = 4, above round-off).
  double prev = 1e9;
  for (int n = 1; n <= 4; ++n) {
    const FrequencyResponse h(pade_delay(t, n));
    const double w = 1.0 / t;
    EXPECT_NEAR(h.magnitude(w), 1.0, 1e-12) << n;
    EXPECT_NEAR(h.magnitude(50.0 / t), 1.0, 1e-12) << n;
    const double err = std::abs(h.phase_rad(w) + 1.0);
    EXPECT_LT(err, prev * 0.05) << n;
    prev = err;
    // n right-half-plane zeros, n left-half-plane poles.
    for (const cplx& z : zeros(pade_delay(t, n))) EXPECT_GT(z.real(), 0.0);
    for (const cplx& p : poles(pade_delay(t, n))) EXPECT_LT(p.real(), 0.0);
  }
  EXPECT_NEAR(std::abs(h1.phase_rad(1.0 / t) + 1.0), 1.0 - 2 * std::atan(0.5), 1e-12);
  // Order 0 is the identity.
  EXPECT_NEAR(FrequencyResponse(pade_delay(t, 0)).magnitude(5.0), 1.0, 1e-15);
}

double second_order_step(double t, double wn, double zeta) {
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  return 1 -
         std::exp(-zeta * wn * t) / std::sqrt(1 - zeta * zeta) * std::sin(wd * t + std::acos(zeta));
}

TEST(Lti, StepResponseOfASecondOrderSystemIsExact) {
  const double wn = 2 * kPi * 2.5, zeta = 0.3;
  const StepResponse s(second(wn, zeta));
  for (double t : {0.0, 0.01, 0.05, 0.1, 0.3, 1.0, 3.0}) {
    EXPECT_NEAR(s.at(t), second_order_step(t, wn, zeta), 1e-12) << t;
  }
  // Sampled on a grid with a delay that is not a multiple of the step: shifted exactly.
  const double delay = 0.0307, dt = 0.002;
  const StepResponse sd(second(wn, zeta), delay);
  const std::vector<double> y = sd.sample(dt, 600);
  for (int k = 0; k < 600; ++k) {
    const double tau = k * dt - delay;
    EXPECT_NEAR(y[k], tau < 0 ? 0.0 : second_order_step(tau, wn, zeta), 1e-11) << k;
    EXPECT_NEAR(sd.at(k * dt), y[k], 1e-11) << k;
  }
  EXPECT_DOUBLE_EQ(s.final_value(), 1.0);
}

TEST(Lti, StepResponseOfAWidelySpreadSystem) {
  // Poles at -1 and -1e4 (a balanced realisation keeps the exponential accurate):
  // y = 1 - (1e4 e^{-t} - e^{-1e4 t}) / (1e4 - 1).
  const StepResponse s(tf({1e4}, {1, 1e4 + 1, 1e4}));
  for (double t : {1e-5, 1e-4, 1e-3, 0.1, 1.0, 5.0}) {
    const double exact = 1 - (1e4 * std::exp(-t) - std::exp(-1e4 * t)) / (1e4 - 1);
    EXPECT_NEAR(s.at(t), exact, 1e-11) << t;  // |A t| up to 5e4: scaling and squaring
  }
}

TEST(Lti, RiseTimes) {
  // First order: ln 9 tau exactly (Eq. 7.14's premise).
  const double tau = 0.0863;
  EXPECT_NEAR(rise_time(StepResponse(tf({1}, {tau, 1}))), std::log(9.0) * tau, 1e-12);
  // With a delay and a negative gain: unchanged.
  EXPECT_NEAR(rise_time(StepResponse(tf({-4}, {tau, 1}), 0.03)), std::log(9.0) * tau, 1e-12);
  // Second order: the first passages through 0.1 and 0.9 of the analytic response, by bisection.
  const double wn = 30.0, zeta = 0.5;
  const auto passage = [&](double frac) {
    double lo = 0.0, hi = 0.0;
    while (second_order_step(hi, wn, zeta) < frac) hi += 1e-3;
    lo = hi - 1e-3;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (second_order_step(mid, wn, zeta) < frac ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  EXPECT_NEAR(rise_time(StepResponse(second(wn, zeta))), passage(0.9) - passage(0.1), 1e-12);
  // Unstable: no final value, no rise time.
  EXPECT_THROW(rise_time(StepResponse(tf({1}, {1, -1}))), InputError);
  EXPECT_THROW(rise_time(StepResponse(tf({1}, {1, 0}))), InputError);
}

TEST(Lti, ValveTransferFunctionOfEq87) {
  // G_v = G_amp(100 Hz, 0.7) G_CV(20 Hz, 0.7) (8.5-8.7): 6.234e9 / (s^4 + 1056 s^3 +
  // 5.653e5 s^2 + 8.334e7 s + 6.234e9), unrounded 1055.6, 5.6533e5, 8.3345e7, 6.2342e9; its
  // half-power point is 20.20 Hz (exactly 3.0 dB: 20.18 Hz), a little above the valve's 20 Hz.
  const TransferFunction gv =
      TransferFunction::second_order(100.0, 0.7) * TransferFunction::second_order(20.0, 0.7);
  const TransferFunction m = gv.normalised();
  const std::vector<double> want = {1.0, 1055.6, 5.6533e5, 8.3345e7, 6.2342e9};
  ASSERT_EQ(m.den().size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(m.den()[i], want[i], 5e-5 * want[i]) << i;
  ASSERT_EQ(m.num().size(), 1u);
  EXPECT_NEAR(m.num()[0], 6.2342e9, 5e-5 * 6.2342e9);
  const FrequencyResponse h(gv);
  EXPECT_NEAR(*bandwidth(h, 10 * std::log10(2.0)) / (2 * kPi), 20.20, 0.005);
  EXPECT_NEAR(*bandwidth(h, 3.0) / (2 * kPi), 20.18, 0.005);
}

TEST(Lti, BadInputIsAnInputError) {
  EXPECT_THROW(FrequencyResponse(tf({1}, {1, 1}), -0.1), InputError);
  EXPECT_THROW(bandwidth(FrequencyResponse(tf({1}, {1, 0}))), InputError);  // infinite DC gain
  EXPECT_THROW(magnitude_crossings(FrequencyResponse(tf({1}, {1, 1})), 0.0), InputError);
  EXPECT_THROW(pade_delay(-1.0, 2), InputError);
  EXPECT_THROW(margins(FrequencyResponse(tf({1}, {1, 1})), {10.0, 1.0}), InputError);
}

}  // namespace
}  // namespace vdvp::solvers

// The Sec. 7.4 figures from the printed transfer functions (7.2-7.8, 7.10-7.12), the gain
// products of the shipped schedules, and the secant/tangent gains. Where the text rounds, the
// tight assertion is what the printed TFs give (control-notes Sec. 2 recomputed the same).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "control/baseline_linear.hpp"
#include "control/io/baseline_io.hpp"

namespace vdvp::control {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;
const std::string kShipped =
    std::string(VDVP_SOURCE_DIR) + "/studies/control/baseline-schedules.csv";

GaAnalysis ga_at(double p) { return analyse_g_a(linearise({p, 1.0, 1.0})); }

void expect_coefficients(const solvers::TransferFunction& a, const solvers::TransferFunction& b,
                         double rel) {
  // Compare after making both denominators monic.
  ASSERT_EQ(a.den().size(), b.den().size());
  ASSERT_EQ(a.num().size(), b.num().size());
  for (size_t i = 0; i < a.den().size(); ++i)
    EXPECT_NEAR(a.den()[i] / a.den()[0], b.den()[i] / b.den()[0],
                rel * std::abs(b.den()[i] / b.den()[0]))
        << i;
  for (size_t i = 0; i < a.num().size(); ++i)
    EXPECT_NEAR(a.num()[i] / a.den()[0], b.num()[i] / b.den()[0],
                rel * std::abs(b.num()[i] / b.den()[0]))
        << i;
}

TEST(BaselineLinear, PrintedCoefficientsAreTheFrequencyForms) {
  // 7.2: 76 Hz / 0.6; 7.3: 75 Hz / 0.7; 7.4: 2.5 Hz / 0.9; 7.5: 15 Hz; 7.7: 50 Hz;
  // 7.8: (70 Hz, 0.05) x 150 Hz pole, printed to 4 digits.
  const BaselineTfs p = printed_tfs(), f = tfs_from(BaselineParams{});
  expect_coefficients(f.g2, p.g2, 2e-6);
  expect_coefficients(f.g3a, p.g3a, 2e-5);  // 2.2207e5 printed to 5 digits
  expect_coefficients(f.g3b, p.g3b, 2e-6);
  expect_coefficients(f.g3f, p.g3f, 2e-6);
  expect_coefficients(f.gf, p.gf, 2e-6);
  expect_coefficients(f.g1, p.g1, 5e-4);
}

TEST(BaselineLinear, GCmdBandwidthRiseTimeAndMargins) {
  const GCmdAnalysis a = analyse_g_cmd(linearise({1.0, 1.0, 1.0}));
  // L1612: 1.84 Hz "regardless of the gain settings"; half power of the printed TFs 1.8454 Hz
  // (exactly 3.0 dB would give 1.8421 Hz).
  EXPECT_NEAR(a.bandwidth_hz, 1.84, 0.01);
  EXPECT_NEAR(a.bandwidth_hz, 1.8454, 2e-4);
  // L1620, 7.13-7.14: 190 ms; the exact step response (delay included) rises in 185.4 ms.
  EXPECT_NEAR(a.rise_time_s, 0.190, 1e-3);
  EXPECT_NEAR(a.rise_time_s, std::log(9.0) / (kTwoPi * a.bandwidth_hz), 1e-15);
  EXPECT_NEAR(a.step_rise_time_s, 0.18537, 2e-5);
  // L1612: gain margin "approximately 10.5 or greater" at 4.1 Hz: 10.749 at 4.0553 Hz with
  // K3B = 1 (so K3B up to ~1.02 keeps "about 10.5").
  ASSERT_TRUE(a.gain_margin.has_value());
  EXPECT_NEAR(*a.gain_margin, 10.749, 2e-3);
  EXPECT_NEAR(*a.gain_margin_hz, 4.0553, 2e-4);
  // Infinite phase margin: |G_CMD| <= K1 K_A = 0.3214 < 1 everywhere, no gain crossover.
  EXPECT_FALSE(a.phase_margin_deg.has_value());
  EXPECT_NEAR(a.dc_gain, 0.114 * 2.819, 1e-12);
  // The 70 Hz resonance of G1 shows in G_CMD at 69.24 Hz (G_A peaks at 69.45-69.56 Hz).
  ASSERT_TRUE(a.resonance_hz.has_value());
  EXPECT_NEAR(*a.resonance_hz, 69.243, 2e-3);
  EXPECT_LT(*a.resonance_magnitude, a.dc_gain);
}

TEST(BaselineLinear, GCmdScalesWithK3BOnly) {
  const GCmdAnalysis one = analyse_g_cmd(linearise({1.0, 1.0, 1.0}));
  const GCmdAnalysis k = analyse_g_cmd(linearise({0.3, 1.7, 1.02}));
  EXPECT_NEAR(k.bandwidth_hz, one.bandwidth_hz, 1e-9);
  EXPECT_NEAR(*k.gain_margin, *one.gain_margin / 1.02, 1e-6);
  EXPECT_NEAR(*k.gain_margin, 10.54, 0.01);
  EXPECT_NEAR(*k.gain_margin_hz, *one.gain_margin_hz, 1e-9);
}

TEST(BaselineLinear, GaAtTheMinimumGainProduct) {
  // L1599: amplified at least twice over 17.6-84.4 Hz at the minimum gains; P = 0.5565
  // reproduces it (17.586-84.388 Hz).
  const GaAnalysis a = ga_at(0.5565);
  ASSERT_TRUE(a.band_2x_hz.has_value());
  EXPECT_NEAR(a.band_2x_hz->first, 17.6, 0.05);
  EXPECT_NEAR(a.band_2x_hz->second, 84.4, 0.05);
  EXPECT_NEAR(a.band_2x_hz->first, 17.5855, 1e-3);
  EXPECT_NEAR(a.band_2x_hz->second, 84.3876, 1e-3);
  EXPECT_EQ(a.bands_2x_hz.size(), 1u);
  EXPECT_NEAR(a.dc_gain, 0.114 * (1 - 2.819 * 0.5565), 1e-12);
  ASSERT_TRUE(a.resonance_hz.has_value());
  EXPECT_NEAR(*a.resonance_hz, 69.56, 0.01);
  // |G_A| stays below 1: no gain crossover at the minimum gains.
  EXPECT_TRUE(a.crossovers.empty());
}

TEST(BaselineLinear, GaAtTheMaximumGainProduct) {
  // L1599: "unstable (negative phase margin) at 72.8 Hz", band 65.6-72.5 Hz. At P = 2.0:
  // crossovers at 65.08 Hz (+70.5 deg) and 72.75 Hz (-38.2 deg), band 65.625-72.434 Hz.
  const GaAnalysis a = ga_at(2.0);
  ASSERT_EQ(a.crossovers.size(), 2u);
  EXPECT_NEAR(a.crossovers[0].hz, 65.084, 2e-3);
  EXPECT_NEAR(a.crossovers[0].phase_margin_deg, 70.49, 0.02);
  EXPECT_NEAR(a.crossovers[1].hz, 72.8, 0.06);
  EXPECT_NEAR(a.crossovers[1].hz, 72.752, 2e-3);
  EXPECT_NEAR(a.crossovers[1].phase_margin_deg, -38.15, 0.02);
  ASSERT_TRUE(a.band_2x_hz.has_value());
  EXPECT_NEAR(a.band_2x_hz->first, 65.6, 0.05);
  EXPECT_NEAR(a.band_2x_hz->second, 72.5, 0.1);
  EXPECT_NEAR(a.band_2x_hz->first, 65.6254, 1e-3);
  EXPECT_NEAR(a.band_2x_hz->second, 72.4337, 1e-3);
  EXPECT_NEAR(*a.resonance_hz, 69.45, 0.01);
}

TEST(BaselineLinear, RightHalfPlaneZeroExistsIffPExceedsOneOverKA) {
  // L1585 and control-notes Sec. 2: a real zero crosses the origin at P = 1/K_A = 0.3547.
  EXPECT_TRUE(ga_at(0.3).rhp_zeros.empty());
  EXPECT_TRUE(ga_at(0.999 / 2.819).rhp_zeros.empty());
  EXPECT_EQ(ga_at(1.001 / 2.819).rhp_zeros.size(), 1u);
  const GaAnalysis a = ga_at(0.556), b = ga_at(2.0);
  ASSERT_EQ(a.rhp_zeros.size(), 1u);
  ASSERT_EQ(b.rhp_zeros.size(), 1u);
  EXPECT_NEAR(a.rhp_zeros[0].real(), 39.5, 0.1);
  EXPECT_NEAR(a.rhp_zeros[0].real(), 39.4735, 1e-3);
  EXPECT_EQ(a.rhp_zeros[0].imag(), 0.0);
  EXPECT_NEAR(b.rhp_zeros[0].real(), 199.0, 0.2);
  EXPECT_NEAR(b.rhp_zeros[0].real(), 198.903, 1e-2);
  EXPECT_NEAR(b.rhp_zeros_hz[0], 198.903 / kTwoPi, 2e-3);
  // Below 1/K_A the DC gain is positive; above it negative.
  EXPECT_GT(ga_at(0.3).dc_gain, 0.0);
  EXPECT_LT(a.dc_gain, 0.0);
}

TEST(BaselineLinear, GaDependsOnTheGainProductOnly) {
  const solvers::FrequencyResponse x(linearise({0.5, 2.0, 1.0}).g_a);
  const solvers::FrequencyResponse y(linearise({1.0, 1.0, 3.0}).g_a);
  const solvers::FrequencyResponse z(g_a(1.0));
  for (double f : {0.1, 5.0, 70.0, 300.0}) {
    EXPECT_NEAR(std::abs(x.at(kTwoPi * f) - y.at(kTwoPi * f)), 0.0, 1e-14) << f;
    EXPECT_NEAR(std::abs(x.at(kTwoPi * f) - z.at(kTwoPi * f)), 0.0, 1e-14) << f;
  }
  EXPECT_THROW(g_a(std::nan("")), InputError);
}

TEST(BaselineLinear, GainProductsOfTheShippedSchedules) {
  // The reconstruction spans P = 10 bar / p_A over 5-18 bar abs: 0.5556 .. 2.0 (the notes'
  // 0.5565 and 2.0); the built-in copy agrees with the shipped file.
  for (const BaselineSchedules& s :
       {read_baseline_schedules(kShipped), reconstructed_gain_schedules()}) {
    const GainRange r = gain_product_range(s, Linearisation::kSecant);
    EXPECT_NEAR(r.p_min, 10.0 / 18.0, 1e-9) << s.source;
    EXPECT_NEAR(r.p_a_at_min, 18.0, 1e-9) << s.source;
    EXPECT_NEAR(r.p_max, 2.0, 1e-9) << s.source;
    EXPECT_NEAR(r.p_a_at_max, 5.0, 1e-9) << s.source;
    EXPECT_NEAR(max_k3b(s), 1.0, 1e-12) << s.source;
  }
  // At P = 10/18 the band is 17.42-84.44 Hz (the text's 17.6 needs P = 0.5565).
  const GaAnalysis a = ga_at(10.0 / 18.0);
  EXPECT_NEAR(a.band_2x_hz->first, 17.419, 2e-3);
  EXPECT_NEAR(a.band_2x_hz->second, 84.435, 2e-3);
}

TEST(BaselineLinear, SecantAndTangentGains) {
  const BaselineSchedules s = read_baseline_schedules(kShipped);
  // Secant at 15 bar: K2 = 10/15, p_B = 10, K3A = 1.
  const LinearGains sec = operating_gains(s, 15.0, Linearisation::kSecant);
  EXPECT_NEAR(sec.k2, 10.0 / 15.0, 1e-9);
  EXPECT_NEAR(sec.k3a, 1.0, 1e-9);
  EXPECT_NEAR(sec.k3b, 1.0, 1e-12);
  // Tangent: V2 holds p_B at 10 bar above 10 bar (d p_B / d p_A = 0), and V3's K3A p_B is
  // 10 bar (d/dp_B = 0): the incremental pilot path nearly vanishes over the operating range,
  // leaving G_A ~ K1 G1 G_f with no right-half-plane zero. Not exactly: the monotone cubic
  // through K3A = 10/p_B is not exactly 10/p_B between nodes (P_t = 0.026 at the 5 bar node,
  // where the node spacing changes; ~1e-8 elsewhere).
  for (double p_a : {5.0, 7.0, 15.0}) {
    const LinearGains tan = operating_gains(s, p_a, Linearisation::kTangent);
    EXPECT_NEAR(tan.p_gain(), 0.0, 0.03) << p_a;
    const GaAnalysis a = analyse_g_a(linearise(tan));
    EXPECT_TRUE(a.rhp_zeros.empty()) << p_a;
    EXPECT_NEAR(a.dc_gain, 0.114 * (1 - 2.819 * tan.p_gain()), 1e-12) << p_a;
  }
  EXPECT_NEAR(operating_gains(s, 7.0, Linearisation::kTangent).p_gain(), 0.0, 1e-6);
  const GainRange tr = gain_product_range(s, Linearisation::kTangent);
  EXPECT_NEAR(tr.p_min, 0.0, 0.03);
  EXPECT_LT(tr.p_max, 1.0 / 2.819);  // below 1/K_A everywhere: never a RHP zero

  // A schedule with slopes: K2 = 0.5 + 0.01 p, K3A = 2 - 0.05 p (linear, reproduced exactly by
  // the monotone cubic): tangent K2 = 0.5 + 0.02 p_A, tangent K3A = 2 - 0.1 p_B.
  BaselineSchedules lin;
  lin.source = "test";
  std::vector<double> x, k2, k3a, k3b;
  for (int i = 0; i <= 20; ++i) {
    x.push_back(1.0 + i);
    k2.push_back(0.5 + 0.01 * x.back());
    k3a.push_back(2.0 - 0.05 * x.back());
    k3b.push_back(1.5);
  }
  lin.k2 = ScheduleTable(x, k2, "k2");
  lin.k3a = ScheduleTable(x, k3a, "k3a");
  lin.k3b = ScheduleTable(x, k3b, "k3b");
  const double p_a = 12.0, p_b = (0.5 + 0.01 * p_a) * p_a;
  const LinearGains t = operating_gains(lin, p_a, Linearisation::kTangent);
  EXPECT_NEAR(t.k2, 0.5 + 0.02 * p_a, 1e-9);
  EXPECT_NEAR(t.k3a, 2.0 - 0.1 * p_b, 1e-9);
  EXPECT_NEAR(t.k3b, 1.5, 1e-12);
  const LinearGains sc = operating_gains(lin, p_a, Linearisation::kSecant);
  EXPECT_NEAR(sc.k2, 0.5 + 0.01 * p_a, 1e-9);
  EXPECT_NEAR(sc.k3a, 2.0 - 0.05 * p_b, 1e-9);
  // A K3B that varies with p_B has no place in the tangent G_A: refused, not dropped.
  for (double& v : k3b) v = 0.5 + 0.1 * (&v - k3b.data());
  lin.k3b = ScheduleTable(x, k3b, "k3b");
  EXPECT_THROW(operating_gains(lin, p_a, Linearisation::kTangent), InputError);
  EXPECT_NO_THROW(operating_gains(lin, p_a, Linearisation::kSecant));
  EXPECT_THROW(operating_gains(s, 0.0, Linearisation::kSecant), InputError);
}

}  // namespace
}  // namespace vdvp::control

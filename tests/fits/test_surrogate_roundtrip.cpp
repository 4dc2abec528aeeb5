// Round trip of the surrogate coefficient file: fit the built-in specs (fits/), write the file,
// load it with the engine's reader (engine/io/surrogate_io) and evaluate it through the
// simplified plant's SI view (engine/surrogate), against the fit's own predictions and the
// known polynomials the data came from.
#include <gtest/gtest.h>

#include <cmath>

#include "common/units.hpp"
#include "engine/io/surrogate_io.hpp"
#include "engine/surrogate.hpp"
#include "fits/surrogate.hpp"
#include "fits/synthetic.hpp"
#include "tests/support.hpp"

namespace vdvp::fits {
namespace {

constexpr double kN[2] = {1000.0, 4000.0}, kP[2] = {2.0, 20.0}, kB[2] = {0.5, 5.6};

// A polynomial over exactly the terms of `spec` (each O(1) over the box: coefficient
// r / (4000^i 20^j 5.6^k)), plus `offset` on the constant term. Variables in spec order
// (speed_rpm, p_out_bar, beta_deg).
struct Truth {
  std::vector<std::vector<int>> terms;
  std::vector<double> c;
  Truth(const PolynomialSpec& spec, uint64_t seed, double offset) : terms(spec.terms()) {
    Prng rng(seed);
    for (const auto& e : terms)
      c.push_back(rng.uniform(-1, 1) /
                      (std::pow(4000.0, e[0]) * std::pow(20.0, e[1]) * std::pow(5.6, e[2])) +
                  (e[0] + e[1] + e[2] == 0 ? offset : 0.0));
  }
  double operator()(const double* x) const {
    double s = 0.0;
    for (size_t t = 0; t < terms.size(); ++t)
      s += c[t] * std::pow(x[0], terms[t][0]) * std::pow(x[1], terms[t][1]) *
           std::pow(x[2], terms[t][2]);
    return s;
  }
  // d/dx_v in the file's units.
  double d(const double* x, int v) const {
    double s = 0.0;
    for (size_t t = 0; t < terms.size(); ++t) {
      const int k = terms[t][v];
      if (k == 0) continue;
      double m = c[t] * k;
      for (int w = 0; w < 3; ++w) m *= std::pow(x[w], w == v ? k - 1 : terms[t][w]);
      s += m;
    }
    return s;
  }
};

Dataset grid(const std::vector<Truth>& truth, int k) {
  Dataset d;
  d.source = "grid";
  d.names = surrogate_columns();
  d.columns.assign(6, {});
  auto lv = [k](const double* r, int i) { return r[0] + (r[1] - r[0]) * i / (k - 1); };
  for (int a = 0; a < k; ++a)
    for (int b = 0; b < k; ++b)
      for (int c = 0; c < k; ++c) {
        const double x[3] = {lv(kN, a), lv(kP, b), lv(kB, c)};
        for (int v = 0; v < 3; ++v) d.columns[v].push_back(x[v]);
        for (int m = 0; m < 3; ++m) d.columns[3 + m].push_back(truth[m](x));
        d.row_where.push_back("grid row " + std::to_string(d.row_where.size() + 1));
      }
  return d;
}

bool rel_near(double a, double b, double rel) {
  return std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b));
}

TEST(SurrogateRoundTrip, FitWriteLoadEvaluateInSiAndFileUnits) {
  const auto specs = builtin_surrogate_specs();  // m1_mean, m1_amplitude, q_a
  ASSERT_EQ(specs.size(), 3u);
  // Q_A* is fitted on relative residuals: keep it positive (an offset larger than the sum of
  // the other terms' magnitudes).
  const std::vector<Truth> truth = {Truth(specs[0], 31, 0.0), Truth(specs[1], 32, 0.5),
                                    Truth(specs[2], 33, 40.0)};
  const Dataset train = grid(truth, 5);  // 125 points: every spec over-determined
  Prng rng(77);
  Dataset probe = grid(truth, 2).subset({});
  for (int s = 0; s < 100; ++s) {
    const double x[3] = {rng.uniform(kN[0], kN[1]), rng.uniform(kP[0], kP[1]),
                         rng.uniform(kB[0], kB[1])};
    for (int v = 0; v < 3; ++v) probe.columns[v].push_back(x[v]);
    for (int m = 0; m < 3; ++m) probe.columns[3 + m].push_back(truth[m](x));
    probe.row_where.push_back("probe " + std::to_string(s));
  }

  std::vector<SurrogateFit> fits;
  for (const auto& s : specs) fits.push_back(fit_surrogate(s, train, nullptr));
  const test_support::TempDir dir;
  const std::string path = dir.file("coeffs.json");
  test_support::write_text(path, surrogate_file_json(fits, SurrogateProvenance{}).dump(2));

  const engine::SurrogateFile file = engine::load_surrogates(path);
  const engine::PlantSurrogates plant(file);
  const engine::PolynomialModel* loaded[3] = {&plant.m1_mean_model(), &plant.m1_amplitude_model(),
                                              &plant.q_a_model()};
  for (int m = 0; m < 3; ++m) {
    std::vector<std::string> warnings;
    const auto own = predict(fits[m].fit.model, probe, &warnings);  // the fit's predictions
    EXPECT_TRUE(warnings.empty()) << warnings.front();
    for (int r = 0; r < probe.rows(); ++r) {
      const double x[3] = {probe.columns[0][r], probe.columns[1][r], probe.columns[2][r]};
      const double omega = units::rpm_to_rad_per_s(x[0]), p = units::bar_to_pa(x[1]),
                   beta = units::deg_to_rad(x[2]);
      // File units through the loaded model and through the file's model list.
      EXPECT_TRUE(rel_near(loaded[m]->evaluate(x), own[r], 1e-12)) << specs[m].name << " " << r;
      EXPECT_TRUE(rel_near(file.evaluate(specs[m].name, x), own[r], 1e-12));
      // SI through the plant's view.
      const double si = m == 0   ? plant.m1_mean(omega, p, beta)
                        : m == 1 ? plant.m1_amplitude(omega, p, beta)
                                 : plant.q_a(omega, p, beta);
      const double own_si = m == 2 ? units::lpm_to_m3_per_s(own[r]) : own[r];
      EXPECT_TRUE(rel_near(si, own_si, 1e-12)) << specs[m].name << " " << si << " vs " << own_si;
      // The known polynomial (the fit reproduces it up to round-off of the solve).
      EXPECT_NEAR(own[r], truth[m](x), 1e-10 * (1.0 + std::abs(truth[m](x)))) << specs[m].name;
      // SI gradients against the truth's, converted: d/domega = d/dn * (rpm per rad/s), ...
      const auto g = m == 0   ? plant.m1_mean_grad(omega, p, beta)
                     : m == 1 ? plant.m1_amplitude_grad(omega, p, beta)
                              : plant.q_a_grad(omega, p, beta);
      const double ys = m == 2 ? units::kM3sPerLpm : 1.0;
      EXPECT_DOUBLE_EQ(g.value, si);
      const double want[3] = {truth[m].d(x, 0) * ys / units::rpm_to_rad_per_s(1.0),
                              truth[m].d(x, 1) * ys / units::kPaPerBar,
                              truth[m].d(x, 2) * ys / units::kRadPerDeg};
      const double got[3] = {g.d_omega, g.d_p, g.d_beta};
      for (int v = 0; v < 3; ++v)
        EXPECT_NEAR(got[v], want[v], 1e-8 * (std::abs(want[v]) + 1e-6 * ys))
            << specs[m].name << " d/dx" << v;
      EXPECT_TRUE(plant.inside_box(omega, p, beta));
    }
  }
  // (8.16): M_1^* = M_1M + M_1A sin(7 omega t) for seven chambers.
  const double omega = units::rpm_to_rad_per_s(1500.0), p = units::bar_to_pa(5.2),
               beta = units::deg_to_rad(5.0), t = 1.3e-3;
  EXPECT_DOUBLE_EQ(
      plant.m1_star(omega, p, beta, t, 7),
      plant.m1_mean(omega, p, beta) + plant.m1_amplitude(omega, p, beta) * std::sin(7 * omega * t));
  // The box of the training grid, in SI.
  EXPECT_FALSE(plant.inside_box(units::rpm_to_rad_per_s(4001.0), p, beta));
  EXPECT_FALSE(plant.inside_box(omega, units::bar_to_pa(1.9), beta));
  EXPECT_FALSE(plant.inside_box(omega, p, units::deg_to_rad(0.4)));
  EXPECT_TRUE(plant.inside_box(units::rpm_to_rad_per_s(4000.0), units::bar_to_pa(2.0),
                               units::deg_to_rad(5.6)));
  // Widened by 1e-9 of the span, as fits' extrapolation warnings are.
  EXPECT_NEAR(plant.box_max_si()[2], units::deg_to_rad(5.6 + 1e-9 * 5.1), 1e-15);
  EXPECT_NEAR(plant.box_min_si()[0], units::rpm_to_rad_per_s(1000.0 - 1e-9 * 3000.0), 1e-12);
}

}  // namespace
}  // namespace vdvp::fits

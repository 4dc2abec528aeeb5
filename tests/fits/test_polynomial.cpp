#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>

#include "common/error.hpp"
#include "fits/polynomial.hpp"
#include "fits/surrogate.hpp"
#include "fits/synthetic.hpp"
#include "tests/support.hpp"

namespace vdvp::fits {
namespace {

using Fn = std::function<double(double, double, double)>;

// Levels spanning the DOE box: speed 1000..4000 rpm, pressure 2..20 bar, beta 0..5.6 deg.
std::vector<double> levels(double lo, double hi, int k) {
  std::vector<double> v;
  for (int i = 0; i < k; ++i) v.push_back(lo + (hi - lo) * i / (k - 1));
  return v;
}

Dataset grid(int k, const Fn& f, const std::string& response, double noise = 0.0,
             uint64_t seed = 1) {
  Dataset d;
  d.source = "grid";
  d.names = {"speed_rpm", "p_out_bar", "beta_deg", response};
  d.columns.assign(4, {});
  Prng rng(seed);
  for (double n : levels(1000, 4000, k))
    for (double p : levels(2, 20, k))
      for (double b : levels(0, 5.6, k)) {
        d.columns[0].push_back(n);
        d.columns[1].push_back(p);
        d.columns[2].push_back(b);
        d.columns[3].push_back(f(n, p, b) + noise * rng.normal());
        d.row_where.push_back("grid row " + std::to_string(d.row_where.size() + 1));
      }
  return d;
}

// A dense polynomial of orders (3, 3, 3) in the raw variables whose terms are each O(1) over
// the box: coefficient r / (4000^i 20^j 5.6^k), r from a fixed stream.
struct Truth {
  double c[4][4][4];
  explicit Truth(uint64_t seed) {
    Prng rng(seed);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 4; ++k)
          c[i][j][k] =
              rng.uniform(-1, 1) / (std::pow(4000.0, i) * std::pow(20.0, j) * std::pow(5.6, k));
  }
  double operator()(double n, double p, double b) const {
    double s = 0.0;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 4; ++k)
          s += c[i][j][k] * std::pow(n, i) * std::pow(p, j) * std::pow(b, k);
    return s;
  }
};

TEST(Polynomial, BuiltinTermCountsAndNesting) {
  const auto m1m = builtin_surrogate_spec("m1_mean");
  const auto m1a = builtin_surrogate_spec("m1_amplitude");
  const auto qa = builtin_surrogate_spec("q_a");
  EXPECT_EQ(m1m.terms().size(), 64u);
  EXPECT_EQ(m1a.terms().size(), 27u);
  ASSERT_EQ(qa.terms().size(), 24u);
  for (const auto& t : qa.terms()) EXPECT_LE(t[0] + t[2], 2);  // i (speed) + j (beta) < 3
  // Innermost nesting variable varies fastest: beta for 8.17, pressure for 8.19.
  EXPECT_EQ(m1m.terms()[1], (std::vector<int>{0, 0, 1}));
  EXPECT_EQ(qa.terms()[1], (std::vector<int>{0, 1, 0}));
  EXPECT_EQ(qa.terms()[4], (std::vector<int>{0, 0, 1}));  // d_010: beta^1
  EXPECT_THROW(builtin_surrogate_spec("m2"), InputError);
}

TEST(Polynomial, RecoversKnownPolynomialExactly) {
  const Truth truth(7);
  const auto spec = builtin_surrogate_spec("m1_mean");
  const Dataset d = grid(5, std::cref(truth), "m1_mean_nm");  // 125 points, 64 terms
  const auto fit = fit_polynomial(spec, d);
  EXPECT_EQ(fit.rank, 64);
  EXPECT_LT(fit.condition, 1e4);
  EXPECT_LT(*fit.train.rmse, 1e-11);
  // Predictions anywhere in the box and the printed-form coefficients.
  Prng rng(3);
  for (int s = 0; s < 200; ++s) {
    const double x[3] = {rng.uniform(1000, 4000), rng.uniform(2, 20), rng.uniform(0, 5.6)};
    EXPECT_NEAR(fit.model.evaluate(x), truth(x[0], x[1], x[2]), 1e-10);
  }
  const auto raw = fit.model.unscaled_coefficients();
  ASSERT_EQ(raw.size(), 64u);
  for (int t = 0; t < 64; ++t) {
    const auto& e = fit.model.terms()[t];
    const double scale = std::pow(4000.0, e[0]) * std::pow(20.0, e[1]) * std::pow(5.6, e[2]);
    EXPECT_NEAR(raw[t] * scale, truth.c[e[0]][e[1]][e[2]] * scale, 1e-9) << fit.model.term_label(t);
  }
  EXPECT_EQ(fit.model.term_label(6), "c_012");  // i in speed, j in pressure, k in beta
}

TEST(Polynomial, ExactlyDeterminedIsFlagged) {
  const Truth truth(11);
  const auto fit =
      fit_polynomial(builtin_surrogate_spec("m1_mean"), grid(4, std::cref(truth), "m1_mean_nm"));
  EXPECT_TRUE(fit.train.exactly_determined);
  EXPECT_FALSE(fit.train.adj_r2.has_value());
  EXPECT_FALSE(fit.train.press.has_value());
  ASSERT_FALSE(fit.warnings.empty());
  EXPECT_NE(fit.warnings[0].find("exactly determined"), std::string::npos);
  Prng rng(5);
  for (int s = 0; s < 50; ++s) {
    const double x[3] = {rng.uniform(1000, 4000), rng.uniform(2, 20), rng.uniform(0, 5.6)};
    EXPECT_NEAR(fit.model.evaluate(x), truth(x[0], x[1], x[2]), 1e-9);
  }
}

TEST(Polynomial, TotalOrderRuleRecoversQaPolynomial) {
  // Q = sum over i + j <= 2 (speed, beta), k <= 3 (pressure) of d_ijk n^i b^j p^k. This one
  // passes through zero: fit it unweighted.
  auto spec = builtin_surrogate_spec("q_a");
  spec.relative_weights = false;
  auto f = [](double n, double p, double b) {
    const double u = n / 1000.0, v = b / 5.6, w = p / 20.0;
    return 10.0 * u * v - 0.4 * u * u + 3.0 * v * v * (1.0 - 0.2 * w * w * w) + 2.0 - w +
           0.3 * u * w * w;
  };
  const auto fit = fit_polynomial(spec, grid(4, f, "q_a_mean_lpm"));
  EXPECT_FALSE(fit.train.exactly_determined);  // 64 points, 24 terms
  EXPECT_LT(*fit.train.rmse, 1e-12);
  EXPECT_NEAR(*fit.train.r2, 1.0, 1e-14);
  ASSERT_TRUE(fit.train.press.has_value());
  EXPECT_LT(*fit.train.loo_rmse, 1e-11);
  const double x[3] = {2345.0, 7.7, 3.3};
  EXPECT_NEAR(fit.model.evaluate(x), f(x[0], x[1], x[2]), 1e-12);
}

// Noise sigma = 0.02 on O(1) responses, 216 points, 64 terms. Stated tolerances: training
// RMSE within 15 % of sigma sqrt((n - p)/n); predictions off by less than 3 sigma over the
// box; R2 above 0.99.
TEST(Polynomial, NoisyFitWithinStatedTolerance) {
  const Truth truth(13);
  const double sigma = 0.02;
  const auto fit = fit_polynomial(builtin_surrogate_spec("m1_mean"),
                                  grid(6, std::cref(truth), "m1_mean_nm", sigma, 99));
  const double expected = sigma * std::sqrt((216.0 - 64.0) / 216.0);
  EXPECT_NEAR(*fit.train.rmse / expected, 1.0, 0.15);
  ASSERT_TRUE(fit.train.loo_rmse.has_value());
  EXPECT_GT(*fit.train.loo_rmse, *fit.train.rmse);
  EXPECT_GT(*fit.train.r2, 0.99);
  Prng rng(17);
  double worst = 0.0;
  for (int s = 0; s < 300; ++s) {
    const double x[3] = {rng.uniform(1000, 4000), rng.uniform(2, 20), rng.uniform(0, 5.6)};
    worst = std::max(worst, std::abs(fit.model.evaluate(x) - truth(x[0], x[1], x[2])));
  }
  EXPECT_LT(worst, 3.0 * sigma);
}

// A response spanning two decades that the polynomial cannot represent exactly: relative
// weights trade absolute error at the large values for relative error at the small ones.
TEST(Polynomial, RelativeWeightsLowerRelativeErrors) {
  auto f = [](double n, double p, double b) {
    return n * b * 4.4e-3 * (1.0 - 0.004 * p) + 0.02 * std::exp(p / 10.0);
  };
  auto spec = builtin_surrogate_spec("q_a");
  spec.relative_weights = false;
  const Dataset d = grid(5, f, "q_a_mean_lpm");
  const auto plain = fit_polynomial(spec, d);
  spec.relative_weights = true;
  const auto weighted = fit_polynomial(spec, d);
  EXPECT_LT(*weighted.train.max_rel_error, *plain.train.max_rel_error);
  EXPECT_LT(*weighted.train.mean_rel_error, *plain.train.mean_rel_error);
  EXPECT_GT(*weighted.train.rmse, *plain.train.rmse);  // what it costs
  ASSERT_TRUE(weighted.train.press.has_value());
  // An exactly representable response is still recovered exactly.
  auto g = [](double n, double p, double b) { return 1.0 + n * b * 1e-3 * (1.0 + 0.01 * p); };
  const auto exact = fit_polynomial(spec, grid(4, g, "q_a_mean_lpm"));
  EXPECT_LT(*exact.train.max_rel_error, 1e-12);
  // A zero response cannot be weighted by 1/|y|.
  Dataset z = grid(4, g, "q_a_mean_lpm");
  z.columns[3][9] = 0.0;
  try {
    fit_polynomial(spec, z);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grid row 10, 'q_a_mean_lpm'"), std::string::npos)
        << e.what();
  }
}

TEST(Polynomial, GradientAndSiEvaluation) {
  const Truth truth(21);
  const auto fit =
      fit_polynomial(builtin_surrogate_spec("m1_mean"), grid(5, std::cref(truth), "m1_mean_nm"));
  const double x[3] = {1800.0, 11.0, 2.2};
  double g[3];
  const double v = fit.model.evaluate_with_gradient(x, g);
  EXPECT_DOUBLE_EQ(v, fit.model.evaluate(x));
  const double h[3] = {0.1, 1e-3, 1e-4};
  for (int k = 0; k < 3; ++k) {
    double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]};
    xp[k] += h[k];
    xm[k] -= h[k];
    EXPECT_NEAR(g[k], (fit.model.evaluate(xp) - fit.model.evaluate(xm)) / (2 * h[k]),
                1e-6 * (std::abs(g[k]) + 1e-3));
  }
  ASSERT_TRUE(fit.model.has_si());
  const double x_si[3] = {1800.0 * 2 * M_PI / 60.0, 11.0e5, 2.2 * M_PI / 180.0};
  EXPECT_NEAR(fit.model.evaluate_si(x_si), v, 1e-12);  // N m is SI already
}

// --- bad input --------------------------------------------------------------------------

Dataset small_grid() {
  return grid(
      4, [](double n, double p, double b) { return n / 1000 + p / 10 + b; }, "m1_mean_nm");
}

// The 27-term model of (8.18) on the small grid's response column.
PolynomialSpec quadratic_spec() {
  auto s = builtin_surrogate_spec("m1_amplitude");
  s.response = "m1_mean_nm";
  return s;
}

using test_support::error_of;

TEST(PolynomialBadInput, TooFewPoints) {
  const Dataset d = small_grid().subset({0, 1, 2, 3, 4, 5, 6, 7, 8, 9});
  const auto msg = error_of([&] { fit_polynomial(builtin_surrogate_spec("m1_mean"), d); });
  EXPECT_NE(msg.find("10 points for 64 coefficients"), std::string::npos) << msg;
}

TEST(PolynomialBadInput, NonFiniteNamesRowAndColumn) {
  Dataset d = small_grid();
  d.columns[1][5] = NAN;
  const auto msg = error_of([&] { fit_polynomial(builtin_surrogate_spec("m1_mean"), d); });
  EXPECT_NE(msg.find("grid row 6"), std::string::npos) << msg;
  EXPECT_NE(msg.find("p_out_bar"), std::string::npos) << msg;
  EXPECT_NE(msg.find("NaN"), std::string::npos) << msg;
  d.columns[1][5] = INFINITY;
  EXPECT_NE(
      error_of([&] { fit_polynomial(builtin_surrogate_spec("m1_mean"), d); }).find("infinite"),
      std::string::npos);
}

TEST(PolynomialBadInput, TooFewLevelsNamesTheVariable) {
  Dataset d = small_grid();
  for (auto& b : d.columns[2]) b = b > 3 ? 5.6 : 0.0;  // two beta levels, order 3 needs four
  const auto msg = error_of([&] { fit_polynomial(builtin_surrogate_spec("m1_mean"), d); });
  EXPECT_NE(msg.find("'beta_deg' takes 2 distinct value(s); order 3 needs at least 4"),
            std::string::npos)
      << msg;
}

TEST(PolynomialBadInput, ConstantVariableWithRoundOffIsConstant) {
  // A speed that is 1500 rpm in every case, up to round-off: scaled to [-1, 1] over its own
  // span it would look like four clean levels and fit "R^2 1".
  Dataset d = small_grid();
  for (int r = 0; r < d.rows(); ++r) d.columns[0][r] = 1500.0 * (1.0 + 1e-13 * (r % 4));
  const auto msg = error_of([&] { fit_polynomial(builtin_surrogate_spec("m1_mean"), d); });
  EXPECT_NE(msg.find("'speed_rpm' takes 1 distinct value(s) (constant, 1500)"), std::string::npos)
      << msg;
  for (auto& n : d.columns[0]) n = 1500.0;  // exactly constant
  EXPECT_NE(error_of([&] {
              fit_polynomial(builtin_surrogate_spec("m1_mean"), d);
            }).find("'speed_rpm' takes 1 distinct value(s)"),
            std::string::npos);
}

TEST(PolynomialBadInput, IllConditionedDesignNamesConditionAndThreshold) {
  // Bilinear model on points where beta follows pressure up to a 1e-9 wobble: full rank by the
  // pivot threshold, condition number far above kMaxDesignCondition.
  auto spec = builtin_surrogate_spec("m1_mean");
  for (auto& v : spec.variables) v.max_order = 1;
  Dataset d = grid(
      5, [](double n, double p, double) { return n / 1000 + p; }, "m1_mean_nm");
  for (int r = 0; r < d.rows(); ++r)
    d.columns[2][r] = 5.6 * (d.columns[1][r] - 2.0) / 18.0 + 2e-9 * ((r / 5) % 2 ? 1 : -1);
  const auto msg = error_of([&] { fit_polynomial(spec, d); });
  EXPECT_NE(msg.find("condition number"), std::string::npos) << msg;
  EXPECT_NE(msg.find("exceeds the threshold 1e+08"), std::string::npos) << msg;
}

TEST(Polynomial, ShippedDesignIsFarBelowTheConditionThreshold) {
  // The 4x4x4 full factorial of the shipped DOE, scaled: the margin fits/README.md states.
  const Dataset d = grid(
      4, [](double n, double p, double b) { return n / 1000 + p / 10 + b; }, "m1_mean_nm");
  const auto m1m = fit_polynomial(builtin_surrogate_spec("m1_mean"), d);
  const auto m1a = fit_polynomial(quadratic_spec(), d);
  std::cout << "scaled condition: m1_mean " << m1m.condition << ", m1_amplitude " << m1a.condition
            << "\n";
  EXPECT_LT(m1m.condition, 1e-4 * kMaxDesignCondition);
  EXPECT_LT(m1a.condition, 1e-4 * kMaxDesignCondition);
}

TEST(PolynomialBadInput, CollinearPointsNameTheVariables) {
  // beta tied to pressure: every point on the plane beta = 5.6 (p - 2)/18. Enough distinct
  // levels in each variable, but the design cannot separate beta terms from pressure terms.
  Dataset d = grid(
      5, [](double n, double p, double) { return n / 1000 + p; }, "m1_mean_nm");
  for (int r = 0; r < d.rows(); ++r) d.columns[2][r] = 5.6 * (d.columns[1][r] - 2.0) / 18.0;
  const auto msg = error_of([&] { fit_polynomial(builtin_surrogate_spec("m1_mean"), d); });
  EXPECT_NE(msg.find("do not determine every coefficient"), std::string::npos) << msg;
  EXPECT_NE(msg.find("beta_deg"), std::string::npos) << msg;
  EXPECT_NE(msg.find("p_out_bar"), std::string::npos) << msg;
  EXPECT_NE(msg.find("duplicate points"), std::string::npos) << msg;
}

TEST(PolynomialBadInput, DuplicatesThatKeepFullRankAreAWarning) {
  Dataset d = small_grid();
  std::vector<int> rows;
  for (int r = 0; r < d.rows(); ++r) rows.push_back(r);
  rows.push_back(10);  // a replicated run
  const auto fit = fit_polynomial(quadratic_spec(), d.subset(rows));
  bool found = false;
  for (const auto& w : fit.warnings)
    found = found || w.find("repeats the point") != std::string::npos;
  EXPECT_TRUE(found);
}

TEST(PolynomialBadInput, UnitMixUpsCaughtByRangeChecks) {
  Dataset d = small_grid();
  for (auto& b : d.columns[2]) b *= M_PI / 180.0;  // radians in a _deg column
  auto msg = error_of([&] { fit_polynomial(builtin_surrogate_spec("m1_mean"), d); });
  EXPECT_NE(msg.find("looks like radians"), std::string::npos) << msg;
  EXPECT_NE(msg.find("beta_deg"), std::string::npos) << msg;

  d = small_grid();
  for (auto& p : d.columns[1]) p *= 1e5;  // Pa in a _bar column
  msg = error_of([&] { fit_polynomial(builtin_surrogate_spec("m1_mean"), d); });
  EXPECT_NE(msg.find("looks like Pa"), std::string::npos) << msg;
  EXPECT_NE(msg.find("grid row 1, 'p_out_bar': 200000"), std::string::npos) << msg;
}

TEST(PolynomialBadInput, ExtrapolationIsAWarning) {
  const auto fit = fit_polynomial(quadratic_spec(), small_grid());
  Dataset v = small_grid().subset({0, 1});
  v.columns[2][1] = 6.5;  // beyond beta_max of the training box
  std::vector<std::string> warnings;
  const auto y = predict(fit.model, v, &warnings);
  ASSERT_EQ(y.size(), 2u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("outside the training range [0, 5.6] (extrapolation)"),
            std::string::npos)
      << warnings[0];
}

TEST(PolynomialBadInput, InvalidSpec) {
  auto s = builtin_surrogate_spec("q_a");
  s.nesting = {"speed_rpm", "beta_deg"};
  EXPECT_THROW(fit_polynomial(s, small_grid()), InputError);
  s = builtin_surrogate_spec("q_a");
  s.total_order->variables = {"temperature_C"};
  EXPECT_THROW(fit_polynomial(s, small_grid()), InputError);
  s = builtin_surrogate_spec("q_a");
  s.response = "q_missing_lpm";
  EXPECT_NE(error_of([&] { fit_polynomial(s, small_grid()); }).find("no column 'q_missing_lpm'"),
            std::string::npos);
}

}  // namespace
}  // namespace vdvp::fits

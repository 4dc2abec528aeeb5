#pragma once
// Nested polynomial regression (Eq. 8.17-8.19) from a general spec. A spec names the variables
// (argument order of evaluate()), a maximum order per variable, an optional total-order rule
// over a subset (Q_A*: i + j < 3 over n and beta) and the nesting order (outermost sum first),
// which fixes how terms are listed and labelled: c_ijk with i the order of the outermost
// variable. Predictors are centred and scaled to [-1, 1] over the training box for
// conditioning; the scaled polynomial spans the same space as the printed one, and the
// coefficients of the printed (unscaled) form are derived for presentation.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fits/dataset.hpp"
#include "fits/metrics.hpp"

namespace vdvp::fits {

struct PolyVariable {
  std::string name;  // dataset column, unit in the key (speed_rpm)
  std::string unit;  // rpm, bar, deg, ... (for the file and SI conversion)
  int max_order = 0;
};

struct TotalOrderRule {
  std::vector<std::string> variables;  // subset of the spec's variables
  int max_total = 0;                   // keep terms whose orders over the subset sum to <= this
};

struct PolynomialSpec {
  std::string name;           // m1_mean
  std::string response;       // dataset column: m1_mean_nm
  std::string response_unit;  // N m
  std::string equation;       // "8.17" (documentation)
  std::string symbol = "c";   // coefficient symbol for labels (c_ijk)
  std::vector<PolyVariable> variables;
  std::vector<std::string> nesting;  // variable names, outermost sum first; empty = variables
  std::optional<TotalOrderRule> total_order;
  // Least squares on relative residuals (weights 1/|y_i|): for a response spanning a decade
  // or more (Q_A* from 600 to 5500 rpm and 20 to 100 % displacement) whose acceptance is a
  // mean relative error. Needs |y_i| > 0 for every training point.
  bool relative_weights = false;

  static constexpr int kMaxVariables = 8;
  static constexpr int kMaxOrder = 12;
  // "" when valid, else the violated field and why.
  std::string IsValid() const;
  // Exponent tuples (in variable order) in nesting order: lexicographic over nesting.
  std::vector<std::vector<int>> terms() const;
  std::string describe() const;  // "speed_rpm^3 p_out_bar^3 beta_deg^3 (64 terms)"
};

class PolynomialModel {
 public:
  PolynomialModel() = default;
  // terms: exponents in variable order; centre/scale per variable (z = (x - centre) / scale);
  // coefficients of the scaled polynomial. Throws InputError (where) when inconsistent.
  PolynomialModel(PolynomialSpec spec, std::vector<std::vector<int>> terms,
                  std::vector<double> centre, std::vector<double> scale,
                  std::vector<double> coefficients, const std::string& where = "polynomial");

  // x in variable order and the variables' units. No allocation, no checks: for ODE RHS use.
  double evaluate(const double* x) const noexcept;
  double evaluate(std::span<const double> x) const noexcept { return evaluate(x.data()); }
  // Gradient with respect to x (variable units), into grad[num_variables()]; returns value.
  double evaluate_with_gradient(const double* x, double* grad) const noexcept;
  // x in SI (rad/s, Pa, rad, ...), result in SI (N m, m^3/s). Only when has_si().
  double evaluate_si(const double* x_si) const noexcept;
  bool has_si() const { return has_si_; }

  const PolynomialSpec& spec() const { return spec_; }
  int num_variables() const { return static_cast<int>(spec_.variables.size()); }
  int num_terms() const { return static_cast<int>(coef_.size()); }
  const std::vector<std::vector<int>>& terms() const { return terms_; }
  const std::vector<double>& centre() const { return centre_; }
  const std::vector<double>& scale() const { return scale_; }
  const std::vector<double>& coefficients() const { return coef_; }
  // Coefficients of the same terms in the unscaled variables (the printed c_ijk form).
  std::vector<double> unscaled_coefficients() const;
  // "c_012": indices in nesting order.
  std::string term_label(int t) const;
  // Training box, when known (set by the fit or the file): for extrapolation warnings.
  std::vector<double> box_min, box_max;

 private:
  using PowerTable = double[PolynomialSpec::kMaxVariables][PolynomialSpec::kMaxOrder + 1];
  // pw[v][k] = z_v^k for the scaled variables z_v of x, k up to the highest order used.
  void powers(const double* x, PowerTable& pw) const noexcept;

  PolynomialSpec spec_;
  std::vector<std::vector<int>> terms_;
  std::vector<double> centre_, scale_, coef_;
  std::vector<uint8_t> exps_;  // flat terms x variables, for evaluate()
  std::vector<double> inv_scale_, si_factor_;
  double response_si_ = 1.0;
  int max_order_ = 0;
  bool has_si_ = false;
};

struct PolynomialFit {
  PolynomialModel model;
  FitMetrics train;
  int rank = 0;
  double condition = 0.0;                           // of the scaled design matrix
  std::vector<double> fitted, residuals, leverage;  // per training row
  std::vector<std::string> warnings;
};

// Fits `spec` to the rows of `train`. Throws InputError for: a missing or non-finite column,
// out-of-range values (unit checks), fewer rows than terms, a variable with fewer distinct
// values than its order needs, and a rank-deficient design (naming the dependent terms and
// any duplicate points). Duplicated points that leave the design full rank are a warning.
PolynomialFit fit_polynomial(const PolynomialSpec& spec, const Dataset& train);

// Predictions of `model` at the rows of `d`; rows outside the model's training box add one
// warning each to `warnings` (extrapolation is reported, not refused).
std::vector<double> predict(const PolynomialModel& model, const Dataset& d,
                            std::vector<std::string>* warnings);

}  // namespace vdvp::fits

#pragma once
// Nested polynomial regression (Eq. 8.17-8.19) from a general spec (engine/surrogate.hpp, which
// also evaluates the fitted model). Predictors are centred and scaled to [-1, 1] over the
// training box for conditioning.
#include <string>
#include <vector>

#include "engine/surrogate.hpp"
#include "fits/dataset.hpp"
#include "fits/metrics.hpp"

namespace vdvp::fits {

// The evaluation side (spec, model) lives in the engine, which loads the coefficient file.
using engine::PolynomialModel;
using engine::PolynomialSpec;
using engine::PolyVariable;
using engine::TotalOrderRule;

struct PolynomialFit {
  PolynomialModel model;
  FitMetrics train;
  int rank = 0;
  double condition = 0.0;                           // of the scaled design matrix
  std::vector<double> fitted, residuals, leverage;  // per training row
  std::vector<std::string> warnings;
};

// The largest 2-norm condition number of the [-1, 1]-scaled (and weighted) design a fit accepts.
// The shipped 64-run DOE (4x4x4, scaled) gives 514 for M1M and 29 for M1A; Q_A*'s 1/Q weights
// make its value depend on the flows (83 on the test stand-in). Beyond 1e8 the coefficients
// keep fewer than half the digits of the data (fits/README.md).
inline constexpr double kMaxDesignCondition = 1e8;

// Fits `spec` to the rows of `train`. Throws InputError for: a missing or non-finite column,
// out-of-range values (unit checks), fewer rows than terms, a variable with fewer distinct
// values than its order needs (values closer than 1e-9 of the variable's magnitude count as
// one, so a constant speed with round-off noise is constant), a rank-deficient design (naming
// the dependent terms and any duplicate points) and a scaled design condition number above
// kMaxDesignCondition. Duplicated points that leave the design full rank are a warning.
PolynomialFit fit_polynomial(const PolynomialSpec& spec, const Dataset& train);

// Predictions of `model` at the rows of `d`; rows outside the model's training box add one
// warning each to `warnings` (extrapolation is reported, not refused).
std::vector<double> predict(const PolynomialModel& model, const Dataset& d,
                            std::vector<std::string>* warnings);

}  // namespace vdvp::fits

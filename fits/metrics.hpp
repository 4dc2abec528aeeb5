#pragma once
// Goodness-of-fit figures for a regression, on the training set (with leave-one-out from the
// hat matrix) and on an independent validation set. A figure that is undefined is empty, never
// NaN, and is written as JSON null: adjusted R^2 and PRESS when the fit is exactly determined
// (n == p: every leverage is 1, the fit interpolates and the training figures mean nothing).
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <optional>

namespace vdvp::fits {

struct FitMetrics {
  int n = 0;                             // points
  int p = 0;                             // fitted coefficients (0 for validation)
  bool exactly_determined = false;       // n == p: training figures are trivially perfect
  std::optional<double> r2;              // 1 - SSE/SST (undefined when SST == 0)
  std::optional<double> adj_r2;          // 1 - (1 - R^2)(n - 1)/(n - p), needs n > p
  std::optional<double> rmse;            // sqrt(SSE / n)
  std::optional<double> mean_rel_error;  // mean |e_i| / |y_i|, a fraction (0.05 = 5 %)
  std::optional<double> max_rel_error;
  int rel_error_excluded = 0;      // points with |y_i| <= 1e-9 max|y| left out of the above
  std::optional<double> press;     // sum (e_i / (1 - h_ii))^2, needs every h_ii < 1
  std::optional<double> loo_rmse;  // sqrt(PRESS / n)
  std::optional<double> q2;        // predicted R^2 = 1 - PRESS / SST
};

// Training metrics of a least-squares fit with p coefficients; `leverage` (h_ii) may be empty,
// which leaves the PRESS figures undefined.
FitMetrics training_metrics(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat, int p,
                            const Eigen::VectorXd& leverage);
// Metrics of predictions on points the fit did not see (R^2 about the validation mean).
FitMetrics validation_metrics(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat);

nlohmann::json to_json(const FitMetrics& m);

}  // namespace vdvp::fits

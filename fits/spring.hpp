#pragma once
// Bias spring rate (Sec. 6.3): the progressive law k(beta) = a - b tanh(c beta - d) (6.7) and
// the constant rate as the simpler alternative, fitted from (beta, k) points here and from
// stator step responses in fits/stator_step.hpp. SI inside (N/m, rad); the boundary and the
// engine JSON use N/mm and rad as the dissertation prints them.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/io/pump_io.hpp"
#include "engine/spring.hpp"
#include "fits/dataset.hpp"
#include "solvers/ipopt_nls.hpp"

namespace vdvp::fits {

enum class SpringKind { linear, progressive };
const char* to_string(SpringKind k);

inline engine::SpringModel::Kind engine_kind(SpringKind k) {
  return k == SpringKind::linear ? engine::SpringModel::Kind::kLinear
                                 : engine::SpringModel::Kind::kProgressive;
}

// Parameters theta, SI: linear [k N/m]; progressive [a N/m, b N/m, c 1/rad, d -]. Thin
// wrappers of engine::SpringModel (from_params(kind, theta).rate(beta), ...), where the law is.
int spring_num_params(SpringKind k);
double spring_rate(SpringKind k, const double* theta, double beta);
double spring_rate_dbeta(SpringKind k, const double* theta, double beta);
void spring_rate_dtheta(SpringKind k, const double* theta, double beta, double* out);

struct SpringFit {
  SpringKind kind = SpringKind::progressive;
  std::string data;                // "points" or "step responses"
  std::vector<std::string> names;  // a, b, c, d (+ C_S) or k (+ C_S)
  std::vector<double> params;      // SI
  std::vector<double> std_errors;  // SI; NaN where undefined
  bool std_errors_valid = false;
  std::vector<bool> at_bound;
  std::vector<double> residuals;  // data minus model: N/m (points) or rad (steps)
  int n = 0;                      // residuals
  int k = 0;                      // fitted parameters
  double rss = 0.0, rmse = 0.0;   // in the residuals' unit
  double aic = 0.0, bic = 0.0;    // n ln(RSS/n) + 2k, n ln(RSS/n) + k ln n
  std::string status;             // solver status
  int iterations = 0;
  bool ok = false;
};

// A SpringFit from a least-squares solution, with its fit statistics. A progressive law is
// reported in the engine's convention b >= 0 (the same law: (b, c, d) -> (-b, -c, -d)).
SpringFit spring_fit_from_nls(SpringKind kind, const std::string& data,
                              const std::vector<std::string>& names, const solvers::NlsResult& res);

struct SpringComparison {
  SpringFit progressive, linear;
  std::string preferred;  // "progressive" or "linear" by BIC
  std::string reason;
};

// Picks the model with the lower BIC; the simpler (linear) one unless BIC favours the
// progressive law by more than 2 (positive evidence).
void choose_spring_model(SpringComparison* c);

// From points: beta in rad, k in N/m (n >= 5 for the progressive law). Throws InputError for
// too few or non-finite points.
SpringComparison fit_spring_points(const std::vector<double>& beta_rad,
                                   const std::vector<double>& k_N_per_m,
                                   const std::string& where = "spring points");
// From a table with columns beta_deg and k_N_per_mm (range-checked for unit mix-ups).
SpringComparison fit_spring_points(const Dataset& d);

// The engine's spring JSON (engine::parse_spring): {"model":"progressive","a_N_per_mm",
// "b_N_per_mm","c_per_rad","d"} or {"model":"linear","k_N_per_mm"}, plus a "note".
nlohmann::json to_engine_json(const SpringFit& f, const std::string& note = "");
// Full report in boundary units (N/mm, 1/rad; residual RMSE in N/mm or deg).
nlohmann::json to_json(const SpringFit& f);
nlohmann::json to_json(const SpringComparison& c);

// Parity / residual CSV of a points fit: beta_deg, k_N_per_mm observed, both models' values
// and residuals.
void write_points_parity_csv(const SpringComparison& c, const std::vector<double>& beta_rad,
                             const std::vector<double>& k_N_per_m, const std::string& path);

}  // namespace vdvp::fits

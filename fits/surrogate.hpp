#pragma once
// Surrogates of the simplified plant (Sec. 8.2.2): M_1M (8.17), M_1A (8.18) and Q_A* (8.19)
// fitted to the full model's DOE results, checked against a validation study, and written as
// the coefficient file that engine/io/surrogate_io.hpp reads. Works on Datasets (a study's
// stored runs become one in fits/study_dataset.hpp).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fits/dataset.hpp"
#include "fits/metrics.hpp"
#include "fits/polynomial.hpp"

namespace vdvp::fits {

// m1_mean (8.17: speed 3, pressure 3, beta 3 -> 64 terms), m1_amplitude (8.18: 2, 2, 2 -> 27),
// q_a (8.19: speed 2, beta 2 with i + j < 3, pressure 3 -> 24; fitted on relative residuals,
// weights 1/Q). Variables speed_rpm, p_out_bar,
// beta_deg in that argument order for all three; responses m1_mean_nm, m1_amplitude_nm,
// q_a_mean_lpm.
std::vector<PolynomialSpec> builtin_surrogate_specs();
PolynomialSpec builtin_surrogate_spec(const std::string& name);  // throws InputError if unknown
// The columns the built-in specs read (variables then responses).
std::vector<std::string> surrogate_columns();
// The columns `specs` read: their variables (first-seen order), then their responses.
std::vector<std::string> surrogate_columns(const std::vector<PolynomialSpec>& specs);
// True when `specs` are the built-in ones (same definitions, same order).
bool are_builtin_specs(const std::vector<PolynomialSpec>& specs);

struct SurrogateFit {
  PolynomialFit fit;
  bool validated = false;
  FitMetrics validate;
  FitMetrics all;  // training and validation points together
  std::vector<double> validate_observed, validate_predicted;
  std::vector<std::string> warnings;  // fit warnings, then extrapolation warnings
};

// `validate` may be null. Errors as fit_polynomial, and an InputError naming the model when
// its validation R^2 is below zero; validation rows outside the training box are warnings.
SurrogateFit fit_surrogate(const PolynomialSpec& spec, const Dataset& train,
                           const Dataset* validate);

struct SurrogateProvenance {
  std::string database, train_study, validate_study;
  std::vector<int64_t> train_case_ids, validate_case_ids;
};

// The whole coefficient file (loadable by engine::load_surrogates).
// `custom_spec`: not the 8.17-8.19 specs, and the file's description says so (the built-in
// specs' file is byte for byte what it was before --spec existed).
nlohmann::json surrogate_file_json(const std::vector<SurrogateFit>& fits,
                                   const SurrogateProvenance& prov, bool custom_spec = false);
// The --json summary (DESIGN.md contract): {name: {train: {n, r2, rmse, mean_rel_error,
// max_rel_error, ...}, validate: {...} or null, all: {...}, warnings: [...]}, ...}.
nlohmann::json surrogate_summary_json(const std::vector<SurrogateFit>& fits);
std::string surrogate_summary_text(const std::vector<SurrogateFit>& fits);
// Parity / residual rows: model, response, unit, set (train|validate), where, case_id, observed,
// predicted, residual, leverage (train only). The header is the first line (no comment lines).
void write_parity_csv(const std::vector<SurrogateFit>& fits, const Dataset& train,
                      const Dataset* validate, const std::string& path);

}  // namespace vdvp::fits

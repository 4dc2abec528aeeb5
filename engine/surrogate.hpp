#pragma once
// Evaluation of the nested polynomial surrogates (Eq. 8.17-8.19) and the simplified plant's
// typed SI view of them (8.16-8.19). fits/ fits the polynomials and writes the coefficient file;
// engine/io/surrogate_io reads it into these structs. No file formats here.
//
// A spec names the variables (argument order of evaluate()), a maximum order per variable, an
// optional total-order rule over a subset (Q_A*: i + j < 3 over n and beta) and the nesting
// order (outermost sum first), which fixes how terms are listed and labelled: c_ijk with i the
// order of the outermost variable. Predictors are centred and scaled (z = (x - centre) / scale)
// for conditioning; the scaled polynomial spans the same space as the printed one, and the
// coefficients of the printed (unscaled) form are derived for presentation.
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vdvp::engine {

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
  // The same with the gradient in SI (e.g. N m per rad/s, per Pa, per rad).
  double evaluate_si_with_gradient(const double* x_si, double* grad_si) const noexcept;
  bool has_si() const { return has_si_; }
  // SI per unit of variable v and of the response (1 where the unit is not known).
  double si_factor(int v) const { return si_factor_[v]; }
  double response_si_factor() const { return response_si_; }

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
  // Nested Horner over a dense coefficient tensor (missing terms zero), when it is small: 63
  // multiply-adds for 8.17 instead of 64 products of 3 powers. Gradient in the scaled z.
  static constexpr int kMaxDense = 512;
  double horner(const double* z) const noexcept;
  double horner_gradient(const double* z, double* dz) const noexcept;
  std::vector<int> dims_;      // 1 + highest exponent per variable
  std::vector<double> dense_;  // row-major, last variable fastest; empty: the generic sum

  PolynomialSpec spec_;
  std::vector<std::vector<int>> terms_;
  std::vector<double> centre_, scale_, coef_;
  std::vector<uint8_t> exps_;  // flat terms x variables, for evaluate()
  std::vector<double> inv_scale_, si_factor_;
  double response_si_ = 1.0;
  int max_order_ = 0;
  bool has_si_ = false;
};

// The spec format of `vdvp fit surrogate --spec` (fits/README.md): one object or a list, each
//   {"response": "q_a_mean_lpm", "variables": {"speed_rpm": 3, "p_out_bar": 2},
//    "total_order": 4, "weights": "relative"}
// with optional "name" (default: the response), "equation", "symbol", "description",
// "response_unit" and "units" (default: from the name's suffix, unit_of_column), "nesting", and
// "total_order" as an integer (over every variable) or {"variables": [...], "max_total": N}.
// The variables' argument order is their order in the text. Throws InputError naming `where`,
// the spec's index and the key for malformed JSON, unknown keys, a degree that is not an
// integer 0..12, a spec PolynomialSpec::IsValid refuses, or two specs of one name.
std::vector<PolynomialSpec> surrogate_specs_from_text(const std::string& json_text,
                                                      const std::string& where);
// The unit a boundary column name carries in its suffix (speed_rpm: rpm, p_out_bar: bar,
// q_a_mean_lpm: L/min, m1_mean_nm: N m, temperature_C: degC, air_fraction: -); "" if none.
std::string unit_of_column(const std::string& name);
// Same model definition (names, units, orders, nesting, total-order rule, weighting).
bool same_spec(const PolynomialSpec& a, const PolynomialSpec& b);

// The simplified plant's polynomials (Sec. 8.2.2): m1_mean (8.17, n^3 p^3 beta^3), m1_amplitude
// (8.18, orders 2, 2, 2) and q_a (8.19, n^2 p^3 beta^2 with i + j < 3 over n and beta). Their one
// source is the shipped spec file studies/doe/surrogate-spec.json, embedded into the library at
// build time. `vdvp fit surrogate` fits them by default (fits/surrogate.hpp) and the plant
// refuses a coefficient file of other orders (control/simplified_plant.hpp).
std::vector<PolynomialSpec> plant_surrogate_specs();

// The polynomials of one coefficient file, by name (m1_mean, m1_amplitude, q_a).
class SurrogateModel {
 public:
  bool has(const std::string& name) const { return models_.count(name) > 0; }
  // Throws InputError naming the source and the models it has when `name` is absent.
  const PolynomialModel& model(const std::string& name) const;
  std::vector<std::string> names() const;
  // Model `name` at x (its variables' order and units; for the built-in surrogates
  // speed_rpm, p_out_bar, beta_deg). Looks the name up: hold model(name) in hot loops.
  double evaluate(const std::string& name, std::span<const double> x) const;
  // The file (or other origin) the models came from, for messages.
  const std::string& source() const { return source_; }
  void set_source(std::string s) { source_ = std::move(s); }

  void add(const PolynomialModel& m) { models_[m.spec().name] = m; }

 private:
  std::map<std::string, PolynomialModel> models_;
  std::string source_;
};

// The simplified plant's surrogates in SI (Sec. 8.2.2): M_1M (8.17), M_1A (8.18) and Q_A*
// (8.19) at shaft speed omega [rad/s], outlet gauge pressure p_A,g [Pa] and stator angle
// beta [rad]. Sign convention: the file's M_1 is the engine's (moments on the stator positive
// when they increase beta, as in (6.1) and engine/stator.hpp's StatorLoad::m_1), so a plant adds
// m1_star() to the stator moment; (8.14) prints the same moment as "- M_1^*".
class PlantSurrogates {
 public:
  // Value and gradient with respect to (omega, p_A,g, beta), all SI.
  struct Eval {
    double value = 0, d_omega = 0, d_p = 0, d_beta = 0;
  };

  PlantSurrogates() = default;
  // Needs models m1_mean, m1_amplitude and q_a, each of exactly the variables speed_rpm,
  // p_out_bar, beta_deg (any order) with units of speed, pressure and angle, responses in
  // N m, N m and a flow unit. InputError naming s.source() otherwise.
  explicit PlantSurrogates(const SurrogateModel& s);

  double m1_mean(double omega_rad_s, double p_out_gauge_Pa, double beta_rad) const noexcept;
  double m1_amplitude(double omega_rad_s, double p_out_gauge_Pa, double beta_rad) const noexcept;
  double q_a(double omega_rad_s, double p_out_gauge_Pa, double beta_rad) const noexcept;  // m^3/s
  Eval m1_mean_grad(double omega_rad_s, double p_out_gauge_Pa, double beta_rad) const noexcept;
  Eval m1_amplitude_grad(double omega_rad_s, double p_out_gauge_Pa, double beta_rad) const noexcept;
  Eval q_a_grad(double omega_rad_s, double p_out_gauge_Pa, double beta_rad) const noexcept;
  // M_1^* of (8.16): M_1M + M_1A sin(n_dc omega t); the dissertation's sin(7 pi n t / 30) with
  // n in rpm is n_dc = 7 chambers passing per revolution.
  double m1_star(double omega_rad_s, double p_out_gauge_Pa, double beta_rad, double t_s,
                 int n_dc) const noexcept;

  // True when the point lies in every model's training box (1e-9 of the span as tolerance);
  // a model without a stored box does not restrict it. Outside, the polynomials extrapolate.
  bool inside_box(double omega_rad_s, double p_out_gauge_Pa, double beta_rad) const noexcept;
  // The common box in SI, order (omega, p, beta); +-infinity where no model has a bound.
  const double* box_min_si() const { return lo_; }
  const double* box_max_si() const { return hi_; }

  const PolynomialModel& m1_mean_model() const { return models_[kM1Mean]; }
  const PolynomialModel& m1_amplitude_model() const { return models_[kM1Amplitude]; }
  const PolynomialModel& q_a_model() const { return models_[kQa]; }

 private:
  enum Which { kM1Mean = 0, kM1Amplitude = 1, kQa = 2 };
  double value(Which w, double omega, double p, double beta) const noexcept;
  Eval grad(Which w, double omega, double p, double beta) const noexcept;

  PolynomialModel models_[3];
  // slot_[w][k]: where (omega, p, beta)[k] goes in model w's argument list.
  int slot_[3][3] = {{0, 1, 2}, {0, 1, 2}, {0, 1, 2}};
  double lo_[3] = {0, 0, 0}, hi_[3] = {0, 0, 0};
};

}  // namespace vdvp::engine

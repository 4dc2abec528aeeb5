#include "fits/surrogate.hpp"

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "common/error.hpp"
#include "engine/io/surrogate_io.hpp"

namespace vdvp::fits {

namespace {

std::string pct(const std::optional<double>& v) {
  if (!v) return "n/a";
  std::ostringstream os;
  os << std::fixed << std::setprecision(2) << 100.0 * *v << " %";
  return os.str();
}

std::string num(const std::optional<double>& v, int prec = 5) {
  if (!v) return "n/a";
  std::ostringstream os;
  os << std::setprecision(prec) << *v;
  return os.str();
}

std::string csv_safe(std::string s) {
  for (auto& c : s)
    if (c == ',') c = ';';
  return s;
}

// "Eq. 8.17" for the built-in models; "custom spec" for a spec without an equation.
std::string label(const PolynomialSpec& s) {
  return s.equation.empty() ? "custom spec" : "Eq. " + s.equation;
}

}  // namespace

// The specs live with the plant that evaluates them (engine/surrogate.hpp), so the fit and the
// plant's check cannot drift apart.
std::vector<PolynomialSpec> builtin_surrogate_specs() { return engine::plant_surrogate_specs(); }

PolynomialSpec builtin_surrogate_spec(const std::string& name) {
  for (const auto& s : builtin_surrogate_specs())
    if (s.name == name) return s;
  throw InputError("surrogate",
                   "unknown built-in model '" + name + "' (m1_mean, m1_amplitude, q_a)");
}

std::vector<std::string> surrogate_columns() {
  return surrogate_columns(builtin_surrogate_specs());
}

std::vector<std::string> surrogate_columns(const std::vector<PolynomialSpec>& specs) {
  std::vector<std::string> vars, resp;
  auto add = [](std::vector<std::string>& to, const std::string& n) {
    if (std::find(to.begin(), to.end(), n) == to.end()) to.push_back(n);
  };
  for (const auto& s : specs)
    for (const auto& v : s.variables) add(vars, v.name);
  for (const auto& s : specs)
    if (std::find(vars.begin(), vars.end(), s.response) == vars.end()) add(resp, s.response);
  vars.insert(vars.end(), resp.begin(), resp.end());
  return vars;
}

bool are_builtin_specs(const std::vector<PolynomialSpec>& specs) {
  const auto b = builtin_surrogate_specs();
  if (specs.size() != b.size()) return false;
  for (size_t i = 0; i < b.size(); ++i)
    if (!engine::same_spec(specs[i], b[i])) return false;
  return true;
}

SurrogateFit fit_surrogate(const PolynomialSpec& spec, const Dataset& train,
                           const Dataset* validate) {
  SurrogateFit out;
  out.fit = fit_polynomial(spec, train);
  out.warnings = out.fit.warnings;
  const auto& y_train = train.column(spec.response);
  std::vector<double> y_all(y_train.begin(), y_train.end());
  std::vector<double> f_all = out.fit.fitted;
  if (validate != nullptr) {
    const auto& yv = validate->column(spec.response);
    require_finite(*validate, {spec.response});
    for (const auto& rule : default_range_rules({spec.response})) check_range(*validate, rule);
    out.validate_predicted = predict(out.fit.model, *validate, &out.warnings);
    out.validate_observed.assign(yv.begin(), yv.end());
    out.validated = true;
    out.validate = validation_metrics(
        Eigen::Map<const Eigen::VectorXd>(out.validate_observed.data(), validate->rows()),
        Eigen::Map<const Eigen::VectorXd>(out.validate_predicted.data(), validate->rows()));
    // Worse than predicting the validation mean: the model is wrong there, whatever its
    // training figures say (an exactly determined fit always looks perfect on its points).
    if (out.validate.r2 && *out.validate.r2 < 0.0) {
      std::ostringstream os;
      os << std::setprecision(4) << *out.validate.r2;
      throw InputError(validate->source, "model " + spec.name + " (" + label(spec) +
                                             "): validation R^2 " + os.str() +
                                             " < 0, worse than the validation mean; not stored");
    }
    y_all.insert(y_all.end(), yv.begin(), yv.end());
    f_all.insert(f_all.end(), out.validate_predicted.begin(), out.validate_predicted.end());
  }
  const Eigen::Map<const Eigen::VectorXd> ya(y_all.data(), y_all.size()),
      fa(f_all.data(), f_all.size());
  out.all = validation_metrics(ya, fa);
  return out;
}

nlohmann::json surrogate_file_json(const std::vector<SurrogateFit>& fits,
                                   const SurrogateProvenance& prov, bool custom_spec) {
  nlohmann::json models = nlohmann::json::object();
  for (const auto& f : fits) {
    nlohmann::json m = engine::to_json(f.fit.model);
    m["rank"] = f.fit.rank;
    m["condition"] = f.fit.condition;
    m["metrics"] = {{"train", to_json(f.fit.train)},
                    {"validate", f.validated ? to_json(f.validate) : nlohmann::json(nullptr)},
                    {"all", to_json(f.all)}};
    m["warnings"] = f.warnings;
    models[f.fit.model.spec().name] = m;
  }
  return {{"format", engine::kSurrogateFormat},
          {"version", engine::kSurrogateFormatVersion},
          {"description",
           std::string(custom_spec ? "Polynomial surrogates of the full model's outputs "
                                     "(vdvp fit surrogate --spec; each model's variables, "
                                     "orders, total-order rule, weighting and training "
                                     "box are its spec)."
                                   : "Surrogates of the simplified plant (Sec. 8.2.2, Eq. "
                                     "8.17-8.19).") +
               " Evaluate a model as "
               "y = sum_t coefficient_t * prod_v z_v^exponents_t[v] with z_v = (x_v - centre_v) / "
               "scale_v, x in the variables' units; coefficient_unscaled holds the same terms in "
               "the raw variables (the printed c_ijk form, ill-conditioned: for reading only)."},
          {"created_by", "vdvp fit surrogate"},
          {"database", prov.database},
          {"train_study", prov.train_study},
          {"validate_study", prov.validate_study},
          {"train_case_ids", prov.train_case_ids},
          {"validate_case_ids", prov.validate_case_ids},
          {"models", models}};
}

nlohmann::json surrogate_summary_json(const std::vector<SurrogateFit>& fits) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& f : fits)
    j[f.fit.model.spec().name] = {
        {"equation", f.fit.model.spec().equation},
        {"terms", f.fit.model.num_terms()},
        {"train", to_json(f.fit.train)},
        {"validate", f.validated ? to_json(f.validate) : nlohmann::json(nullptr)},
        {"all", to_json(f.all)},
        {"condition", f.fit.condition},
        {"warnings", f.warnings}};
  return j;
}

std::string surrogate_summary_text(const std::vector<SurrogateFit>& fits) {
  std::ostringstream os;
  for (const auto& f : fits) {
    const auto& s = f.fit.model.spec();
    os << s.name << " (" << label(s) << ", " << f.fit.model.num_terms() << " terms, condition "
       << num(f.fit.condition, 3) << ")\n";
    const auto& t = f.fit.train;
    os << "  train     n " << t.n << "  R2 " << num(t.r2) << "  adj R2 " << num(t.adj_r2)
       << "  RMSE " << num(t.rmse, 4) << " " << s.response_unit << "  mean rel "
       << pct(t.mean_rel_error) << "  max rel " << pct(t.max_rel_error) << "  LOO RMSE "
       << num(t.loo_rmse, 4) << (t.exactly_determined ? "  [exactly determined]" : "") << "\n";
    if (f.validated) {
      const auto& v = f.validate;
      os << "  validate  n " << v.n << "  R2 " << num(v.r2) << "  RMSE " << num(v.rmse, 4) << " "
         << s.response_unit << "  mean rel " << pct(v.mean_rel_error) << "  max rel "
         << pct(v.max_rel_error) << "\n";
      os << "  all       n " << f.all.n << "  R2 " << num(f.all.r2) << "\n";
    }
    for (const auto& w : f.warnings) os << "  warning: " << w << "\n";
  }
  return os.str();
}

void write_parity_csv(const std::vector<SurrogateFit>& fits, const Dataset& train,
                      const Dataset* validate, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot write parity CSV");
  // No comment line above the header, so pandas.read_csv and spreadsheets read it as it is; the
  // response and its unit are columns.
  out << "model,response,unit,set,where,case_id,observed,predicted,residual,leverage\n";
  out << std::setprecision(12);
  for (const auto& f : fits) {
    const std::string name = f.fit.model.spec().name + "," + f.fit.model.spec().response + "," +
                             csv_safe(f.fit.model.spec().response_unit);
    const auto& y = train.column(f.fit.model.spec().response);
    for (int r = 0; r < train.rows(); ++r)
      out << name << ",train," << csv_safe(train.row_where[r]) << ","
          << (train.case_ids.empty() ? -1 : train.case_ids[r]) << "," << y[r] << ","
          << f.fit.fitted[r] << "," << f.fit.residuals[r] << "," << f.fit.leverage[r] << "\n";
    if (validate == nullptr || !f.validated) continue;
    for (int r = 0; r < validate->rows(); ++r)
      out << name << ",validate," << csv_safe(validate->row_where[r]) << ","
          << (validate->case_ids.empty() ? -1 : validate->case_ids[r]) << ","
          << f.validate_observed[r] << "," << f.validate_predicted[r] << ","
          << f.validate_observed[r] - f.validate_predicted[r] << ",\n";
  }
  if (!out) throw InputError(path, "write failed");
}

}  // namespace vdvp::fits

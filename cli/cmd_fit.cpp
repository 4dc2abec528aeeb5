// vdvp fit surrogate | spring | leakage | synthetic: the regressions of fits/ from the command
// line. Each writes the file the next stage reads (coefficient file, engine spring or leakage
// JSON) and prints a readable summary, or a JSON report with --json.
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <numbers>
#include <sstream>

#include "cli/commands.hpp"
#include "common/error.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/io/surrogate_io.hpp"
#include "engine/pump.hpp"
#include "fits/leakage.hpp"
#include "fits/output_file.hpp"
#include "fits/spring.hpp"
#include "fits/stator_step.hpp"
#include "fits/study_dataset.hpp"
#include "fits/surrogate.hpp"
#include "fits/synthetic.hpp"
#include "results/store.hpp"

namespace vdvp::cli {
namespace {

// Through `<path>.tmp.<pid>`, fsync and rename: a kill never leaves a truncated file.
void write_json(const std::string& path, const nlohmann::json& j,
                const std::function<void()>& before_rename = {}) {
  fits::write_file_atomic(path, j.dump(2) + "\n", before_rename);
}

std::string g(double v, int prec = 5) {
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}

// --- surrogate ------------------------------------------------------------------------------

struct SurrogateArgs {
  std::string db, train, validate, out, parity, spec;
  bool json = false, no_store = false;
};

int run_surrogate(const SurrogateArgs& a) {
  // The spec first: a bad spec is refused before the database is opened.
  const std::vector<fits::PolynomialSpec> specs =
      a.spec.empty() ? fits::builtin_surrogate_specs() : engine::load_surrogate_specs(a.spec);
  const bool custom = !fits::are_builtin_specs(specs);
  const std::vector<std::string> columns = fits::surrogate_columns(specs);
  std::vector<std::string> notes;
  results::StoreOptions so;
  so.must_exist = true;  // a mistyped --db is exit 2, not a new empty database
  results::Store store(a.db, so);
  const fits::Dataset train = fits::study_dataset(store, a.train, columns, &notes);
  std::unique_ptr<fits::Dataset> val;
  if (!a.validate.empty())
    val = std::make_unique<fits::Dataset>(fits::study_dataset(store, a.validate, columns, &notes));
  else
    notes.push_back(custom ? "no --validate study: the fits are judged on their training "
                             "points only"
                           : "no --validate study: the exactly determined M1M fit cannot be "
                             "judged");
  for (const auto& n : notes) std::cerr << "vdvp fit: warning: " << n << "\n";

  // Every model is fitted and checked before anything is written or stored: one that would lie
  // (constant or collinear variable, ill-conditioned design, validation R^2 < 0) is exit 2.
  std::vector<fits::SurrogateFit> fits;
  for (const auto& spec : specs) fits.push_back(fits::fit_surrogate(spec, train, val.get()));

  fits::SurrogateProvenance prov{store.path(), a.train, a.validate, train.case_ids,
                                 val ? val->case_ids : std::vector<int64_t>{}};
  const nlohmann::json file = fits::surrogate_file_json(fits, prov, custom);
  // Ordering (a kill at any point): 1. the complete file is written and fsynced under a
  // temporary name (killed here: old file, no row, at most a stray .tmp); 2. the fits row and
  // its case links are committed in one transaction (killed before COMMIT: SQLite rolls it
  // back, old state); 3. rename(2) puts the file in place atomically (new row and new file).
  // The one window, between COMMIT and rename, leaves the new row, which holds the whole
  // file's JSON, beside the old file and the complete .tmp: nothing is truncated or lost. The
  // next fit written to the same --out removes such a stray .tmp (fits/output_file.hpp).
  int64_t fit_id = -1;
  write_json(a.out, file, [&] {
    if (a.no_store) return;
    std::vector<int64_t> ids = train.case_ids;
    if (val) ids.insert(ids.end(), val->case_ids.begin(), val->case_ids.end());
    fit_id = store.insert_fit("surrogate", a.train, a.validate, file.dump(), ids);
  });
  if (!a.parity.empty()) fits::write_parity_csv(fits, train, val.get(), a.parity);
  if (a.json) {
    std::cout << fits::surrogate_summary_json(fits).dump(2) << "\n";
  } else {
    std::cout << "surrogates from study '" << a.train << "' (" << train.rows() << " cases)"
              << (val ? ", validated on '" + a.validate + "' (" + std::to_string(val->rows()) +
                            " cases)"
                      : "")
              << "\n"
              << fits::surrogate_summary_text(fits) << "wrote " << a.out
              << (fit_id >= 0 ? "; stored as fit " + std::to_string(fit_id) + " in " + a.db : "")
              << "\n";
  }
  return 0;
}

// --- spring ---------------------------------------------------------------------------------

struct SpringArgs {
  std::string points, out, pump, parity, model = "progressive";
  std::vector<std::string> steps;
  double m1_nm = 0.0;
  int substeps = 4;
  bool json = false, fit_damping = false;
};

std::string spring_text(const fits::SpringFit& f) {
  std::ostringstream os;
  const bool steps = f.data != "points";
  os << "  " << std::left << std::setw(12) << fits::to_string(f.kind);
  for (size_t j = 0; j < f.params.size(); ++j) {
    const std::string& n = f.names[j];
    const bool rate = n == "a" || n == "b" || n == "k";
    const double s = rate ? 1e-3 : 1.0;
    os << n << " = " << g(f.params[j] * s)
       << (f.std_errors_valid ? " +- " + g(f.std_errors[j] * s, 2) : "")
       << (rate         ? " N/mm"
           : n == "c"   ? " 1/rad"
           : n == "C_S" ? " kg m^2/s"
                        : "")
       << (f.at_bound[j] ? " [at bound]" : "") << "   ";
  }
  os << "\n               RMSE "
     << (steps ? g(f.rmse * 180.0 / std::numbers::pi) + " deg" : g(f.rmse * 1e-3) + " N/mm")
     << "  AIC " << g(f.aic, 7) << "  BIC " << g(f.bic, 7) << "  (" << f.status << ", n " << f.n
     << ")\n";
  return os.str();
}

int run_spring(const SpringArgs& a) {
  if (a.points.empty() == a.steps.empty())
    throw InputError("vdvp fit spring", "give either --points FILE or --steps FILE (repeatable)");
  fits::SpringComparison c;
  std::string source;
  if (!a.points.empty()) {
    const fits::Dataset d = fits::read_csv(a.points);
    c = fits::fit_spring_points(d);
    source = a.points;
    if (!a.parity.empty()) {
      std::vector<double> beta, k;
      for (int r = 0; r < d.rows(); ++r) {
        beta.push_back(d.column("beta_deg")[r] * std::numbers::pi / 180.0);
        k.push_back(d.column("k_N_per_mm")[r] * 1e3);
      }
      fits::write_points_parity_csv(c, beta, k, a.parity);
    }
  } else {
    fits::StatorParams s;  // the reference pump unless --pump
    if (!a.pump.empty()) {
      const engine::Pump p = engine::load_pump(a.pump);
      s = fits::stator_params_from(p.adjustment, p.geometry.beta_min, p.geometry.beta_max);
    }
    std::vector<fits::StepRecord> records;
    for (const auto& f : a.steps)
      records.push_back(fits::step_record_from(fits::read_csv(f), a.m1_nm));
    fits::StepFitOptions o;
    o.fit_damping = a.fit_damping;
    o.sim.substeps = a.substeps;
    c = fits::fit_spring_steps(records, s, o);
    for (const auto& f : a.steps) source += (source.empty() ? "" : ", ") + f;
    if (!a.parity.empty()) fits::write_steps_parity_csv(records, s, c, o, a.parity);
  }
  const std::string chosen = a.model == "auto" ? c.preferred : a.model;
  const fits::SpringFit& f = chosen == "linear" ? c.linear : c.progressive;
  if (!f.ok) throw SolverError("the " + chosen + " spring fit did not converge (" + f.status + ")");
  const std::string rmse = f.data == "points" ? g(f.rmse * 1e-3) + " N/mm"
                                              : g(f.rmse * 180.0 / std::numbers::pi) + " deg";
  write_json(a.out, fits::to_engine_json(f, "vdvp fit spring from " + source + " (" + f.data +
                                                ", RMSE " + rmse + ")"));
  if (a.json) {
    nlohmann::json j = fits::to_json(c);
    j["written"] = chosen;
    j["out"] = a.out;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "spring rate from " << c.progressive.data << " (" << source << ")\n"
              << spring_text(c.progressive) << spring_text(c.linear)
              << "  preferred: " << c.preferred << " (" << c.reason << ")\nwrote the " << chosen
              << " law to " << a.out << "\n";
  }
  return 0;
}

// --- leakage --------------------------------------------------------------------------------

struct LeakageArgs {
  std::string points, out, parity;
  bool json = false, two_stage = false;
};

int run_leakage(const LeakageArgs& a) {
  const fits::Dataset d = fits::read_csv(a.points, {"path"});
  fits::LeakageOptions o;
  o.joint_refine = !a.two_stage;
  const auto f = fits::fit_leakage(d, o);
  write_json(a.out, fits::to_engine_json(f, "vdvp fit leakage from " + a.points +
                                                " (L/min, bar, cP as Eq. 6.14-6.19)"));
  if (!a.parity.empty()) fits::write_parity_csv(f, d, a.parity);
  if (a.json) {
    std::cout << fits::to_json(f).dump(2) << "\n";
    return 0;
  }
  const auto& c = f.coefficients;
  std::cout << "leakage from " << a.points << "\n";
  if (f.has_pivot) {
    std::cout << "  pivot (6.14): c1 = " << g(c.c1[0], 4) << " L^3 + " << g(c.c1[1], 4) << " L^2 + "
              << g(c.c1[2], 4) << " L + " << g(c.c1[3], 4)
              << "  (L = log10 mu_cP)\n                c2 = " << g(c.c2[0], 4) << " mu^2 + "
              << g(c.c2[1], 4) << " mu + " << g(c.c2[2], 4) << "\n";
    for (size_t k = 0; k < f.pivot.per_viscosity.size(); ++k) {
      const auto& v = f.pivot.per_viscosity[k];
      std::cout << "    mu " << std::setw(6) << g(v.mu_cP, 4) << " cP  n " << v.n << "  R_t "
                << g(v.R_t, 4) << "  R_l " << g(v.R_l, 4) << "  R2 (6.13) " << g(v.r2_flow, 6)
                << "  R2 (6.14) " << g(f.pivot.r2_model[k], 6) << "\n";
    }
    std::cout << "    mean R2 " << g(f.pivot.r2_model_mean, 6) << ", overall R2 "
              << g(f.pivot.r2_overall, 6) << ", RMSE " << g(f.pivot.rmse_lpm, 3) << " L/min; "
              << f.pivot.method << "\n";
  }
  if (f.has_case_drain)
    std::cout << "  case drain (6.17): c3 = " << g(c.c3) << ", c4 = " << g(c.c4) << "  R2 "
              << g(f.case_drain.r2, 6) << ", c3 spread over viscosities "
              << g(100 * f.case_drain.c3_spread, 3) << " %\n";
  for (const auto& w : f.warnings) std::cout << "  warning: " << w << "\n";
  std::cout << "wrote " << a.out << "\n";
  return 0;
}

// --- synthetic ------------------------------------------------------------------------------

struct SyntheticArgs {
  std::string kind, out;
  uint64_t seed = 1;
  double noise = -1.0;  // < 0: the kind's default
};

int run_synthetic(const SyntheticArgs& a) {
  const std::string gen =
      "generated by: vdvp fit synthetic " + a.kind + " --seed " + std::to_string(a.seed);
  if (a.kind == "leakage") {
    fits::LeakageDesign des;
    if (a.noise >= 0) des.noise_rel = a.noise;
    fits::write_csv(
        fits::synthetic_leakage(fits::LeakageCoefficients{}, des, a.seed), a.out,
        "SYNTHETIC / RECONSTRUCTED: not CFD results. The dissertation's pivot and case-drain CFD\n"
        "points (Figs. 54, 55) exist only as figures; these points are generated from its fitted\n"
        "model, Eq. 6.14-6.16 (pivot) and 6.17-6.19 (case drain), at 5-180 cP (Sec. 6.5), with\n"
        "relative scatter " +
            g(des.noise_rel) + " in q_lpm. Units: dp_bar, q_lpm, mu_cP.\n" + gen,
        10);
  } else if (a.kind == "spring-points") {
    const fits::StatorParams s;
    fits::write_csv(
        fits::synthetic_spring_points(fits::SpringKind::progressive, fits::eq67_theta(), 25,
                                      s.beta_min, s.beta_max, a.noise >= 0 ? a.noise : 0.1, a.seed),
        a.out,
        "SYNTHETIC / RECONSTRUCTED: the dissertation's spring-rate points (Sec. 6.3, Fig. 50) are\n"
        "not published; these follow Eq. 6.7, k = 34.5 - 3.5 tanh(60 beta - 4.08) N/mm (beta in\n"
        "rad), over 0..5.6 deg with N(0, " +
            g(a.noise >= 0 ? a.noise : 0.1) + " N/mm) scatter.\n" + gen,
        10);
  } else if (a.kind == "steps") {
    const fits::StatorParams s;
    fits::StepProgram pr = fits::shipped_step_program();
    if (a.noise >= 0) pr.noise_deg = a.noise;
    const auto rec = fits::synthetic_step_record(s, fits::SpringKind::progressive,
                                                 fits::eq67_theta(), pr, a.seed);
    fits::write_csv(
        fits::step_record_table(rec), a.out,
        "SYNTHETIC: a stator step-response record like those of Sec. 6.1 (Fig. 49), simulated\n"
        "with Eq. 6.1-6.2 for the reference pump (b_L 90 mm, l_f - l_0 12.8 mm, I_S 1.03e-3\n"
        "kg m^2, C_S 7.66 kg m^2/s, tau_RC -1e-4 m^3, beta 0..5.6 deg), spring Eq. 6.7,\n"
        "M_1 = " +
            g(pr.m1_Nm) + " N m, p_SC = 0, control pressure plateaus of " + g(pr.hold_s) +
            " s joined by a " + g(pr.lag_s * 1e3) + " ms lag, sampled at 2 kHz,\nbeta with N(0, " +
            g(pr.noise_deg) +
            " deg) LVDT noise. Columns: t_s, p_D_bar (gauge), beta_deg, m1_nm.\n" + gen,
        9);
  } else {
    throw InputError("vdvp fit synthetic",
                     "unknown kind '" + a.kind + "' (leakage, spring-points, steps)");
  }
  std::cout << "wrote " << a.out << "\n";
  return 0;
}

std::function<int()> setup(CLI::App& sub) {
  sub.require_subcommand(1);
  auto sa = std::make_shared<SurrogateArgs>();
  CLI::App* s = sub.add_subcommand(
      "surrogate",
      "fit M1M (8.17), M1A (8.18) and Q_A* (8.19), or the polynomials of --spec, to a study's "
      "done cases");
  s->add_option("--db", sa->db, "results database")->required();
  s->add_option("--train", sa->train, "training study (e.g. the 64-run DOE)")->required();
  s->add_option("--validate", sa->validate, "validation study (e.g. its 32 random points)");
  s->add_option("--out", sa->out, "coefficient file to write (format in fits/README.md)")
      ->required();
  s->add_option("--spec", sa->spec,
                "polynomial spec file: one object or a list of {\"response\": R, "
                "\"variables\": {NAME: MAX_DEGREE, ...}, \"total_order\": N, \"weights\": "
                "\"relative\"} over the study's factors or outputs (default: the 8.17-8.19 specs "
                "of studies/doe/surrogate-spec.json)");
  s->add_option("--parity-csv", sa->parity, "write observed/predicted/residual per case");
  s->add_flag("--json", sa->json,
              "print {model: {train: {n, r2, rmse, mean_rel_error, max_rel_error, ...}, "
              "validate: {...}}}");
  s->add_flag("--no-store", sa->no_store, "do not record the fit in the database");

  auto sp = std::make_shared<SpringArgs>();
  CLI::App* p = sub.add_subcommand(
      "spring", "fit the spring rate (6.7) and a constant rate from points or step responses");
  p->add_option("--points", sp->points, "CSV with beta_deg, k_N_per_mm");
  p->add_option("--steps", sp->steps,
                "stator step-response CSV with t_s, p_D_bar, beta_deg [, m1_nm] (repeatable)");
  p->add_option("--out", sp->out, "engine spring JSON to write")->required();
  p->add_option("--model", sp->model, "law to write: progressive, linear or auto (by BIC)")
      ->check(CLI::IsMember({"progressive", "linear", "auto"}))
      ->capture_default_str();
  p->add_option("--pump", sp->pump,
                "pump JSON for the stator parameters (default: the reference pump's)");
  p->add_option("--m1-nm", sp->m1_nm, "constant M_1 when a record has no m1_nm column")
      ->capture_default_str();
  p->add_option("--substeps", sp->substeps, "BDF2 steps per record sample")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  p->add_flag("--fit-damping", sp->fit_damping, "also identify C_S from the step responses");
  p->add_option("--parity-csv", sp->parity, "write observed and fitted values per point/sample");
  p->add_flag("--json", sp->json, "print the full report (both laws, std errors, AIC/BIC)");

  auto la = std::make_shared<LeakageArgs>();
  CLI::App* l = sub.add_subcommand(
      "leakage", "fit pivot (6.14-6.16) and case-drain (6.17-6.19) leakage coefficients");
  l->add_option("--points", la->points, "CSV with path (pivot|case_drain), dp_bar, q_lpm, mu_cP")
      ->required();
  l->add_option("--out", la->out, "engine leakage JSON to write")->required();
  l->add_flag("--two-stage", la->two_stage,
              "stop after the per-viscosity fits and the c1/c2 regressions (no joint refinement)");
  l->add_option("--parity-csv", la->parity, "write observed and fitted flows per point");
  l->add_flag("--json", la->json, "print the full report");

  auto ya = std::make_shared<SyntheticArgs>();
  CLI::App* y = sub.add_subcommand(
      "synthetic", "write a synthetic / reconstructed data set (as shipped in fits/data)");
  y->add_option("KIND", ya->kind, "leakage, spring-points or steps")
      ->required()
      ->check(CLI::IsMember({"leakage", "spring-points", "steps"}));
  y->add_option("--out", ya->out, "CSV to write")->required();
  y->add_option("--seed", ya->seed, "noise seed")->capture_default_str();
  y->add_option("--noise", ya->noise, "noise level (kind's unit; default per kind)");

  return [=]() {
    if (s->parsed()) return run_surrogate(*sa);
    if (p->parsed()) return run_spring(*sp);
    if (l->parsed()) return run_leakage(*la);
    return run_synthetic(*ya);
  };
}

const Registrar reg{
    {"fit", setup, "fit surrogates (8.17-8.19), spring rate (6.7) or leakage (6.14-6.19)"}};

}  // namespace
}  // namespace vdvp::cli

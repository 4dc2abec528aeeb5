// vdvp sweep STUDY.json --db FILE: run a DOE study into the results database, resuming by
// default. Under mpirun/srun the same command runs distributed (studies/mpi_runner.hpp).
#include <iostream>

#include "cli/commands.hpp"
#include "cli/input.hpp"
#include "common/error.hpp"
#include "results/store.hpp"
#include "studies/duty_evaluator.hpp"
#include "studies/evaluate.hpp"
#include "studies/mpi_runner.hpp"
#include "studies/runner.hpp"
#include "studies/study.hpp"
#include "studies/synthetic.hpp"

namespace vdvp::cli {
namespace {

struct SweepArgs {
  std::string study_file;
  studies::SweepOptions opt;
  bool keep_failed = false;
  bool json = false;
  bool dry_run = false;
  bool strict = false;
  std::vector<std::string> sets;
  std::string progress = "auto";
};

bool is_mpi_rank_zero() {
  for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
    if (const char* r = std::getenv(v)) return std::string(r) == "0";
  return true;
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<SweepArgs>();
  sub.add_option("STUDY", a->study_file,
                 "study JSON (schema in studies/doe/README.md); - reads stdin")
      ->required();
  add_set_option(sub, a->sets);
  sub.add_flag("--strict", a->strict,
               "exit 4 when any case of the study carries validity warnings (they are stored "
               "first; list them with vdvp cases --status warning)");
  sub.add_option("--db", a->opt.db_path, "results database (SQLite; created if absent)")
      ->capture_default_str();
  sub.add_option("--threads", a->opt.threads, "worker threads per process, 0 = all cores")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub.add_flag("--keep-failed", a->keep_failed,
               "do not re-evaluate cases that failed in an earlier run (default: retry them)");
  sub.add_option("--progress", a->progress,
                 "auto (live bar on a terminal, a line every 5 s otherwise), live or plain")
      ->check(CLI::IsMember({"auto", "live", "plain"}))
      ->capture_default_str();
  sub.add_flag("--force", a->opt.force,
               "take the study over from a run that still looks live (its process is gone but "
               "its pid was reused, or its heartbeat is not yet stale)");
  sub.add_flag("--dry-run", a->dry_run,
               "print how many cases are new, cached (done under the same key, in this or "
               "another study) or failed before, and write nothing");
  sub.add_flag("--json", a->json,
               "print the run summary as one JSON object on stdout (with --dry-run: "
               "{\"new\", \"cached\", \"failed_before\"})");
  return [a]() {
    InputDocument doc = read_input(a->study_file, "study file");
    apply_overrides(doc, a->sets);
    studies::Study study;
    validate_with_overrides(doc, [&] { study = studies::parse_study(doc.json, doc.ref_file); });
    studies::SweepOptions opt = a->opt;
    opt.quiet = verbosity().quiet;  // the global -q/--quiet: no progress, no summary line
    opt.retry_failed = !a->keep_failed;
    if (a->progress == "live") opt.progress.mode = studies::ProgressMode::live;
    if (a->progress == "plain") opt.progress.mode = studies::ProgressMode::plain;
    studies::Evaluator evaluate;
    if (studies::synthetic_requested()) {
      // Test hook (results/README.md): a cheap deterministic evaluator instead of the model.
      evaluate = studies::synthetic_evaluator(studies::synthetic_options_from_env());
      opt.model_version = studies::kSyntheticModelVersion;
    } else if (study.kind == studies::StudyKind::duty) {
      evaluate = studies::duty_evaluator();  // control::run_duty per point
      opt.model_version = studies::duty_model_version();
    } else {
      evaluate = studies::engine_evaluator(study.record_profiles);
      opt.model_version = studies::model_version();
    }
    const bool mpi = studies::launched_by_mpi();
    if (a->dry_run) {
      const results::RunPreview p = studies::preview_sweep(study, opt);
      if (mpi && !is_mpi_rank_zero()) return exit_code::ok;
      if (a->json)
        std::cout << nlohmann::json{{"new", p.fresh},
                                    {"cached", p.cached},
                                    {"failed_before", p.failed_before}}
                         .dump()
                  << "\n";
      else
        std::cout << studies::preview_line(p, study.name, opt.db_path) << "\n";
      return exit_code::ok;
    }
    studies::SweepSummary s;
    if (mpi) {
#ifdef VDVP_HAVE_MPI
      try {
        s = studies::run_sweep_mpi(study, evaluate, opt);
      } catch (const std::exception& e) {
        if (is_mpi_rank_zero()) throw;
        // Every rank gets the same error; only rank 0 reports it.
        if (dynamic_cast<const InputError*>(&e)) return exit_code::bad_input;
        if (dynamic_cast<const SolverError*>(&e)) return exit_code::solver_failure;
        return exit_code::other;
      }
#else
      throw InputError("sweep", "started by an MPI launcher but this vdvp was built without MPI");
#endif
    } else {
      s = studies::run_sweep(study, evaluate, opt);
    }
    const bool speaker = !mpi || is_mpi_rank_zero();
    if (speaker && !opt.quiet)
      std::cerr << studies::summary_line(s, study.name, opt.db_path) << "\n";
    if (speaker && a->json) {
      nlohmann::json j = {{"study", study.name},
                          {"db", opt.db_path},
                          {"total", s.total},
                          {"skipped", s.skipped},
                          {"reused", s.reused},
                          {"done", s.done},
                          {"failed", s.failed},
                          {"interrupted", s.interrupted},
                          {"failed_in_study", s.failed_in_study},
                          {"pending_in_study", s.pending_in_study},
                          {"wall_time_s", s.wall_s},
                          {"db_busy_s", s.db_busy_s}};
      std::cout << j.dump(2) << "\n";
    }
    const int rc = studies::sweep_exit_code(s);
    if (a->strict && rc == exit_code::ok && speaker) {
      results::StoreOptions so;
      so.read_only = true;
      const auto warned = results::Store(opt.db_path, so).list_cases(study.name, "warning");
      if (!warned.empty()) {
        std::cerr << "vdvp: --strict: " << warned.size() << " case"
                  << (warned.size() == 1 ? "" : "s") << " of study '" << study.name << "' "
                  << (warned.size() == 1 ? "carries" : "carry")
                  << " validity warnings (vdvp cases --db " << opt.db_path << " --study "
                  << study.name << " --status warning)\n";
        return exit_code::warnings;
      }
    }
    return rc;
  };
}

const Registrar reg{{"sweep", setup,
                     "run a DOE study into the results database (resumes; TBB threads; MPI "
                     "under mpirun)"}};

}  // namespace
}  // namespace vdvp::cli

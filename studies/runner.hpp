#pragma once
// The parallel sweep: expands nothing itself (the Study is already expanded), turns its points
// into batch jobs, registers them in the results database (Store::begin_run) and evaluates
// what is not done yet with run_batch (studies/batch.hpp: a TBB arena with dynamic load
// balancing) into a StoreSink, whose single writer thread stores the outcomes. Resumable: a case is
// identified by case_key(resolved_case, model_version); done cases are skipped, cases left
// pending/running by a killed run and (by default) failed cases are evaluated again, in
// place (no duplicate rows).
//
// SIGINT/SIGTERM (when handle_signals): no new case is started, cases in flight finish and
// are written, the run is recorded as interrupted and the study stays unfinished; a second
// signal terminates at once (the database is still consistent, the batch in flight is lost
// and redone on resume).
#include <cstdint>
#include <string>
#include <vector>

#include "results/store.hpp"
#include "results/writer.hpp"
#include "studies/batch.hpp"
#include "studies/outcome.hpp"
#include "studies/progress.hpp"
#include "studies/study.hpp"

namespace vdvp::studies {

struct SweepOptions {
  std::string db_path = "vdvp.db";
  int threads = 0;  // 0 = all cores
  bool quiet = false;
  std::string model_version;  // part of the case key
  bool retry_failed = true;   // re-evaluate cases that failed in an earlier run (not invalid ones)
  bool handle_signals = true;
  bool force = false;   // take the study over from a run that still looks live (--force)
  double lease_s = 60;  // a 'running' run with an older heartbeat is stale (RunSpec::lease_s)
  int busy_timeout_ms = 5000;  // wait for another process's lock before giving up (exit 2)
  ProgressOptions progress;    // quiet overrides its mode
  results::WriterOptions writer;
  bool IsValid(std::string* error) const;
};

struct SweepSummary {
  int64_t total = 0;    // cases in the study
  int64_t skipped = 0;  // already done (and failed ones kept when !retry_failed)
  int64_t reused = 0;   // of the skipped: copied now from another study's case (same key)
  int64_t added = 0;    // cases new to the study in this run
  int64_t done = 0;     // evaluated ok in this run
  int64_t failed = 0;   // failed in this run
  double wall_s = 0;
  bool interrupted = false;
  int signal = 0;                // SIGINT or SIGTERM when interrupted by a signal
  int64_t failed_in_study = 0;   // failed or invalid cases in the database after the run
  int64_t pending_in_study = 0;  // not evaluated yet (interrupted, or failed kept)
  double db_busy_s = 0;          // wall time in write transactions (writer thread) + setup + finish
  double db_cpu_s = 0;           // CPU time of the same (what the database costs the machine)
  int64_t transactions = 0;
};

SweepSummary run_sweep(const Study& study, const Evaluator& evaluate, const SweepOptions& options);

// `vdvp sweep --dry-run`: how many of the study's cases are new, cached (done under the same
// key in this or another study) or failed before, writing nothing (a missing database stays
// missing, an older one unmigrated). The same InputError as run_sweep for a conflicting study.
results::RunPreview preview_sweep(const Study& study, const SweepOptions& options);
// One line for a dry run.
std::string preview_line(const results::RunPreview& p, const std::string& study,
                         const std::string& db_path);

// 0 when every case of the study is done; 130/143 when stopped by SIGINT/SIGTERM (1 when
// stopped otherwise); 3 when the sweep completed but some cases failed.
int sweep_exit_code(const SweepSummary& s);

// One line for the end of a sweep: counts, time, database, hints for failed cases.
std::string summary_line(const SweepSummary& s, const std::string& study,
                         const std::string& db_path);

// --- building blocks shared with the MPI runner ---------------------------------------
// (request_stop, evaluate_isolated, to_result and StopSignals live in studies/batch.hpp.)
// Keys and canonical parameters of every point (in parallel). Throws InputError for a point
// the canonical form refuses (NaN) or indices that are not 0..n-1.
std::vector<results::CaseSpec> case_specs(const Study& study, const std::string& model_version);
results::StudySpec study_spec(const Study& study, const std::string& model_version);
// The run spec of a sweep (threads, retry, lease, force).
results::RunSpec run_spec(const SweepOptions& options, int threads, int ranks = 1);
// The study's points as batch jobs, keyed by the specs of case_specs (no specs: no keys).
std::vector<BatchJob> study_jobs(const Study& study, const std::vector<results::CaseSpec>& specs);
// The batch options of a sweep (threads resolved by the caller).
BatchOptions batch_options(const Study& study, const SweepOptions& options, int threads);

}  // namespace vdvp::studies

#pragma once
// Batch evaluation apart from the store: jobs in, outcomes out. One parallel path (a TBB arena
// locally, master/worker across MPI ranks in studies/mpi_runner.hpp) for a study, one
// generation of an optimiser or a sensitivity run. Where the outcomes go, and which jobs are
// already done (resume by key), is a sink's business: the store (StoreSink), memory
// (MemorySink) or both (ChainSink).
//
// Deterministic: a job's outcome depends on the job only (the evaluator must be), never on
// the thread count or the order of completion. Failures are isolated: whatever the evaluator
// throws becomes a failed outcome of that job (evaluate_isolated) and the batch goes on.
//
// SIGINT/SIGTERM (when handle_signals) or request_stop(): no new job is started, jobs in flight
// finish and reach the sink; a second signal terminates at once.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "results/store.hpp"
#include "results/writer.hpp"
#include "studies/outcome.hpp"
#include "studies/progress.hpp"
#include "studies/study.hpp"

namespace vdvp::studies {

// One unit of work. point.index is the job's position in its batch (0..n-1), point.resolved_case
// the input (a resolved case, or any JSON the evaluator understands), point.factors the typed
// columns stored with it; so an Evaluator(DesignPoint) is called with job.point unchanged.
struct BatchJob {
  std::string key;  // identity for resume: case_key(input, model_version); may be empty in memory
  DesignPoint point;
};

// A job keyed like a study's case: key = case_key(input, model_version).
BatchJob make_job(int64_t index, nlohmann::json input,
                  std::vector<std::pair<std::string, double>> factors,
                  const std::string& model_version);

// Where outcomes go. is_done/recall/skipped are called on the driving thread before any job
// starts; started/finished from evaluating threads concurrently (must be thread-safe);
// close once at the end, also after a stop or an error.
class BatchSink {
 public:
  virtual ~BatchSink() = default;
  // True when the job needs no evaluation (resume).
  virtual bool is_done(const BatchJob&) { return false; }
  // The earlier outcome of a job is_done skipped, when this sink has it.
  virtual std::optional<CaseOutcome> recall(const BatchJob&) { return std::nullopt; }
  // A job is_done skipped; `earlier` is what recall gave (nullptr if nothing).
  virtual void skipped(const BatchJob&, const CaseOutcome* /*earlier*/) {}
  virtual void started(const BatchJob&) {}
  virtual void finished(const BatchJob& job, CaseOutcome&& outcome) = 0;
  // Flushes; rethrows the first error the sink had (e.g. a failed write).
  virtual void close() {}
};

// Outcomes by job index, for callers that need them in memory (an optimiser generation).
// Skipped jobs get what the resume authority recalled (in a ChainSink: the store).
class MemorySink : public BatchSink {
 public:
  explicit MemorySink(size_t n_jobs) : outcomes_(n_jobs) {}
  void skipped(const BatchJob& job, const CaseOutcome* earlier) override;
  void finished(const BatchJob& job, CaseOutcome&& outcome) override;
  // In index order; empty for a job not evaluated (stopped) or skipped with nothing recalled.
  const std::vector<std::optional<CaseOutcome>>& outcomes() const { return outcomes_; }

 private:
  std::optional<CaseOutcome>& slot(const BatchJob& job);
  std::vector<std::optional<CaseOutcome>> outcomes_;
};

// Several sinks as one. The first decides what is done and recalls skipped outcomes (the
// resume authority, e.g. the store); every sink sees skipped/started/finished in order.
class ChainSink : public BatchSink {
 public:
  explicit ChainSink(std::vector<BatchSink*> sinks);
  bool is_done(const BatchJob& job) override;
  std::optional<CaseOutcome> recall(const BatchJob& job) override;
  void skipped(const BatchJob& job, const CaseOutcome* earlier) override;
  void started(const BatchJob& job) override;
  void finished(const BatchJob& job, CaseOutcome&& outcome) override;
  void close() override;  // closes every sink, then rethrows the first error

 private:
  std::vector<BatchSink*> sinks_;
};

// The results database as a sink: the plan of Store::begin_run decides what is done (done cases
// skipped; failed ones skipped only when the run does not retry them; pending/running redone),
// outcomes stream through the one Writer thread. The store must outlive the sink and must not
// be used by anyone else until close().
struct StoreSinkOptions {
  bool keep_profiles = false;  // the study records profiles
  // Load the outcomes of skipped cases so recall() hands them back (costs a read of the study;
  // non-finite scalars come back as NaN, scalars in name order).
  bool recall = false;
  std::string study;  // needed for recall
  results::WriterOptions writer;
};

class StoreSink : public BatchSink {
 public:
  StoreSink(results::Store& store, const results::RunPlan& plan, const StoreSinkOptions& options);
  bool is_done(const BatchJob& job) override;
  std::optional<CaseOutcome> recall(const BatchJob& job) override;
  void started(const BatchJob& job) override;
  void finished(const BatchJob& job, CaseOutcome&& outcome) override;
  void close() override;
  results::WriterStats stats() const { return writer_.stats(); }

 private:
  int64_t case_id(const BatchJob& job) const;

  StoreSinkOptions options_;
  std::unordered_map<int64_t, int64_t> todo_;  // job index -> case_id
  std::unordered_map<int64_t, CaseOutcome> recalled_;
  results::Writer writer_;  // last: its thread starts once the rest is set up
};

// Registers a batch that is not a study (jobs built in code) under `name` in the studies table:
// its definition says it is a programmatic batch (with `definition` inside), the factor columns
// are the jobs' factor names in first-seen order, every job needs a key. Then begins a run as
// run_sweep does (same resume rules, same conflicts: InputError). Close it with
// Store::finish_run after run_batch.
results::RunPlan store_batch(results::Store& store, const std::string& name,
                             const std::vector<BatchJob>& jobs, const std::string& model_version,
                             const results::RunSpec& run, bool record_profiles = false,
                             const nlohmann::json& definition = nullptr);

// Keys and canonical parameters of every job (in parallel), for Store::begin_run.
std::vector<results::CaseSpec> case_specs(const std::vector<BatchJob>& jobs);
// f(i) for i in [0, n) on the TBB pool, in blocks of 16; the first exception any call throws is
// rethrown once all have run. For per-case preparation (canonical JSON, SHA-256 keys).
void parallel_each(size_t n, const std::function<void(size_t)>& f);

struct BatchOptions {
  std::string name = "batch";  // label of the progress display
  int threads = 0;             // 0 = all cores (locally); evaluating threads per MPI worker
  bool quiet = false;
  bool handle_signals = true;
  ProgressOptions progress;  // quiet overrides its mode
  bool IsValid(std::string* error) const;
};

struct BatchSummary {
  int64_t total = 0;    // jobs in the batch
  int64_t skipped = 0;  // is_done by the sink
  int64_t done = 0;     // evaluated ok in this run
  int64_t failed = 0;   // failed in this run
  double wall_s = 0;
  bool interrupted = false;  // a stop (signal or request_stop) or a sink error
  int signal = 0;            // SIGINT or SIGTERM when stopped by a signal or request_stop
};

// Evaluates every job the sink does not call done, on a TBB arena of options.threads with
// dynamic grain-1 scheduling. Throws InputError for bad options, no evaluator or job indices
// that are not 0..n-1; rethrows a sink error after closing the sink (interrupted).
BatchSummary run_batch(const std::vector<BatchJob>& jobs, const Evaluator& evaluate,
                       BatchSink& sink, const BatchOptions& options);

// --- building blocks shared by the runners ---------------------------------------------
// Asks a running batch to stop as a signal would (tests, the MPI master, an evaluator).
void request_stop(int signal);
int stop_requested();  // the signal number, 0 if none
void clear_stop_request();

// Calls the evaluator and turns every exception into a failed outcome; checks the outcome's
// fields (a malformed outcome becomes a failed case of class "other"); sets wall_time_s.
CaseOutcome evaluate_isolated(const Evaluator& evaluate, const DesignPoint& point);
results::CaseResult to_result(int64_t case_id, CaseOutcome&& outcome, bool keep_profiles);

// Installs the SIGINT/SIGTERM handlers for its lifetime (restores the previous ones).
class StopSignals {
 public:
  explicit StopSignals(bool install);
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  bool installed_;
};

// Checks the options, the evaluator and that job i has index i (InputError).
void check_batch(const std::vector<BatchJob>& jobs, const Evaluator& evaluate,
                 const BatchOptions& options);
// Asks the sink about every job (is_done, recall, skipped) and returns the positions to
// evaluate, in order.
std::vector<size_t> plan_batch(const std::vector<BatchJob>& jobs, BatchSink& sink);

}  // namespace vdvp::studies

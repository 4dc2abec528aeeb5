#include "studies/batch.hpp"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <exception>
#include <mutex>
#include <optional>
#include <stdexcept>

#include "common/error.hpp"
#include "studies/canonical.hpp"

namespace vdvp::studies {
namespace {

std::atomic<int> g_stop{0};
struct sigaction g_old_int, g_old_term;

extern "C" void on_stop_signal(int sig) {
  // A second signal: give up at once with the default action (the database stays consistent).
  if (g_stop.exchange(sig) != 0) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool valid_exit_class(const std::string& c) {
  return c == "ok" || c == "bad_input" || c == "solver_failure" || c == "other";
}

// A stored case back as the outcome the evaluator gave (what the database keeps of it).
CaseOutcome outcome_of(const results::CaseRow& row, std::vector<Profile> profiles) {
  CaseOutcome o;
  o.status = row.status == "invalid" ? "failed" : row.status;  // stored apart, same outcome
  o.exit_class = row.exit_class;
  o.error = row.error;
  o.wall_time_s = row.wall_time_s.value_or(0.0);
  o.solver = row.solver;
  for (const auto& [name, v] : row.scalars)
    o.scalars.emplace_back(name, v.value_or(std::nan("")));  // stored NULL = non-finite
  o.profiles = std::move(profiles);
  o.warnings = row.warnings;
  return o;
}

}  // namespace

void request_stop(int signal) { g_stop.store(signal == 0 ? SIGTERM : signal); }
int stop_requested() { return g_stop.load(); }
void clear_stop_request() { g_stop.store(0); }

StopSignals::StopSignals(bool install) : installed_(install) {
  if (!installed_) return;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a sleeping evaluator may return early, that is fine
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

StopSignals::~StopSignals() {
  if (!installed_) return;
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

CaseOutcome evaluate_isolated(const Evaluator& evaluate, const DesignPoint& point) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseOutcome o;
  auto failed = [&](const char* cls, const std::string& msg) {
    o = CaseOutcome{};
    o.status = "failed";
    o.exit_class = cls;
    o.error = msg;
  };
  try {
    o = evaluate(point);
    if (o.status != "done" && o.status != "failed") {
      failed("other", "evaluator returned status '" + o.status + "'");
    } else if (o.status == "done") {
      o.exit_class = "ok";
      o.error.clear();
      for (const auto& p : o.profiles)
        if (p.values.size() != p.phi_deg.size() * p.columns.size()) {
          failed("other", "profile '" + p.name + "' has " + std::to_string(p.values.size()) +
                              " values for " + std::to_string(p.phi_deg.size()) + " x " +
                              std::to_string(p.columns.size()));
          break;
        }
    } else if (!valid_exit_class(o.exit_class) || o.exit_class == "ok") {
      o.exit_class = "other";
    }
  } catch (const InputError& e) {
    failed("bad_input", e.what());
  } catch (const SolverError& e) {
    failed("solver_failure", e.what());
  } catch (const std::exception& e) {
    failed("other", e.what());
  } catch (...) {
    failed("other", "unknown exception");
  }
  o.wall_time_s = seconds_since(t0);
  return o;
}

results::CaseResult to_result(int64_t case_id, CaseOutcome&& o, bool keep_profiles) {
  results::CaseResult r;
  r.case_id = case_id;
  r.status = std::move(o.status);
  r.exit_class = std::move(o.exit_class);
  r.error = std::move(o.error);
  r.wall_time_s = o.wall_time_s;
  r.solver = std::move(o.solver);
  r.scalars = std::move(o.scalars);
  if (keep_profiles) r.profiles = std::move(o.profiles);
  r.warnings = std::move(o.warnings);
  return r;
}

BatchJob make_job(int64_t index, nlohmann::json input,
                  std::vector<std::pair<std::string, double>> factors,
                  const std::string& model_version) {
  BatchJob j;
  j.key = case_key(input, model_version);
  j.point.index = index;
  j.point.resolved_case = std::move(input);
  j.point.factors = std::move(factors);
  return j;
}

// --- sinks ------------------------------------------------------------------------------

std::optional<CaseOutcome>& MemorySink::slot(const BatchJob& job) {
  const int64_t i = job.point.index;
  if (i < 0 || i >= static_cast<int64_t>(outcomes_.size()))
    throw std::out_of_range("MemorySink: job index " + std::to_string(i) + " outside 0.." +
                            std::to_string(outcomes_.size()));
  return outcomes_[static_cast<size_t>(i)];
}

void MemorySink::skipped(const BatchJob& job, const CaseOutcome* earlier) {
  if (earlier) slot(job) = *earlier;
}

// Distinct jobs write distinct slots: no lock needed.
void MemorySink::finished(const BatchJob& job, CaseOutcome&& outcome) {
  slot(job) = std::move(outcome);
}

ChainSink::ChainSink(std::vector<BatchSink*> sinks) : sinks_(std::move(sinks)) {
  if (sinks_.empty()) throw std::invalid_argument("ChainSink: no sinks");
  for (auto* s : sinks_)
    if (s == nullptr) throw std::invalid_argument("ChainSink: null sink");
}

bool ChainSink::is_done(const BatchJob& job) { return sinks_.front()->is_done(job); }

std::optional<CaseOutcome> ChainSink::recall(const BatchJob& job) {
  return sinks_.front()->recall(job);
}

void ChainSink::skipped(const BatchJob& job, const CaseOutcome* earlier) {
  for (auto* s : sinks_) s->skipped(job, earlier);
}

void ChainSink::started(const BatchJob& job) {
  for (auto* s : sinks_) s->started(job);
}

void ChainSink::finished(const BatchJob& job, CaseOutcome&& outcome) {
  for (size_t i = 0; i + 1 < sinks_.size(); ++i) sinks_[i]->finished(job, CaseOutcome(outcome));
  sinks_.back()->finished(job, std::move(outcome));
}

void ChainSink::close() {
  std::exception_ptr first;
  for (auto* s : sinks_) {
    try {
      s->close();
    } catch (...) {
      if (!first) first = std::current_exception();
    }
  }
  if (first) std::rethrow_exception(first);
}

StoreSink::StoreSink(results::Store& store, const results::RunPlan& plan,
                     const StoreSinkOptions& options)
    : options_(options),
      todo_([&] {
        std::unordered_map<int64_t, int64_t> m;
        for (const auto& t : plan.todo) m.emplace(t.index, t.case_id);
        return m;
      }()),
      recalled_([&] {
        std::unordered_map<int64_t, CaseOutcome> m;
        if (!options.recall) return m;
        if (options.study.empty())
          throw InputError("StoreSinkOptions", "recall needs the study name");
        // Before the writer thread exists: the store is still ours alone.
        for (const auto& row : store.list_cases(options.study)) {
          if (todo_.count(row.index) != 0 || row.status == "pending" || row.status == "running")
            continue;
          std::vector<Profile> profiles;
          if (options.keep_profiles) profiles = store.profiles(row.case_id);
          m.emplace(row.index, outcome_of(row, std::move(profiles)));
        }
        return m;
      }()),
      writer_(store, plan.run_id, options.writer) {}

bool StoreSink::is_done(const BatchJob& job) { return todo_.count(job.point.index) == 0; }

std::optional<CaseOutcome> StoreSink::recall(const BatchJob& job) {
  auto it = recalled_.find(job.point.index);
  if (it == recalled_.end()) return std::nullopt;
  CaseOutcome o = std::move(it->second);
  recalled_.erase(it);
  return o;
}

int64_t StoreSink::case_id(const BatchJob& job) const {
  auto it = todo_.find(job.point.index);
  if (it == todo_.end())
    throw std::logic_error("StoreSink: job " + std::to_string(job.point.index) +
                           " is not in the run's plan");
  return it->second;
}

void StoreSink::started(const BatchJob& job) { writer_.started(case_id(job)); }

void StoreSink::finished(const BatchJob& job, CaseOutcome&& outcome) {
  writer_.submit(to_result(case_id(job), std::move(outcome), options_.keep_profiles));
}

void StoreSink::close() { writer_.close(); }

void parallel_each(size_t n, const std::function<void(size_t)>& f) {
  std::exception_ptr err;
  std::mutex err_mu;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 16), [&](const auto& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      try {
        f(i);
      } catch (...) {
        std::lock_guard lk(err_mu);
        if (!err) err = std::current_exception();
      }
    }
  });
  if (err) std::rethrow_exception(err);
}

std::vector<results::CaseSpec> case_specs(const std::vector<BatchJob>& jobs) {
  std::vector<results::CaseSpec> specs(jobs.size());
  parallel_each(jobs.size(), [&](size_t i) {
    const BatchJob& j = jobs[i];
    if (j.key.empty())
      throw InputError("batch", "job " + std::to_string(i) + " has no key (see make_job)");
    specs[i].index = j.point.index;
    specs[i].params = canonical_json(j.point.resolved_case);
    specs[i].key = j.key;
    specs[i].factors = j.point.factors;
  });
  return specs;
}

results::RunPlan store_batch(results::Store& store, const std::string& name,
                             const std::vector<BatchJob>& jobs, const std::string& model_version,
                             const results::RunSpec& run, bool record_profiles,
                             const nlohmann::json& definition) {
  for (size_t i = 0; i < jobs.size(); ++i)
    if (jobs[i].point.index != static_cast<int64_t>(i))
      throw InputError("batch '" + name + "'", "job " + std::to_string(i) + " has index " +
                                                   std::to_string(jobs[i].point.index));
  results::StudySpec s;
  s.name = name;
  s.definition = nlohmann::json{
      {"programmatic_batch", true},
      {"name", name},
      {"jobs", jobs.size()},
      {"definition",
       definition}}.dump();
  s.source_path = "<batch>";
  for (const auto& j : jobs)
    for (const auto& [f, v] : j.point.factors)
      if (std::find(s.factor_columns.begin(), s.factor_columns.end(), f) == s.factor_columns.end())
        s.factor_columns.push_back(f);
  s.model_version = model_version;
  s.record_profiles = record_profiles;
  return store.begin_run(s, case_specs(jobs), run);
}

// --- the local runner -------------------------------------------------------------------

bool BatchOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (threads < 0) return fail("threads must be >= 0 (0 = all cores)");
  return progress.IsValid(error);
}

void check_batch(const std::vector<BatchJob>& jobs, const Evaluator& evaluate,
                 const BatchOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("BatchOptions", why);
  if (!evaluate) throw InputError("BatchOptions", "no evaluator");
  for (size_t i = 0; i < jobs.size(); ++i)
    if (jobs[i].point.index != static_cast<int64_t>(i))
      throw InputError("batch '" + options.name + "'", "job " + std::to_string(i) + " has index " +
                                                           std::to_string(jobs[i].point.index));
}

std::vector<size_t> plan_batch(const std::vector<BatchJob>& jobs, BatchSink& sink) {
  std::vector<size_t> todo;
  todo.reserve(jobs.size());
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (!sink.is_done(jobs[i])) {
      todo.push_back(i);
      continue;
    }
    const std::optional<CaseOutcome> earlier = sink.recall(jobs[i]);
    sink.skipped(jobs[i], earlier ? &*earlier : nullptr);
  }
  return todo;
}

BatchSummary run_batch(const std::vector<BatchJob>& jobs, const Evaluator& evaluate,
                       BatchSink& sink, const BatchOptions& opt) {
  check_batch(jobs, evaluate, opt);
  const auto t0 = std::chrono::steady_clock::now();
  clear_stop_request();  // a stop belongs to one batch
  BatchSummary sum;
  sum.total = static_cast<int64_t>(jobs.size());
  const std::vector<size_t> todo = plan_batch(jobs, sink);
  sum.skipped = sum.total - static_cast<int64_t>(todo.size());
  const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();

  ProgressOptions po = opt.progress;
  if (opt.quiet) po.mode = ProgressMode::quiet;
  Progress progress(opt.name, sum.total, sum.skipped, static_cast<int64_t>(todo.size()), po);
  std::atomic<int64_t> n_done{0}, n_failed{0};
  std::exception_ptr fatal;
  {
    StopSignals signals(opt.handle_signals);
    // Honour --threads above the core count too (TBB caps its workers at the cores otherwise).
    std::optional<tbb::global_control> more_threads;
    if (threads > tbb::info::default_concurrency())
      more_threads.emplace(tbb::global_control::max_allowed_parallelism,
                           static_cast<size_t>(threads));
    tbb::task_arena arena(threads);
    try {
      arena.execute([&] {
        // Grain 1 + simple_partitioner: every job is its own task, so idle threads steal
        // single jobs and slow and fast ones balance.
        tbb::parallel_for(
            tbb::blocked_range<size_t>(0, todo.size(), 1),
            [&](const tbb::blocked_range<size_t>& r) {
              for (size_t i = r.begin(); i != r.end(); ++i) {
                if (g_stop.load() != 0) return;
                const BatchJob& job = jobs[todo[i]];
                sink.started(job);
                CaseOutcome o = evaluate_isolated(evaluate, job.point);
                const bool ok = o.status == "done";
                sink.finished(job, std::move(o));
                (ok ? n_done : n_failed).fetch_add(1);
                progress.case_finished(ok);
              }
            },
            tbb::simple_partitioner());
      });
    } catch (...) {
      fatal = std::current_exception();  // the sink failed (disk full, lock held too long)
    }
    try {
      sink.close();
    } catch (...) {
      if (!fatal) fatal = std::current_exception();
    }
    sum.signal = g_stop.load();
  }
  sum.interrupted = sum.signal != 0 || fatal != nullptr;
  progress.stop(sum.interrupted);
  if (fatal) std::rethrow_exception(fatal);
  sum.done = n_done.load();
  sum.failed = n_failed.load();
  sum.wall_s = seconds_since(t0);
  return sum;
}

}  // namespace vdvp::studies

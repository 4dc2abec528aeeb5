#include "studies/runner.hpp"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <exception>
#include <optional>
#include <sstream>
#include <unordered_map>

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

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

bool valid_exit_class(const std::string& c) {
  return c == "ok" || c == "bad_input" || c == "solver_failure" || c == "other";
}

}  // namespace

bool SweepOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (db_path.empty()) return fail("db_path is empty");
  if (threads < 0) return fail("threads must be >= 0 (0 = all cores)");
  if (busy_timeout_ms < 0) return fail("busy_timeout_ms must be >= 0");
  if (!progress.IsValid(error)) return false;
  if (!writer.IsValid(error)) return false;
  return true;
}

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

std::vector<results::CaseSpec> case_specs(const Study& study, const std::string& model_version) {
  const size_t n = study.points.size();
  for (size_t i = 0; i < n; ++i)
    if (study.points[i].index != static_cast<int64_t>(i))
      throw InputError(study.source_path, "design point " + std::to_string(i) + " has index " +
                                              std::to_string(study.points[i].index));
  std::vector<results::CaseSpec> specs(n);
  std::exception_ptr err;
  std::mutex err_mu;
  // Canonical JSON + SHA-256 of resolved cases with the pump inlined: worth doing in parallel.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 16), [&](const auto& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      try {
        const DesignPoint& p = study.points[i];
        specs[i].index = p.index;
        specs[i].params = canonical_json(p.resolved_case);
        specs[i].key = case_key(p.resolved_case, model_version);
        specs[i].factors = p.factors;
      } catch (...) {
        std::lock_guard lk(err_mu);
        if (!err) err = std::current_exception();
      }
    }
  });
  if (err) std::rethrow_exception(err);
  return specs;
}

results::StudySpec study_spec(const Study& study, const std::string& model_version) {
  results::StudySpec s;
  s.name = study.name;
  s.definition = study.definition.is_null() ? "{}" : study.definition.dump();
  s.source_path = study.source_path;
  s.factor_columns = study.factor_columns;
  s.model_version = model_version;
  s.record_profiles = study.record_profiles;
  return s;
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
  return r;
}

SweepSummary run_sweep(const Study& study, const Evaluator& evaluate, const SweepOptions& opt) {
  std::string why;
  if (!opt.IsValid(&why)) throw InputError("SweepOptions", why);
  if (!evaluate) throw InputError("SweepOptions", "no evaluator");
  if (study.points.empty()) throw InputError(study.source_path, "the design has no points");
  const auto t0 = std::chrono::steady_clock::now();
  SweepSummary sum;
  clear_stop_request();  // a stop belongs to one sweep

  const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
  const auto specs = case_specs(study, opt.model_version);
  const double cpu0 = thread_cpu_s();
  results::StoreOptions so;
  so.busy_timeout_ms = opt.busy_timeout_ms;
  results::Store store(opt.db_path, so);
  results::RunSpec rs;
  rs.threads = threads;
  rs.retry_failed = opt.retry_failed;
  const results::RunPlan plan = store.begin_run(study_spec(study, opt.model_version), specs, rs);
  double db_s = seconds_since(t0);
  double db_cpu = thread_cpu_s() - cpu0;
  sum.total = plan.total;
  sum.skipped = plan.total - static_cast<int64_t>(plan.todo.size());

  ProgressOptions po = opt.progress;
  if (opt.quiet) po.mode = ProgressMode::quiet;
  Progress progress(study.name, plan.total, sum.skipped, static_cast<int64_t>(plan.todo.size()),
                    po);
  std::atomic<int64_t> n_done{0}, n_failed{0};
  std::exception_ptr fatal;
  results::WriterStats ws;
  {
    StopSignals signals(opt.handle_signals);
    results::Writer writer(store, plan.run_id, opt.writer);
    // Honour --threads above the core count too (TBB caps its workers at the cores otherwise).
    std::optional<tbb::global_control> more_threads;
    if (threads > tbb::info::default_concurrency())
      more_threads.emplace(tbb::global_control::max_allowed_parallelism,
                           static_cast<size_t>(threads));
    tbb::task_arena arena(threads);
    try {
      arena.execute([&] {
        // Grain 1 + simple_partitioner: every case is its own task, so idle threads steal
        // single cases and slow and fast cases balance.
        tbb::parallel_for(
            tbb::blocked_range<size_t>(0, plan.todo.size(), 1),
            [&](const tbb::blocked_range<size_t>& r) {
              for (size_t i = r.begin(); i != r.end(); ++i) {
                if (g_stop.load() != 0) return;
                const results::TodoCase& t = plan.todo[i];
                writer.started(t.case_id);
                CaseOutcome o = evaluate_isolated(evaluate, study.points[t.index]);
                const bool ok = o.status == "done";
                writer.submit(to_result(t.case_id, std::move(o), study.record_profiles));
                (ok ? n_done : n_failed).fetch_add(1);
                progress.case_finished(ok);
              }
            },
            tbb::simple_partitioner());
      });
    } catch (...) {
      fatal = std::current_exception();  // the writer failed (disk full, lock held too long)
    }
    try {
      writer.close();
    } catch (...) {
      if (!fatal) fatal = std::current_exception();
    }
    ws = writer.stats();
    sum.signal = g_stop.load();
  }
  sum.interrupted = sum.signal != 0 || fatal != nullptr;
  progress.stop(sum.interrupted);
  if (fatal) std::rethrow_exception(fatal);
  sum.done = n_done.load();
  sum.failed = n_failed.load();
  const auto t1 = std::chrono::steady_clock::now();
  const double cpu1 = thread_cpu_s();
  store.finish_run(plan.run_id, sum.interrupted, sum.done, sum.failed);
  db_s += seconds_since(t1);
  db_cpu += thread_cpu_s() - cpu1;
  const auto counts = store.study(study.name).status_counts;
  sum.failed_in_study = counts.at("failed");
  sum.pending_in_study = counts.at("pending") + counts.at("running");
  sum.db_busy_s = db_s + ws.busy_s;
  sum.db_cpu_s = db_cpu + ws.cpu_s;
  sum.transactions = ws.transactions;
  sum.wall_s = seconds_since(t0);
  return sum;
}

int sweep_exit_code(const SweepSummary& s) {
  if (s.interrupted) {
    if (s.signal == SIGINT) return 130;
    if (s.signal == SIGTERM) return 143;
    return exit_code::other;
  }
  if (s.failed_in_study > 0) return exit_code::solver_failure;
  return exit_code::ok;
}

std::string summary_line(const SweepSummary& s, const std::string& study,
                         const std::string& db_path) {
  std::ostringstream o;
  o << "study '" << study << "': " << s.done << " done, " << s.failed << " failed, " << s.skipped
    << " skipped of " << s.total << " in " << format_duration(s.wall_s) << " -> " << db_path;
  if (s.interrupted)
    o << " (interrupted; " << s.pending_in_study << " cases left, run the same command to resume)";
  if (s.failed_in_study > 0)
    o << "\n  " << s.failed_in_study << " failed case(s): vdvp cases --db " << db_path
      << " --study " << study << " --status failed";
  return o.str();
}

}  // namespace vdvp::studies

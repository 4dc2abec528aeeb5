#include "studies/runner.hpp"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <time.h>

#include <chrono>
#include <csignal>
#include <exception>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <unordered_map>

#include "common/error.hpp"
#include "studies/canonical.hpp"

namespace vdvp::studies {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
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
  if (!(lease_s > 0)) return fail("lease_s must be > 0");
  if (!progress.IsValid(error)) return false;
  if (!writer.IsValid(error)) return false;
  return true;
}

std::vector<results::CaseSpec> case_specs(const Study& study, const std::string& model_version) {
  const size_t n = study.points.size();
  for (size_t i = 0; i < n; ++i)
    if (study.points[i].index != static_cast<int64_t>(i))
      throw InputError(study.source_path, "design point " + std::to_string(i) + " has index " +
                                              std::to_string(study.points[i].index));
  std::vector<results::CaseSpec> specs(n);
  // Canonical JSON + SHA-256 of resolved cases with the pump inlined: worth doing in parallel.
  parallel_each(n, [&](size_t i) {
    const DesignPoint& p = study.points[i];
    specs[i].index = p.index;
    specs[i].params = canonical_json(p.resolved_case);
    specs[i].key = case_key(p.resolved_case, model_version);
    specs[i].factors = p.factors;
  });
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

results::RunSpec run_spec(const SweepOptions& opt, int threads, int ranks) {
  results::RunSpec rs;
  rs.threads = threads;
  rs.ranks = ranks;
  rs.retry_failed = opt.retry_failed;
  rs.lease_s = opt.lease_s;
  rs.force = opt.force;
  return rs;
}

std::vector<BatchJob> study_jobs(const Study& study, const std::vector<results::CaseSpec>& specs) {
  std::vector<BatchJob> jobs(study.points.size());
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (!specs.empty()) jobs[i].key = specs.at(i).key;
    jobs[i].point = study.points[i];
  }
  return jobs;
}

BatchOptions batch_options(const Study& study, const SweepOptions& opt, int threads) {
  BatchOptions bo;
  bo.name = study.name;
  bo.threads = threads;
  bo.quiet = opt.quiet;
  bo.handle_signals = opt.handle_signals;
  bo.progress = opt.progress;
  return bo;
}

SweepSummary run_sweep(const Study& study, const Evaluator& evaluate, const SweepOptions& opt) {
  std::string why;
  if (!opt.IsValid(&why)) throw InputError("SweepOptions", why);
  if (!evaluate) throw InputError("SweepOptions", "no evaluator");
  if (study.points.empty()) throw InputError(study.source_path, "the design has no points");
  const auto t0 = std::chrono::steady_clock::now();
  SweepSummary sum;

  const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
  const auto specs = case_specs(study, opt.model_version);
  const double cpu0 = thread_cpu_s();
  results::StoreOptions so;
  so.busy_timeout_ms = opt.busy_timeout_ms;
  results::Store store(opt.db_path, so);
  const results::RunPlan plan =
      store.begin_run(study_spec(study, opt.model_version), specs, run_spec(opt, threads));
  double db_s = seconds_since(t0);
  double db_cpu = thread_cpu_s() - cpu0;
  sum.total = plan.total;
  sum.skipped = plan.total - static_cast<int64_t>(plan.todo.size());
  sum.reused = plan.reused;
  sum.added = plan.added;

  const std::vector<BatchJob> jobs = study_jobs(study, specs);
  StoreSinkOptions sso;
  sso.keep_profiles = study.record_profiles;
  sso.writer = opt.writer;
  StoreSink sink(store, plan, sso);
  const BatchSummary bs = run_batch(jobs, evaluate, sink, batch_options(study, opt, threads));
  const results::WriterStats ws = sink.stats();
  sum.done = bs.done;
  sum.failed = bs.failed;
  sum.interrupted = bs.interrupted;
  sum.signal = bs.signal;
  const auto t1 = std::chrono::steady_clock::now();
  const double cpu1 = thread_cpu_s();
  store.finish_run(plan.run_id, sum.interrupted, sum.done, sum.failed);
  db_s += seconds_since(t1);
  db_cpu += thread_cpu_s() - cpu1;
  const auto counts = store.study(study.name).status_counts;
  sum.failed_in_study = counts.at("failed") + counts.at("invalid");
  sum.pending_in_study = counts.at("pending") + counts.at("running");
  sum.db_busy_s = db_s + ws.busy_s;
  sum.db_cpu_s = db_cpu + ws.cpu_s;
  sum.transactions = ws.transactions;
  sum.wall_s = seconds_since(t0);
  return sum;
}

results::RunPreview preview_sweep(const Study& study, const SweepOptions& opt) {
  std::string why;
  if (!opt.IsValid(&why)) throw InputError("SweepOptions", why);
  if (study.points.empty()) throw InputError(study.source_path, "the design has no points");
  const auto specs = case_specs(study, opt.model_version);
  const results::StudySpec spec = study_spec(study, opt.model_version);
  std::error_code ec;
  if (!std::filesystem::exists(opt.db_path, ec) ||
      std::filesystem::file_size(opt.db_path, ec) == 0) {
    // No database yet: nothing is cached, but the design itself is still checked.
    results::RunPreview p;
    std::unordered_map<std::string, int64_t> seen;
    for (const auto& c : specs)
      if (!seen.emplace(c.key, c.index).second)
        throw InputError("study '" + study.name + "'",
                         "design points " + std::to_string(seen[c.key]) + " and " +
                             std::to_string(c.index) + " resolve to the same case (key " + c.key +
                             ")");
    p.total = p.fresh = static_cast<int64_t>(specs.size());
    return p;
  }
  results::StoreOptions so;
  so.read_only = true;
  so.busy_timeout_ms = opt.busy_timeout_ms;
  const results::Store store(opt.db_path, so);
  return store.preview_run(spec, specs);
}

std::string preview_line(const results::RunPreview& p, const std::string& study,
                         const std::string& db_path) {
  std::ostringstream o;
  o << "study '" << study << "' (dry run, nothing written): " << p.total << " cases: " << p.fresh
    << " new, " << p.cached << " cached, " << p.failed_before << " failed before -> " << db_path;
  return o.str();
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
    << " skipped";
  if (s.reused > 0) o << " (" << s.reused << " reused from other studies)";
  o << " of " << s.total << " in " << format_duration(s.wall_s) << " -> " << db_path;
  if (s.interrupted)
    o << " (interrupted; " << s.pending_in_study << " cases left, run the same command to resume)";
  if (s.failed_in_study > 0)
    o << "\n  " << s.failed_in_study << " failed case(s): vdvp cases --db " << db_path
      << " --study " << study << " --status failed";
  return o.str();
}

}  // namespace vdvp::studies

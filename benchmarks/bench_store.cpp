// Results-store benchmarks: writer throughput on trivial cases (target >= 5,000 cases/s), a
// whole sweep of trivial cases, and the database overhead as a fraction of sweep time for
// cases that cost CPU like a (very fast) model run. Run:
//   build/benchmarks/bench_store --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "results/store.hpp"
#include "results/writer.hpp"
#include "studies/runner.hpp"

namespace {

using namespace vdvp;

std::string temp_db(const char* tag) {
  auto p = std::filesystem::temp_directory_path() /
           ("vdvp-bench-" + std::string(tag) + "-" + std::to_string(getpid()) + ".db");
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(p.string() + ext);
  return p.string();
}

// A quiet two-thread sweep into db, as a batch job on this machine runs.
studies::SweepOptions sweep_options(const std::string& db) {
  studies::SweepOptions o;
  o.db_path = db;
  o.threads = 2;
  o.quiet = true;
  o.model_version = "bench";
  o.handle_signals = false;
  return o;
}

void remove_db(const std::string& p) {
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(p + ext);
}

// The 16 scalar outputs of the `vdvp simulate --json` contract, with made-up values.
std::vector<std::pair<std::string, double>> contract_scalars(double x) {
  std::vector<std::pair<std::string, double>> s;
  for (const char* n :
       {"displacement_cc_per_rev", "speed_rpm", "p_out_bar", "beta_deg", "q_a_mean_lpm",
        "q_theoretical_lpm", "m1_mean_nm", "m1_amplitude_nm", "m_dc_mean_nm", "m_vo_mean_nm",
        "torque_mean_nm", "eta_v", "eta_m", "eta_t", "revolutions", "wall_time_s"})
    s.emplace_back(n, x += 0.1);
  return s;
}

studies::Study trivial_study(int64_t n) {
  studies::Study st;
  st.name = "bench";
  st.source_path = "<bench>";
  st.definition = {{"name", "bench"}};
  st.factor_columns = {"speed_rpm", "p_out_bar", "displacement_fraction"};
  for (int64_t i = 0; i < n; ++i) {
    studies::DesignPoint p;
    p.index = i;
    const double a = 600 + i, b = 5 + (i % 13), c = 0.2 + 0.01 * (i % 80);
    p.resolved_case = {
        {"pump", "reference"},
        {"operating_point", {{"speed_rpm", a}, {"p_out_bar", b}, {"displacement_fraction", c}}}};
    p.factors = {{"speed_rpm", a}, {"p_out_bar", b}, {"displacement_fraction", c}};
    st.points.push_back(std::move(p));
  }
  return st;
}

// Fixed work (not fixed time) so results stay deterministic: ~`iters` sin/cos evaluations.
double burn(double seed, int iters) {
  double acc = seed;
  for (int k = 0; k < iters; ++k) acc += std::sin(acc) * 1e-3 + std::cos(k * 1e-3) * 1e-6;
  return acc;
}

studies::Evaluator cpu_evaluator(int iters) {
  return [iters](const studies::DesignPoint& p) {
    studies::CaseOutcome o;
    o.scalars = contract_scalars(burn(p.factors[0].second, iters));
    o.solver = {{"steps", 1}, {"rhs_evals", 1}, {"jac_evals", 0}, {"failures", 0}};
    return o;
  };
}

// The writer alone: started + result (16 scalars) per case through batched transactions.
void BM_WriterThroughput(benchmark::State& state) {
  const int64_t n = state.range(0);
  double writer_busy = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const std::string db = temp_db("writer");
    results::Store store(db);
    std::vector<results::CaseSpec> cases;
    for (int64_t i = 0; i < n; ++i) {
      std::string k = std::to_string(i);
      cases.push_back({i, std::string(64 - k.size(), 'f') + k, "{}", {{"x", double(i)}}});
    }
    results::StudySpec spec;
    spec.name = "bench";
    spec.definition = "{}";
    spec.factor_columns = {"x"};
    spec.model_version = "bench";
    const results::RunPlan plan = store.begin_run(spec, cases, {});
    state.ResumeTiming();
    {
      results::Writer w(store, plan.run_id);
      for (const auto& t : plan.todo) {
        w.started(t.case_id);
        results::CaseResult r;
        r.case_id = t.case_id;
        r.wall_time_s = 1e-3;
        r.solver = {{"steps", 1}, {"rhs_evals", 2}, {"jac_evals", 0}, {"failures", 0}};
        r.scalars = contract_scalars(static_cast<double>(t.index));
        w.submit(std::move(r));
      }
      w.close();
      writer_busy += w.stats().busy_s;
    }
    state.PauseTiming();
    remove_db(db);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["cases_per_s"] =
      benchmark::Counter(static_cast<double>(n) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["writer_busy_s"] = writer_busy / static_cast<double>(state.iterations());
}
BENCHMARK(BM_WriterThroughput)
    ->Arg(20000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

// A whole sweep of trivial cases: keys, registration, TBB, writer, finish.
void BM_SweepTrivialCases(benchmark::State& state) {
  const int64_t n = state.range(0);
  const studies::Study st = trivial_study(n);
  const studies::Evaluator eval = cpu_evaluator(0);
  for (auto _ : state) {
    const std::string db = temp_db("sweep");
    const studies::SweepOptions o = sweep_options(db);
    const auto s = studies::run_sweep(st, eval, o);
    benchmark::DoNotOptimize(s.done);
    state.PauseTiming();
    remove_db(db);
    state.ResumeTiming();
  }
  state.counters["cases_per_s"] =
      benchmark::Counter(static_cast<double>(n) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SweepTrivialCases)
    ->Arg(20000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Database overhead: the same CPU-bound cases on 2 threads, through run_sweep (store, writer,
// keys, progress) vs. a bare TBB loop over the evaluator. Wall times are the minimum over the
// iterations (bare and stored runs alternate, so load from other processes hits both alike);
// db_cpu_pct is the database's share of the sweep's CPU time, which load does not distort.
// state.range(0) = cases, range(1) = work per case (burn iterations).
void BM_DatabaseOverhead(benchmark::State& state) {
  const int64_t n = state.range(0);
  const int iters = static_cast<int>(state.range(1));
  const studies::Study st = trivial_study(n);
  const studies::Evaluator eval = cpu_evaluator(iters);
  double with_db = 1e300, bare = 1e300, db_cpu = 0, sweep_cpu = 0, bare_cpu = 0;
  for (auto _ : state) {
    const double b0 = process_cpu_s();
    auto t0 = std::chrono::steady_clock::now();
    tbb::task_arena arena(2);
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<size_t>(0, st.points.size(), 1),
          [&](const auto& r) {
            for (size_t i = r.begin(); i != r.end(); ++i)
              benchmark::DoNotOptimize(eval(st.points[i]));
          },
          tbb::simple_partitioner());
    });
    bare = std::min(bare,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    bare_cpu += process_cpu_s() - b0;

    const std::string db = temp_db("overhead");
    const studies::SweepOptions o = sweep_options(db);
    const double c0 = process_cpu_s();
    t0 = std::chrono::steady_clock::now();
    const auto s = studies::run_sweep(st, eval, o);
    with_db = std::min(
        with_db, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    sweep_cpu += process_cpu_s() - c0;
    db_cpu += s.db_cpu_s;
    remove_db(db);
  }
  state.counters["sweep_s"] = with_db;
  state.counters["bare_s"] = bare;
  const double k = static_cast<double>(state.iterations());
  state.counters["cpu_ms_per_case"] = 1e3 * bare_cpu / k / static_cast<double>(n);
  state.counters["overhead_wall_pct"] = 100.0 * (with_db - bare) / with_db;
  state.counters["db_cpu_pct"] = 100.0 * db_cpu / sweep_cpu;
}
BENCHMARK(BM_DatabaseOverhead)
    ->Args({400, 20000})   // ~1 ms of CPU per case
    ->Args({100, 200000})  // ~10 ms per case
    ->Args({20, 2000000})  // ~100 ms per case (a full-model run takes seconds)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

}  // namespace

BENCHMARK_MAIN();

// Full-model speed: wall time per simulated shaft revolution at 1500 and 5500 rpm with default
// tolerances, the real-time factor, and the accuracy of the defaults against a run with 100x
// tighter tolerances. Run: ./build/benchmarks/bench_engine
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "engine/case.hpp"
#include "engine/io/case_io.hpp"
#include "engine/simulate.hpp"

namespace {

using namespace vdvp::engine;

Case reference_case(double rpm, double rtol_scale) {
  std::ifstream in(std::string(VDVP_SOURCE_DIR) + "/studies/cases/table2.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["pump"] = std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json";
  j["operating_point"]["speed_rpm"] = rpm;
  Case c = parse_case(j, "bench", VDVP_SOURCE_DIR);
  c.solver.rtol *= rtol_scale;
  c.solver.atol_pressure *= rtol_scale;
  return c;
}

// Simulates the case over and over on tables built once; counts revolutions and steps.
void run_case(benchmark::State& state, const Case& c, double& revs, double& steps) {
  auto geo = build_geometry_tables(c);
  auto areas = build_area_table(*c.pump, c.run.tables);
  revs = steps = 0;
  for (auto _ : state) {
    const SimulationResult r = simulate(c, {}, geo, areas);
    revs += r.revolutions;
    steps += r.solver.steps;
    benchmark::DoNotOptimize(r.q_a.mean);
  }
  state.counters["s_per_rev"] =
      benchmark::Counter(revs, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["steps_per_rev"] = steps / revs;
}

void BM_Revolution(benchmark::State& state) {
  const double rpm = static_cast<double>(state.range(0));
  double revs = 0, steps = 0;
  run_case(state, reference_case(rpm, 1.0), revs, steps);
  const double period = 60.0 / rpm;
  state.counters["revolutions"] = benchmark::Counter(revs);
  state.counters["real_time_factor"] =
      benchmark::Counter(revs * period, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Revolution)->Arg(1500)->Arg(5500)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same case run for a fixed 7 revolutions (min = max), the run length of the steady test
// before the sliding window: the integration cost per revolution on its own, with the start-up
// spread as it was, so the figure compares with older builds' BM_Revolution.
void BM_SevenRevolutions(benchmark::State& state) {
  Case c = reference_case(static_cast<double>(state.range(0)), 1.0);
  c.run.min_revolutions = c.run.max_revolutions = 7;
  double revs = 0, steps = 0;
  run_case(state, c, revs, steps);
}
BENCHMARK(BM_SevenRevolutions)->Arg(1500)->Unit(benchmark::kMillisecond)->UseRealTime();

void report_accuracy() {
  auto rel = [](double a, double b) { return std::abs(a / b - 1); };
  for (double rpm : {1500.0, 5500.0}) {
    const SimulationResult a = simulate(reference_case(rpm, 1.0));
    const SimulationResult b = simulate(reference_case(rpm, 0.01));
    std::printf(
        "accuracy %5.0f rpm: mean Q_A %.6f vs %.6f L/min (rel %.2e), mean M_1 %.6f vs %.6f N m "
        "(rel %.2e, abs %.2e, %.2e of the M_1 amplitude)\n",
        rpm, a.q_a.mean * 6e4, b.q_a.mean * 6e4, rel(a.q_a.mean, b.q_a.mean), a.m_1.mean,
        b.m_1.mean, rel(a.m_1.mean, b.m_1.mean), std::abs(a.m_1.mean - b.m_1.mean),
        std::abs(a.m_1.mean - b.m_1.mean) / b.m_1.amplitude);
    // M_1 = M_DC + M_vo (3.82): where the two nearly cancel, the parts show the real accuracy.
    std::printf(
        "               parts: mean M_DC %.6f vs %.6f (rel %.2e), mean M_vo %.6f vs %.6f "
        "(rel %.2e); %.3g and %.3g revolutions\n",
        a.m_dc_mean, b.m_dc_mean, rel(a.m_dc_mean, b.m_dc_mean), a.m_vo_mean, b.m_vo_mean,
        rel(a.m_vo_mean, b.m_vo_mean), a.revolutions, b.revolutions);
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  report_accuracy();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// Duty cycles in SI: interpolation per column, the step times of the hold columns, the load law,
// and CycleSource as a component whose events make the integrator restart at every step.
#include <gtest/gtest.h>

#include <cmath>

#include "common/units.hpp"
#include "control/duty_cycle.hpp"
#include "engine/system.hpp"
#include "engine/transient.hpp"
#include "solvers/ode.hpp"

namespace vdvp::control {
namespace {

using units::bar_to_pa;
using units::lpm_to_m3_per_s;
using units::rpm_to_rad_per_s;

// t = 0, 1, 2, 4 s: speed ramps (linear), p_ref and the load step (hold).
DutyCycle small_cycle() {
  DutyCycle d;
  d.t = {0, 1, 2, 4};
  auto set = [&](Column c, std::vector<double> v, Interpolation in) {
    d.values[static_cast<int>(c)] = std::move(v);
    d.interpolation[static_cast<int>(c)] = in;
  };
  set(Column::kSpeed,
      {rpm_to_rad_per_s(1000), rpm_to_rad_per_s(2000), rpm_to_rad_per_s(2000),
       rpm_to_rad_per_s(3000)},
      Interpolation::kLinear);
  set(Column::kPRef, {bar_to_pa(6), bar_to_pa(10), bar_to_pa(10), bar_to_pa(6)},
      Interpolation::kHold);
  set(Column::kLoadA, {1e11, 1e11, 2e11, 2e11}, Interpolation::kHold);
  set(Column::kLoadB, {1e8, 1e8, 1e8, 1e8}, Interpolation::kHold);
  return d;
}

TEST(DutyCycle, NamesRoundTrip) {
  for (int i = 0; i < kColumnCount; ++i) {
    const Column c = static_cast<Column>(i);
    EXPECT_EQ(column_from_key(column_key(c)), c);
  }
  EXPECT_FALSE(column_from_key("speed"));
  EXPECT_EQ(interpolation_from_name("hold"), Interpolation::kHold);
  EXPECT_EQ(interpolation_from_name("linear"), Interpolation::kLinear);
  EXPECT_FALSE(interpolation_from_name("cubic"));
  EXPECT_EQ(event_kind_from_name("speed_transient"), EventKind::kSpeedTransient);
  EXPECT_EQ(provenance_from_name("measured"), Provenance::kMeasured);
  EXPECT_FALSE(provenance_from_name("guessed"));
  // SI factors: 1 bar/(L/min)^2 = 1e5 / (1/60000)^2 Pa/(m^3/s)^2.
  EXPECT_DOUBLE_EQ(column_si_per_unit(Column::kLoadA), 1e5 * 6e4 * 6e4);
  EXPECT_DOUBLE_EQ(column_si_per_unit(Column::kLoadB), 1e5 * 6e4);
  EXPECT_DOUBLE_EQ(column_si_per_unit(Column::kSpeed), 2 * units::kPi / 60);
}

TEST(DutyCycle, InterpolatesEachColumnByItsRule) {
  const DutyCycle d = small_cycle();
  // Linear speed: halfway between samples; clamped outside.
  EXPECT_NEAR(d.value(Column::kSpeed, 0.5), rpm_to_rad_per_s(1500), 1e-12);
  EXPECT_NEAR(d.value(Column::kSpeed, 3.0), rpm_to_rad_per_s(2500), 1e-12);
  EXPECT_DOUBLE_EQ(d.value(Column::kSpeed, -1.0), rpm_to_rad_per_s(1000));
  EXPECT_DOUBLE_EQ(d.value(Column::kSpeed, 9.0), rpm_to_rad_per_s(3000));
  // Hold p_ref: the sample at or before t; the new value from the step time on.
  EXPECT_DOUBLE_EQ(d.value(Column::kPRef, 0.999999), bar_to_pa(6));
  EXPECT_DOUBLE_EQ(d.value(Column::kPRef, 1.0), bar_to_pa(10));
  EXPECT_DOUBLE_EQ(d.value(Column::kPRef, 3.9), bar_to_pa(10));
  EXPECT_DOUBLE_EQ(d.value(Column::kPRef, 4.0), bar_to_pa(6));
  EXPECT_DOUBLE_EQ(d.value(Column::kLoadA, 1.5), 1e11);
  EXPECT_DOUBLE_EQ(d.value(Column::kLoadA, 2.0), 2e11);
  // An absent column reads 0.
  EXPECT_FALSE(d.has(Column::kCmd));
  EXPECT_EQ(d.value(Column::kCmd, 1.0), 0.0);
  // The same column as hold instead of linear.
  DutyCycle h = d;
  h.interpolation[static_cast<int>(Column::kSpeed)] = Interpolation::kHold;
  EXPECT_DOUBLE_EQ(h.value(Column::kSpeed, 0.5), rpm_to_rad_per_s(1000));
  EXPECT_DOUBLE_EQ(h.value(Column::kSpeed, 3.0), rpm_to_rad_per_s(2000));
}

TEST(DutyCycle, StepTimesAreTheHoldColumnsChanges) {
  DutyCycle d = small_cycle();
  EXPECT_EQ(d.step_times(Column::kPRef), (std::vector<double>{1, 4}));
  EXPECT_EQ(d.step_times(Column::kLoadA), (std::vector<double>{2}));
  EXPECT_TRUE(d.step_times(Column::kLoadB).empty());
  EXPECT_TRUE(d.step_times(Column::kSpeed).empty());  // linear: no steps
  EXPECT_EQ(d.step_times(), (std::vector<double>{1, 2, 4}));
}

TEST(DutyCycle, SignalOutlivesTheCycle) {
  std::function<double(double)> f;
  {
    const DutyCycle d = small_cycle();
    f = d.p_ref_function();
  }
  EXPECT_DOUBLE_EQ(f(0.5), bar_to_pa(6));
  EXPECT_DOUBLE_EQ(f(1.5), bar_to_pa(10));
}

TEST(DutyCycle, LoadFlowSolvesTheQuadraticLoad) {
  // 8.23: p = 0.01 Q^2 + 0.11 Q (bar, L/min): 5 bar takes 17.52 L/min.
  const double a = 0.01 * column_si_per_unit(Column::kLoadA);
  const double b = 0.11 * column_si_per_unit(Column::kLoadB);
  const double q = load_flow(a, b, bar_to_pa(5));
  EXPECT_NEAR(a * q * q + b * q, bar_to_pa(5), 1e-6);
  EXPECT_NEAR(units::m3_per_s_to_lpm(q), (-0.11 + std::sqrt(0.0121 + 0.2)) / 0.02, 1e-9);
  EXPECT_NEAR(load_flow(0, b, bar_to_pa(5)), bar_to_pa(5) / b, 1e-15);
  EXPECT_NEAR(load_flow(a, b, -bar_to_pa(5)), -q, 1e-15);
  CycleLimits l;
  EXPECT_TRUE(std::isinf(l.band_at(100)));
  l.tracking_bands = {{rpm_to_rad_per_s(2000), 1e5}, {rpm_to_rad_per_s(5500), 1.5e5}};
  EXPECT_EQ(l.band_at(rpm_to_rad_per_s(1000)), 1e5);
  EXPECT_EQ(l.band_at(rpm_to_rad_per_s(3000)), 1.5e5);
  EXPECT_EQ(l.band_at(rpm_to_rad_per_s(6000)), 1.5e5);
}

TEST(CycleSource, OutputsFollowTheContract) {
  const CycleSource src(small_cycle());
  EXPECT_EQ(src.name(), "cycle");
  for (const char* n : {"omega", "p_ref", "load_a", "load_b", "q_demand", "cmd"})
    EXPECT_GE(src.output_index(n), 0) << n;
  EXPECT_EQ(src.num_states(), 0);
  EXPECT_EQ(src.num_inputs(), 0);
  ASSERT_EQ(src.num_events(), 3);
  double y[6];
  const engine::Context c{3.0, nullptr, nullptr};
  ASSERT_TRUE(src.evaluate_outputs(c, nullptr, y));
  EXPECT_NEAR(y[CycleSource::kOmega], rpm_to_rad_per_s(2500), 1e-12);
  EXPECT_EQ(y[CycleSource::kPRef], bar_to_pa(10));
  EXPECT_EQ(y[CycleSource::kLoadA], 2e11);
  EXPECT_EQ(y[CycleSource::kLoadB], 1e8);
  EXPECT_EQ(y[CycleSource::kQDemand], 0.0);  // the cycle gives a, b
  EXPECT_EQ(y[CycleSource::kCmd], 0.0);      // no cmd_V column
  double g[3];
  ASSERT_TRUE(src.event_functions(c, nullptr, g));
  EXPECT_EQ(g[0], 2.0);
  EXPECT_EQ(g[1], 1.0);
  EXPECT_EQ(g[2], -1.0);

  // A flow-demand cycle reports q_demand and zero a, b.
  DutyCycle q = small_cycle();
  q.values[static_cast<int>(Column::kLoadA)].clear();
  q.values[static_cast<int>(Column::kLoadB)].clear();
  q.values[static_cast<int>(Column::kQDemand)] = std::vector<double>(4, lpm_to_m3_per_s(10));
  q.values[static_cast<int>(Column::kCmd)] = {5, 5, 6, 6};
  q.interpolation[static_cast<int>(Column::kCmd)] = Interpolation::kLinear;
  const CycleSource qs(q, "duty");
  EXPECT_EQ(qs.name(), "duty");
  ASSERT_TRUE(qs.evaluate_outputs(c, nullptr, y));
  EXPECT_NEAR(y[CycleSource::kQDemand], lpm_to_m3_per_s(10), 1e-15);
  EXPECT_EQ(y[CycleSource::kLoadA], 0.0);
  EXPECT_DOUBLE_EQ(y[CycleSource::kCmd], 6.0);
  EXPECT_EQ(qs.num_events(), 2);  // only the p_ref steps now (cmd is linear, q_demand constant)
}

// x' = u: integrates whatever it is connected to.
class Integrator final : public engine::Component {
 public:
  Integrator() : Component("int") {
    add_state({"x", "-", 1e-12, -1e12, 1e12, 1.0});
    add_input({"u", "-", false, 1.0});
  }
  bool evaluate_outputs(const engine::Context&, engine::Scratch*, double*) const override {
    return true;
  }
  bool derivatives(const engine::Context& c, engine::Scratch*, double* xdot) const override {
    xdot[0] = c.u[0] * 1e-5;  // p_ref in bar s
    return true;
  }
};

struct RunResult {
  double x6;
  std::vector<double> fired;
  long error_test_failures;
};

// across_steps: the transient driver stopping at the cycle's step times (TransientOptions::
// stop_times), in two runs split at `split` (0: one run); else CVODE across them.
RunResult integrate(const DutyCycle& d, bool across_steps, double split = 0) {
  engine::SystemBuilder b("cycle-test");
  auto& src = b.add(std::make_unique<CycleSource>(d));
  b.add(std::make_unique<Integrator>());
  b.connect("cycle.p_ref", "int.u");
  auto sys = b.build();
  RunResult r{};
  if (across_steps) {
    engine::TransientOptions o;
    o.ode.rtol = 1e-10;
    o.dt_out = 0.5;
    o.outputs = {"int.x"};
    o.stop_times = src.event_times();
    std::vector<double> y0;
    if (split > 0) {
      o.t_end = split;
      const engine::TransientResult first = engine::run_transient(*sys, o);
      y0 = {first.values[0].back()};
      r.error_test_failures += first.solver.error_test_failures;
      for (const auto& e : first.events) r.fired.push_back(e.t);
      o.t0 = split;
    }
    o.t_end = 6.0;
    const engine::TransientResult res = engine::run_transient(*sys, o, y0);
    r.x6 = res.values[0].back();
    r.error_test_failures += res.solver.error_test_failures;
    for (const auto& e : res.events) r.fired.push_back(e.t);
    return r;
  }
  solvers::OdeOptions o;
  o.rtol = 1e-10;
  o.atol = sys->abs_tolerances();
  solvers::CvodeIntegrator cv(*sys, o);
  std::vector<double> y0(1);
  sys->initial_state(y0.data());
  cv.reset(0, y0.data());
  EXPECT_GE(cv.step_to(6.0), 6.0);
  double y[1];
  cv.interpolate(6.0, y);
  r.x6 = y[0];
  for (const auto& e : cv.event_log()) r.fired.push_back(e.t);
  r.error_test_failures = cv.stats().error_test_failures;
  return r;
}

TEST(CycleSource, IntegratorRestartsAtEveryStep) {
  // p_ref steps at 1 s and 4 s, the load at 2 s; the speed ramps. The integral of a held p_ref
  // is piecewise linear.
  DutyCycle d = small_cycle();
  d.t.push_back(6);
  for (auto& v : d.values)
    if (!v.empty()) v.push_back(v.back());
  const double exact = 6 * 1 + 10 * 3 + 6 * 2;
  // Root events alone: the integrator restarts at each step once a step across it has passed.
  const RunResult roots = integrate(d, false);
  EXPECT_NEAR(roots.x6, exact, 1e-7);
  ASSERT_EQ(roots.fired.size(), 3u);
  EXPECT_NEAR(roots.fired[0], 1.0, 1e-9);
  EXPECT_NEAR(roots.fired[1], 2.0, 1e-9);
  EXPECT_NEAR(roots.fired[2], 4.0, 1e-9);
  // At the located time the new value already holds, so the restart starts on the right side.
  for (double tf : roots.fired)
    EXPECT_DOUBLE_EQ(d.value(Column::kPRef, tf), d.value(Column::kPRef, tf + 1e-6));
  // Stopping at the step times: exact, and no step is ever rejected for straddling a jump.
  const RunResult stops = integrate(d, true);
  EXPECT_NEAR(stops.x6, exact, 1e-10);
  EXPECT_EQ(stops.error_test_failures, 0);
  EXPECT_GT(roots.error_test_failures, 0);  // what the stops save
  // Two calls, the first ending on the 4 s step: the second restarts there.
  const RunResult split = integrate(d, true, 4.0);
  EXPECT_NEAR(split.x6, exact, 1e-10);
  EXPECT_EQ(split.error_test_failures, 0);
}

}  // namespace
}  // namespace vdvp::control

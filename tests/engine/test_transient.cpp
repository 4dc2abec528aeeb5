#include <gtest/gtest.h>

#include <memory>

#include "engine/component.hpp"
#include "engine/system.hpp"
#include "engine/transient.hpp"

namespace vdvp::engine {
namespace {

// A held input: 0 before t_step, 1 from it on (a reference step of a duty cycle).
class Step final : public Component {
 public:
  explicit Step(double t_step) : Component("step"), t_(t_step) { add_output({"u", "1"}); }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    y[0] = c.t >= t_ ? 1.0 : 0.0;
    return true;
  }

 private:
  double t_;
};

// x' = -x + u: after the step x = 1 - exp(-(t - t_step)).
class Lag final : public Component {
 public:
  Lag() : Component("lag") {
    add_state({.name = "x", .unit = "1", .atol = 1e-12});
    add_input({.name = "u", .unit = "1", .feedthrough = false});
  }
  bool evaluate_outputs(const Context&, Scratch*, double*) const override { return true; }
  bool derivatives(const Context& c, Scratch*, double* xdot) const override {
    xdot[0] = -c.x[0] + c.u[0];
    return true;
  }
};

TransientResult run(const std::vector<double>& stops) {
  SystemBuilder b("test");
  b.add(std::make_unique<Step>(0.3));
  b.add(std::make_unique<Lag>());
  b.connect("step.u", "lag.u");
  auto sys = b.build();
  TransientOptions o;
  o.t_end = 1.0;
  o.dt_out = 0.01;
  o.outputs = {"lag.x"};
  o.ode.rtol = 1e-10;
  o.stop_times = stops;
  return run_transient(*sys, o);
}

TEST(Transient, StopTimesRestartAtAJumpOfAHeldInput) {
  const TransientResult with = run({0.3, 5.0, -1.0});  // outside the span: ignored
  const TransientResult without = run({});
  ASSERT_EQ(with.t.size(), 101u);
  ASSERT_EQ(without.t.size(), 101u);
  double worst = 0;
  for (std::size_t k = 0; k < with.t.size(); ++k) {
    EXPECT_NEAR(with.t[k], 0.01 * static_cast<double>(k), 1e-12);
    const double t = with.t[k];
    const double exact = t < 0.3 ? 0.0 : 1.0 - std::exp(-(t - 0.3));
    worst = std::max(worst, std::abs(with.values[0][k] - exact));
  }
  EXPECT_LT(worst, 1e-8);
  // Without the stop the integrator finds the jump by failing steps across it.
  EXPECT_LT(with.solver.error_test_failures + with.solver.nonlinear_failures,
            without.solver.error_test_failures + without.solver.nonlinear_failures);
}

}  // namespace
}  // namespace vdvp::engine

// The composer: components wired by name into one ODE system. A mass on a spring split into two
// components against its closed form, the chain-rule Jacobian against differences of the
// composed right-hand side, and the error messages for miswired systems.
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.hpp"
#include "engine/system.hpp"
#include "tests/support.hpp"

namespace vdvp::engine {
namespace {

// m x'' = F: states x, v; input F (read by the derivatives only); output momentum m v.
class Mass final : public Component {
 public:
  Mass(double m, double x0) : Component("mass"), m_(m), x0_(x0) {
    add_state({"x", "m", 1e-10, -1, 1, 1e-2});
    add_state({"v", "m/s", 1e-10, -10, 10, 1e-1});
    add_input({"F", "N", false, 1.0});
    add_output({"momentum", "kg m/s"});
  }
  void initial_state(double* x) const override {
    x[0] = x0_;
    x[1] = 0;
  }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    y[0] = m_ * c.x[1];
    return true;
  }
  bool derivatives(const Context& c, Scratch*, double* xdot) const override {
    xdot[0] = c.x[1];
    xdot[1] = c.u[0] / m_;
    return true;
  }
  bool jacobian(const Context&, Scratch*, JacobianBlocks& J) const override {
    J.fx(0, 1) = 1;
    J.fu(1, 0) = 1 / m_;
    J.gx(0, 1) = m_;
    J.u_known[0] = 1;
    return true;
  }

 private:
  double m_, x0_;
};

// F = -k x - c v with a cubic hardening term: no analytic Jacobian, so the composer differences it.
class Spring final : public Component {
 public:
  Spring(double k, double c, double k3) : Component("spring"), k_(k), c_(c), k3_(k3) {
    add_input({"x", "m", true, 1e-2});
    add_input({"v", "m/s", true, 1e-1});
    add_output({"F", "N"});
  }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    const double x = c.u[0];
    y[0] = -k_ * x - c_ * c.u[1] - k3_ * x * x * x;
    return true;
  }

 private:
  double k_, c_, k3_;
};

// A pass-through with direct feedthrough, for loops.
class Gain final : public Component {
 public:
  explicit Gain(std::string name) : Component(std::move(name)) {
    add_input({"in", "-", true, 1.0});
    add_output({"out", "-"});
  }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    y[0] = 2 * c.u[0];
    return true;
  }
};

std::unique_ptr<System> oscillator(double k, double c, double k3) {
  SystemBuilder b("oscillator");
  b.add(std::make_unique<Mass>(2.0, 0.05));
  b.add(std::make_unique<Spring>(k, c, k3));
  b.connect("mass.x", "spring.x");
  b.connect("mass.v", "spring.v");
  b.connect("spring.F", "mass.F");
  return b.build();
}

TEST(System, MassOnSpringFollowsItsClosedForm) {
  auto sys = oscillator(50.0, 0.0, 0.0);
  solvers::OdeOptions o;
  o.rtol = 1e-10;
  o.atol = sys->abs_tolerances();
  solvers::CvodeIntegrator cv(*sys, o);
  std::vector<double> y(sys->size());
  sys->initial_state(y.data());
  cv.reset(0.0, y.data());
  const double w = std::sqrt(50.0 / 2.0);
  for (double t : {0.1, 0.7, 1.3, 2.9}) {
    cv.step_to(t);
    cv.interpolate(t, y.data());
    EXPECT_NEAR(y[0], 0.05 * std::cos(w * t), 1e-8) << t;
    EXPECT_NEAR(y[1], -0.05 * w * std::sin(w * t), 1e-7) << t;
    ASSERT_TRUE(sys->observe(t, y.data()));
    EXPECT_DOUBLE_EQ(sys->value(sys->signal("mass.momentum")), 2.0 * y[1]);
  }
}

TEST(System, ChainRuleJacobianMatchesDifferencesOfTheComposedSystem) {
  auto sys = oscillator(50.0, 0.7, 3e4);
  const int n = sys->size();
  std::vector<double> y = {0.031, -0.4}, f(n), fp(n), fm(n);
  ASSERT_TRUE(sys->rhs(0.2, y.data(), f.data()));
  Eigen::MatrixXd J(n, n);
  ASSERT_TRUE(sys->jacobian(0.2, y.data(), f.data(), J));
  for (int j = 0; j < n; ++j) {
    std::vector<double> a = y, b = y;
    const double h = 1e-6;
    a[j] += h;
    b[j] -= h;
    sys->rhs(0.2, a.data(), fp.data());
    sys->rhs(0.2, b.data(), fm.data());
    for (int i = 0; i < n; ++i)
      EXPECT_NEAR(J(i, j), (fp[i] - fm[i]) / (2 * h), 1e-5 * (1 + std::abs(J(i, j))))
          << "J(" << i << ", " << j << ")";
  }
  // d v' / d x = -(k + 3 k3 x^2) / m exactly.
  EXPECT_NEAR(J(1, 0), -(50.0 + 3 * 3e4 * 0.031 * 0.031) / 2.0, 1e-5);
}

TEST(System, UnconnectedInputNamesTheInput) {
  SystemBuilder b("rig.json");
  b.add(std::make_unique<Mass>(1.0, 0.0));
  const std::string m = test_support::error_of([&] { b.build(); });
  EXPECT_NE(m.find("rig.json"), std::string::npos) << m;
  EXPECT_NE(m.find("mass.F"), std::string::npos) << m;
  EXPECT_NE(m.find("not connected"), std::string::npos) << m;
}

TEST(System, FeedthroughLoopNamesBothEnds) {
  SystemBuilder b("loop");
  b.add(std::make_unique<Gain>("a"));
  b.add(std::make_unique<Gain>("b"));
  b.connect("a.out", "b.in");
  b.connect("b.out", "a.in");
  const std::string m = test_support::error_of([&] { b.build(); });
  EXPECT_NE(m.find("algebraic loop"), std::string::npos) << m;
  EXPECT_NE(m.find("a.out -> b.in"), std::string::npos) << m;
  EXPECT_NE(m.find("b.out -> a.in"), std::string::npos) << m;
}

TEST(System, StatesBreakLoops) {
  // mass.x -> spring -> mass.F is a loop of signals but not of feedthrough: it builds.
  EXPECT_NO_THROW(oscillator(1, 0, 0));
}

TEST(System, MiswiringIsRefusedWithBothEnds) {
  auto expect = [](const std::function<void(SystemBuilder&)>& wire, const std::string& a,
                   const std::string& b) {
    SystemBuilder sb("w");
    sb.add(std::make_unique<Mass>(1.0, 0.0));
    sb.add(std::make_unique<Spring>(1, 0, 0));
    wire(sb);
    const std::string m = test_support::error_of([&] { sb.build(); });
    EXPECT_NE(m.find(a), std::string::npos) << m;
    EXPECT_NE(m.find(b), std::string::npos) << m;
  };
  expect([](SystemBuilder& b) { b.connect("mass.y", "spring.x"); }, "mass.y",
         "no output or state 'y'");
  expect([](SystemBuilder& b) { b.connect("mass.x", "damper.x"); }, "damper.x",
         "no component 'damper'");
  expect([](SystemBuilder& b) { b.connect("mass.x", "spring.q"); }, "spring.q", "has no input 'q'");
  expect(
      [](SystemBuilder& b) {
        b.connect("mass.x", "spring.x");
        b.connect("mass.v", "spring.x");
      },
      "spring.x", "connected twice");
  expect([](SystemBuilder& b) { b.connect("massx", "spring.x"); }, "massx", "component.name");
}

// An event on x (a state) or on the spring's force (an input): g = x - 0.01 or g = F.
class Trigger final : public Component {
 public:
  explicit Trigger(bool on_input) : Component("trigger"), on_input_(on_input) {
    add_state({"z", "-", 1e-10, -1e9, 1e9, 1.0});
    add_input({"F", "N", false, 1.0});
    add_event({"crossing", 0, false});
  }
  bool evaluate_outputs(const Context&, Scratch*, double*) const override { return true; }
  bool derivatives(const Context& c, Scratch*, double* xdot) const override {
    xdot[0] = c.u[0];
    return true;
  }
  bool events_read_inputs() const override { return on_input_; }
  bool event_functions(const Context& c, Scratch*, double* g) const override {
    g[0] = on_input_ ? c.u[0] : c.x[0] - 0.01;
    return true;
  }

 private:
  bool on_input_;
};

// Counts its evaluations: a spring whose outputs only the events might need.
class CountingSpring final : public Component {
 public:
  explicit CountingSpring(int* n) : Component("spring"), n_(n) {
    add_input({"x", "m", true, 1e-2});
    add_output({"F", "N"});
  }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    ++*n_;
    y[0] = -100 * c.u[0];
    return true;
  }

 private:
  int* n_;
};

// Event functions of states only need no outputs: the composer evaluates none for them, and
// their values are those of the states; one that reads an input sees its current value.
TEST(System, EventsOfStatesOnlyEvaluateNoOutputs) {
  for (const bool on_input : {false, true}) {
    int n = 0;
    SystemBuilder b("events");
    b.add(std::make_unique<Mass>(2.0, 0.05));
    b.add(std::make_unique<CountingSpring>(&n));
    b.add(std::make_unique<Trigger>(on_input));
    b.connect("mass.x", "spring.x");
    b.connect("spring.F", "mass.F");
    b.connect("spring.F", "trigger.F");
    auto sys = b.build();
    const double y[3] = {0.03, 0.0, 0.5};
    double g = 0;
    const int before = n;
    ASSERT_TRUE(sys->event_functions(0.0, y, &g));
    if (on_input) {
      EXPECT_EQ(n, before + 1);
      EXPECT_DOUBLE_EQ(g, -100 * 0.03);
    } else {
      EXPECT_EQ(n, before);
      EXPECT_DOUBLE_EQ(g, 0.5 - 0.01);
    }
  }
}

TEST(System, DuplicateComponentNamesAreRefused) {
  SystemBuilder b("dup");
  b.add(std::make_unique<Gain>("g"));
  EXPECT_THROW(b.add(std::make_unique<Gain>("g")), InputError);
}

}  // namespace
}  // namespace vdvp::engine

// Events (root functions) of the CVODE wrapper, each against a closed-form answer.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "oscillator.hpp"
#include "solvers/ode.hpp"

namespace vdvp::solvers {
namespace {

constexpr double kPi = std::numbers::pi;

// A ball dropped from h: y'' = -g, at the floor (y falls through 0) v <- -e v. The apex
// (v falls through 0) is a second, non-resetting event. q' = y integrates the height.
class BouncingBall : public OdeSystem {
 public:
  double g = 9.81, e = 0.8;
  int on_event_calls = 0;
  int size() const override { return 2; }
  bool rhs(double, const double* y, double* f) override {
    f[0] = y[1];
    f[1] = -g;
    return true;
  }
  int quadrature_size() const override { return 1; }
  bool quadrature_rhs(double, const double* y, double* q) override {
    q[0] = y[0];
    return true;
  }
  // In the error test: y is a parabola the steps grow over, q a cubic they must resolve too.
  std::vector<double> quadrature_atol() const override { return {1e-12}; }
  std::vector<EventSpec> event_specs() const override {
    return {{"floor", -1, false}, {"apex", -1, false}};
  }
  bool event_functions(double, const double* y, double* gout) override {
    gout[0] = y[0];
    gout[1] = y[1];
    return true;
  }
  bool on_event(double, double* y, const std::vector<EventRecord>& fired) override {
    ++on_event_calls;
    bool changed = false;
    for (const EventRecord& r : fired) {
      EXPECT_FALSE(r.reset);  // not known before on_event returns
      if (r.index == 0) {
        y[1] = -e * y[1];
        changed = true;
      }
    }
    return changed;
  }
};

OdeOptions tight() {
  OdeOptions o;
  o.rtol = 1e-10;
  o.atol = {1e-12};
  return o;
}

// Bounce k (k >= 1) at t_k = T (1 + 2 e (1 - e^(k-1)) / (1 - e)), T = sqrt(2h/g): the first fall
// takes T, flight k-1 -> k takes 2 e^(k-1) T... summed: T + sum_{j=1}^{k-1} 2 e^j T. The apex
// after bounce k is e^k T later at height (e^k g T)^2 / (2g) = e^(2k) h.
TEST(CvodeEvents, BouncingBallMatchesClosedForm) {
  BouncingBall sys;
  const double h = 1.0, e = sys.e, g = sys.g;
  const double T = std::sqrt(2 * h / g);
  auto t_bounce = [&](int k) { return T * (1 + 2 * e * (1 - std::pow(e, k - 1)) / (1 - e)); };
  CvodeIntegrator cv(sys, tight());
  const double y0[2] = {h, 0.0};
  cv.reset(0, y0);
  const int n_bounces = 8;
  const double t_end = t_bounce(n_bounces) + 1.5 * std::pow(e, n_bounces) * T;
  cv.set_stop_time(t_end);  // one_step() steps past tout, into bounce 9, without it
  int floors = 0, apexes = 0;
  while (cv.time() < t_end) {
    cv.one_step(t_end);
    if (!cv.stopped_at_event()) continue;
    const EventRecord& r = cv.event_log().back();
    EXPECT_DOUBLE_EQ(r.t, cv.time());
    double y[2];
    cv.interpolate(r.t, y);
    if (r.index == 0) {
      ++floors;
      const double tk = t_bounce(floors);
      EXPECT_NEAR(r.t, tk, 1e-6 * tk) << "bounce " << floors;
      EXPECT_NEAR(y[1], -std::pow(e, floors - 1) * g * T, 1e-6 * g * T);  // before the reset
    } else {
      ++apexes;
      const double ta = t_bounce(apexes) + std::pow(e, apexes) * T;
      const double ha = std::pow(e, 2 * apexes) * h;
      EXPECT_NEAR(r.t, ta, 1e-6 * ta) << "apex " << apexes;
      EXPECT_NEAR(y[0], ha, 1e-6 * ha) << "apex " << apexes;
    }
  }
  EXPECT_EQ(floors, n_bounces);
  EXPECT_EQ(apexes, n_bounces);  // none at t = 0, where v starts exactly at 0
  const auto& log = cv.event_log();
  ASSERT_EQ(log.size(), 2u * n_bounces);
  for (size_t i = 0; i < log.size(); ++i) {
    const bool floor = i % 2 == 0;
    EXPECT_EQ(log[i].index, floor ? 0 : 1) << i;
    EXPECT_EQ(log[i].name, floor ? "floor" : "apex") << i;
    EXPECT_EQ(log[i].direction, -1) << i;
    EXPECT_EQ(log[i].reset, floor) << i;
  }
  EXPECT_EQ(sys.on_event_calls, 2 * n_bounces);
  EXPECT_EQ(cv.events_dropped(), 0);
  EXPECT_FALSE(cv.terminated());
}

// Quadratures continue across the resets: int_0^{t_k} y dt = 2hT/3 (the first fall) plus the
// parabolic arches of flights 1..k-1, (2/3) base height = (2/3)(2 e^j T)(e^(2j) h).
TEST(CvodeEvents, QuadratureContinuesAcrossResets) {
  BouncingBall sys;
  const double h = 1.0, e = sys.e;
  const double T = std::sqrt(2 * h / sys.g);
  CvodeIntegrator cv(sys, tight());
  const double y0[2] = {h, 0.0};
  cv.reset(0, y0);
  int floors = 0;
  double expected = 2 * h * T / 3;
  while (floors < 6) {
    cv.one_step(10.0);
    if (!cv.stopped_at_event() || cv.event_log().back().index != 0) continue;
    ++floors;
    if (floors > 1) expected += 4.0 / 3.0 * std::pow(e, 3 * (floors - 1)) * h * T;
    double q = 0;
    cv.interpolate_quadrature(cv.time(), &q);
    EXPECT_NEAR(q, expected, 1e-7 * expected) << "bounce " << floors;
  }
}

// Before the next step the state is the one just before the reset; after the reset the history
// before the event is gone.
TEST(CvodeEvents, InterpolationUpToEventIsPreReset) {
  BouncingBall sys;
  const double h = 1.0, g = sys.g;
  const double T = std::sqrt(2 * h / g);
  CvodeIntegrator cv(sys, tight());
  const double y0[2] = {h, 0.0};
  cv.reset(0, y0);
  while (!cv.stopped_at_event()) cv.one_step(10.0);
  const double te = cv.time();
  EXPECT_NEAR(te, T, 1e-8);
  EXPECT_NEAR(cv.state()[1], -g * T, 1e-7);  // state() too is pre-reset
  double y[2];
  cv.interpolate(te, y);
  EXPECT_NEAR(y[0], 0.0, 1e-8);
  EXPECT_NEAR(y[1], -g * T, 1e-7);
  const double tb = te - 1e-4;  // inside the last step, before the event
  cv.interpolate(tb, y);
  EXPECT_NEAR(y[0], h - 0.5 * g * tb * tb, 1e-8);
  EXPECT_FALSE(cv.event_log()[0].reset);  // not applied yet

  cv.one_step(10.0);  // applies the reset, then steps on from te
  EXPECT_FALSE(cv.stopped_at_event());
  EXPECT_TRUE(cv.event_log()[0].reset);
  cv.interpolate(te, y);
  EXPECT_NEAR(y[1], sys.e * g * T, 1e-7);
  EXPECT_THROW(cv.interpolate(tb, y), SolverError);
}

// x' = u - x, u = 1 until x rises through 0.7, then 0 until x falls through 0.3, ...
// From x(0) = 0: x = 1 - e^-t reaches 0.7 at ln(1/0.3); x = 0.7 e^-s falls to 0.3 after
// ln(0.7/0.3); x = 1 - 0.7 e^-s rises to 0.7 after ln(0.7/0.3) again: period 2 ln(7/3).
// u is held in the state (u' = 0) and switched by on_event. The first crossing of x = 0.3 is
// rising and is filtered out by its direction.
class Relay : public OdeSystem {
 public:
  int switches = 0;
  int size() const override { return 2; }
  bool rhs(double, const double* y, double* f) override {
    f[0] = y[1] - y[0];
    f[1] = 0.0;
    return true;
  }
  std::vector<EventSpec> event_specs() const override {
    return {{"off", +1, false}, {"on", -1, false}};
  }
  bool event_functions(double, const double* y, double* g) override {
    g[0] = y[0] - 0.7;
    g[1] = y[0] - 0.3;
    return true;
  }
  bool on_event(double, double* y, const std::vector<EventRecord>& fired) override {
    for (const EventRecord& r : fired) y[1] = r.index == 0 ? 0.0 : 1.0;
    switches += static_cast<int>(fired.size());
    return true;
  }
};

double relay_switch_time(int k) {  // k = 1, 2, ...
  return std::log(1 / 0.3) + (k - 1) * std::log(0.7 / 0.3);
}

TEST(CvodeEvents, RelayWithHysteresisSwitchesAtClosedFormTimes) {
  Relay sys;
  CvodeIntegrator cv(sys, tight());
  const double y0[2] = {0.0, 1.0};
  cv.reset(0, y0);
  const int n = 10;
  const double t_end = relay_switch_time(n) + 0.1;
  cv.set_stop_time(t_end);  // survives the restarts at the switches
  EXPECT_EQ(cv.step_to(t_end), t_end);
  const auto& log = cv.event_log();
  ASSERT_EQ(log.size(), static_cast<size_t>(n));
  for (int k = 1; k <= n; ++k) {
    const EventRecord& r = log[k - 1];
    EXPECT_NEAR(r.t, relay_switch_time(k), 1e-6) << "switch " << k;
    EXPECT_EQ(r.name, k % 2 ? "off" : "on");
    EXPECT_EQ(r.direction, k % 2 ? +1 : -1);
    EXPECT_TRUE(r.reset);
  }
  EXPECT_NEAR(log[2].t - log[0].t, 2 * std::log(7.0 / 3.0), 1e-6);  // the period
  // After switch 10 (on, at x = 0.3): x = 1 - 0.7 e^-(t - t10).
  EXPECT_NEAR(cv.state()[0], 1 - 0.7 * std::exp(-(cv.time() - log.back().t)), 1e-7);
  EXPECT_EQ(cv.state()[1], 1.0);
}

TEST(CvodeEvents, EventLogLimitCountsDropped) {
  Relay sys;
  OdeOptions o = tight();
  o.max_event_log = 3;
  CvodeIntegrator cv(sys, o);
  const double y0[2] = {0.0, 1.0};
  cv.reset(0, y0);
  cv.step_to(relay_switch_time(10) + 0.1);
  EXPECT_EQ(sys.switches, 10);  // dropped from the log, still applied
  ASSERT_EQ(cv.event_log().size(), 3u);
  EXPECT_NEAR(cv.event_log()[2].t, relay_switch_time(3), 1e-6);  // the first ones are kept
  EXPECT_EQ(cv.events_dropped(), 7);
  EXPECT_NEAR(cv.state()[0], 1 - 0.7 * std::exp(-(cv.time() - relay_switch_time(10))), 1e-7);
  cv.clear_event_log();
  EXPECT_TRUE(cv.event_log().empty());
  EXPECT_EQ(cv.events_dropped(), 0);
  o.max_event_log = -1;
  EXPECT_THROW(CvodeIntegrator(sys, o), InputError);
}

// y = (sin t, cos t) with g = sin t - 1/2: rising at pi/6, 13pi/6, falling at 5pi/6, 17pi/6.
class OscillatorEvent : public OdeSystem {
 public:
  int direction = 0;
  bool terminal = false;
  bool fail = false;
  int copies = 1;  // identical event functions, all firing at the same time
  int on_event_calls = 0;
  size_t last_fired = 0;
  int size() const override { return 2; }
  bool rhs(double, const double* y, double* f) override {
    f[0] = y[1];
    f[1] = -y[0];
    return true;
  }
  std::vector<EventSpec> event_specs() const override {
    std::vector<EventSpec> s;
    for (int i = 0; i < copies; ++i) s.push_back({"half" + std::to_string(i), direction, terminal});
    return s;
  }
  bool event_functions(double, const double* y, double* g) override {
    for (int i = 0; i < copies; ++i) g[i] = y[0] - 0.5;
    return !fail;
  }
  bool on_event(double, double*, const std::vector<EventRecord>& fired) override {
    ++on_event_calls;
    last_fired = fired.size();
    return false;
  }
};

std::vector<double> event_times(const CvodeIntegrator& cv) {
  std::vector<double> t;
  for (const EventRecord& r : cv.event_log()) t.push_back(r.t);
  return t;
}

TEST(CvodeEvents, DirectionFiltersCrossings) {
  const double rise1 = kPi / 6, fall1 = 5 * kPi / 6, rise2 = 13 * kPi / 6, fall2 = 17 * kPi / 6;
  const std::vector<std::vector<double>> expected = {
      {rise1, rise2}, {fall1, fall2}, {rise1, fall1, rise2, fall2}};
  const int dirs[3] = {+1, -1, 0};
  for (int c = 0; c < 3; ++c) {
    OscillatorEvent sys;
    sys.direction = dirs[c];
    CvodeIntegrator cv(sys, tight());
    const double y0[2] = {0.0, 1.0};
    cv.reset(0, y0);
    cv.step_to(4 * kPi);
    const std::vector<double> t = event_times(cv);
    ASSERT_EQ(t.size(), expected[c].size()) << "direction " << dirs[c];
    for (size_t i = 0; i < t.size(); ++i) {
      EXPECT_NEAR(t[i], expected[c][i], 1e-8) << "direction " << dirs[c];
      const bool rising = std::cos(expected[c][i]) > 0;  // d/dt sin t
      EXPECT_EQ(cv.event_log()[i].direction, rising ? +1 : -1);
      EXPECT_FALSE(cv.event_log()[i].reset);
    }
    EXPECT_EQ(sys.on_event_calls, static_cast<int>(t.size()));
  }
}

TEST(CvodeEvents, SimultaneousEventsFireTogether) {
  OscillatorEvent sys;
  sys.copies = 3;
  sys.direction = +1;
  CvodeIntegrator cv(sys, tight());
  const double y0[2] = {0.0, 1.0};
  cv.reset(0, y0);
  cv.step_to(1.0);  // past pi/6
  ASSERT_EQ(cv.event_log().size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(cv.event_log()[i].index, i);
    EXPECT_EQ(cv.event_log()[i].name, "half" + std::to_string(i));
    EXPECT_EQ(cv.event_log()[i].t, cv.event_log()[0].t);
  }
  EXPECT_EQ(sys.on_event_calls, 1);
  EXPECT_EQ(sys.last_fired, 3u);
}

TEST(CvodeEvents, TerminalEventStopsStepTo) {
  OscillatorEvent sys;
  sys.direction = -1;
  sys.terminal = true;
  CvodeIntegrator cv(sys, tight());
  const double y0[2] = {0.0, 1.0};
  cv.reset(0, y0);
  const double te = cv.step_to(10.0);
  EXPECT_NEAR(te, 5 * kPi / 6, 1e-8);
  EXPECT_EQ(te, cv.time());
  EXPECT_TRUE(cv.terminated());
  EXPECT_TRUE(cv.stopped_at_event());
  double y[2];
  cv.interpolate(te, y);
  EXPECT_NEAR(y[0], 0.5, 1e-9);
  const long steps = cv.steps();
  EXPECT_EQ(cv.step_to(10.0), te);  // returns at once
  EXPECT_EQ(cv.one_step(10.0), te);
  EXPECT_EQ(cv.steps(), steps);
  EXPECT_EQ(sys.on_event_calls, 0);  // a terminal stop is never applied
  ASSERT_EQ(cv.event_log().size(), 1u);

  // reinit continues past a terminal stop, keeping the log: the next falling crossing.
  cv.reinit(te, y);
  EXPECT_FALSE(cv.terminated());
  EXPECT_NEAR(cv.step_to(10.0), 17 * kPi / 6, 1e-8);
  EXPECT_TRUE(cv.terminated());
  EXPECT_EQ(cv.event_log().size(), 2u);

  // reset starts afresh: log and terminated flag cleared.
  cv.reset(0, y0);
  EXPECT_FALSE(cv.terminated());
  EXPECT_TRUE(cv.event_log().empty());
  EXPECT_NEAR(cv.step_to(10.0), 5 * kPi / 6, 1e-8);
  EXPECT_EQ(cv.event_log().size(), 1u);
}

TEST(CvodeEvents, FailingEventFunctionIsSolverError) {
  OscillatorEvent sys;
  sys.fail = true;
  CvodeIntegrator cv(sys, tight());
  const double y0[2] = {0.0, 1.0};
  cv.reset(0, y0);
  try {
    cv.step_to(1.0);
    FAIL() << "expected a SolverError";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("t = "), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("state"), std::string::npos);
  }
}

TEST(CvodeEvents, BadDirectionIsInputError) {
  OscillatorEvent sys;
  sys.direction = 2;
  EXPECT_THROW(CvodeIntegrator(sys, tight()), InputError);
}

// q' = y for y = sin t gives q = 1 - cos t.
using test_support::OscillatorWithIntegral;

// reinit from y = (0, 1) at t = 1 makes y = sin(t - 1): q(2) = 2 (1 - cos 1). The counters go on.
TEST(CvodeEvents, ReinitKeepsQuadraturesAndCounters) {
  OscillatorWithIntegral sys;
  CvodeIntegrator cv(sys, tight());
  const double y0[2] = {0.0, 1.0};
  cv.reset(0, y0);
  cv.step_to(1.0);
  const OdeStats before = cv.stats();
  cv.reinit(1.0, y0);
  EXPECT_EQ(cv.time(), 1.0);
  const OdeStats at = cv.stats();
  EXPECT_EQ(at.steps, before.steps);
  EXPECT_EQ(at.rhs_evals, before.rhs_evals);
  EXPECT_EQ(at.jac_evals, before.jac_evals);
  EXPECT_EQ(cv.steps(), before.steps);
  cv.reinit(1.0, y0);  // twice in a row: nothing counted twice, quadratures unchanged
  EXPECT_EQ(cv.stats().rhs_evals, before.rhs_evals);
  EXPECT_EQ(cv.stats().jac_evals, before.jac_evals);
  cv.step_to(2.0);
  EXPECT_GT(cv.steps(), before.steps);
  double q = 0;
  cv.interpolate_quadrature(2.0, &q);
  EXPECT_NEAR(q, 2 * (1 - std::cos(1.0)), 1e-8);
  double y[2];
  cv.interpolate(2.0, y);
  EXPECT_NEAR(y[0], std::sin(1.0), 1e-8);
  // The quadratures at t = 0 are no longer known: refused, and nothing changed.
  const double t_now = cv.time(), y_now = cv.state()[0];
  const double far[2] = {5.0, 5.0};
  EXPECT_THROW(cv.reinit(0.0, far), SolverError);
  EXPECT_EQ(cv.time(), t_now);
  EXPECT_EQ(cv.state()[0], y_now);
  cv.step_to(3.0);
  cv.interpolate(3.0, y);
  EXPECT_NEAR(y[0], std::sin(2.0), 1e-8);
}

// Event functions that would fail if ever called: an empty spec list must not set up root
// finding at all, so the integration is bit for bit the one of the system without events.
class OscillatorNoEvents : public OscillatorWithIntegral {
 public:
  std::vector<EventSpec> event_specs() const override { return {}; }
  bool event_functions(double, const double*, double*) override { return false; }
};

// An event that never fires (g = 2 + sin t > 0): root finding only watches, it does not steer.
class OscillatorIdleEvent : public OscillatorWithIntegral {
 public:
  std::vector<EventSpec> event_specs() const override { return {{"never", 0, false}}; }
  bool event_functions(double, const double* y, double* g) override {
    g[0] = 2 + y[0];
    return true;
  }
};

struct RunResult {
  OdeStats stats;
  double y0, y1, q;
};

RunResult run(OdeSystem& sys) {
  CvodeIntegrator cv(sys, tight());
  const double y0[2] = {0.0, 1.0};
  cv.reset(0, y0);
  cv.step_to(20.0);
  RunResult r{cv.stats(), cv.state()[0], cv.state()[1], 0.0};
  cv.interpolate_quadrature(cv.time(), &r.q);
  return r;
}

TEST(CvodeEvents, NoEventsIsBitIdentical) {
  OscillatorWithIntegral plain;
  OscillatorNoEvents empty;
  OscillatorIdleEvent idle;
  const RunResult a = run(plain), b = run(empty), c = run(idle);
  for (const RunResult* r : {&b, &c}) {
    EXPECT_EQ(r->stats.steps, a.stats.steps);
    EXPECT_EQ(r->stats.rhs_evals, a.stats.rhs_evals);
    EXPECT_EQ(r->stats.jac_evals, a.stats.jac_evals);
    EXPECT_EQ(r->stats.error_test_failures, a.stats.error_test_failures);
    EXPECT_EQ(r->stats.nonlinear_failures, a.stats.nonlinear_failures);
    EXPECT_EQ(r->stats.last_order, a.stats.last_order);
    EXPECT_EQ(r->stats.last_step, a.stats.last_step);
    EXPECT_EQ(r->y0, a.y0);
    EXPECT_EQ(r->y1, a.y1);
    EXPECT_EQ(r->q, a.q);
  }
}

// A duty cycle: y' = u, u toggling between 1 and 2 at t = k/10 - 1e-13, just short of the
// output times step_to() is asked for. From y(0.05) = 0 with u = 1:
// y(k/10) = 0.05 + 0.1 (u_1 + ... + u_{k-1}), u_j = 2 for odd j, 1 for even j.
class DutyCycle : public OdeSystem {
 public:
  double u = 1.0;
  int size() const override { return 1; }
  bool rhs(double, const double*, double* f) override {
    f[0] = u;
    return true;
  }
  std::vector<EventSpec> event_specs() const override { return {{"switch", 0, false}}; }
  bool event_functions(double t, const double*, double* g) override {
    g[0] = std::sin(10 * kPi * (t + 1e-13));
    return true;
  }
  bool on_event(double, double*, const std::vector<EventRecord>&) override {
    u = 3.0 - u;
    return true;  // the right-hand side changed: restart
  }
};

TEST(CvodeEvents, EventsJustShortOfOutputTimes) {
  DutyCycle sys;
  OdeOptions o = tight();
  o.max_step = 0.05;  // CVODE sees sign changes between step ends: one root per step at most
  CvodeIntegrator cv(sys, o);
  const double y0[1] = {0.0};
  cv.reset(0.05, y0);
  const int n = 40;
  double expected = 0.05;
  for (int k = 1; k <= n; ++k) {
    const double t = 0.1 * k;
    cv.step_to(t);
    double y = 0;
    cv.interpolate(t, &y);
    EXPECT_NEAR(y, expected, 1e-10) << "t = " << t;
    expected += 0.1 * (k % 2 ? 2.0 : 1.0);
  }
  ASSERT_EQ(cv.event_log().size(), static_cast<size_t>(n));
  for (int k = 1; k <= n; ++k) {
    const double tk = cv.event_log()[k - 1].t;
    EXPECT_LT(tk, 0.1 * k);  // so step_to(0.1 k) had to restart right at its target
    EXPECT_NEAR(tk, 0.1 * k - 1e-13, 1e-12);
  }
  // A restart sized by the 1e-13 left to the target would crawl up from a 1e-14 step: about 12
  // steps per interval (482 in all) instead of 4.
  EXPECT_LT(cv.steps(), 8 * n);
}

}  // namespace
}  // namespace vdvp::solvers

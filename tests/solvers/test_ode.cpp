#include <gtest/gtest.h>

#include <cmath>

#include "common/error.hpp"
#include "oscillator.hpp"
#include "solvers/ode.hpp"

namespace vdvp::solvers {
namespace {

// Robertson's chemical kinetics: the classic stiff test with a known solution at t = 40.
class Robertson : public OdeSystem {
 public:
  int size() const override { return 3; }
  bool rhs(double, const double* y, double* f) override {
    f[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
    f[2] = 3e7 * y[1] * y[1];
    f[1] = -f[0] - f[2];
    return true;
  }
  bool has_jacobian() const override { return true; }
  bool jacobian(double, const double* y, const double*, Eigen::Ref<Eigen::MatrixXd> J) override {
    J << -0.04, 1e4 * y[2], 1e4 * y[1], 0.04, -1e4 * y[2] - 6e7 * y[1], -1e4 * y[1], 0, 6e7 * y[1],
        0;
    return true;
  }
};

// y' = -lambda (y - cos t): stiff relaxation onto a known closed form.
class Relax : public OdeSystem {
 public:
  double lambda = 1e6;
  int size() const override { return 1; }
  bool rhs(double t, const double* y, double* f) override {
    f[0] = -lambda * (y[0] - std::cos(t));
    return true;
  }
};

// A small oscillation x = y - C on a large offset C (a port pressure riding on the outlet
// pressure): y' = -sin t with y(0) = C + 1. rtol |y| hides x; weighing y against C resolves it.
class Offset : public OdeSystem {
 public:
  static constexpr double kC = 1e6;
  bool reference = false;
  int size() const override { return 1; }
  bool rhs(double t, const double*, double* f) override {
    f[0] = -std::sin(t);
    return true;
  }
  bool has_error_reference() const override { return reference; }
  void error_reference(double, const double* y, double* v, double*) const override {
    v[0] = y[0] - kC;
  }
};

double offset_error(bool reference, long* steps) {
  Offset sys;
  sys.reference = reference;
  OdeOptions o;
  o.rtol = 1e-6;
  o.atol = {1e-8};
  CvodeIntegrator cv(sys, o);
  const double y0 = Offset::kC + 1.0;
  cv.reset(0, &y0);
  double worst = 0, y = 0;
  for (int k = 1; k <= 100; ++k) {
    const double t = 0.2 * k;
    cv.step_to(t);
    cv.interpolate(t, &y);
    worst = std::max(worst, std::abs(y - Offset::kC - std::cos(t)));
  }
  *steps = cv.stats().steps;
  return worst;
}

TEST(CvodeIntegrator, ErrorReferenceHoldsTheDifferenceNotTheOffset) {
  long plain_steps = 0, ref_steps = 0;
  const double plain = offset_error(false, &plain_steps);
  const double ref = offset_error(true, &ref_steps);
  EXPECT_GT(plain, 1e-2);  // rtol |y| = 1: the oscillation of 1 is barely followed
  EXPECT_LT(ref, 1e-4);    // rtol |x| + atol
  EXPECT_GT(ref_steps, plain_steps);
}

// Robertson's problem integrated to t = 40 with the tolerances of the reference comparison.
OdeOptions robertson_options() {
  OdeOptions o;
  o.rtol = 1e-8;
  o.atol = {1e-12, 1e-16, 1e-12};
  return o;
}
void run_robertson_to_40(CvodeIntegrator& cv) {
  const double y0[3] = {1, 0, 0};
  cv.reset(0, y0);
  cv.set_stop_time(40.0);
  cv.step_to(40.0);
}

TEST(CvodeIntegrator, RobertsonMatchesReferenceAtT40) {
  Robertson sys;
  CvodeIntegrator cv(sys, robertson_options());
  run_robertson_to_40(cv);
  // Reference values (Hairer & Wanner, Solving ODEs II) at t = 40.
  EXPECT_NEAR(cv.state()[0], 0.7158270687, 1e-6);
  EXPECT_NEAR(cv.state()[2], 0.2841637457, 1e-6);
  EXPECT_NEAR(cv.state()[0] + cv.state()[1] + cv.state()[2], 1.0, 1e-9);  // conserved
  EXPECT_GT(cv.stats().jac_evals, 0);
}

// Harmonic oscillator y'' = -y: the global error must fall as the tolerance is tightened.
using test_support::Oscillator;

TEST(CvodeIntegrator, ErrorShrinksWithTolerance) {
  double err_prev = 1e9;
  for (double rtol : {1e-4, 1e-6, 1e-8, 1e-10}) {
    Oscillator sys;
    OdeOptions o;
    o.rtol = rtol;
    o.atol = {rtol};
    CvodeIntegrator cv(sys, o);
    const double y0[2] = {0.0, 1.0};
    cv.reset(0, y0);
    cv.set_stop_time(10.0);
    cv.step_to(10.0);
    const double err = std::abs(cv.state()[0] - std::sin(10.0));
    EXPECT_LT(err, err_prev) << "rtol " << rtol;
    err_prev = err;
  }
  EXPECT_LT(err_prev, 1e-7);
}

TEST(CvodeIntegrator, StiffRelaxationStaysOnSlowManifold) {
  Relax sys;
  OdeOptions o;
  o.rtol = 1e-8;
  o.atol = {1e-10};
  CvodeIntegrator cv(sys, o);
  const double y0[1] = {1.0};
  cv.reset(0, y0);
  cv.set_stop_time(3.0);
  cv.step_to(3.0);
  // Outer solution y = cos t + sin t / lambda + O(1/lambda^2).
  EXPECT_NEAR(cv.state()[0], std::cos(3.0) + std::sin(3.0) / sys.lambda, 1e-7);
  EXPECT_LT(cv.stats().steps, 2000);  // an explicit method would need ~1e6 steps
}

TEST(CvodeIntegrator, DenseOutputInsideStep) {
  Relax sys;
  sys.lambda = 1.0;
  OdeOptions o;
  o.rtol = 1e-10;
  o.atol = {1e-12};
  CvodeIntegrator cv(sys, o);
  const double y0[1] = {0.5};  // y = cos t + sin t)/2 + c e^-t solves y' = cos t - y
  cv.reset(0, y0);
  cv.step_to(1.0);
  double y = 0;
  const double t = cv.time() - 0.25 * cv.stats().last_step;
  cv.interpolate(t, &y);
  const double exact = 0.5 * (std::cos(t) + std::sin(t));
  EXPECT_NEAR(y, exact, 1e-8);
}

// Quadratures: q' = y for the oscillator y = sin t gives q = 1 - cos t exactly.
using test_support::OscillatorWithIntegral;

TEST(CvodeIntegrator, QuadratureIntegratesOutput) {
  OscillatorWithIntegral sys;
  OdeOptions o;
  o.rtol = 1e-10;
  o.atol = {1e-12};
  CvodeIntegrator cv(sys, o);
  const double y0[2] = {0.0, 1.0};
  cv.reset(0, y0);
  cv.step_to(2.0);
  double q = 0;
  cv.interpolate_quadrature(2.0, &q);
  EXPECT_NEAR(q, 1 - std::cos(2.0), 1e-7);
  cv.reset(0, y0);  // restarts the integral at zero
  cv.step_to(1.0);
  cv.interpolate_quadrature(1.0, &q);
  EXPECT_NEAR(q, 1 - std::cos(1.0), 1e-7);
}

// Jacobian and setup reuse and the BDF stability-limit detection change the work, not the
// solution: Robertson at t = 40 still matches its reference.
TEST(CvodeIntegrator, NewtonReuseAndStabilityLimitSettingsKeepTheSolution) {
  Robertson sys;
  OdeOptions o = robertson_options();
  o.jacobian_update_steps = 100;
  o.setup_update_steps = 40;
  o.gamma_change_limit = 0.5;
  o.stability_limit_detection = true;
  CvodeIntegrator cv(sys, o);
  run_robertson_to_40(cv);
  EXPECT_NEAR(cv.state()[0], 0.7158270687, 1e-6);
  EXPECT_NEAR(cv.state()[2], 0.2841637457, 1e-6);
  OdeOptions bad;
  bad.jacobian_update_steps = -1;
  EXPECT_FALSE(bad.IsValid(3).empty());
  bad = OdeOptions{};
  bad.gamma_change_limit = -0.1;
  EXPECT_FALSE(bad.IsValid(3).empty());
}

TEST(CvodeIntegrator, RejectsBadOptions) {
  Relax sys;
  OdeOptions o;
  o.rtol = -1;
  EXPECT_THROW(CvodeIntegrator(sys, o), InputError);
}

class Blowup : public OdeSystem {
 public:
  int size() const override { return 1; }
  bool rhs(double, const double* y, double* f) override {
    f[0] = y[0] * y[0];
    return std::isfinite(f[0]);
  }
};

TEST(CvodeIntegrator, FailureReportsTimeAndState) {
  Blowup sys;
  OdeOptions o;
  o.max_steps = 2000;
  CvodeIntegrator cv(sys, o);
  const double y0[1] = {1.0};  // blows up at t = 1
  cv.reset(0, y0);
  try {
    cv.step_to(2.0);
    FAIL() << "expected a SolverError";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("t = "), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("state"), std::string::npos);
  }
}

}  // namespace
}  // namespace vdvp::solvers

#pragma once
// The harmonic oscillator the CVODE wrapper's tests integrate against closed forms
// (tests/solvers/test_ode.cpp, test_ode_events.cpp).
#include "solvers/ode.hpp"

namespace vdvp::test_support {

// y'' = -y as y = (y0, y1): from (0, 1) at t = 0, y0 = sin t.
class Oscillator : public solvers::OdeSystem {
 public:
  int size() const override { return 2; }
  bool rhs(double, const double* y, double* f) override {
    f[0] = y[1];
    f[1] = -y[0];
    return true;
  }
};

// With the quadrature q' = y0: from (0, 1) at t = 0, q = 1 - cos t.
class OscillatorWithIntegral : public Oscillator {
 public:
  int quadrature_size() const override { return 1; }
  bool quadrature_rhs(double, const double* y, double* q) override {
    q[0] = y[0];
    return true;
  }
};

}  // namespace vdvp::test_support

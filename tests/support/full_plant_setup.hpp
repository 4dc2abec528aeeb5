#pragma once
// The set-up the full model's composed-system tests share (tests/engine/test_pump_components.cpp,
// tests/control/test_full_plant.cpp): a constant time table, and the system Jacobian against
// central differences of the right-hand side at states reached by a short run.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/case.hpp"
#include "engine/system.hpp"
#include "solvers/ode.hpp"

namespace vdvp::test_support {

inline engine::TimeTable constant_table(double v) { return {{0.0, 1.0}, {v, v}}; }

// At each of `times` (integrated there from the initial state with the system's tolerances):
// every Jacobian entry within 2e-3 of the central difference, relative to the larger of the two
// and a floor of 1e-6 of the column's largest entry. Pressures are perturbed by 1 Pa (atol >=
// 0.04), the chambers' masses [m^3] by 1e-9 relative (1.5 Pa in oil), the rest relatively (the
// shaft angle by 1e-7 rad at most).
inline void check_jacobian(engine::System& s, const std::vector<double>& times) {
  const int n = s.size();
  solvers::OdeOptions o;
  o.atol = s.abs_tolerances();
  solvers::CvodeIntegrator cv(s, o);
  const std::vector<std::string> units = s.state_units();
  std::vector<double> y(n), f(n), fp(n), fm(n);
  s.initial_state(y.data());
  cv.reset(0, y.data());
  for (double t_to : times) {
    cv.step_to(t_to);
    const double t = cv.time();
    std::copy(cv.state(), cv.state() + n, y.begin());
    ASSERT_TRUE(s.rhs(t, y.data(), f.data()));
    Eigen::MatrixXd J(n, n);
    ASSERT_TRUE(s.jacobian(t, y.data(), f.data(), J));
    for (int j = 0; j < n; ++j) {
      std::vector<double> yp = y, ym = y;
      const double h = units[j] == "m^3"   ? 1e-9 * std::max(std::abs(y[j]), 1e-9)
                       : o.atol[j] >= 0.04 ? 1.0
                                           : 1e-7 * std::max(1.0, std::abs(y[j]));
      yp[j] += h;
      ym[j] -= h;
      ASSERT_TRUE(s.rhs(t, yp.data(), fp.data()));
      ASSERT_TRUE(s.rhs(t, ym.data(), fm.data()));
      for (int i = 0; i < n; ++i) {
        const double fd = (fp[i] - fm[i]) / (2 * h);
        const double scale =
            std::abs(fd) + std::abs(J(i, j)) + 1e-6 * (std::abs(J.col(j).maxCoeff()) + 1);
        EXPECT_NEAR(J(i, j), fd, 2e-3 * scale) << "d f" << i << " / d y" << j << " at t = " << t;
      }
    }
  }
}

}  // namespace vdvp::test_support

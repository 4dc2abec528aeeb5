#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/linear_block.hpp"
#include "engine/pump_components.hpp"
#include "engine/system.hpp"
#include "engine/transient.hpp"

namespace vdvp::engine {
namespace {

using solvers::TransferFunction;

// A unit step through a second-order block: the recorded output follows the closed form.
TEST(LinearBlock, StepResponseOfASecondOrderBlockMatchesTheClosedForm) {
  const double f = 20.0, zeta = 0.7, wn = 2 * std::numbers::pi * f;
  SystemBuilder b("test");
  b.add(std::make_unique<TableSource>("step", "value", "1", TimeTable{{0.0, 10.0}, {1.0, 1.0}}));
  b.add(std::make_unique<LinearBlock>("g", TransferFunction::second_order(f, zeta), "1", "1", 1e-10,
                                      1.0));
  b.connect("step.value", "g.u");
  auto sys = b.build();
  TransientOptions o;
  o.t_end = 0.2;
  o.dt_out = 1e-3;
  o.outputs = {"g.y"};
  o.ode.rtol = 1e-9;
  const TransientResult r = run_transient(*sys, o);
  // Started in steady state at u = 1 and held: stays at 1.
  for (double v : r.values[0]) EXPECT_NEAR(v, 1.0, 1e-8);

  SystemBuilder b2("test");
  b2.add(std::make_unique<TableSource>("step", "value", "1", TimeTable{{0.0, 10.0}, {1.0, 1.0}}));
  b2.add(std::make_unique<LinearBlock>("g", TransferFunction::second_order(f, zeta), "1", "1",
                                       1e-10, 0.0));
  b2.connect("step.value", "g.u");
  auto sys2 = b2.build();
  const TransientResult r2 = run_transient(*sys2, o);
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  double worst = 0;
  for (std::size_t k = 0; k < r2.t.size(); ++k) {
    const double t = r2.t[k];
    const double exact =
        1 - std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta * wn / wd * std::sin(wd * t));
    worst = std::max(worst, std::abs(r2.values[0][k] - exact));
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(LinearBlock, JacobianIsTheRealisation) {
  const TransferFunction g({3.0, 12.0}, {1.0, 4.0, 9.0});
  LinearBlock blk("g", g, "1", "1");
  EXPECT_EQ(blk.num_states(), 2);
  EXPECT_FALSE(blk.inputs()[0].feedthrough);
  // The steady state at u reproduces y = H(0) u.
  const Eigen::VectorXd x = blk.steady_state(2.0);
  double y = 0;
  const double u = 2.0;
  Context c{0.0, x.data(), &u};
  ASSERT_TRUE(blk.evaluate_outputs(c, nullptr, &y));
  EXPECT_NEAR(y, 2.0 * g.dc_gain(), 1e-12);
  LinearBlock lead("l", TransferFunction({3.0, 12.0}, {1.0, 4.0}), "1", "1");
  EXPECT_TRUE(lead.inputs()[0].feedthrough);
}

}  // namespace
}  // namespace vdvp::engine

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "solvers/transfer_function.hpp"

namespace vdvp::solvers {
namespace {

using cd = std::complex<double>;

TEST(TransferFunction, SecondOrderCoefficientsOfEq72) {
  // 7.2: 76 Hz, zeta 0.6 -> s^2 + 573.026 s + 2.28027e5.
  const TransferFunction g = TransferFunction::second_order(76, 0.6);
  EXPECT_NEAR(g.den()[1], 573.026, 1e-3);
  EXPECT_NEAR(g.den()[2], 2.28027e5, 1.0);
  EXPECT_DOUBLE_EQ(g.dc_gain(), 1.0);
}

TEST(TransferFunction, SeriesParallelAndFeedbackAgreeWithPointwiseAlgebra) {
  const TransferFunction a({2.0, 1.0}, {1.0, 3.0, 5.0});
  const TransferFunction b({4.0}, {1.0, 7.0});
  for (cd s : {cd(0.3, 1.1), cd(-2.0, 0.5), cd(0.0, 40.0)}) {
    EXPECT_LT(std::abs((a * b)(s)-a(s) * b(s)), 1e-12 * std::abs(a(s) * b(s)));
    EXPECT_LT(std::abs((a + b)(s) - (a(s) + b(s))), 1e-12 * std::abs(a(s) + b(s)));
    EXPECT_LT(std::abs((a - b)(s) - (a(s) - b(s))), 1e-12 * std::abs(a(s) - b(s)) + 1e-14);
    const cd cl = a(s) / (1.0 + a(s) * b(s));
    EXPECT_LT(std::abs(a.feedback(b)(s) - cl), 1e-12 * std::abs(cl));
  }
}

TEST(TransferFunction, RealisationReproducesTheFrequencyResponse) {
  // Proper with a direct term, strictly proper, high-frequency: C (sI - A)^-1 B + D = H(s).
  const TransferFunction g1({1.823e8}, {1.0, 986.5, 2.349e5, 1.823e8});  // 7.8
  const TransferFunction lead({3.0, 12.0}, {1.0, 4.0});
  const TransferFunction pi = TransferFunction::pi(5.0, 10.0);
  for (const TransferFunction* tf : {&g1, &lead, &pi}) {
    const StateSpace ss = tf->realise();
    ASSERT_EQ(ss.order(), tf->order());
    for (double w : {0.1, 3.0, 300.0, 2000.0}) {
      const cd s(0.0, w);
      const Eigen::MatrixXcd M =
          s * Eigen::MatrixXcd::Identity(ss.order(), ss.order()) - ss.A.cast<cd>();
      const cd h = (ss.C.cast<cd>() * M.inverse() * ss.B.cast<cd>())(0, 0) + ss.D;
      EXPECT_LT(std::abs(h - (*tf)(s)), 1e-9 * std::abs((*tf)(s))) << w;
    }
  }
}

TEST(TransferFunction, RefusesImproperAndZeroDenominators) {
  EXPECT_THROW(TransferFunction({1.0, 0.0, 0.0}, {1.0, 1.0}), InputError);
  EXPECT_THROW(TransferFunction({1.0}, {0.0}), InputError);
  EXPECT_THROW(TransferFunction({NAN}, {1.0}), InputError);
  EXPECT_TRUE(std::isinf(TransferFunction::pi(1.0, 2.0).dc_gain()));
}

}  // namespace
}  // namespace vdvp::solvers

#include <gtest/gtest.h>

#include <cmath>

#include "../support.hpp"
#include "common/error.hpp"
#include "control/baseline_schedules.hpp"
#include "engine/adjustment.hpp"

namespace vdvp::control {
namespace {

// The reconstruction behind the shipped CSV, at the reference pump's 50 degC viscosity.
BaselineSchedules reconstructed() {
  return reconstruct_schedules(reference_reconstruction_inputs(engine::LeakageModel{}, 0.0171054));
}

TEST(ScheduleTable, InterpolatesNodesExactlyAndHoldsBeyondTheEnds) {
  const ScheduleTable t({1, 2, 4, 8}, {3, 1, 1, 0}, "t");
  for (size_t i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(t.value(t.x()[i]), t.y()[i]);
  EXPECT_DOUBLE_EQ(t.value(0.0), 3.0);
  EXPECT_DOUBLE_EQ(t.value(100.0), 0.0);
  EXPECT_DOUBLE_EQ(t.derivative(0.5), 0.0);
  EXPECT_DOUBLE_EQ(t.derivative(9.0), 0.0);
}

TEST(ScheduleTable, MonotoneDataGiveMonotoneValuesWithoutOvershoot) {
  const ScheduleTable t({0, 1, 2, 3, 4}, {0, 0, 1, 1, 5}, "t");
  double prev = t.value(0.0);
  for (double x = 0.0; x <= 4.0; x += 0.01) {
    const double v = t.value(x);
    EXPECT_GE(v, prev - 1e-12) << x;
    EXPECT_GE(t.derivative(x), -1e-12) << x;
    prev = v;
  }
  // The flat interval stays flat: Fritsch-Carlson zeroes the slope at its ends.
  EXPECT_NEAR(t.value(2.5), 1.0, 1e-15);
  EXPECT_NEAR(t.value(0.5), 0.0, 1e-15);
}

TEST(ScheduleTable, DerivativeMatchesDifferencesAndIsContinuousAtNodes) {
  const ScheduleTable t({1, 2, 3.5, 5, 7}, {1, 0.7, 0.2, 0.1, 0.05}, "t");
  for (double x : {1.3, 1.999, 2.0, 2.001, 3.0, 4.2, 6.9}) {
    const double h = 1e-6;
    EXPECT_NEAR(t.derivative(x), (t.value(x + h) - t.value(x - h)) / (2 * h), 1e-6) << x;
  }
  for (double node : {2.0, 3.5, 5.0})
    EXPECT_NEAR(t.derivative(node - 1e-9), t.derivative(node + 1e-9), 1e-6) << node;
}

TEST(ScheduleTable, RefusesBadNodes) {
  using test_support::error_of;
  EXPECT_NE(error_of([] {
              ScheduleTable({1, 1, 2}, {0, 0, 0}, "k2");
            }).find("increase"),
            std::string::npos);
  EXPECT_NE(error_of([] { ScheduleTable({1}, {0}, "k2"); }).find("at least 2"), std::string::npos);
  EXPECT_NE(error_of([] { ScheduleTable({1, NAN}, {0, 0}, "k2"); }).find("k2"), std::string::npos);
  EXPECT_THROW(ScheduleTable({1, 2}, {0}, "k2"), InputError);
}

TEST(BaselineSchedules, ReconstructedValuesAtTheFigurePoints) {
  const BaselineSchedules s = reconstructed();
  EXPECT_DOUBLE_EQ(s.k2.value(5.0), 1.0);
  EXPECT_DOUBLE_EQ(s.k2.value(10.0), 1.0);
  EXPECT_NEAR(s.k2.value(18.0), 10.0 / 18.0, 1e-12);
  EXPECT_NEAR(s.k2.value(12.3), 10.0 / 12.3, 2e-4);  // between nodes
  EXPECT_DOUBLE_EQ(s.k3a.value(5.0), 2.0);
  EXPECT_DOUBLE_EQ(s.k3a.value(10.0), 1.0);
  EXPECT_NEAR(s.k3a.value(12.6), 10.0 / 12.6, 1e-5);
  EXPECT_DOUBLE_EQ(s.k3b.value(7.0), 1.0);
  // V2 holds about 10 bar downstream once p_A exceeds 10 bar (L1445).
  for (double p : {11.0, 14.0, 18.0, 25.0}) EXPECT_NEAR(s.p_b_static(p), 10.0, 2e-3) << p;
  for (double p : {3.0, 5.0, 8.0}) EXPECT_DOUBLE_EQ(s.p_b_static(p), p);
}

TEST(BaselineSchedules, GainProductSpansTheSec74Range) {
  const GainRange r = reconstructed().gain_range();
  EXPECT_NEAR(r.p_min, 0.5556, 5e-4);  // band 17.6-84.4 Hz at P = 0.5565 (control-notes 0.1)
  EXPECT_NEAR(r.p_max, 2.0, 1e-9);     // band 65.6-72.5 Hz at P = 1.95-2.0
  EXPECT_NEAR(r.p_a_at_min, 18.0, 1e-9);
  EXPECT_NEAR(r.p_a_at_max, 5.0, 1e-9);
  // Both exceed 1/K_A = 0.355: the secant G_A has its right-half-plane zero everywhere.
  EXPECT_GT(r.p_min, 1.0 / 2.819);
}

TEST(BaselineSchedules, StaticV3PressureIsMonotoneWithSmallTangentGain) {
  // The regulation condition needs d(K3A p_B)/dp_A < 1/K_A (studies/control/README.md).
  const BaselineSchedules s = reconstructed();
  for (double p = 1.01; p <= 30.0; p += 0.01) {  // above the first node (held below)
    const double slope = s.gain_product_tangent(p);
    EXPECT_LT(slope, 1.0 / 2.819) << p;
    // 4e-3 bar in the first interval, whose end slope is one-sided.
    EXPECT_NEAR(s.p_c0_static(s.p_b_static(p)), 10.0, p < 1.05 ? 4e-3 : 1e-3) << p;
  }
}

TEST(BaselineSchedules, TangentGainProductIsNearZeroOverTheOperatingRange) {
  const BaselineSchedules s = reconstructed();
  for (double p = 5.0; p <= 18.0; p += 0.1) {
    const double h = 1e-6;
    const double fd =
        (s.p_c0_static(s.p_b_static(p + h)) - s.p_c0_static(s.p_b_static(p - h))) / (2 * h);
    EXPECT_NEAR(s.gain_product_tangent(p), fd, 1e-5) << p;
    // 0.026 at the 5 bar node, where the node spacing changes; the secant P is 0.56..2.0.
    EXPECT_LT(std::abs(s.gain_product_tangent(p)), 0.03) << p;
  }
}

TEST(BaselineSchedules, DerivativesMatchDifferences) {
  const BaselineSchedules s = reconstructed();
  for (double p : {2.1, 5.0, 7.37, 9.9, 10.1, 13.0, 18.0, 26.6}) {
    const double h = 1e-6;
    EXPECT_NEAR(s.k2.derivative(p), (s.k2.value(p + h) - s.k2.value(p - h)) / (2 * h), 1e-6);
    EXPECT_NEAR(s.k3a.derivative(p), (s.k3a.value(p + h) - s.k3a.value(p - h)) / (2 * h), 1e-6);
    EXPECT_NEAR(s.k_o.derivative(p), (s.k_o.value(p + h) - s.k_o.value(p - h)) / (2 * h), 1e-5);
    EXPECT_NEAR(s.p_b_static_dpa(p), (s.p_b_static(p + h) - s.p_b_static(p - h)) / (2 * h), 1e-6);
    EXPECT_NEAR(s.p_c0_static_dpb(p), (s.p_c0_static(p + h) - s.p_c0_static(p - h)) / (2 * h),
                1e-5);
  }
}

TEST(BaselineSchedules, PumpOffSetScalesTheV3GainsAsL1494) {
  const BaselineSchedules s = reconstructed();
  const BaselineSchedules off = s.pump_off();
  for (double p : {1.0, 4.4, 5.0, 7.7, 10.0, 18.0, 29.0}) {
    EXPECT_NEAR(off.k3a.value(p), 0.58 * s.k3a.value(p), 1e-12) << p;
    EXPECT_NEAR(off.k3b.value(p), 0.40 * s.k3b.value(p), 1e-12) << p;
    EXPECT_DOUBLE_EQ(off.k2.value(p), s.k2.value(p));
    EXPECT_DOUBLE_EQ(off.k_o.value(p), s.k_o.value(p));
  }
  EXPECT_NE(off.source.find("pump off"), std::string::npos);
}

TEST(BaselineSchedules, OffsetBalancesThePivotLeakageWithTheSwitchHalfOpen) {
  const ReconstructionInputs in = reference_reconstruction_inputs(engine::LeakageModel{}, 0.0171);
  const BaselineSchedules s = reconstruct_schedules(in);
  for (double p : {5.0, 8.0, 12.0, 18.0}) {
    const double p_d = reconstructed_p_d_hold_bar(in, p), q_se = reconstructed_q_se_lpm(in, p);
    // corrected 7.9 at sigma = 1/2, G_f{p_A} = p_A
    const double q = in.k1_lpm_per_bar * 0.5 * ((p - p_d - s.k_o.value(p)) + (1.0 - p_d));
    EXPECT_NEAR(q, q_se, 1e-12) << p;
    EXPECT_GT(q_se, 0.45);  // the 0.5-1.1 L/min of control-notes Sec. 0.4
    EXPECT_LT(q_se, 1.1);
  }
  // The fitted hold line: 2.9032 - 0.11511 p_A,g bar gauge.
  EXPECT_NEAR(reconstructed_p_d_hold_bar(in, 18.0), 1.0 + 2.9032 - 0.11511 * 17.0, 1e-12);
  EXPECT_DOUBLE_EQ(balance_offset_bar(10.0, 3.0, 0.57, 0.114), 10.0 + 1.0 - 6.0 - 10.0);
}

}  // namespace
}  // namespace vdvp::control

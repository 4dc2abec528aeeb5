#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "common/error.hpp"
#include "common/units.hpp"
#include "engine/geometry_tables.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/pump_summary.hpp"

namespace vdvp::engine {
namespace {

Pump reference_pump() {
  return load_pump(std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json");
}

// The DESIGN.md reference-pump targets, as tests/cli/test_cli_geometry.cpp checks them through
// `vdvp geometry --json`, here in SI.
TEST(PumpSummary, ReferencePumpMeetsTheDesignTargets) {
  const Pump p = reference_pump();
  const PumpSummary s = summarize(p, TableOptions{}.n_beta);
  EXPECT_NEAR(units::m3_to_cc(s.displacement), 25.0, 0.05);
  EXPECT_NEAR(units::rad_to_deg(s.beta_max), 5.6, 1e-12);
  EXPECT_NEAR(s.beta_min, 0.0, 1e-15);

  ASSERT_EQ(s.dc_volume.size(), 7u);
  for (double v : s.dc_volume) EXPECT_GT(v, 0.0);
  EXPECT_NEAR(std::accumulate(s.dc_volume.begin(), s.dc_volume.end(), 0.0), s.displacement, 1e-15);
  const std::vector<double> table1 = {53.3, 49.3, 52.3, 50.1, 53.0, 49.8, 52.2};
  ASSERT_EQ(s.dc_span.size(), table1.size());
  for (size_t i = 0; i < table1.size(); ++i)
    EXPECT_NEAR(units::rad_to_deg(s.dc_span[i]), table1[i], 1e-9) << i;
  EXPECT_GT(s.dc_volume[0], s.dc_volume[1]);

  // 78.8-87.2 Hz over the beta range (Sec. 6.4).
  EXPECT_GE(s.fn_min_hz, 78.5);
  EXPECT_LE(s.fn_max_hz, 87.5);
  EXPECT_LT(s.fn_min_hz, s.fn_max_hz);
  EXPECT_NEAR(s.fn_min_hz, 78.8, 0.2);

  const double e = 2 * 41e-3 * std::sin(0.5 * units::deg_to_rad(5.6));  // l = L = 41 mm
  EXPECT_NEAR(s.e_max, e, 1e-12);
  EXPECT_NEAR(units::rad_to_deg(s.theta_max), 90.0 - 2.8, 1e-9);
  EXPECT_NEAR(s.min_gap, 29.0e-3 - 24.8e-3 - e, 1e-12);  // R - r - e at beta_max
  EXPECT_NEAR(s.dead_volume, units::mm3_to_m3(50.0), 1e-15);
  EXPECT_NEAR(s.spring_compression, 12.8e-3 - 90e-3 * std::sin(units::deg_to_rad(5.6)), 1e-12);
  // (8.2) at beta = 0: k(0) b_L (l_f - l_0) / tau_RC with k(0) from (6.7).
  const double k0 = 34.5e3 - 3.5e3 * std::tanh(-4.08);
  ASSERT_TRUE(s.p_d_hold_zero.has_value());
  EXPECT_NEAR(*s.p_d_hold_zero, k0 * 0.09 * 0.0128 / 1e-4, 1e-6);
}

TEST(PumpSummary, NoHoldingPressureWithoutAControlArea) {
  Pump p = reference_pump();
  p.adjustment.tau_rc = 0.0;
  EXPECT_FALSE(summarize(p, 10).p_d_hold_zero.has_value());
}

TEST(PumpSummary, ExtremesAreTakenOverTheBetaGrid) {
  const Pump p = reference_pump();
  // One interval: only beta_min and beta_max are sampled; a finer grid can only widen the
  // natural-frequency range, and the gap is smallest at beta_max either way.
  const PumpSummary coarse = summarize(p, 1), fine = summarize(p, 100);
  EXPECT_LE(fine.fn_min_hz, coarse.fn_min_hz);
  EXPECT_GE(fine.fn_max_hz, coarse.fn_max_hz);
  EXPECT_NEAR(coarse.min_gap, fine.min_gap, 1e-15);
  EXPECT_THROW(summarize(p, 0), InputError);
}

}  // namespace
}  // namespace vdvp::engine

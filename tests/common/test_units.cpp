// Units say their direction: each conversion and its inverse round-trip, and the values are the
// ones the boundary files mean (1 bar = 1e5 Pa, 60000 L/min = 1 m^3/s, 1 rev/min = 2 pi/60 rad/s).
#include "common/units.hpp"

#include <gtest/gtest.h>

namespace vdvp::units {
namespace {

TEST(Units, ConversionsGoTheWayTheirNamesSay) {
  EXPECT_DOUBLE_EQ(bar_to_pa(5.2), 5.2e5);
  EXPECT_DOUBLE_EQ(pa_to_bar(5.2e5), 5.2);
  EXPECT_DOUBLE_EQ(deg_to_rad(180.0), kPi);
  EXPECT_DOUBLE_EQ(rad_to_deg(kPi / 2), 90.0);
  EXPECT_DOUBLE_EQ(rpm_to_rad_per_s(60.0), 2 * kPi);
  EXPECT_DOUBLE_EQ(rad_per_s_to_rpm(2 * kPi), 60.0);
  EXPECT_DOUBLE_EQ(lpm_to_m3_per_s(60000.0), 1.0);
  EXPECT_DOUBLE_EQ(m3_per_s_to_lpm(1e-3 / 60), 1.0);
  EXPECT_DOUBLE_EQ(mm_to_m(41.0), 0.041);
  EXPECT_DOUBLE_EQ(m_to_mm(0.041), 41.0);
  EXPECT_DOUBLE_EQ(mm2_to_m2(6.073), 6.073e-6);
  EXPECT_DOUBLE_EQ(m2_to_mm2(6.073e-6), 6.073);
  EXPECT_DOUBLE_EQ(mm3_to_m3(1e9), 1.0);
  EXPECT_DOUBLE_EQ(m3_to_mm3(1e-9), 1.0);
  EXPECT_DOUBLE_EQ(cc_to_m3(25.0), 25e-6);
  EXPECT_DOUBLE_EQ(m3_to_cc(25e-6), 25.0);
  EXPECT_DOUBLE_EQ(cp_to_pa_s(29.7), 0.0297);
  EXPECT_DOUBLE_EQ(pa_s_to_cp(0.0297), 29.7);
  EXPECT_DOUBLE_EQ(n_per_mm_to_n_per_m(34.5), 34500.0);
  EXPECT_DOUBLE_EQ(n_per_m_to_n_per_mm(34500.0), 34.5);
}

TEST(Units, FileUnitNamesMapToSi) {
  EXPECT_DOUBLE_EQ(*si_per_unit("bar"), 1e5);
  EXPECT_DOUBLE_EQ(*si_per_unit("rpm"), 2 * kPi / 60);
  EXPECT_DOUBLE_EQ(*si_per_unit("deg"), kPi / 180);
  EXPECT_DOUBLE_EQ(*si_per_unit("L/min"), 1e-3 / 60);
  EXPECT_DOUBLE_EQ(*si_per_unit("N m"), 1.0);
  EXPECT_DOUBLE_EQ(*si_per_unit("-"), 1.0);
  EXPECT_FALSE(si_per_unit("furlong").has_value());
}

}  // namespace
}  // namespace vdvp::units

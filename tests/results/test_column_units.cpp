#include <gtest/gtest.h>

#include "results/column_units.hpp"

namespace vdvp::results {
namespace {

TEST(ColumnUnits, SuffixesGiveTheUnit) {
  EXPECT_EQ(column_unit("q_a_mean_lpm"), "L/min");
  EXPECT_EQ(column_unit("p_out_bar"), "bar");
  EXPECT_EQ(column_unit("m1_mean_nm"), "N*m");
  EXPECT_EQ(column_unit("m_dc_mean_nm"), "N*m");  // the leading m is the symbol, not metres
  EXPECT_EQ(column_unit("beta_deg"), "deg");
  EXPECT_EQ(column_unit("speed_rpm"), "rpm");
  EXPECT_EQ(column_unit("spool_open_pct"), "%");
  EXPECT_EQ(column_unit("m1_frequency_hz"), "Hz");
  EXPECT_EQ(column_unit("wall_time_s"), "s");
  EXPECT_EQ(column_unit("temperature_C"), "degC");
  EXPECT_EQ(column_unit("tau_rc_m3"), "m^3");
  EXPECT_EQ(column_unit("bandwidth_hz_100"), "Hz");  // a trailing number is a label
}

TEST(ColumnUnits, RatiosAndTheExplicitTable) {
  EXPECT_EQ(column_unit("displacement_cc_per_rev"), "cm^3/rev");
  EXPECT_EQ(column_unit("flow_gain_lpm_per_bar"), "L/min/bar");
  EXPECT_EQ(column_unit("ki_per_s"), "1/s");
  EXPECT_EQ(column_unit("rating_density_kg_per_m3"), "kg/m^3");
  for (const char* n : {"eta_v", "eta_m", "eta_t", "eta_t_energy", "air_fraction",
                        "displacement_fraction", "tau_rc_factor"})
    EXPECT_EQ(column_unit(n), "1") << n;
  EXPECT_EQ(column_unit("revolutions"), "rev");
  EXPECT_EQ(column_unit("steady"), "0/1");
  EXPECT_EQ(column_unit("syn_sum"), "");  // not known: no unit rather than a guess
  EXPECT_EQ(column_unit("x"), "");
  EXPECT_EQ(column_unit("key"), "");
}

}  // namespace
}  // namespace vdvp::results

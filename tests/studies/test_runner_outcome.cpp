#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "studies/outcome.hpp"

namespace vdvp::studies {
namespace {

TEST(OutcomeCodec, RoundTripsEveryBit) {
  CaseOutcome o;
  o.status = "done";
  o.exit_class = "ok";
  o.wall_time_s = 1.25;
  o.solver = {{"steps", 12}, {"rhs_evals", 34}};
  o.scalars = {{"a", 0.1 + 0.2},
               {"nan", std::numeric_limits<double>::quiet_NaN()},
               {"inf", -std::numeric_limits<double>::infinity()},
               {"tiny", 4.9e-324},
               {"f32", 0.5}};
  o.profiles.push_back({"dc", {0, 1}, {"x", "y"}, {1.0 / 3, 2.0, 3.0, 1e300}});
  const CaseOutcome r = decode_outcome(encode_outcome(o));
  EXPECT_EQ(r.status, o.status);
  EXPECT_EQ(r.solver, o.solver);
  ASSERT_EQ(r.scalars.size(), o.scalars.size());
  for (size_t i = 0; i < o.scalars.size(); ++i) {
    EXPECT_EQ(r.scalars[i].first, o.scalars[i].first);
    if (std::isnan(o.scalars[i].second)) {
      EXPECT_TRUE(std::isnan(r.scalars[i].second));
    } else {
      EXPECT_EQ(std::memcmp(&r.scalars[i].second, &o.scalars[i].second, 8), 0) << i;
    }
  }
  ASSERT_EQ(r.profiles.size(), 1u);
  EXPECT_EQ(r.profiles[0].values, o.profiles[0].values);
  EXPECT_EQ(r.profiles[0].columns, o.profiles[0].columns);
}

TEST(OutcomeCodec, MalformedBytesThrow) { EXPECT_ANY_THROW(decode_outcome({0xff, 0x00, 0x12})); }

}  // namespace
}  // namespace vdvp::studies

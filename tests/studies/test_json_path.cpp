// The dotted-path rules shared by a study's factors and `--set` (studies/json_path.hpp).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "studies/json_path.hpp"

namespace vdvp::studies {
namespace {

using Segments = std::vector<std::string>;

TEST(JsonPath, SplitsOnEveryDot) {
  EXPECT_EQ(split_dotted_path("operating_point.speed_rpm"),
            (Segments{"operating_point", "speed_rpm"}));
  EXPECT_EQ(split_dotted_path("factors.0.max"), (Segments{"factors", "0", "max"}));
  EXPECT_EQ(split_dotted_path("name"), (Segments{"name"}));
}

TEST(JsonPath, KeepsEmptySegmentsForTheCallerToRefuse) {
  EXPECT_EQ(split_dotted_path(""), (Segments{""}));
  EXPECT_EQ(split_dotted_path("a..b"), (Segments{"a", "", "b"}));
  EXPECT_EQ(split_dotted_path(".a"), (Segments{"", "a"}));
  EXPECT_EQ(split_dotted_path("a."), (Segments{"a", ""}));
}

TEST(JsonPath, ArrayIndexIsOneToNineDigits) {
  EXPECT_TRUE(is_array_index("0"));
  EXPECT_TRUE(is_array_index("12"));
  EXPECT_TRUE(is_array_index("999999999"));
  EXPECT_FALSE(is_array_index(""));
  EXPECT_FALSE(is_array_index("9999999999"));  // ten digits can exceed a 32-bit unsigned long
  EXPECT_FALSE(is_array_index("-1"));
  EXPECT_FALSE(is_array_index("1e2"));
  EXPECT_FALSE(is_array_index(" 1"));
  EXPECT_FALSE(is_array_index("max"));
}

}  // namespace
}  // namespace vdvp::studies

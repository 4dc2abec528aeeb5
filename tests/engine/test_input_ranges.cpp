// The one table of physical input ranges (engine/io/input_ranges.hpp).
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "common/error.hpp"
#include "engine/io/case_io.hpp"
#include "engine/io/input_ranges.hpp"

namespace vdvp::engine {
namespace {

TEST(InputRanges, FindNormalisesIndicesAndPorts) {
  ASSERT_NE(find_input_range("operating_point.p_out_bar"), nullptr);
  EXPECT_EQ(find_input_range("operating_point.p_out_bar")->hi, 250);
  EXPECT_EQ(find_input_range("pump.ports.relief_grooves.1.area_mm2"),
            find_input_range("pump.ports.relief_grooves.*.area_mm2"));
  ASSERT_NE(find_input_range("pump.ports.delivery.max_area_mm2"), nullptr);
  EXPECT_EQ(find_input_range("pump.ports.delivery.max_area_mm2"),
            find_input_range("pump.ports.suction.max_area_mm2"));
  EXPECT_EQ(find_input_range("pump.ports.outlet.max_area_mm2"), nullptr);
  EXPECT_EQ(find_input_range("operating_point.beta_deg"), nullptr);  // depends on the pump
  EXPECT_EQ(find_input_range("model.revolutions"), nullptr);
}

TEST(InputRanges, TableIsConsistent) {
  std::set<std::string_view> paths;
  for (const InputRange& r : input_ranges()) {
    EXPECT_TRUE(paths.insert(r.path).second) << r.path << " given twice";
    EXPECT_LT(r.lo, r.hi) << r.path;
    EXPECT_FALSE(r.why.empty()) << r.path;
    if (r.magnitude) {
      EXPECT_GT(r.lo, 0) << r.path;
    }
  }
}

TEST(InputRanges, ErrorsStateTheRange) {
  const InputRange& p = *find_input_range("operating_point.p_out_bar");
  EXPECT_EQ(range_error(p, 250), "");
  EXPECT_EQ(range_error(p, 500),
            "value 500 is out of range: expected -0.9 <= value <= 250 (gauge outlet pressure; no "
            "vane pump is rated above about 250 bar)");
  const InputRange& t = *find_input_range("pump.adjustment.tau_rc_m3");
  EXPECT_EQ(range_error(t, -1e-4), "");
  EXPECT_NE(range_error(t, 0).find("1e-08 <= |value| <= 0.01"), std::string::npos);
  EXPECT_NE(range_error(t, -1), "");
  EXPECT_NE(range_error(p, std::numeric_limits<double>::quiet_NaN()), "");
}

// The case reader takes its ranges from the table: 500 bar was accepted (the old bound was
// the oil model's 500).
TEST(InputRanges, CaseReaderUsesTheTable) {
  std::ifstream in(std::string(VDVP_SOURCE_DIR) + "/studies/cases/table2.json");
  nlohmann::json c = nlohmann::json::parse(in);
  c["pump"] = std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json";
  EXPECT_NO_THROW(parse_case(c, "c.json", "/"));
  c["operating_point"]["p_out_bar"] = 500;
  try {
    parse_case(c, "c.json", "/");
    ADD_FAILURE() << "500 bar accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("c.json: operating_point.p_out_bar: value 500 is out "
                                          "of range: expected -0.9 <= value <= 250",
                                          0),
              0u)
        << e.what();
  }
}

}  // namespace
}  // namespace vdvp::engine

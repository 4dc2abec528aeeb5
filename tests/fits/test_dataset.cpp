#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "common/error.hpp"
#include "fits/dataset.hpp"
#include "tests/support.hpp"

namespace vdvp::fits {
namespace {

std::string write(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "vdvp_test_dataset";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

using test_support::error_of;

TEST(Dataset, ReadsCommentsTextColumnsAndNumbers) {
  const auto path = write("ok.csv",
                          "# reconstructed\n\npath,dp_bar,q_lpm,mu_cP\n"
                          "pivot, 1.5, 0.25, 46\n# mid comment\ncase_drain,0.5,6.8e0,5\n");
  const Dataset d = read_csv(path, {"path"});
  ASSERT_EQ(d.rows(), 2);
  EXPECT_EQ(d.names, (std::vector<std::string>{"dp_bar", "q_lpm", "mu_cP"}));
  EXPECT_EQ(d.text("path")[1], "case_drain");
  EXPECT_DOUBLE_EQ(d.column("q_lpm")[1], 6.8);
  EXPECT_EQ(d.row_where[1], path + ":6");
  EXPECT_EQ(d.where(1, "q_lpm"), path + ":6, column 3 'q_lpm'");  // CSV column incl. text
}

TEST(Dataset, ReadsBomCrlfAndQuotedText) {
  // As a spreadsheet saves it: UTF-8 BOM, CRLF, a quoted text field holding a comma.
  const auto path = write("bom.csv",
                          "\xEF\xBB\xBFpath,dp_bar,q_lpm\r\n# c\r\n\"pivot, new\",1.5,0.25\r\n"
                          "case_drain,0.5,6.8\r\n");
  const Dataset d = read_csv(path, {"path"});
  ASSERT_EQ(d.rows(), 2);
  EXPECT_EQ(d.text_names, (std::vector<std::string>{"path"}));
  EXPECT_EQ(d.text("path")[0], "pivot, new");
  EXPECT_EQ(d.column("q_lpm")[1], 6.8);
  EXPECT_EQ(d.row_where[1], path + ":4");
}

TEST(Dataset, BadFieldsNameFileLineAndColumn) {
  auto msg = error_of([] { read_csv(write("a.csv", "beta_deg,k_N_per_mm\n1,30\n2,3o\n")); });
  EXPECT_NE(msg.find("a.csv:3, column 2 'k_N_per_mm': '3o' is not a number"), std::string::npos)
      << msg;
  msg = error_of([] { read_csv(write("b.csv", "beta_deg,k_N_per_mm\n1,30,4\n")); });
  EXPECT_NE(msg.find("b.csv:2: expected 2 fields"), std::string::npos) << msg;
  msg = error_of([] { read_csv(write("c.csv", "beta_deg,beta_deg\n1,2\n")); });
  EXPECT_NE(msg.find("duplicate column name"), std::string::npos) << msg;
  msg = error_of([] { read_csv(write("d.csv", "# only comments\n")); });
  EXPECT_NE(msg.find("no header"), std::string::npos) << msg;
  msg = error_of([] { read_csv(write("e.csv", "beta_deg,k_N_per_mm\n")); });
  EXPECT_NE(msg.find("no data rows"), std::string::npos) << msg;
  msg = error_of([] { read_csv("/nonexistent/x.csv"); });
  EXPECT_NE(msg.find("cannot open"), std::string::npos) << msg;
}

TEST(Dataset, NonFiniteAndRangeChecks) {
  const Dataset d = read_csv(write("f.csv", "beta_deg,k_N_per_mm\n1,30\n2,nan\n3,inf\n"));
  auto msg = error_of([&] { require_finite(d, {"k_N_per_mm"}); });
  EXPECT_NE(msg.find("f.csv:3, column 2 'k_N_per_mm': value is NaN"), std::string::npos) << msg;

  const Dataset nm = read_csv(write("g.csv", "beta_deg,k_N_per_mm\n1,34500\n2,33000\n"));
  msg = error_of([&] {
    for (const auto& r : default_range_rules(nm.names)) check_range(nm, r);
  });
  EXPECT_NE(msg.find("looks like N/m"), std::string::npos) << msg;
  EXPECT_NE(msg.find("g.csv:2"), std::string::npos) << msg;

  const Dataset pas = read_csv(write("h.csv", "dp_bar,q_lpm,mu_cP\n1,0.3,0.046\n2,0.5,0.046\n"));
  msg = error_of([&] {
    for (const auto& r : default_range_rules(pas.names)) check_range(pas, r);
  });
  EXPECT_NE(msg.find("look like Pa s"), std::string::npos) << msg;

  const Dataset m3 = read_csv(write("i.csv", "dp_bar,q_lpm,mu_cP\n1,5e-6,46\n2,8e-6,46\n"));
  msg = error_of([&] {
    for (const auto& r : default_range_rules(m3.names)) check_range(m3, r);
  });
  EXPECT_NE(msg.find("looks like m^3/s"), std::string::npos) << msg;
}

TEST(Dataset, WriteReadRoundTripIsExact) {
  Dataset d;
  d.source = "mem";
  d.names = {"x", "y"};
  d.text_names = {"path"};
  d.columns = {{0.1, 1.0 / 3.0}, {M_PI, -2e-300}};
  d.texts = {{"pivot", "case_drain"}};
  d.row_where = {"a", "b"};
  const auto path = write("rt.csv", "");
  write_csv(d, path, "line one\nline two");
  const Dataset r = read_csv(path, {"path"});
  EXPECT_EQ(r.column("x")[1], 1.0 / 3.0);
  EXPECT_EQ(r.column("y")[0], M_PI);
  EXPECT_EQ(r.column("y")[1], -2e-300);
  EXPECT_EQ(r.text("path")[0], "pivot");
}

}  // namespace
}  // namespace vdvp::fits

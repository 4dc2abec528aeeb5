// vdvp export: the CSV keeps one header line (pandas.read_csv defaults) and its units go to
// the FILE.units.csv sidecar.
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(CliExport, UnitsGoToASidecarBesideTheCsv) {
  const TempDir dir;
  setenv("VDVP_TEST_EVALUATOR", "synthetic", 1);
  const std::string study = source_path("studies/doe/sensitivity.json");
  const RunResult run = run_vdvp({"-q", "sweep", study, "--db", dir.file("r.db")});
  unsetenv("VDVP_TEST_EVALUATOR");
  ASSERT_EQ(run.exit_code, 0) << describe(run);
  const RunResult ex = run_vdvp(
      {"export", "--db", dir.file("r.db"), "--study", "sensitivity", "--out", dir.file("s.csv")});
  ASSERT_EQ(ex.exit_code, 0) << describe(ex);
  const auto csv = lines(read_text(dir.file("s.csv")));
  const auto units = lines(read_text(dir.file("s.units.csv")));
  const auto header = split_csv_line(csv.at(0));
  ASSERT_EQ(csv.size(), 7u);  // one header line, six cases
  ASSERT_EQ(units.size(), header.size() + 1);
  EXPECT_EQ(units[0], "column,unit");
  for (size_t i = 0; i < header.size(); ++i)
    EXPECT_EQ(split_csv_line(units[i + 1]).at(0), header[i]) << i;
  auto unit_of = [&](const std::string& col) {
    for (size_t i = 1; i < units.size(); ++i) {
      const auto cells = split_csv_line(units[i]);
      if (cells.at(0) == col) return cells.size() > 1 ? cells[1] : std::string();
    }
    return std::string("<missing>");
  };
  EXPECT_EQ(unit_of("speed_rpm"), "rpm");
  EXPECT_EQ(unit_of("p_out_bar"), "bar");
  EXPECT_EQ(unit_of("temperature_C"), "degC");
  EXPECT_EQ(unit_of("air_fraction"), "1");
  EXPECT_EQ(unit_of("wall_time_s"), "s");
  EXPECT_EQ(unit_of("key"), "");
}

}  // namespace
}  // namespace vdvp::cli::testing

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "common/error.hpp"
#include "engine/io/geometry_csv.hpp"
#include "tests/engine/fixtures.hpp"
#include "tests/support.hpp"

namespace vdvp::engine {
namespace {

std::vector<double> fields(const std::string& line) {
  std::vector<double> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(std::strtod(f.c_str(), nullptr));
  return out;
}

TEST(GeometryCsv, OneRowPerBetaAndPhiWithUnitsInTheHeader) {
  TableOptions opt;
  opt.dphi_deg = 10.0;
  opt.n_beta = 2;
  const GeometryTables t(testing::reference_geometry(), opt);
  const test_support::TempDir dir;
  const std::string path = dir.file("geometry_dc3.csv");
  write_geometry_csv(path, t, 2);
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("phi_deg,beta_deg,V_mm3,dV_dphi_mm3_per_rad,", 0), 0u) << header;
  EXPECT_NE(header.find(",gamma_v_mm"), std::string::npos);
  std::vector<std::vector<double>> rows;
  for (std::string l; std::getline(in, l);) rows.push_back(fields(l));
  ASSERT_EQ(rows.size(), 3u * 36u);
  // Row 36 + 4: the middle beta level (2.8 deg), phi = 40 deg; values read back exactly.
  const auto& r = rows[36 + 4];
  ASSERT_EQ(r.size(), 2u + kGeoCount);
  EXPECT_NEAR(r[0], 40.0, 1e-12);
  EXPECT_NEAR(r[1], 2.8, 1e-12);
  const double* e = t.entry(2, t.first_row() + 1, 4);
  EXPECT_EQ(r[2 + kV], e[kV] * 1e9);    // m^3 -> mm^3
  EXPECT_EQ(r[2 + kRo], e[kRo] * 1e3);  // m -> mm
  EXPECT_GT(r[2 + kV], 0.0);
}

TEST(GeometryCsv, UnwritablePathIsInputError) {
  TableOptions opt;
  opt.dphi_deg = 10.0;
  opt.n_beta = 2;
  const GeometryTables t(testing::reference_geometry(), opt);
  EXPECT_THROW(write_geometry_csv("/nonexistent-dir/x.csv", t, 0), InputError);
}

}  // namespace
}  // namespace vdvp::engine

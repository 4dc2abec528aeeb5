#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "common/error.hpp"
#include "engine/area_table.hpp"
#include "engine/io/area_csv.hpp"

namespace vdvp::engine {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// A table whose entries are a known function of (dc, level, iphi), so interpolation has a closed
// form to check against.
AreaTable make_table() {
  AreaTable t(2, 8, {1.0 * kDeg, 2.0 * kDeg, 4.0 * kDeg});
  for (int dc = 0; dc < 2; ++dc)
    for (int lv = 0; lv < 3; ++lv)
      for (int i = 0; i < 8; ++i) {
        t.hp(dc, lv, i) = 1e-6 * (100 * dc + 10 * lv + i);
        t.lp(dc, lv, i) = 1e-6 * (1000 + 100 * dc + 10 * lv + 2 * i);
      }
  return t;
}

TEST(AreaTable, ShapeAndZeroFill) {
  AreaTable t(7, 720, {0.0, 0.05});
  EXPECT_EQ(t.n_dc(), 7);
  EXPECT_EQ(t.n_phi(), 720);
  EXPECT_EQ(t.n_levels(), 2);
  EXPECT_DOUBLE_EQ(t.phi_step(), 2 * kPi / 720);
  EXPECT_EQ(t.hp(6, 1, 719), 0.0);
  EXPECT_EQ(t.lp(3, 0, 100), 0.0);
  EXPECT_THROW(AreaTable(0, 10, {0.0}), std::invalid_argument);
  EXPECT_THROW(AreaTable(1, 1, {0.0}), std::invalid_argument);
  EXPECT_THROW(AreaTable(1, 10, {}), std::invalid_argument);
  EXPECT_THROW(AreaTable(1, 10, {0.1, 0.1}), std::invalid_argument);
}

TEST(AreaTable, GridPointsAndLinearInPhi) {
  const AreaTable t = make_table();
  const double step = 2 * kPi / 8;
  double hp, lp;
  for (int i = 0; i < 8; ++i) {
    t.evaluate(1, i * step, 2.0 * kDeg, hp, lp);
    EXPECT_NEAR(hp, 1e-6 * (100 + 10 + i), 1e-18);
    EXPECT_NEAR(lp, 1e-6 * (1000 + 100 + 10 + 2 * i), 1e-18);
  }
  // A third of the way from point 2 to 3.
  t.evaluate(0, (2 + 1.0 / 3) * step, 1.0 * kDeg, hp, lp);
  EXPECT_NEAR(hp, 1e-6 * (2 + 1.0 / 3), 1e-15);
  EXPECT_NEAR(lp, 1e-6 * (1000 + 2 * (2 + 1.0 / 3)), 1e-15);
}

TEST(AreaTable, PeriodicInPhi) {
  const AreaTable t = make_table();
  const double step = 2 * kPi / 8;
  double a, b, la, lb;
  for (double phi : {0.0, 0.3, 1.7, 2 * kPi - 1e-9, 5.5}) {
    t.evaluate(0, phi, 3.0 * kDeg, a, la);
    for (int k : {-3, -1, 1, 2, 10}) {
      t.evaluate(0, phi + 2 * kPi * k, 3.0 * kDeg, b, lb);
      EXPECT_NEAR(a, b, 1e-15) << phi << " " << k;
      EXPECT_NEAR(la, lb, 1e-15);
    }
  }
  // Between the last grid point (i = 7) and 2*pi (= point 0): interpolates across the seam.
  t.evaluate(0, 7.5 * step, 1.0 * kDeg, a, la);
  EXPECT_NEAR(a, 1e-6 * 0.5 * (7 + 0), 1e-15);
  t.evaluate(0, -0.5 * step, 1.0 * kDeg, b, lb);
  EXPECT_NEAR(a, b, 1e-15);
  // Just below 0: floating rounding must not index past the end.
  t.evaluate(0, -1e-18, 1.0 * kDeg, a, la);
  EXPECT_NEAR(a, 0.0, 1e-15);
}

TEST(AreaTable, LinearInBetaClampedOutside) {
  const AreaTable t = make_table();
  double hp, lp;
  // Level values at iphi = 0: 0, 10, 20 (x1e-6) at 1, 2, 4 deg.
  t.evaluate(0, 0.0, 1.5 * kDeg, hp, lp);
  EXPECT_NEAR(hp, 5e-6, 1e-15);
  t.evaluate(0, 0.0, 3.0 * kDeg, hp, lp);
  EXPECT_NEAR(hp, 15e-6, 1e-15);
  t.evaluate(0, 0.0, 0.0, hp, lp);  // below the first level: held
  EXPECT_NEAR(hp, 0.0, 1e-15);
  t.evaluate(0, 0.0, 9.0 * kDeg, hp, lp);  // above the last level: held
  EXPECT_NEAR(hp, 20e-6, 1e-15);
  t.evaluate(0, 0.0, 4.0 * kDeg, hp, lp);
  EXPECT_NEAR(hp, 20e-6, 1e-15);
  // A single level is constant in beta.
  AreaTable one(1, 4, {0.05});
  one.hp(0, 0, 1) = 3e-6;
  one.evaluate(0, 2 * kPi / 4, -1.0, hp, lp);
  EXPECT_DOUBLE_EQ(hp, 3e-6);
  one.evaluate(0, 2 * kPi / 4, 1.0, hp, lp);
  EXPECT_DOUBLE_EQ(hp, 3e-6);
}

TEST(AreaTable, ValidateNamesEntry) {
  AreaTable t = make_table();
  EXPECT_NO_THROW(t.validate("x"));
  t.lp(1, 2, 3) = -1e-9;
  try {
    t.validate("pump.json");
    ADD_FAILURE() << "no throw";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("pump.json"), std::string::npos) << m;
    EXPECT_NE(m.find("A_LP of dc 2"), std::string::npos) << m;
    EXPECT_NE(m.find("beta_deg 4"), std::string::npos) << m;
    EXPECT_NE(m.find("phi_deg 135"), std::string::npos) << m;
  }
  t.lp(1, 2, 3) = 0.0;
  t.hp(0, 0, 0) = NAN;
  EXPECT_THROW(t.validate("x"), InputError);
}

// --- CSV ---

std::string temp_path(const std::string& name) { return ::testing::TempDir() + "vdvp_" + name; }

std::string write_text(const std::string& name, const std::string& text) {
  const std::string p = temp_path(name);
  std::ofstream(p) << text;
  return p;
}

// 2 DCs x 2 levels x the given phi (deg); entry values depend on the phi index modulo 4, so a
// 360 row repeats the 0 row. Lines: 1 header, then dc 1 / 1.12, dc 1 / 5.6, dc 2 / 1.12, dc 2
// / 5.6.
std::string good_csv(std::vector<int> phis = {0, 90, 180, 270}) {
  std::ostringstream s;
  s << "dc,phi_deg,beta_deg,A_HP_mm2,A_LP_mm2\n";
  for (int dc = 1; dc <= 2; ++dc)
    for (double beta : {1.12, 5.6})
      for (size_t i = 0; i < phis.size(); ++i) {
        const int ii = static_cast<int>(i % 4);
        s << dc << "," << phis[i] << "," << beta << "," << dc + ii << "," << 10 * dc + ii << "\n";
      }
  return s.str();
}

TEST(AreaCsv, RoundTrip) {
  AreaTable t = make_table();
  t.hp(1, 2, 5) = 6.073e-6;  // an area with many digits
  t.lp(0, 1, 7) = 1.0 / 3.0 * 1e-6;
  const std::string p = temp_path("roundtrip.csv");
  write_area_csv(p, t);
  const AreaTable r = read_area_csv(p, 2);
  ASSERT_EQ(r.n_dc(), 2);
  ASSERT_EQ(r.n_phi(), 8);
  ASSERT_EQ(r.n_levels(), 3);
  for (int lv = 0; lv < 3; ++lv) EXPECT_NEAR(r.beta_levels()[lv], t.beta_levels()[lv], 1e-15);
  for (int dc = 0; dc < 2; ++dc)
    for (int lv = 0; lv < 3; ++lv)
      for (int i = 0; i < 8; ++i) {
        EXPECT_NEAR(r.hp(dc, lv, i), t.hp(dc, lv, i), 1e-14 * t.hp(dc, lv, i));
        EXPECT_NEAR(r.lp(dc, lv, i), t.lp(dc, lv, i), 1e-14 * t.lp(dc, lv, i));
      }
}

TEST(AreaCsv, ReadsGoodFileWithAndWithout360Row) {
  for (bool with_360 : {false, true}) {
    const AreaTable t = read_area_csv(
        write_text("good.csv", with_360 ? good_csv({0, 90, 180, 270, 360}) : good_csv()), 2);
    EXPECT_EQ(t.n_phi(), 4);
    EXPECT_EQ(t.n_levels(), 2);
    EXPECT_NEAR(t.beta_levels()[1], 5.6 * kDeg, 1e-15);
    EXPECT_NEAR(t.hp(1, 1, 3), 5e-6, 1e-18);  // dc 2, phi 270: 2 + 3
    EXPECT_NEAR(t.lp(0, 0, 2), 12e-6, 1e-18);
  }
  // CRLF line endings and a trailing blank line are accepted.
  std::string crlf;
  for (char c : good_csv()) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  EXPECT_NO_THROW(read_area_csv(write_text("crlf.csv", crlf + "\r\n"), 2));
  // With a UTF-8 byte order mark as well, and a comment line above the header: same table.
  const AreaTable plain = read_area_csv(write_text("plain.csv", good_csv()), 2);
  const AreaTable bom = read_area_csv(write_text("bom.csv", "\xEF\xBB\xBF# areas\r\n" + crlf), 2);
  ASSERT_EQ(bom.n_phi(), plain.n_phi());
  ASSERT_EQ(bom.n_levels(), plain.n_levels());
  for (int dc = 0; dc < 2; ++dc)
    for (int lv = 0; lv < plain.n_levels(); ++lv)
      for (int i = 0; i < plain.n_phi(); ++i) {
        EXPECT_EQ(bom.hp(dc, lv, i), plain.hp(dc, lv, i));
        EXPECT_EQ(bom.lp(dc, lv, i), plain.lp(dc, lv, i));
      }
}

// Expects an InputError whose message contains the file name and every fragment.
void expect_csv_error(const std::string& name, const std::string& text,
                      std::vector<std::string> fragments, int n_dc = 2) {
  const std::string p = write_text(name, text);
  try {
    read_area_csv(p, n_dc);
    ADD_FAILURE() << name << ": no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(p), std::string::npos) << m;
    for (const auto& f : fragments) EXPECT_NE(m.find(f), std::string::npos) << name << ": " << m;
  }
}

std::string replace_line(const std::string& text, int line, const std::string& with) {
  std::istringstream in(text);
  std::string out, l;
  for (int k = 1; std::getline(in, l); ++k) out += (k == line ? with : l) + "\n";
  return out;
}

TEST(AreaCsv, Errors) {
  const std::string g = good_csv();
  expect_csv_error("header.csv", replace_line(g, 1, "dc,phi,beta_deg,A_HP_mm2,A_LP_mm2"),
                   {"line 1", "header"});
  expect_csv_error("nonnum.csv", replace_line(g, 4, "1,180,1.12,abc,3"),
                   {"line 4", "A_HP_mm2", "abc"});
  expect_csv_error("nonint.csv", replace_line(g, 3, "1.5,90,1.12,1,1"), {"line 3", "dc"});
  expect_csv_error("cells.csv", replace_line(g, 5, "1,270,1.12,1"), {"line 5", "5 cells"});
  expect_csv_error("negative.csv", replace_line(g, 6, "1,0,5.6,1,-0.5"),
                   {"line 6", "negative", "A_LP_mm2"});
  expect_csv_error("nonuniform.csv", good_csv({0, 90, 200, 270}), {"not uniform", "line 4"});
  expect_csv_error("nozero.csv", good_csv({90, 180, 270}), {"start at phi_deg 0", "line 2"});
  // phi 270 dropped everywhere: 0, 90, 180 does not close the circle.
  expect_csv_error("shortgrid.csv", good_csv({0, 90, 180}), {"missing phi"});
  // One row missing for dc 2 only.
  expect_csv_error("missingrow.csv", replace_line(g, 15, ""),
                   {"missing row", "dc 2", "beta_deg 5.6", "phi_deg 90"});
  expect_csv_error("dup.csv", replace_line(g, 3, "1,0,1.12,1,10"), {"line 3", "duplicate"});
  // 360 row that differs from 0.
  const std::string g360 = good_csv({0, 90, 180, 270, 360});
  expect_csv_error("periodic.csv", replace_line(g360, 6, "1,360,1.12,1.5,10"),
                   {"line 6", "not periodic"});
  expect_csv_error("phirange.csv", replace_line(g, 3, "1,400,1.12,1,10"), {"line 3", "phi_deg"});
  // Wrong dc count: a third DC, or expecting 3 from a 2-DC file.
  expect_csv_error("dc3.csv", replace_line(g, 9, "3,0,1.12,1,10"), {"line 9", "dc 3", "dc count"});
  expect_csv_error("dccount.csv", g, {"dc count", "expected 3"}, 3);
  expect_csv_error("empty.csv", "dc,phi_deg,beta_deg,A_HP_mm2,A_LP_mm2\n", {"no data"});
  EXPECT_THROW(read_area_csv(temp_path("does-not-exist.csv"), 2), InputError);
}

}  // namespace
}  // namespace vdvp::engine

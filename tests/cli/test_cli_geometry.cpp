// vdvp geometry through the built binary: the reference pump's DESIGN.md geometry targets in the
// --json summary, the --export-tables CSV files, and bad options / pump files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

const std::string kPump = source_path("studies/pumps/reference.json");

nlohmann::json geometry_json(const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"geometry", kPump, "--json"};
  args.insert(args.end(), extra.begin(), extra.end());
  const RunResult r = run_vdvp(args);
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.out.find("null"), std::string::npos) << r.out;
  return nlohmann::json::parse(r.out);
}

TEST(CliGeometry, ReferencePumpMeetsTheDesignTargets) {
  const nlohmann::json j = geometry_json();
  // DESIGN.md reference-pump table: 25.0 cc/rev at beta_max = 5.6 deg.
  EXPECT_NEAR(j["displacement_cc_per_rev"].get<double>(), 25.0, 0.05);
  EXPECT_NEAR(j["beta_max_deg"].get<double>(), 5.6, 1e-12);
  EXPECT_NEAR(j["beta_min_deg"].get<double>(), 0.0, 1e-12);

  // Seven DCs whose displaced volumes add up to the displacement; spans as Table 1.
  const auto vols = j["dc_displaced_volume_cc"].get<std::vector<double>>();
  ASSERT_EQ(vols.size(), 7u);
  for (double v : vols) EXPECT_GT(v, 0.0);
  EXPECT_NEAR(std::accumulate(vols.begin(), vols.end(), 0.0),
              j["displacement_cc_per_rev"].get<double>(), 1e-9);
  const auto spans = j["dc_span_deg"].get<std::vector<double>>();
  const std::vector<double> table1 = {53.3, 49.3, 52.3, 50.1, 53.0, 49.8, 52.2};
  ASSERT_EQ(spans.size(), table1.size());
  for (size_t i = 0; i < spans.size(); ++i) EXPECT_NEAR(spans[i], table1[i], 1e-9) << i;
  // A wider chamber displaces more: the largest span (53.3) beats the smallest (49.3).
  EXPECT_GT(vols[0], vols[1]);

  // Stator natural frequency 78.8-87.2 Hz over the beta range (Sec. 6.4).
  const auto& fn = j["stator_natural_frequency_hz"];
  const double fmin = fn["min"].get<double>(), fmax = fn["max"].get<double>();
  EXPECT_GE(fmin, 78.5);
  EXPECT_LE(fmax, 87.5);
  EXPECT_LT(fmin, fmax);
  EXPECT_NEAR(fmin, 78.8, 0.2);

  // l = L = 41 mm: e = 2 L sin(beta/2), theta = 90 deg - beta/2, gap 0.19 mm, ~4 mm spring
  // compression, ~4.4 bar to hold beta = 0 (the reference pump's notes).
  const double e = 2 * 41.0 * std::sin(0.5 * 5.6 * M_PI / 180);
  EXPECT_NEAR(j["eccentricity_at_beta_max_mm"].get<double>(), e, 1e-9);
  EXPECT_NEAR(j["theta_at_beta_max_deg"].get<double>(), 90.0 - 2.8, 1e-9);
  EXPECT_NEAR(j["min_tip_gap_mm"].get<double>(), 29.0 - 24.8 - e, 1e-9);
  EXPECT_NEAR(j["dead_volume_per_dc_mm3"].get<double>(), 50.0, 1e-9);
  EXPECT_NEAR(j["spring_compression_at_beta_max_mm"].get<double>(),
              12.8 - 90 * std::sin(5.6 * M_PI / 180), 1e-9);
  const double k0 = 34.5 - 3.5 * std::tanh(-4.08);  // N/mm at beta = 0 (6.7)
  EXPECT_NEAR(j["p_d_hold_beta_zero_bar"].get<double>(), k0 * 1e3 * 0.09 * 0.0128 / 1e-4 / 1e5,
              1e-9);
}

TEST(CliGeometry, HumanSummaryCarriesUnits) {
  const RunResult r = run_vdvp({"geometry", kPump});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  for (const char* s : {"cc/rev", "deg", "mm", "Hz", "bar"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << " missing in\n" << r.out;
  EXPECT_NE(r.out.find("25.0"), std::string::npos) << r.out;
}

TEST(CliGeometry, HelpGivesUnitsForEveryOption) {
  const RunResult r = run_vdvp({"geometry", "--help"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  for (const char* s : {"--json", "--export-tables", "--dphi-deg", "[deg]", "--n-beta", "mm^3"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << " missing in\n" << r.out;
}

// A coarse table keeps the export small and quick (the default is 7 x 720 x 101 rows).
TEST(CliGeometry, ExportTablesWritesEveryTableAsCsv) {
  const TempDir dir;
  const std::string out = dir.file("tables/nested");  // created by the command
  const nlohmann::json j =
      geometry_json({"--export-tables", out, "--dphi-deg", "0.5", "--n-beta", "2"});
  ASSERT_TRUE(j.contains("exported_files"));
  EXPECT_EQ(j["exported_files"].size(), 8u);

  const double beta_max = 5.6;
  double displacement_from_tables = 0;
  for (int dc = 1; dc <= 7; ++dc) {
    const std::string f = out + "/geometry_dc" + std::to_string(dc) + ".csv";
    ASSERT_TRUE(std::filesystem::exists(f)) << f;
    const Csv c = read_csv(f);
    ASSERT_GE(c.header.size(), 7u);
    const std::vector<std::string> first = {
        "phi_deg",    "beta_deg", "V_mm3", "dV_dphi_mm3_per_rad", "dV_dbeta_mm3_per_rad",
        "tau_dc_mm3", "psi_mm3"};
    EXPECT_TRUE(std::equal(first.begin(), first.end(), c.header.begin())) << f;
    EXPECT_EQ(c.header.size(), 21u);           // phi, beta and the 19 tabulated quantities
    ASSERT_EQ(c.rows.size(), 720u * 3u) << f;  // 720 phi x (n_beta + 1) beta rows
    double vmin = 1e300, vmax = -1e300;
    for (const auto& row : c.rows) {
      ASSERT_EQ(row.size(), c.header.size());
      const double phi = std::stod(row[0]), beta = std::stod(row[1]), v = std::stod(row[2]);
      EXPECT_GE(phi, 0.0);
      EXPECT_LT(phi, 360.0);
      EXPECT_GE(beta, -1e-12);
      EXPECT_LE(beta, beta_max + 1e-12);
      EXPECT_GE(v, 50.0 - 1e-9);  // never below the dead volume
      EXPECT_LT(v, 10000.0);      // a DC of this pump holds a few cm^3 at most
      if (std::abs(beta - beta_max) < 1e-9) vmin = std::min(vmin, v), vmax = std::max(vmax, v);
    }
    displacement_from_tables += vmax - vmin;
  }
  // The tabulated volumes reproduce the displacement (the 0.5 deg grid misses the exact ODC/IDC
  // by at most 0.25 deg, where V is flat).
  EXPECT_NEAR(displacement_from_tables / 1000.0, j["displacement_cc_per_rev"].get<double>(), 0.01);

  const Csv a = read_csv(out + "/areas.csv");
  ASSERT_EQ(a.header,
            (std::vector<std::string>{"dc", "phi_deg", "beta_deg", "A_HP_mm2", "A_LP_mm2"}));
  EXPECT_EQ(a.rows.size(), 7u * 3u * 720u);  // dc x 20/50/100 % levels x phi
  double hp_max = 0, lp_max = 0;
  for (const auto& row : a.rows) {
    const double hp = std::stod(row[3]), lp = std::stod(row[4]);
    EXPECT_GE(hp, 0.0);
    EXPECT_GE(lp, 0.0);
    hp_max = std::max(hp_max, hp), lp_max = std::max(lp_max, lp);
  }
  // The reference ports' throats: 60 mm^2 delivery, 150 mm^2 suction.
  EXPECT_NEAR(hp_max, 60.0, 1e-6);
  EXPECT_NEAR(lp_max, 150.0, 1e-6);
}

TEST(CliGeometry, ExportedAreasReadBackAsAnAreaFile) {
  const TempDir dir;
  const RunResult r = run_vdvp(
      {"geometry", kPump, "--export-tables", dir.file("t"), "--dphi-deg", "2", "--n-beta", "2"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  nlohmann::json pump = read_json(kPump);
  pump.erase("ports");
  pump["area_file"] = "t/areas.csv";  // relative to the pump file
  write_json(dir.file("pump.json"), pump);
  const RunResult back = run_vdvp({"geometry", dir.file("pump.json"), "--json", "--export-tables",
                                   dir.file("u"), "--dphi-deg", "2", "--n-beta", "2"});
  ASSERT_EQ(back.exit_code, 0) << describe(back);
  EXPECT_EQ(read_text(dir.file("u/areas.csv")), read_text(dir.file("t/areas.csv")));
}

TEST(CliGeometry, BadTableOptionsAreBadInput) {
  const RunResult r = run_vdvp({"geometry", kPump, "--dphi-deg", "0.7"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("--dphi-deg"), std::string::npos) << describe(r);
  EXPECT_NE(r.err.find("divide 360"), std::string::npos) << describe(r);
  const RunResult n = run_vdvp({"geometry", kPump, "--n-beta", "1"});
  EXPECT_EQ(n.exit_code, 2) << describe(n);
  EXPECT_NE(n.err.find("n_beta"), std::string::npos) << describe(n);
  const RunResult t = run_vdvp({"geometry", kPump, "--n-beta", "many"});
  EXPECT_EQ(t.exit_code, 2) << describe(t);
  EXPECT_NE(t.err.find("--n-beta"), std::string::npos) << describe(t);
}

TEST(CliGeometry, ExportIntoAFileIsBadInput) {
  const TempDir dir;
  write_text(dir.file("occupied"), "x");
  const RunResult r = run_vdvp({"geometry", kPump, "--export-tables", dir.file("occupied")});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find(dir.file("occupied")), std::string::npos) << describe(r);
}

TEST(CliGeometry, BadPumpFileIsBadInputNamingFileAndKey) {
  const TempDir dir;
  nlohmann::json pump = read_json(kPump);
  pump["geometry"]["R_mm"] = "large";
  write_json(dir.file("pump.json"), pump);
  const RunResult r = run_vdvp({"geometry", dir.file("pump.json"), "--json"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find(dir.file("pump.json")), std::string::npos) << describe(r);
  EXPECT_NE(r.err.find("R_mm"), std::string::npos) << describe(r);
  EXPECT_TRUE(r.out.empty()) << "no partial summary on stdout: " << r.out;

  const RunResult missing = run_vdvp({"geometry", dir.file("nope.json")});
  EXPECT_EQ(missing.exit_code, 2) << describe(missing);
  EXPECT_NE(missing.err.find(dir.file("nope.json")), std::string::npos) << describe(missing);
}

}  // namespace
}  // namespace vdvp::cli::testing

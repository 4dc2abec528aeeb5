// vdvp analyze baseline through the built binary: the Sec. 7.4 figures in the --json object,
// --p-gain, the --bode CSV, the text report, and bad input (exit 2). vdvp analyze pi-tune: its
// --json keys, --write reproducing the shipped system, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

const std::string kSchedules = source_path("studies/control/baseline-schedules.csv");

nlohmann::json analyze_json(const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"analyze", "baseline", "--json"};
  args.insert(args.end(), extra.begin(), extra.end());
  const RunResult r = run_vdvp(args);
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  return nlohmann::json::parse(r.out);
}

TEST(CliAnalyze, BaselineJsonHoldsTheSection74Figures) {
  const nlohmann::json j = analyze_json();
  const auto& c = j.at("g_cmd");
  EXPECT_NEAR(c.at("bandwidth_hz").get<double>(), 1.845, 0.001);
  EXPECT_NEAR(c.at("rise_time_s").get<double>(), 0.1895, 0.0005);
  EXPECT_NEAR(c.at("gain_margin").get<double>(), 10.749, 0.002);
  EXPECT_NEAR(c.at("gain_margin_hz").get<double>(), 4.055, 0.001);
  EXPECT_TRUE(c.at("phase_margin_deg").is_null());  // infinite, explained in notes
  bool noted = false;
  for (const auto& n : c.at("notes"))
    noted = noted || n.get<std::string>().find("infinite") != std::string::npos;
  EXPECT_TRUE(noted) << c.dump(2);
  EXPECT_NEAR(c.at("resonance_hz").get<double>(), 69.24, 0.01);
  EXPECT_NEAR(c.at("delay_s").get<double>(), 0.03, 1e-15);

  const auto& lo = j.at("g_a").at("min_gain");
  EXPECT_NEAR(lo.at("p_gain").get<double>(), 10.0 / 18.0, 1e-9);
  EXPECT_NEAR(lo.at("band_2x_hz")[0].get<double>(), 17.42, 0.01);
  EXPECT_NEAR(lo.at("band_2x_hz")[1].get<double>(), 84.44, 0.01);
  EXPECT_TRUE(lo.at("crossovers").empty());
  ASSERT_EQ(lo.at("rhp_zeros_hz").size(), 1u);
  EXPECT_NEAR(lo.at("rhp_zeros_hz")[0].get<double>(), 39.395 / (2 * M_PI), 1e-3);
  EXPECT_NEAR(lo.at("resonance_hz").get<double>(), 69.56, 0.01);

  const auto& hi = j.at("g_a").at("max_gain");
  EXPECT_NEAR(hi.at("p_gain").get<double>(), 2.0, 1e-9);
  EXPECT_NEAR(hi.at("band_2x_hz")[0].get<double>(), 65.63, 0.01);
  EXPECT_NEAR(hi.at("band_2x_hz")[1].get<double>(), 72.43, 0.01);
  ASSERT_EQ(hi.at("crossovers").size(), 2u);
  EXPECT_NEAR(hi.at("crossovers")[1].at("hz").get<double>(), 72.75, 0.01);
  EXPECT_NEAR(hi.at("crossovers")[1].at("phase_margin_deg").get<double>(), -38.15, 0.05);
  EXPECT_NEAR(hi.at("crossovers")[0].at("phase_margin_deg").get<double>(), 70.49, 0.05);
  EXPECT_NEAR(hi.at("rhp_zeros_hz")[0].get<double>(), 198.9 / (2 * M_PI), 2e-3);
  EXPECT_FALSE(j.at("g_a").contains("at_p_gain"));
  // Pole-zero maps: G_A (Fig. 71) has 9 poles and 5 zeros (one of them the RHP zero); G_CMD
  // with a 3rd-order Pade delay has 3 RHP zeros.
  EXPECT_EQ(hi.at("poles_rad_s").size(), 9u);
  EXPECT_EQ(hi.at("zeros_rad_s").size(), 5u);
  EXPECT_EQ(c.at("pade3_poles_rad_s").size(), 9u);
  ASSERT_EQ(c.at("pade3_zeros_rad_s").size(), 3u);
  for (const auto& z : c.at("pade3_zeros_rad_s")) EXPECT_GT(z[0].get<double>(), 0.0);
  EXPECT_EQ(j.at("linearisation"), "secant");

  // The shipped CSV gives the same as the built-in reconstruction.
  const nlohmann::json f = analyze_json({"--schedules", kSchedules});
  EXPECT_NEAR(f["g_a"]["min_gain"]["p_gain"].get<double>(), lo["p_gain"].get<double>(), 1e-12);
  EXPECT_NEAR(f["g_a"]["max_gain"]["p_gain"].get<double>(), hi["p_gain"].get<double>(), 1e-12);
  EXPECT_EQ(f["g_cmd"]["gain_margin"], c["gain_margin"]);
}

TEST(CliAnalyze, PGainAddsOneProduct) {
  const nlohmann::json j = analyze_json({"--p-gain", "0.5565"});
  const auto& a = j.at("g_a").at("at_p_gain");
  EXPECT_NEAR(a.at("p_gain").get<double>(), 0.5565, 1e-15);
  EXPECT_NEAR(a.at("band_2x_hz")[0].get<double>(), 17.59, 0.01);
  EXPECT_NEAR(a.at("band_2x_hz")[1].get<double>(), 84.39, 0.01);
  // Below 1/K_A: no right-half-plane zero.
  const nlohmann::json k = analyze_json({"--p-gain", "0.3"});
  EXPECT_TRUE(k["g_a"]["at_p_gain"]["rhp_zeros_hz"].empty());
}

TEST(CliAnalyze, BodeCsvAndTextReport) {
  const TempDir dir;
  const std::string csv = dir.file("bode.csv");
  const RunResult r = run_vdvp({"analyze", "baseline", "--bode", csv, "--p-gain", "1.2"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("bandwidth 1.845 Hz"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("infinite"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + csv), std::string::npos) << r.out;
  const Csv c = read_csv(csv);
  for (const char* col : {"frequency_hz", "g_cmd_magnitude_lpm_per_v", "g_cmd_phase_deg",
                          "g_a_min_gain_magnitude_lpm_per_bar", "g_a_min_gain_phase_deg",
                          "g_a_max_gain_magnitude_lpm_per_bar", "g_a_max_gain_phase_deg",
                          "g_a_at_p_gain_magnitude_lpm_per_bar"})
    EXPECT_GE(column(c, col), 0) << col;
  ASSERT_EQ(c.rows.size(), 251u);
  const int f = column(c, "frequency_hz"), m = column(c, "g_cmd_magnitude_lpm_per_v");
  const int ph = column(c, "g_cmd_phase_deg");
  EXPECT_NEAR(std::stod(c.rows[0][f]), 0.01, 1e-12);
  EXPECT_NEAR(std::stod(c.rows.back()[f]), 1000.0, 1e-6);
  EXPECT_NEAR(std::stod(c.rows[0][m]), 0.114 * 2.819, 1e-4);  // DC gain at 0.01 Hz
  // The delay keeps turning the phase: far beyond -180 deg at 1 kHz (-0.03 s * 360 deg/s * f).
  EXPECT_LT(std::stod(c.rows.back()[ph]), -10000.0);
}

TEST(CliAnalyze, BadInputIsExit2) {
  for (const std::string p : {"0", "-1", "nan"}) {
    const RunResult r = run_vdvp({"analyze", "baseline", "--p-gain", p});
    EXPECT_EQ(r.exit_code, 2) << p << "\n" << describe(r);
    if (p != "nan") EXPECT_NE(r.err.find("--p-gain"), std::string::npos) << describe(r);
  }
  const RunResult w = run_vdvp({"analyze", "baseline", "--bode", "/nonexistent-dir/bode.csv"});
  EXPECT_EQ(w.exit_code, 2) << describe(w);
  EXPECT_NE(w.err.find("/nonexistent-dir/bode.csv"), std::string::npos) << describe(w);
  const RunResult s = run_vdvp({"analyze", "baseline", "--schedules", "/nonexistent.csv"});
  EXPECT_EQ(s.exit_code, 2) << describe(s);
  // --json errors are one JSON object on stderr.
  const RunResult j = run_vdvp({"analyze", "baseline", "--json", "--p-gain", "0"});
  EXPECT_EQ(j.exit_code, 2) << describe(j);
  EXPECT_EQ(nlohmann::json::parse(j.err)["error"]["where"], "--p-gain");
  const RunResult none = run_vdvp({"analyze"});
  EXPECT_EQ(none.exit_code, 2) << describe(none);
}

TEST(CliAnalyze, TangentAndPumpOff) {
  const nlohmann::json t = analyze_json({"--tangent"});
  EXPECT_EQ(t["linearisation"], "tangent");
  EXPECT_NEAR(t["g_a"]["min_gain"]["p_gain"].get<double>(), 0.0, 0.05);
  EXPECT_TRUE(t["g_a"]["min_gain"]["rhp_zeros_hz"].empty());
  // Pump off: K3B x 0.40 raises the G_CMD gain margin 2.5-fold, K3A x 0.58 scales P.
  const nlohmann::json p = analyze_json({"--pump-off"});
  EXPECT_NEAR(p["g_cmd"]["gain_margin"].get<double>(), 10.749 / 0.4, 0.01);
  EXPECT_NEAR(p["g_a"]["max_gain"]["p_gain"].get<double>(), 2.0 * 0.58, 1e-6);
}

// pi-tune at two points of the shipped cycle (the Fig. 73 step's 6 and 10 bar): the --json keys,
// the margins at every point, the text's gains failing them, and --write giving a system file
// that carries the gains and the command (and that vdvp reads back).
TEST(CliAnalyze, PiTuneJsonAndWrite) {
  TempDir dir;
  const std::string sys = dir.file("pi.json");
  nlohmann::json j0 = read_json(source_path("studies/control/pi-20hz-text.json"));
  j0["pump"]["file"] = source_path("studies/pumps/reference.json");
  j0["surrogates"] = source_path("studies/control/reference-surrogates.json");
  j0["valve"] = source_path("studies/control/valves/design-20hz.json");
  write_json(sys, j0);
  const std::string cycle = source_path("studies/cycles/transmission.csv");
  const std::string out = dir.file("tuned.json");
  const RunResult r = run_vdvp({"analyze", "pi-tune", sys, "--cycle", cycle, "--at-time", "16.9",
                                "--at-time", "18.5", "--json", "--write", out},
                               120);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* k : {"kp", "ki_per_s", "feasible", "target_ms", "target_met", "rise_time_ms",
                        "worst_gain_margin_db", "worst_phase_margin_deg", "points", "skipped",
                        "system_gains", "model", "binding"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(j.at("feasible").get<bool>());
  EXPECT_EQ(j.at("model"), "linearised");
  EXPECT_DOUBLE_EQ(j.at("target_ms").get<double>(), 20.0);
  ASSERT_EQ(j.at("points").size(), 4u);  // two points, both metering edges at the null
  for (const auto& p : j.at("points")) {
    EXPECT_GE(p.at("gain_margin_db").get<double>(), 6.0 - 1e-6);
    EXPECT_GE(p.at("phase_margin_deg").get<double>(), 45.0 - 1e-6);
    EXPECT_TRUE(p.at("meets").get<bool>());
    EXPECT_GT(p.at("rise_time_ms").get<double>(), 0.0);
  }
  EXPECT_DOUBLE_EQ(j.at("system_gains").at("kp").get<double>(), 5.0);
  EXPECT_FALSE(j.at("system_gains").at("meets").get<bool>());
  EXPECT_LT(j.at("system_gains").at("worst_gain_margin_db").get<double>(), 0.0);
  const nlohmann::json w = read_json(out);
  EXPECT_DOUBLE_EQ(w.at("controller").at("kp").get<double>(), j.at("kp").get<double>());
  EXPECT_DOUBLE_EQ(w.at("controller").at("ki_per_s").get<double>(), j.at("ki_per_s").get<double>());
  const std::string cmd = w.at("controller").at("tuning").at("command");
  EXPECT_NE(cmd.find("vdvp analyze pi-tune"), std::string::npos) << cmd;
  EXPECT_NE(cmd.find("--at-time 16.9"), std::string::npos) << cmd;
  // The written system runs its own tuning again: same gains, now meeting the margins.
  const RunResult r2 = run_vdvp({"analyze", "pi-tune", out, "--cycle", cycle, "--at-time", "16.9",
                                 "--at-time", "18.5", "--json"},
                                120);
  ASSERT_EQ(r2.exit_code, 0) << describe(r2);
  const nlohmann::json j2 = nlohmann::json::parse(r2.out);
  EXPECT_DOUBLE_EQ(j2.at("kp").get<double>(), j.at("kp").get<double>());
  EXPECT_TRUE(j2.at("system_gains").at("meets").get<bool>());
}

TEST(CliAnalyze, PiTuneBadInput) {
  const std::string cycle = source_path("studies/cycles/transmission.csv");
  // Not a PI system.
  RunResult r = run_vdvp(
      {"analyze", "pi-tune", source_path("studies/control/fblz-20hz.json"), "--cycle", cycle});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("fblz-20hz.json"), std::string::npos) << r.err;
  r = run_vdvp({"analyze", "pi-tune", source_path("studies/control/pi-20hz.json"), "--cycle", cycle,
                "--at-time", "1000"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("--at-time"), std::string::npos) << r.err;
  r = run_vdvp({"analyze", "pi-tune", source_path("studies/control/pi-20hz.json"), "--cycle", cycle,
                "--target-ms", "-1"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  // A cycle without events has no operating points: its sidecar is named.
  const TempDir dir;
  write_text(dir.file("none.csv"), read_text(cycle));
  nlohmann::json side = read_json(source_path("studies/cycles/transmission.json"));
  side["events"] = nlohmann::json::array();
  write_json(dir.file("none.json"), side);
  r = run_vdvp({"analyze", "pi-tune", source_path("studies/control/pi-20hz.json"), "--cycle",
                dir.file("none.csv")});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("none.json: \"events\": the cycle has none, so there are no operating "
                       "points to tune at"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace vdvp::cli::testing

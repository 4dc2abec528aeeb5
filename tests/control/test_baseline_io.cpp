#include <gtest/gtest.h>

#include <cmath>

#include "../support.hpp"
#include "common/error.hpp"
#include "control/io/baseline_io.hpp"
#include "engine/io/pump_io.hpp"

namespace vdvp::control {
namespace {

using test_support::error_of;
using test_support::TempDir;
using test_support::write_text;

const std::string kSource = VDVP_SOURCE_DIR;
const std::string kShipped = kSource + "/studies/control/baseline-schedules.csv";

const char* kHeader =
    "p_abs_bar,k2,k3a,k3b_bar_per_v,k_o_bar,k3a_pump_off,k3b_pump_off_bar_per_v\n";

std::string small_csv(const std::string& rows) {
  return std::string("# reconstructed\n") + kHeader + rows;
}
const char* kGoodRows =
    "1,1,2,1,-5,1.16,0.4\n"
    "5,1,2,1,-3,1.16,0.4\n"
    "10,1,1,1,0,0.58,0.4\n"
    "20,0.5,1,1,4,0.58,0.4\n";

TEST(BaselineIo, ShippedCsvIsTheReconstruction) {
  const BaselineSchedules shipped = read_baseline_schedules(kShipped);
  const engine::Pump pump = engine::load_pump(kSource + "/studies/pumps/reference.json");
  const double mu = pump.oil->viscosity(3e5, 50.0);  // 50 degC, as the README says
  EXPECT_NEAR(mu * 1e3, 17.1, 0.05);
  const BaselineSchedules r =
      reconstruct_schedules(reference_reconstruction_inputs(pump.adjustment.leakage, mu));
  ASSERT_EQ(shipped.k2.x().size(), r.k2.x().size());
  const auto same = [](const ScheduleTable& a, const ScheduleTable& b, const char* what) {
    for (size_t i = 0; i < a.x().size(); ++i) {
      EXPECT_NEAR(a.x()[i], b.x()[i], 1e-12) << what;
      EXPECT_NEAR(a.y()[i], b.y()[i], 1e-8 * std::max(1.0, std::abs(b.y()[i]))) << what << i;
    }
  };
  same(shipped.k2, r.k2, "k2");
  same(shipped.k3a, r.k3a, "k3a");
  same(shipped.k3b, r.k3b, "k3b");
  same(shipped.k_o, r.k_o, "k_o");
  same(shipped.k3a_pump_off, r.k3a_pump_off, "k3a_pump_off");
  same(shipped.k3b_pump_off, r.k3b_pump_off, "k3b_pump_off");
  EXPECT_NE(test_support::read_text(kShipped).find("RECONSTRUCTED"), std::string::npos);
}

TEST(BaselineIo, CsvRoundTripsThroughTheWriter) {
  TempDir d;
  const BaselineSchedules s = read_baseline_schedules(kShipped);
  write_text(d.file("s.csv"), baseline_schedules_csv(s, "reconstructed\nsecond line"));
  const BaselineSchedules t = read_baseline_schedules(d.file("s.csv"));
  for (double p : {1.0, 5.5, 9.87, 18.0}) EXPECT_NEAR(t.k_o.value(p), s.k_o.value(p), 1e-8);
  EXPECT_EQ(t.source, d.file("s.csv"));
}

TEST(BaselineIo, BadCsvNamesFileAndLine) {
  TempDir d;
  const std::string f = d.file("bad.csv");
  auto err = [&](const std::string& text) {
    write_text(f, text);
    return error_of([&] { read_baseline_schedules(f); });
  };
  write_text(f, small_csv(kGoodRows));
  EXPECT_NO_THROW(read_baseline_schedules(f));
  // Line 4 (comment, header, two rows): p falls.
  std::string m =
      err(small_csv("1,1,2,1,-5,1.16,0.4\n5,1,2,1,-3,1.16,0.4\n4,1,1,1,0,0.58,0.4\n"
                    "20,0.5,1,1,4,0.58,0.4\n"));
  EXPECT_NE(m.find(f + ":5"), std::string::npos) << m;
  EXPECT_NE(m.find("increase"), std::string::npos) << m;
  m =
      err(small_csv("1,1,2,1,-5,1.16,0.4\n5,x,2,1,-3,1.16,0.4\n10,1,1,1,0,0.58,0.4\n"
                    "20,0.5,1,1,4,0.58,0.4\n"));
  EXPECT_NE(m.find(f + ":4"), std::string::npos) << m;
  EXPECT_NE(m.find("k2"), std::string::npos) << m;
  m =
      err(small_csv("1,1,2,1,-5,1.16,0.4\n5,1,-2,1,-3,1.16,0.4\n10,1,1,1,0,0.58,0.4\n"
                    "20,0.5,1,1,4,0.58,0.4\n"));
  EXPECT_NE(m.find(f + ":4"), std::string::npos) << m;
  EXPECT_NE(m.find("k3a"), std::string::npos) << m;
  m = err("p_abs_bar,k2,k3a,k3b_bar_per_v,k_o_bar,k3a_pump_off\n1,1,2,1,0,1\n30,1,2,1,0,1\n");
  EXPECT_NE(m.find("k3b_pump_off_bar_per_v"), std::string::npos) << m;
  EXPECT_NE(m.find(f + ":1"), std::string::npos) << m;
  m =
      err("p_abs_bar,k2,k3a,k3b_bar_per_v,k_o_bar,k3a_pump_off,k3b_pump_off_bar_per_v,k9\n"
          "1,1,2,1,0,1,1,1\n30,1,2,1,0,1,1,1\n");
  EXPECT_NE(m.find("k9"), std::string::npos) << m;
  m = err(small_csv("6,1,2,1,-5,1.16,0.4\n20,0.5,1,1,4,0.58,0.4\n"));
  EXPECT_NE(m.find("5..18"), std::string::npos) << m;
  EXPECT_NE(m.find(f), std::string::npos) << m;
  m = error_of([&] { read_baseline_schedules(d.file("missing.csv")); });
  EXPECT_NE(m.find("missing.csv"), std::string::npos) << m;
}

nlohmann::json section(const std::string& text) { return parse_json_text(text, "sys.json"); }

TEST(BaselineIo, JsonSectionDefaultsAreTheText) {
  const auto j = section(R"({"type": "baseline"})");
  const BaselineParams p = parse_baseline_params(JsonReader(j, "sys.json: controller"), "/a/b");
  EXPECT_DOUBLE_EQ(p.k_a, 2.819);
  EXPECT_DOUBLE_EQ(p.k1_lpm_per_bar, 0.114);
  EXPECT_DOUBLE_EQ(p.delay_s, 0.030);
  EXPECT_DOUBLE_EQ(p.p_tank_bar, 1.0);
  EXPECT_DOUBLE_EQ(p.switch_gain_per_bar, 10.0);
  EXPECT_DOUBLE_EQ(p.g2_hz, 76.0);
  EXPECT_DOUBLE_EQ(p.g2_zeta, 0.6);
  EXPECT_DOUBLE_EQ(p.g3a_hz, 75.0);
  EXPECT_DOUBLE_EQ(p.g3a_zeta, 0.7);
  EXPECT_DOUBLE_EQ(p.g3b_hz, 2.5);
  EXPECT_DOUBLE_EQ(p.g3b_zeta, 0.9);
  EXPECT_DOUBLE_EQ(p.g3f_hz, 15.0);
  EXPECT_DOUBLE_EQ(p.gf_hz, 50.0);
  EXPECT_DOUBLE_EQ(p.g1_hz, 70.0);
  EXPECT_DOUBLE_EQ(p.g1_zeta, 0.05);
  EXPECT_DOUBLE_EQ(p.g1_pole_hz, 150.0);
  EXPECT_EQ(p.cmd_source, CmdSource::kPRef);
  EXPECT_FALSE(p.pump_off);
  EXPECT_EQ(p.schedules_path, "/a/b/baseline-schedules.csv");
  EXPECT_EQ(p.IsValid(), "");
}

TEST(BaselineIo, JsonSectionReadsEveryKey) {
  const auto j = section(R"({"type": "baseline", "note": "x", "k_a": 3, "k1_lpm_per_bar": 0.2,
    "p_tank_abs_bar": 1.2, "switch_gain_per_bar": 20, "delay_s": 0.05, "g2_hz": 70,
    "g2_zeta": 0.5, "g3a_hz": 60, "g3a_zeta": 0.6, "g3b_hz": 10, "g3b_zeta": 0.93,
    "g3f_hz": 12, "gf_hz": 40, "g1_hz": 65, "g1_zeta": 0.1, "g1_pole_hz": 140,
    "cmd_source": "cycle_cmd", "schedules": "../s/x.csv", "schedule_set": "pump_off"})");
  const BaselineParams p = parse_baseline_params(JsonReader(j, "sys.json: controller"), "/a/b");
  EXPECT_DOUBLE_EQ(p.k_a, 3);
  EXPECT_DOUBLE_EQ(p.k1_lpm_per_bar, 0.2);
  EXPECT_DOUBLE_EQ(p.p_tank_bar, 1.2);
  EXPECT_DOUBLE_EQ(p.switch_gain_per_bar, 20);
  EXPECT_DOUBLE_EQ(p.delay_s, 0.05);
  EXPECT_DOUBLE_EQ(p.g3b_hz, 10);
  EXPECT_DOUBLE_EQ(p.g3b_zeta, 0.93);
  EXPECT_DOUBLE_EQ(p.g1_pole_hz, 140);
  EXPECT_EQ(p.cmd_source, CmdSource::kCycleCmd);
  EXPECT_TRUE(p.pump_off);
  EXPECT_EQ(p.schedules_path, "/a/s/x.csv");
}

TEST(BaselineIo, BadJsonNamesFileAndKey) {
  auto err = [](const std::string& text) {
    const auto j = section(text);
    return error_of([&] { parse_baseline_params(JsonReader(j, "sys.json: controller"), "."); });
  };
  std::string m = err(R"({"type": "baseline", "k_A": 2})");
  EXPECT_NE(m.find("sys.json"), std::string::npos) << m;
  EXPECT_NE(m.find("k_A"), std::string::npos) << m;
  m = err(R"({"type": "pi"})");
  EXPECT_NE(m.find("controller.type"), std::string::npos) << m;
  m = err(R"({"type": "baseline", "delay_s": -0.01})");
  EXPECT_NE(m.find("controller.delay_s"), std::string::npos) << m;
  m = err(R"({"type": "baseline", "k1_lpm_per_bar": "fast"})");
  EXPECT_NE(m.find("controller.k1_lpm_per_bar"), std::string::npos) << m;
  m = err(R"({"type": "baseline", "cmd_source": "volts"})");
  EXPECT_NE(m.find("controller.cmd_source"), std::string::npos) << m;
  EXPECT_NE(m.find("cycle_cmd"), std::string::npos) << m;
  m = err(R"({"type": "baseline", "schedule_set": "off"})");
  EXPECT_NE(m.find("controller.schedule_set"), std::string::npos) << m;
  m = err(R"({"k_a": 2})");
  EXPECT_NE(m.find("type"), std::string::npos) << m;
  m = err(R"({"type": "baseline", "g1_zeta": 0})");
  EXPECT_NE(m.find("controller.g1_zeta"), std::string::npos) << m;
}

}  // namespace
}  // namespace vdvp::control

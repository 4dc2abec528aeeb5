// Duty-cycle files: a valid cycle reads into SI, every bad input names the file and the line or
// key, and the shipped synthetic transmission cycle loads and has what its README claims.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "common/units.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "engine/surrogate.hpp"
#include "small_cycle.hpp"
#include "tests/support.hpp"

namespace vdvp::control {
namespace {

using test_support::error_of;
using units::bar_to_pa;
using units::rpm_to_rad_per_s;

const char* kCsv =
    "# a small cycle\n"                                                 // line 1
    "t_s,speed_rpm,p_ref_bar,load_a_bar_per_lpm2,load_b_bar_per_lpm\n"  // line 2 (the fixture's)
    "0.0,1000,6,0.01,0.11\n"                                            // line 3
    "0.5,1500,6,0.01,0.11\n"                                            // line 4
    "1.0,2000,10,0.01,0.11\n"                                           // line 5
    "1.5,2000,10,0.02,0.11\n"                                           // line 6
    "2.0,2000,10,0.02,0.11\n";                                          // line 7

const std::string kJson = test_support::small_cycle_sidecar("the test", "0.2", "0.5", R"J(,
  "limits": {"p_floor_bar": 3, "below_ref_margin_bar": 0.4,
             "tracking_bands": [{"speed_max_rpm": 2000, "band_bar": 1.0},
                                {"speed_max_rpm": 5500, "band_bar": 1.5}]},
  "events": [
    {"t_start_s": 1.0, "t_end_s": 2.0, "kind": "p_ref_step", "direction": "up", "label": "step",
     "targets": {"rise_time_s": 0.1, "delay_s": 0.05, "overshoot_bar": 1, "error_band_bar": 1}},
    {"t_start_s": 1.5, "t_end_s": 2.0, "kind": "flow_step", "direction": "down"},
    {"t_start_s": 0.0, "t_end_s": 1.0, "kind": "speed_transient", "direction": "up"}
  ])J");

DutyCycle parse(const std::string& csv, const std::string& json, const CycleReadOptions& o = {}) {
  return parse_duty_cycle(csv, "c.csv", json, "c.json", o);
}

// kJson with `from` replaced by `to` (once; the test fails if `from` is absent).
std::string json_with(const std::string& from, const std::string& to) {
  std::string j = kJson;
  const auto p = j.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) j.replace(p, from.size(), to);
  return j;
}
std::string csv_with(const std::string& from, const std::string& to) {
  std::string c = kCsv;
  const auto p = c.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) c.replace(p, from.size(), to);
  return c;
}

void expect_has(const std::string& msg, const std::vector<const char*>& parts) {
  for (const char* p : parts)
    EXPECT_NE(msg.find(p), std::string::npos) << msg << "\n  lacks: " << p;
}

TEST(DutyCycleIo, ReadsIntoSi) {
  const DutyCycle d = parse(kCsv, kJson);
  EXPECT_EQ(d.meta.name, "small");
  EXPECT_EQ(d.meta.provenance, Provenance::kSynthetic);
  EXPECT_EQ(d.meta.pump_id, "reference");
  EXPECT_DOUBLE_EQ(d.meta.warmup_s, 0.2);
  EXPECT_DOUBLE_EQ(d.meta.p_tank_abs_Pa, 101325);
  ASSERT_EQ(d.t.size(), 5u);
  EXPECT_NEAR(d.value(Column::kSpeed, 0.25), rpm_to_rad_per_s(1250), 1e-12);
  EXPECT_EQ(d.value(Column::kPRef, 0.99), bar_to_pa(6));
  EXPECT_EQ(d.value(Column::kPRef, 1.0), bar_to_pa(10));
  EXPECT_DOUBLE_EQ(d.value(Column::kLoadA, 1.6), 0.02 * column_si_per_unit(Column::kLoadA));
  EXPECT_DOUBLE_EQ(d.value(Column::kLoadB, 1.6), 0.11 * column_si_per_unit(Column::kLoadB));
  EXPECT_FALSE(d.flow_demand());
  EXPECT_DOUBLE_EQ(d.limits.p_floor_Pa, 3e5);
  EXPECT_DOUBLE_EQ(d.limits.below_ref_margin_Pa, 0.4e5);
  EXPECT_DOUBLE_EQ(d.limits.band_at(rpm_to_rad_per_s(3000)), 1.5e5);
  ASSERT_EQ(d.events.size(), 3u);
  EXPECT_EQ(d.events[0].kind, EventKind::kPRefStep);
  EXPECT_EQ(d.events[0].direction, Direction::kUp);
  EXPECT_DOUBLE_EQ(*d.events[0].targets.rise_time_s, 0.1);
  EXPECT_DOUBLE_EQ(*d.events[0].targets.overshoot_Pa, 1e5);
  EXPECT_FALSE(d.events[1].targets.rise_time_s);
  EXPECT_EQ(d.step_times(), (std::vector<double>{1.0, 1.5}));
}

const char* kFlowJson = R"({
  "name": "q", "provenance": "measured", "source": "rig log", "pump": "reference",
  "temperature_C": 40, "air_fraction": 0.01, "p_tank_bar_abs": 1.0, "warmup_s": 0,
  "max_gap_s": 1, "q_demand_rule": "flow_sink",
  "columns": {
    "t_s": {"unit": "s"},
    "speed_rpm": {"unit": "rpm", "interpolation": "linear"},
    "p_ref_bar": {"unit": "bar", "interpolation": "hold"},
    "q_demand_lpm": {"unit": "L/min", "interpolation": "hold"},
    "cmd_V": {"unit": "V", "interpolation": "linear"},
    "p_a_measured_bar": {"unit": "bar", "interpolation": "linear"}
  }
})";
const char* kFlowCsv =
    "t_s,speed_rpm,p_ref_bar,q_demand_lpm,cmd_V,p_a_measured_bar\n"
    "0,1000,6,10,5,5.9\n"
    "1,1000,6,20,6,6.1\n";

TEST(DutyCycleIo, FlowDemandCycle) {
  const DutyCycle d = parse(kFlowCsv, kFlowJson);
  EXPECT_EQ(d.meta.provenance, Provenance::kMeasured);
  EXPECT_TRUE(d.flow_demand());
  EXPECT_NEAR(d.value(Column::kQDemand, 0.5), units::lpm_to_m3_per_s(10), 1e-15);
  EXPECT_NEAR(d.value(Column::kQDemand, 1.0), units::lpm_to_m3_per_s(20), 1e-15);
  EXPECT_DOUBLE_EQ(d.value(Column::kCmd, 0.5), 5.5);
  EXPECT_DOUBLE_EQ(d.value(Column::kPAMeasured, 0.5), 6.0e5);
  auto without = [](const std::string& from, const std::string& to) {
    std::string j = kFlowJson;
    j.replace(j.find(from), from.size(), to);
    return j;
  };
  expect_has(error_of([&] { parse(kFlowCsv, without(R"("q_demand_rule": "flow_sink",)", "")); }),
             {"c.json: q_demand_rule", "missing"});
  expect_has(error_of([&] {
               parse(kFlowCsv,
                     without(R"("q_demand_rule": "flow_sink",)", R"("q_demand_rule": "orifice",)"));
             }),
             {"c.json: q_demand_rule", "orifice"});
  // Both load forms at once are ambiguous.
  const std::string both_csv =
      "t_s,speed_rpm,p_ref_bar,q_demand_lpm,cmd_V,p_a_measured_bar,load_a_bar_per_lpm2,"
      "load_b_bar_per_lpm\n0,1000,6,10,5,5.9,0.01,0.1\n1,1000,6,20,6,6.1,0.01,0.1\n";
  const std::string both_json = without(
      R"("t_s": {"unit": "s"},)",
      R"J("t_s": {"unit": "s"}, "load_a_bar_per_lpm2": {"unit": "bar/(L/min)^2", "interpolation": "hold"},
         "load_b_bar_per_lpm": {"unit": "bar/(L/min)", "interpolation": "hold"},)J");
  expect_has(error_of([&] { parse(both_csv, both_json); }), {"c.csv:1", "give one of them"});
}

struct BadCase {
  const char* name;
  std::string csv, json;
  std::vector<const char*> expect;
};

TEST(DutyCycleIo, EveryBadInputNamesFileAndLineOrKey) {
  const std::vector<BadCase> cases = {
      {"duplicated time", csv_with("1.0,2000,10", "0.5,2000,10"), kJson, {"c.csv:5", "repeats"}},
      {"time going back", csv_with("1.0,2000,10", "0.4,2000,10"), kJson, {"c.csv:5", "before"}},
      {"gap",
       csv_with("1.0,2000,10", "1.1,2000,10"),
       json_with("\"max_gap_s\": 0.5", "\"max_gap_s\": 0.55"),
       {"c.csv:5", "gap of", "max_gap_s"}},
      {"non-finite value",
       csv_with("0.5,1500,6", "0.5,nan,6"),
       kJson,
       {"c.csv:4", "speed_rpm", "finite"}},
      {"infinite pressure",
       csv_with("0.5,1500,6", "0.5,1500,inf"),
       kJson,
       {"c.csv:4", "p_ref_bar", "finite"}},
      {"speed above the range",
       csv_with("0.5,1500,6", "0.5,6000,6"),
       kJson,
       {"c.csv:4", "speed_rpm", "6000 rpm", "600-5500"}},
      {"speed below the range", csv_with("0.5,1500,6", "0.5,300,6"), kJson, {"c.csv:4", "300 rpm"}},
      {"pressure above the range",
       csv_with("1.5,2000,10", "1.5,2000,25"),
       kJson,
       {"c.csv:6", "25 bar", "5-18"}},
      {"negative load",
       csv_with("0.5,1500,6,0.01", "0.5,1500,6,-0.01"),
       kJson,
       {"c.csv:4", "load_a_bar_per_lpm2", "negative"}},
      {"no load",
       csv_with("0.5,1500,6,0.01,0.11", "0.5,1500,6,0,0"),
       kJson,
       {"c.csv:4", "both zero"}},
      {"missing p_ref column",
       "t_s,speed_rpm,load_a_bar_per_lpm2,load_b_bar_per_lpm\n0,1000,0.01,0.1\n",
       json_with(R"("p_ref_bar": {"unit": "bar", "interpolation": "hold"},)", ""),
       {"c.csv:1", "missing column \"p_ref_bar\""}},
      {"missing load_b",
       "t_s,speed_rpm,p_ref_bar,load_a_bar_per_lpm2\n0,1000,6,0.01\n",
       json_with(R"J(,
    "load_b_bar_per_lpm": {"unit": "bar/(L/min)", "interpolation": "hold"})J",
                 ""),
       {"c.csv:1", "load_b_bar_per_lpm"}},
      {"unknown CSV column",
       "t_s,speed_rpm,p_ref_bar,load_a_bar_per_lpm2,load_b_bar_per_lpm,extra\n0,1000,6,0.01,0.11,"
       "1\n",
       kJson,
       {"c.csv:1", "extra", "not a known column"}},
      {"declared column not in the file",
       kCsv,
       json_with(R"("t_s": {"unit": "s"},)",
                 R"("t_s": {"unit": "s"}, "cmd_V": {"unit": "V", "interpolation": "hold"},)"),
       {"c.json: columns.cmd_V", "no such column"}},
      {"unknown interpolation",
       kCsv,
       json_with(R"("speed_rpm": {"unit": "rpm", "interpolation": "linear"})",
                 R"("speed_rpm": {"unit": "rpm", "interpolation": "spline"})"),
       {"c.json: columns.speed_rpm.interpolation", "spline"}},
      {"missing interpolation",
       kCsv,
       json_with(R"("speed_rpm": {"unit": "rpm", "interpolation": "linear"})",
                 R"("speed_rpm": {"unit": "rpm"})"),
       {"c.json: columns.speed_rpm.interpolation", "missing"}},
      {"wrong unit",
       kCsv,
       json_with(R"("p_ref_bar": {"unit": "bar",)", R"("p_ref_bar": {"unit": "psi",)"),
       {"c.json: columns.p_ref_bar.unit", "psi"}},
      {"event after the cycle",
       kCsv,
       json_with(R"("t_start_s": 1.5, "t_end_s": 2.0)", R"("t_start_s": 1.5, "t_end_s": 2.5)"),
       {"c.json: events[1].t_end_s", "outside the cycle"}},
      {"event before the cycle",
       kCsv,
       json_with(R"("t_start_s": 0.0, "t_end_s": 1.0)", R"("t_start_s": -1.0, "t_end_s": 1.0)"),
       {"c.json: events[2].t_start_s", "outside the cycle"}},
      {"event ends before it starts",
       kCsv,
       json_with(R"("t_start_s": 1.0, "t_end_s": 2.0)", R"("t_start_s": 1.0, "t_end_s": 0.8)"),
       {"c.json: events[0].t_end_s", "not after"}},
      {"reference step where p_ref does not step",
       kCsv,
       json_with(R"("t_start_s": 1.0, "t_end_s": 2.0)", R"("t_start_s": 0.5, "t_end_s": 2.0)"),
       {"c.json: events[0].t_start_s", "not a step"}},
      {"step direction against the data",
       kCsv,
       json_with(R"("direction": "up", "label")", R"("direction": "down", "label")"),
       {"c.json: events[0].direction", "from 6 to 10"}},
      {"flow step where the load does not step",
       kCsv,
       json_with(R"("t_start_s": 1.5, "t_end_s": 2.0, "kind": "flow_step")",
                 R"("t_start_s": 1.0, "t_end_s": 2.0, "kind": "flow_step")"),
       {"c.json: events[1].t_start_s", "not a step of a hold load column"}},
      {"unknown event kind",
       kCsv,
       json_with(R"("kind": "flow_step")", R"("kind": "valve_step")"),
       {"c.json: events[1].kind", "valve_step"}},
      {"speed transient at constant speed",
       kCsv,
       json_with(R"("t_start_s": 0.0, "t_end_s": 1.0, "kind": "speed_transient")",
                 R"("t_start_s": 1.0, "t_end_s": 2.0, "kind": "speed_transient")"),
       {"c.json: events[2]", "both ends"}},
      {"unknown provenance",
       kCsv,
       json_with(R"("provenance": "synthetic")", R"("provenance": "guessed")"),
       {"c.json: provenance", "guessed"}},
      {"unknown header key",
       kCsv,
       json_with(R"("pump": "reference",)", R"("pump": "reference", "pumps": 1,)"),
       {"c.json: pumps"}},
      {"warm-up covering the cycle",
       kCsv,
       json_with("\"warmup_s\": 0.2", "\"warmup_s\": 2.0"),
       {"c.json: warmup_s", "whole cycle"}},
      {"air fraction out of range",
       kCsv,
       json_with("\"air_fraction\": 0.03", "\"air_fraction\": 3"),
       {"c.json: air_fraction"}},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string msg = error_of([&] { parse(c.csv, c.json); });
    expect_has(msg, c.expect);
  }
  // Too few samples.
  const std::string one =
      "t_s,speed_rpm,p_ref_bar,load_a_bar_per_lpm2,load_b_bar_per_lpm\n0,1000,6,0.01,0.1\n";
  expect_has(error_of([&] { parse(one, kJson); }), {"c.csv", "at least two samples"});
  // Another pump's cycle.
  CycleReadOptions o;
  o.expected_pump = "pump-b";
  expect_has(error_of([&] { parse(kCsv, kJson, o); }), {"c.json: pump", "pump-b"});
  // A configured range admits what the default refuses.
  o = {};
  o.range.speed_max_rpm = 7000;
  EXPECT_NO_THROW(parse(csv_with("0.5,1500,6", "0.5,6000,6"), kJson, o));
  // Malformed CSV and JSON keep their own positions.
  expect_has(error_of([&] { parse(csv_with("0.5,1500,6", "0.5,\"1500,6"), kJson); }), {"c.csv:4"});
  expect_has(error_of([&] { parse(kCsv, "{\"name\": }"); }), {"c.json:1"});
}

TEST(DutyCycleIo, FilesAndSidecar) {
  test_support::TempDir dir;
  EXPECT_EQ(sidecar_path("a/b/cycle.csv"), "a/b/cycle.json");
  EXPECT_EQ(sidecar_path("cycle.txt"), "cycle.txt.json");
  const std::string csv = dir.file("c.csv");
  test_support::write_text(csv, kCsv);
  expect_has(error_of([&] { read_duty_cycle(csv); }), {dir.file("c.json").c_str(), "cannot open"});
  test_support::write_text(dir.file("c.json"), kJson);
  const DutyCycle d = read_duty_cycle(csv);
  EXPECT_EQ(d.t.size(), 5u);
  // Messages name the real file.
  test_support::write_text(csv, csv_with("1.0,2000,10", "0.4,2000,10"));
  expect_has(error_of([&] { read_duty_cycle(csv); }), {(csv + ":5").c_str()});
}

TEST(DutyCycleIo, RangeFromTheSurrogatesBox) {
  engine::PolynomialSpec s;
  s.variables = {{"speed_rpm", "rpm", 1}, {"p_out_bar", "bar", 1}, {"beta_deg", "deg", 1}};
  engine::SurrogateModel m;
  m.set_source("coeffs.json");
  for (const char* n : {"m1_mean", "m1_amplitude", "q_a"}) {
    s.name = n;
    s.response = n;
    s.response_unit = std::string(n) == "q_a" ? "L/min" : "N m";
    engine::PolynomialModel p(s, {{0, 0, 0}, {1, 0, 0}}, {3000, 10, 3}, {2000, 5, 2}, {1, 1}, n);
    p.box_min = {1200, 4, 1};
    p.box_max = {5000, 20, 5.6};
    m.add(p);
  }
  const CycleRange r = range_from_surrogates(engine::PlantSurrogates(m), "coeffs.json");
  // The box as PlantSurrogates stores it (widened by 1e-9 of its span).
  EXPECT_NEAR(r.speed_min_rpm, 1200, 1e-4);
  EXPECT_NEAR(r.speed_max_rpm, 5000, 1e-4);
  EXPECT_NEAR(r.p_min_bar, 4, 1e-6);
  EXPECT_NEAR(r.p_max_bar, 20, 1e-6);
  CycleReadOptions o;
  o.range = r;
  expect_has(error_of([&] { parse(kCsv, kJson, o); }), {"c.csv:3", "1000 rpm", "coeffs.json"});
}

// --- the shipped cycle -------------------------------------------------------------------------

class ShippedCycle : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    d_ = new DutyCycle(
        read_duty_cycle(std::string(VDVP_SOURCE_DIR) + "/studies/cycles/transmission.csv"));
  }
  static void TearDownTestSuite() { delete d_; }
  static double rpm(double t) { return units::rad_per_s_to_rpm(d_->value(Column::kSpeed, t)); }
  static double bar(double t) { return units::pa_to_bar(d_->value(Column::kPRef, t)); }
  // Q_load(p_ref) / Q_th(n) at 25 cc/rev: the displacement fraction a leak-free pump needs.
  static double beta_ideal(double t) {
    const double q = load_flow(d_->value(Column::kLoadA, t), d_->value(Column::kLoadB, t),
                               d_->value(Column::kPRef, t));
    return q / (25e-6 * d_->value(Column::kSpeed, t) / (2 * units::kPi));
  }
  static const CycleSegment& segment(const std::string& n) {
    for (const auto& s : d_->segments)
      if (s.name == n) return s;
    ADD_FAILURE() << "no segment " << n;
    return d_->segments.front();
  }
  static DutyCycle* d_;
};
DutyCycle* ShippedCycle::d_ = nullptr;

TEST_F(ShippedCycle, HeaderAndRanges) {
  const DutyCycle& d = *d_;
  EXPECT_EQ(d.meta.provenance, Provenance::kSynthetic);
  EXPECT_EQ(d.meta.pump_id, "reference");
  EXPECT_DOUBLE_EQ(d.meta.warmup_s, 5.0);
  EXPECT_DOUBLE_EQ(d.meta.temperature_C, 50);
  EXPECT_DOUBLE_EQ(d.meta.air_fraction, 0.03);
  EXPECT_DOUBLE_EQ(d.t_begin(), 0);
  EXPECT_DOUBLE_EQ(d.t_end(), 60);
  EXPECT_LT(d.t.size(), 2500u);  // a modest sample count
  EXPECT_EQ(d.interpolation[static_cast<int>(Column::kSpeed)], Interpolation::kLinear);
  EXPECT_EQ(d.interpolation[static_cast<int>(Column::kPRef)], Interpolation::kHold);
  double nmin = 1e9, nmax = 0, pmin = 1e9, pmax = 0, bmin = 9, bmax = 0;
  for (size_t i = 0; i < d.t.size(); ++i) {
    nmin = std::min(nmin, rpm(d.t[i]));
    nmax = std::max(nmax, rpm(d.t[i]));
    pmin = std::min(pmin, bar(d.t[i]));
    pmax = std::max(pmax, bar(d.t[i]));
    bmin = std::min(bmin, beta_ideal(d.t[i]));
    bmax = std::max(bmax, beta_ideal(d.t[i]));
  }
  // Inside the surrogates' box: 600-5500 rpm, 5-18 bar, 20-100 % displacement (with margin).
  EXPECT_GE(nmin, 600 - 1e-9);
  EXPECT_NEAR(nmax, 5500, 1e-9);
  EXPECT_EQ(pmin, 5);
  EXPECT_EQ(pmax, 18);
  EXPECT_GE(bmin, 0.25);
  EXPECT_LE(bmax, 0.85);
}

TEST_F(ShippedCycle, SegmentsAreWhatTheReadmeSays) {
  // Warm-up and idle: 600-800 rpm, 5-6 bar, constant lube flow of 8-12 L/min.
  const auto& idle = segment("idle");
  EXPECT_DOUBLE_EQ(segment("warm-up").t_end_s, 5.0);
  double nlo = 1e9, nhi = 0, plo = 1e9, phi = 0, qlo = 1e9, qhi = 0;
  for (double t = 0; t < idle.t_end_s; t += 0.01) {
    nlo = std::min(nlo, rpm(t));
    nhi = std::max(nhi, rpm(t));
    plo = std::min(plo, bar(t));
    phi = std::max(phi, bar(t));
    const double q = units::m3_per_s_to_lpm(
        load_flow(d_->value(Column::kLoadA, t), d_->value(Column::kLoadB, t), bar(t) * 1e5));
    qlo = std::min(qlo, q);
    qhi = std::max(qhi, q);
  }
  EXPECT_GE(nlo, 600 - 1e-9);
  EXPECT_LE(nhi, 800 + 1e-9);
  EXPECT_GE(plo, 5);
  EXPECT_LE(phi, 6);
  EXPECT_NEAR(qlo, 11.76, 0.01);  // 0.6 x the rig's 19.6 L/min at 6 bar
  EXPECT_EQ(qlo, qhi);            // constant
  // Launch ramps between 1000 and 2500 rpm/s.
  std::set<long> rates;
  for (const auto& e : d_->events)
    if (e.kind == EventKind::kSpeedTransient && e.direction == Direction::kUp &&
        e.label.find("ramp") != std::string::npos) {
      const double r = (rpm(e.t_end_s) - rpm(e.t_start_s)) / (e.t_end_s - e.t_start_s);
      EXPECT_GE(r, 1000 - 1e-6) << e.label;
      EXPECT_LE(r, 2500 + 1e-6) << e.label;
      rates.insert(std::lround(r));
    }
  EXPECT_TRUE(rates.count(1000) && rates.count(1500) && rates.count(2500));
  // Clutch fills: 6 -> 12 -> 6 bar for 0.5-1 s, each with a fill-flow pulse of +5-10 L/min.
  int fills = 0;
  for (const auto& e : d_->events) {
    if (e.kind != EventKind::kPRefStep || bar(e.t_start_s) != 12) continue;
    ++fills;
    EXPECT_EQ(bar(e.t_start_s - 1e-6), 6);
    EXPECT_EQ(bar(e.t_end_s), 6);
    EXPECT_GE(e.t_end_s - e.t_start_s, 0.5);
    EXPECT_LE(e.t_end_s - e.t_start_s, 1.0);
    bool pulse = false;
    for (const auto& f : d_->events)
      if (f.kind == EventKind::kFlowStep && f.t_start_s == e.t_start_s) {
        pulse = true;
        // The pulse: the flow at 12 bar above what the load draws once it ends.
        const double a = d_->value(Column::kLoadA, f.t_start_s),
                     b = d_->value(Column::kLoadB, f.t_start_s);
        const double a1 = d_->value(Column::kLoadA, f.t_end_s),
                     b1 = d_->value(Column::kLoadB, f.t_end_s);
        const double dq = units::m3_per_s_to_lpm(load_flow(a, b, 12e5) - load_flow(a1, b1, 12e5));
        EXPECT_GE(dq, 5 - 1e-6);
        EXPECT_LE(dq, 10 + 1e-6);
      }
    EXPECT_TRUE(pulse) << e.label;
  }
  EXPECT_EQ(fills, 3);
  // A Fig. 73-like set-point step at constant speed and load.
  const auto& step = segment("set-point-step");
  bool fig73 = false;
  for (const auto& e : d_->events)
    if (e.kind == EventKind::kPRefStep && e.t_start_s >= step.t_start_s &&
        e.t_end_s <= step.t_end_s && bar(e.t_start_s) == 10) {
      fig73 = true;
      EXPECT_EQ(bar(e.t_start_s - 1e-6), 6);
      EXPECT_EQ(rpm(e.t_start_s), rpm(e.t_end_s));
      EXPECT_EQ(d_->value(Column::kLoadA, e.t_start_s - 1e-6),
                d_->value(Column::kLoadA, e.t_end_s));
    }
  EXPECT_TRUE(fig73);
  // The sizing event (L1679): beta of a leak-free pump rises 30 % within 100 ms.
  const auto& tip = segment("tip-out");
  bool sizing = false;
  for (const auto& e : d_->events)
    if (e.kind == EventKind::kSpeedTransient && e.label.find("sizing") != std::string::npos) {
      sizing = true;
      EXPECT_GE(e.t_start_s, tip.t_start_s);
      EXPECT_NEAR(beta_ideal(e.t_start_s + 0.1) / beta_ideal(e.t_start_s), 1.30, 0.01);
      EXPECT_NEAR(beta_ideal(e.t_end_s), beta_ideal(e.t_start_s + 0.1), 1e-12);
      EXPECT_EQ(bar(e.t_start_s), bar(e.t_end_s));
    }
  EXPECT_TRUE(sizing);
  // Cruise at 4000-5500 rpm and 5 bar, apart from the one 18 bar event.
  const auto& cruise = segment("cruise");
  double clo = 1e9, chi = 0;
  int off = 0;
  for (double t = cruise.t_start_s; t <= cruise.t_end_s; t += 0.01) {
    clo = std::min(clo, rpm(t));
    chi = std::max(chi, rpm(t));
    if (bar(t) != 5 && bar(t) != 18) ++off;
  }
  EXPECT_GE(clo, 4000 - 1e-9);
  EXPECT_LE(chi, 5500 + 1e-9);
  EXPECT_EQ(off, 0);
  int high = 0;
  for (const auto& e : d_->events)
    if (e.kind == EventKind::kPRefStep && bar(e.t_start_s) == 18) ++high;
  EXPECT_EQ(high, 1);
  // Every event lies in the cycle and every p_ref step is an event.
  std::vector<double> ev;
  for (const auto& e : d_->events)
    if (e.kind == EventKind::kPRefStep) ev.push_back(e.t_start_s);
  EXPECT_EQ(ev, d_->step_times(Column::kPRef));
}

// Surrogates whose q_a is the leak-free pump: Q = 25 cc/rev * n * beta / beta_max, in L/min; the
// box is the DOE's (600-5500 rpm, 5-18 bar) with beta from beta_lo_frac of 5.6 deg.
engine::PlantSurrogates ideal_surrogates(double beta_lo_frac) {
  engine::SurrogateModel m;
  m.set_source("ideal.json");
  for (const char* n : {"m1_mean", "m1_amplitude", "q_a"}) {
    engine::PolynomialSpec s;
    s.name = n;
    s.response = n;
    s.response_unit = std::string(n) == "q_a" ? "L/min" : "N m";
    s.variables = {{"speed_rpm", "rpm", 1}, {"p_out_bar", "bar", 1}, {"beta_deg", "deg", 1}};
    engine::PolynomialModel p(s, {{1, 0, 1}}, {0, 0, 0}, {1, 1, 1}, {0.025 / 5.6}, n);
    p.box_min = {600, 5, beta_lo_frac * 5.6};
    p.box_max = {5500, 18, 5.6};
    m.add(p);
  }
  return engine::PlantSurrogates(m);
}

TEST_F(ShippedCycle, SteadyDisplacementStaysInTheBox) {
  const SteadyDisplacement s = steady_displacement(*d_, ideal_surrogates(0.2), "transmission.csv");
  ASSERT_EQ(s.beta_rad.size(), d_->t.size());
  const double beta_max = units::deg_to_rad(5.6);
  for (size_t i = 0; i < d_->t.size(); i += 7)
    EXPECT_NEAR(s.beta_rad[i] / beta_max, beta_ideal(d_->t[i]), 1e-9) << d_->t[i];
  EXPECT_NEAR(s.min_rad / beta_max, 0.265, 0.001);  // what the README states
  EXPECT_NEAR(s.max_rad / beta_max, 0.798, 0.001);
  // A box that starts at 30 % displacement: the cycle leaves it, and the message says where.
  const std::string msg = test_support::error_of(
      [&] { steady_displacement(*d_, ideal_surrogates(0.3), "transmission.csv"); });
  expect_has(msg, {"transmission.csv", "at t = ", "rpm", "leaves the surrogates' box"});
}

}  // namespace
}  // namespace vdvp::control

// Valve sizing through the batch engine on a short constructed cycle (a Fig. 73-like 6 -> 10 bar
// step at 2000 rpm, 1.2 s): the answer is feasible and honest, every case is stored and read
// back, an interrupted sizing continued on the same database gives the uninterrupted answer, 1
// and 2 threads agree, and an infeasible box names its binding constraint and event.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "common/json.hpp"
#include "common/units.hpp"
#include "control/eh_valve.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/io/system_io.hpp"
#include "control/pi_tuning.hpp"
#include "results/store.hpp"
#include "step_cycle.hpp"
#include "studies/sizing.hpp"
#include "studies/sizing_study.hpp"
#include "tests/support.hpp"

namespace vdvp::studies {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string src(const std::string& rel) { return (fs::path(VDVP_SOURCE_DIR) / rel).string(); }

class Sizing : public ::testing::Test {
 protected:
  void SetUp() override { test_support::write_step_cycle(dir_, "test_sizing"); }

  json study() const {
    return json::parse(R"({
      "name": "t", "system": ")" +
                       src("studies/control/pi-20hz.json") + R"(",
      "cycle": "step.csv",
      "decision": {"rated_flow_lpm_at_5bar": {"min": 2, "max": 20},
                   "bandwidth_hz": {"min": 20, "max": 60},
                   "kp": {"min": 2, "max": 2}, "ki_per_s": {"min": 2, "max": 2}},
      "constraints": {"max_time_outside_band_s": 0.2},
      "optimiser": {"batch_size": 2, "polish": "none", "flow_tolerance_lpm": 3,
                    "bandwidth_tolerance_hz": 15},
      "curves": {"flow_points": 0, "bandwidth_points": 0},
      "verify_full_model": false
    })");
  }

  SizingStudy load(const json& j) const {
    test_support::write_text(dir_.file("study.json"), j.dump());
    return load_sizing_study(dir_.file("study.json"));
  }

  SizingRunOptions options(const std::string& db, int threads) const {
    SizingRunOptions o;
    o.db_path = dir_.file(db);
    o.threads = threads;
    o.quiet = true;
    o.curves_dir = dir_.path();
    return o;
  }

  test_support::TempDir dir_;
};

void expect_same(const SizingAnswer& a, const SizingAnswer& b) {
  EXPECT_EQ(a.feasible, b.feasible);
  EXPECT_DOUBLE_EQ(a.valve.rated_flow_lpm_at_5bar, b.valve.rated_flow_lpm_at_5bar);
  EXPECT_DOUBLE_EQ(a.valve.bandwidth_hz, b.valve.bandwidth_hz);
  EXPECT_EQ(a.evaluation.binding.name, b.evaluation.binding.name);
  EXPECT_DOUBLE_EQ(a.evaluation.binding.normalised, b.evaluation.binding.normalised);
}

TEST_F(Sizing, InterruptAndContinueGivesTheUninterruptedAnswerWithOneOrTwoThreads) {
  const SizingStudy s = load(study());
  const SizingResult full = run_sizing(s, options("a.db", 2));
  ASSERT_FALSE(full.interrupted);
  ASSERT_TRUE(full.nominal.feasible) << constraint_json(full.nominal.evaluation.binding);
  EXPECT_GE(full.nominal.valve.rated_flow_lpm_at_5bar, 2.0);
  EXPECT_LE(full.nominal.valve.rated_flow_lpm_at_5bar, 20.0);
  EXPECT_DOUBLE_EQ(full.nominal.flow_gain_lpm_per_bar,
                   full.nominal.valve.rated_flow_lpm_at_5bar / 5);
  EXPECT_GT(full.nominal.bandwidth_hz_100, 0);
  EXPECT_EQ(full.simulations_this_run, full.evaluations);
  // The nominal answer meets every constraint; no scenarios: the robust answer is the nominal.
  for (const ConstraintValue& c : full.nominal.evaluation.constraints)
    EXPECT_LE(c.normalised, 0) << c.name;
  expect_same(full.robust, full.nominal);

  // Stopped after 5 new simulations, then continued on the same database with one thread.
  SizingRunOptions stop = options("b.db", 1);
  stop.stop_after_new = 5;
  const SizingResult part = run_sizing(s, stop);
  EXPECT_TRUE(part.interrupted);
  EXPECT_EQ(part.simulations_this_run, 5);
  const SizingResult cont = run_sizing(s, options("b.db", 1));
  EXPECT_FALSE(cont.interrupted);
  EXPECT_EQ(cont.simulations_this_run, full.evaluations - 5);
  EXPECT_EQ(cont.evaluations, full.evaluations);
  expect_same(cont.nominal, full.nominal);

  // Everything is stored: a third run simulates nothing and gives the same answer.
  const SizingResult again = run_sizing(s, options("b.db", 2));
  EXPECT_EQ(again.simulations_this_run, 0);
  expect_same(again.nominal, full.nominal);
  // The cases are in the database under sizing studies, with the candidate as factors.
  const results::Store store(dir_.file("b.db"), {.read_only = true});
  int64_t cases = 0;
  for (const std::string& n : store.study_names())
    if (n.rfind("sizing:t:", 0) == 0) cases += store.study(n).n_cases;
  EXPECT_EQ(cases, full.evaluations);
}

// "pi_tuning": every candidate valve runs with the gains the text's procedure gives for it
// (control/pi_tuning.hpp at the step's two points), so the loop-margin constraint holds at the
// answer; the gains differ from valve to valve and are those tune_system_pi gives directly.
TEST_F(Sizing, PiRetunedPerCandidateMeetsTheLoopMargins) {
  json j = study();
  j["decision"].erase("kp");
  j["decision"].erase("ki_per_s");
  j["pi_tuning"] = {{"target_ms", 20}};
  j["constraints"]["gain_margin_db_min"] = 6;
  j["constraints"]["phase_margin_deg_min"] = 45;
  const SizingStudy s = load(j);
  ASSERT_TRUE(s.pi_tuning);
  const SizingResult r = run_sizing(s, options("tuned.db", 2));
  ASSERT_TRUE(r.nominal.feasible) << constraint_json(r.nominal.evaluation.binding);
  const ValveCandidate& v = r.nominal.valve;
  ASSERT_TRUE(std::isfinite(v.kp) && std::isfinite(v.ki_per_s));
  int margins = 0;
  for (const ConstraintValue& c : r.nominal.evaluation.constraints)
    if (c.name == "gain_margin" || c.name == "phase_margin") {
      ++margins;
      EXPECT_LE(c.normalised, 1e-9) << c.name << " " << c.value;
    }
  EXPECT_EQ(margins, 2);
  // The gains are the procedure's for that valve.
  control::DutySystem sys = control::load_duty_system(src("studies/control/pi-20hz.json"));
  control::CycleReadOptions ro;
  ro.range = control::range_from_surrogates(*sys.surrogates, sys.surrogate_source);
  const control::DutyCycle c = control::read_duty_cycle(dir_.file("step.csv"), ro);
  sys.valve.area = control::metering_area(units::lpm_to_m3_per_s(v.rated_flow_lpm_at_5bar),
                                          units::bar_to_pa(5.0), 850.0);
  sys.valve.spool_f_hz = v.bandwidth_hz;
  if (!std::isnan(v.slew_limit_strokes_per_s)) sys.valve.slew_rate = v.slew_limit_strokes_per_s;
  control::TuningPoint before = control::cycle_tuning_point(c, 0.2 - 1e-6),
                       after = control::cycle_tuning_point(c, 0.2);
  after.p_ref_bar = 10;
  const control::PiTuning t =
      control::tune_system_pi(sys, {before, after}, control::TuningModel::kLinearised, {});
  EXPECT_NEAR(v.kp, t.kp, 1e-9 * t.kp);
  EXPECT_NEAR(v.ki_per_s, t.ki, 1e-9 * t.ki);
  // A smaller valve than the system's 25 L/min: a larger proportional gain than pi-20hz's.
  EXPECT_LT(v.rated_flow_lpm_at_5bar, 25.0);
  EXPECT_GT(v.kp, sys.pi.kp);

  // The reported binding constraint is what sets the size, not the phase margin the tuned gains
  // sit on by construction: the constraint the valve one flow tolerance smaller misses (met at
  // the answer), with the margin kept visible as the answer's active constraint.
  const SizingAnswer::SizeLimit& fl = r.nominal.flow_limit;
  ASSERT_FALSE(fl.at_answer.name.empty());
  const json out = sizing_result_json(r);
  if (fl.at_answer.name != "box_lower_bound") {
    EXPECT_NE(fl.at_answer.name, "phase_margin");
    EXPECT_NE(fl.at_answer.name, "gain_margin");
    EXPECT_LE(fl.at_answer.normalised, 0);
    EXPECT_GT(fl.below.normalised, 0) << fl.below.name;
    EXPECT_EQ(fl.below.name, fl.at_answer.name);
    // One flow tolerance (3 L/min) below, clamped to the box's 2 L/min.
    EXPECT_NEAR(fl.below_valve.rated_flow_lpm_at_5bar, std::max(2.0, v.rated_flow_lpm_at_5bar - 3),
                1e-9);
    EXPECT_LT(fl.below_valve.rated_flow_lpm_at_5bar, v.rated_flow_lpm_at_5bar);
    EXPECT_EQ(out["binding_constraint"]["name"], fl.at_answer.name);
    EXPECT_FALSE(out["binding_constraint"]["below_answer"]["met"].get<bool>());
  }
  EXPECT_EQ(out["active_constraint"]["name"], r.nominal.evaluation.binding.name);
  EXPECT_TRUE(out.contains("bandwidth_binding_constraint"));
}

// Several run windows: each is one duty case per candidate (run in parallel by the batch
// engine, each starting from the plant's steady state at its start), an event is constrained in
// the window that holds it, and the cycle-wide constraints are per window. With "ripple":
// "harmonic" the cases carry the simplified plant's harmonic ripple (and so their own keys).
TEST_F(Sizing, EveryWindowIsOneCasePerCandidateAndHoldsItsEvents) {
  json j = study();
  j["windows"] = json::array({{{"from_s", 0.0}, {"to_s", 0.15}}, {{"from_s", 0.1}, {"to_s", 1.2}}});
  j["ripple"] = "harmonic";
  const SizingStudy s = load(j);
  ASSERT_EQ(s.windows.size(), 2u);
  const SizingResult r = run_sizing(s, options("w.db", 2));
  ASSERT_FALSE(r.interrupted);
  ASSERT_TRUE(r.nominal.feasible) << constraint_json(r.nominal.evaluation.binding);
  int rise = 0, band = 0;
  for (const ConstraintValue& c : r.nominal.evaluation.constraints) {
    if (c.name == "rise_time") {
      ++rise;
      EXPECT_EQ(c.event, 0);
    }
    if (c.name == "tracking_band") ++band;
  }
  EXPECT_EQ(rise, 1);  // the step lies in the second window only
  EXPECT_EQ(band, 2);  // one per window
  // Two cases per candidate, each with the harmonic ripple.
  const results::Store store(dir_.file("w.db"), {.read_only = true});
  int64_t cases = 0, harmonic = 0;
  for (const std::string& n : store.study_names()) {
    if (n.rfind("sizing:t:", 0) != 0) continue;
    for (const results::CaseRow& row : store.list_cases(n)) {
      ++cases;
      const json p = json::parse(row.params);
      if (p["system"]["plant"].value("ripple", "") == "harmonic") ++harmonic;
    }
  }
  EXPECT_EQ(cases, r.evaluations);
  EXPECT_EQ(cases % 2, 0);
  EXPECT_EQ(harmonic, cases);
}

TEST_F(Sizing, InfeasibleBoxNamesTheBindingConstraintAndEvent) {
  json j = study();
  j["decision"]["rated_flow_lpm_at_5bar"] = {{"min", 0.2}, {"max", 0.3}};
  j["decision"]["bandwidth_hz"] = {{"min", 5}, {"max", 6}};
  const SizingResult r = run_sizing(load(j), options("c.db", 2));
  EXPECT_FALSE(r.interrupted);
  EXPECT_FALSE(r.nominal.feasible);
  const ConstraintValue& b = r.nominal.evaluation.binding;
  EXPECT_GT(b.normalised, 0);
  EXPECT_EQ(b.event, 0);
  EXPECT_EQ(b.event_label, "step 6 -> 10 bar");
  EXPECT_EQ(b.scenario, "nominal");
  const json jb = constraint_json(b);
  EXPECT_FALSE(jb["met"].get<bool>());
  EXPECT_TRUE(jb["missed_by"].is_null() || jb["missed_by"].get<double>() > 0) << jb.dump();
  const json out = sizing_result_json(r);
  EXPECT_FALSE(out["feasible"].get<bool>());
  EXPECT_EQ(out["binding_constraint"]["event"], 0);
}

TEST_F(Sizing, RobustAnswerIsNeverSmallerAndNamesItsScenario) {
  json j = study();
  j["scenarios"] = {{"list", json::array({{{"name", "spring-17pct"}, {"spring_rate_factor", 0.83}},
                                          {{"name", "air-9pct"}, {"air_fraction", 0.09}}})},
                    {"monte_carlo", {{"samples", 2}, {"seed", 3}}}};
  const SizingResult r = run_sizing(load(j), options("d.db", 2));
  ASSERT_FALSE(r.interrupted);
  ASSERT_TRUE(r.nominal.feasible);
  EXPECT_GE(r.robust.valve.rated_flow_lpm_at_5bar, r.nominal.valve.rated_flow_lpm_at_5bar);
  if (r.robust.valve.rated_flow_lpm_at_5bar == r.nominal.valve.rated_flow_lpm_at_5bar) {
    EXPECT_GE(r.robust.valve.bandwidth_hz, r.nominal.valve.bandwidth_hz);
  }
  ASSERT_EQ(r.robust.scenarios.size(), 3u);  // nominal + the two
  EXPECT_EQ(r.robust.scenarios[0], "nominal");
  const std::string& binds = r.robust.evaluation.binding.scenario;
  EXPECT_TRUE(binds == "nominal" || binds == "spring-17pct" || binds == "air-9pct") << binds;
  const json out = sizing_result_json(r);
  EXPECT_EQ(out["robust"]["monte_carlo"]["robust"]["samples"], 2);
  const double p = out["robust"]["monte_carlo"]["robust"]["probability_meets_all"].get<double>();
  EXPECT_GE(p, 0.0);
  EXPECT_LE(p, 1.0);
}

TEST(SizingConstraints, NormalisedToTheirTargets) {
  control::DutyCycle c;
  control::CycleEvent e;
  e.t_start_s = 1;
  e.t_end_s = 2;
  e.label = "up";
  e.targets.rise_time_s = 0.1;
  e.targets.delay_s = 0.05;
  e.targets.overshoot_Pa = 1e5;
  c.events = {e};
  SizingConstraints k;
  k.max_time_outside_band_s = 0.2;
  const std::vector<std::pair<std::string, double>> s = {{"event0_rise_time_s", 0.15},
                                                         {"event0_delay_s", 0.02},
                                                         {"event0_overshoot_bar", kSizingNaN},
                                                         {"time_outside_band_s", 0.1},
                                                         {"time_below_floor_s", 0.0}};
  const auto v = duty_constraints(k, c, 0, 3, s, "cold");
  ASSERT_EQ(v.size(), 4u);  // rise, delay, (no overshoot: undefined), band, floor
  EXPECT_EQ(v[0].name, "rise_time");
  EXPECT_NEAR(v[0].normalised, 0.5, 1e-12);
  EXPECT_EQ(v[0].scenario, "cold");
  EXPECT_EQ(v[1].name, "delay");
  EXPECT_NEAR(v[1].normalised, -0.6, 1e-12);
  EXPECT_EQ(v[2].name, "tracking_band");
  EXPECT_NEAR(v[2].normalised, -0.5, 1e-12);
  EXPECT_EQ(v[3].name, "pressure_floor");
  EXPECT_DOUBLE_EQ(v[3].normalised, -1.0);  // no time below the floor: a whole scale inside
  // An event outside the window is not constrained; an unreached level misses by the limit.
  EXPECT_EQ(duty_constraints(k, c, 1.5, 3, s, "").size(), 2u);
  const auto u = duty_constraints(k, c, 0, 3, {{"event0_rise_time_s", kSizingNaN}}, "");
  EXPECT_DOUBLE_EQ(u[0].normalised, 1.0);
}

}  // namespace
}  // namespace vdvp::studies

// Bad input through the built vdvp binary (issue 2, item 11): every class exits 2 with a message
// on stderr naming the file and the key (or CSV line) and what was expected; nothing partial on
// stdout. Fixtures are the shipped reference pump and Table 2 case, mutated one key at a time and
// written to a temporary directory, so each test states exactly what is wrong with its input.
#include <gtest/gtest.h>

#include <functional>
#include <initializer_list>
#include <sstream>
#include <string>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

const std::string kPump = source_path("studies/pumps/reference.json");
const std::string kCase = source_path("studies/cases/table2.json");

class BadInput : public ::testing::Test {
 protected:
  // The Table 2 case with its pump given by absolute path, so it can live in the temp dir.
  nlohmann::json base_case() const {
    nlohmann::json c = read_json(kCase);
    c["pump"] = kPump;
    return c;
  }
  std::string write_case(const std::string& name, const nlohmann::json& c) const {
    write_json(dir_.file(name), c);
    return dir_.file(name);
  }
  std::string case_with(const std::string& name,
                        const std::function<void(nlohmann::json&)>& mutate) const {
    nlohmann::json c = base_case();
    mutate(c);
    return write_case(name, c);
  }
  std::string pump_with(const std::string& name,
                        const std::function<void(nlohmann::json&)>& mutate) const {
    nlohmann::json p = read_json(kPump);
    mutate(p);
    write_json(dir_.file(name), p);
    return dir_.file(name);
  }
  // A case using the pump file `pump` (absolute path).
  std::string case_for_pump(const std::string& name, const std::string& pump) const {
    return case_with(name, [&](nlohmann::json& c) { c["pump"] = pump; });
  }

  TempDir dir_;
};

// Exit 2 and nothing on stdout. Every run here passes --json, so stderr is exactly one JSON
// error object of kind bad_input whose "where: message" contains every `needle` (the plain
// "vdvp: error:" line without --json: tests/cli/test_cli_main.cpp).
void expect_bad_input(const RunResult& r, std::initializer_list<std::string> needles) {
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_FALSE(r.timed_out) << describe(r);
  const nlohmann::json j = nlohmann::json::parse(r.err, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << "stderr is not one JSON object\n" << describe(r);
  EXPECT_EQ(j["error"]["kind"], "bad_input") << describe(r);
  EXPECT_EQ(j["error"]["exit_code"], 2) << describe(r);
  const std::string where = j["error"]["where"].get<std::string>();
  const std::string text = where + ": " + j["error"]["message"].get<std::string>();
  for (const std::string& n : needles)
    EXPECT_NE(text.find(n), std::string::npos) << "error lacks \"" << n << "\"\n" << describe(r);
  EXPECT_TRUE(r.out.empty()) << describe(r);
}

RunResult simulate(const std::string& case_file) {
  return run_vdvp({"simulate", case_file, "--json"}, 30);
}
RunResult geometry(const std::string& pump_file) {
  return run_vdvp({"geometry", pump_file, "--json"}, 30);
}

// The unmutated fixtures are fine: every failure below comes from its one mutation.
TEST_F(BadInput, UnmutatedFixturesAreAccepted) {
  const std::string pump = pump_with("pump.json", [](nlohmann::json&) {});
  const RunResult g = geometry(pump);
  ASSERT_EQ(g.exit_code, 0) << describe(g);
  // Shortest valid run: one revolution is enough to show the case parses and runs.
  const RunResult s = simulate(case_with("case.json", [&](nlohmann::json& c) {
    c["pump"] = pump;
    c["model"] = {{"run", {{"min_revolutions", 1}, {"max_revolutions", 1}}}};
  }));
  ASSERT_EQ(s.exit_code, 0) << describe(s);
}

TEST_F(BadInput, MissingKey) {
  const std::string f =
      case_with("case.json", [](nlohmann::json& c) { c["operating_point"].erase("speed_rpm"); });
  expect_bad_input(simulate(f), {f, "operating_point.speed_rpm", "missing required key"});
}

TEST_F(BadInput, MisspelledKeyIsUnknownWithASuggestion) {
  const std::string f = case_with("case.json", [](nlohmann::json& c) {
    c["operating_point"]["speed_rmp"] = c["operating_point"]["speed_rpm"];
    c["operating_point"].erase("speed_rpm");
  });
  expect_bad_input(simulate(f), {f, "speed_rmp", "unknown key", "did you mean 'speed_rpm'"});
  const std::string top = case_with("top.json", [](nlohmann::json& c) { c["modle"] = {}; });
  expect_bad_input(simulate(top), {top, "unknown key 'modle'", "did you mean 'model'"});
  const std::string p = pump_with("pump.json", [](nlohmann::json& j) {
    j["geometry"]["vane_hieght_mm"] = j["geometry"]["vane_height_mm"];
    j["geometry"].erase("vane_height_mm");
  });
  expect_bad_input(geometry(p), {p, "geometry.vane_hieght_mm", "did you mean 'vane_height_mm'"});
}

TEST_F(BadInput, WrongType) {
  const std::string f =
      case_with("case.json", [](nlohmann::json& c) { c["operating_point"]["speed_rpm"] = "fast"; });
  expect_bad_input(simulate(f), {f, "operating_point.speed_rpm", "expected a number", "string"});
  const std::string p =
      pump_with("pump.json", [](nlohmann::json& j) { j["geometry"]["dc_spans_deg"][2] = "52.3"; });
  expect_bad_input(geometry(p), {p, "dc_spans_deg[2]", "expected a number"});
}

TEST_F(BadInput, NegativeSpeed) {
  const std::string f =
      case_with("case.json", [](nlohmann::json& c) { c["operating_point"]["speed_rpm"] = -1500; });
  expect_bad_input(simulate(f), {f, "operating_point.speed_rpm", "-1500", "out of range"});
}

TEST_F(BadInput, BetaOutsideItsStops) {
  for (double beta : {7.0, -0.5}) {
    const std::string f = case_with("case.json", [&](nlohmann::json& c) {
      c["operating_point"].erase("displacement_fraction");
      c["operating_point"]["beta_deg"] = beta;
    });
    expect_bad_input(simulate(f), {f, "operating_point.beta_deg", "out of range", "5.6"});
  }
  const std::string d = case_with(
      "frac.json", [](nlohmann::json& c) { c["operating_point"]["displacement_fraction"] = 1.2; });
  expect_bad_input(simulate(d), {d, "displacement_fraction", "out of range"});
}

TEST_F(BadInput, AirFractionOutsideZeroToHalf) {
  for (double air : {0.6, -0.1, 0.5}) {
    const std::string f = case_with(
        "case.json", [&](nlohmann::json& c) { c["operating_point"]["air_fraction"] = air; });
    expect_bad_input(simulate(f), {f, "operating_point.air_fraction", "[0, 0.5)"});
  }
}

TEST_F(BadInput, TemperatureOutsideTheOilModelRange) {
  const std::string f = case_with(
      "case.json", [](nlohmann::json& c) { c["operating_point"]["temperature_C"] = 150; });
  expect_bad_input(simulate(f), {f, "operating_point.temperature_C", "oil range"});
}

// The message must name the key that is out of range. Engine bug (engine/case.cpp): the oil
// range check of the outlet pressure is reported against operating_point.temperature_C.
TEST_F(BadInput, OutletPressureBelowTheOilModelRangeNamesPOut) {
  const std::string f =
      case_with("case.json", [](nlohmann::json& c) { c["operating_point"]["p_out_bar"] = -0.9; });
  expect_bad_input(simulate(f), {f, "operating_point.p_out_bar"});
}

TEST_F(BadInput, MalformedJson) {
  std::string text = base_case().dump(2);
  text.resize(text.size() - 3);  // cut off the closing braces
  write_text(dir_.file("case.json"), text);
  expect_bad_input(simulate(dir_.file("case.json")), {dir_.file("case.json"), "malformed JSON"});
  // A malformed pump behind a good case names the pump file.
  write_text(dir_.file("pump.json"), "{\"name\": \"x\", \"geometry\": {\"l_mm\": 41,}}");
  const std::string c = case_for_pump("good.json", dir_.file("pump.json"));
  expect_bad_input(simulate(c), {dir_.file("pump.json"), "malformed JSON", "line 1"});
  expect_bad_input(geometry(dir_.file("pump.json")), {dir_.file("pump.json"), "malformed JSON"});
}

TEST_F(BadInput, MissingFile) {
  expect_bad_input(simulate(dir_.file("none.json")), {dir_.file("none.json"), "cannot open"});
  expect_bad_input(geometry(dir_.file("none.json")), {dir_.file("none.json"), "cannot open"});
  const std::string c = case_for_pump("case.json", dir_.file("no-pump.json"));
  expect_bad_input(simulate(c), {dir_.file("no-pump.json"), "cannot open pump file"});
}

TEST_F(BadInput, RotorWouldHitTheStator) {
  // R - r - e = 29.0 - 25.5 - 4.006 < 0 at beta_max.
  const std::string p =
      pump_with("pump.json", [](nlohmann::json& j) { j["geometry"]["r_mm"] = 25.5; });
  expect_bad_input(geometry(p), {p, "geometry", "rotor would hit the stator", "R - r - e"});
  expect_bad_input(simulate(case_for_pump("case.json", p)), {p, "rotor would hit the stator"});
}

TEST_F(BadInput, SpansNotSummingTo360) {
  const std::string p = pump_with("pump.json", [](nlohmann::json& j) {
    j["geometry"]["dc_spans_deg"] = {53.3, 49.3, 52.3, 50.1, 53.0, 49.8, 50.2};  // 358
  });
  expect_bad_input(geometry(p), {p, "dc_spans_deg", "360", "358"});
}

TEST_F(BadInput, UnknownOutletType) {
  const std::string f = case_with("case.json", [](nlohmann::json& c) {
    c["model"] = {{"outlet", {{"type", "orifice"}}}};
  });
  expect_bad_input(simulate(f), {f, "model.outlet.type", "orifice", "fixed_pressure"});
}

TEST_F(BadInput, UnknownStatorModeAndSolverSetting) {
  const std::string f = case_with("case.json", [](nlohmann::json& c) {
    c["model"] = {{"stator", {{"mode", "loose"}}}};
  });
  expect_bad_input(simulate(f), {f, "model.stator.mode", "loose", "locked or free"});
  const std::string s = case_with("solver.json", [](nlohmann::json& c) {
    c["model"] = {{"solver", {{"rtol", 0.5}}}};
  });
  expect_bad_input(simulate(s), {s, "model.solver.rtol", "out of range"});
}

// --- Area files: a pump with "area_file" instead of "ports" ------------------------------------

// A small valid area table: 7 DCs, one beta level, phi every 90 deg, and the optional periodic
// row at 360. Line numbers below count the header as line 1.
std::vector<std::string> area_rows() {
  std::vector<std::string> rows = {"dc,phi_deg,beta_deg,A_HP_mm2,A_LP_mm2"};
  for (int dc = 1; dc <= 7; ++dc)
    for (int phi : {0, 90, 180, 270, 360}) {
      const bool delivery = phi == 180;
      std::ostringstream row;
      row << dc << "," << phi << ",5.6," << (delivery ? "60,0" : "0,150");
      rows.push_back(row.str());
    }
  return rows;
}

class AreaFile : public BadInput {
 protected:
  std::string pump_with_areas(const std::vector<std::string>& rows) {
    std::string text;
    for (const std::string& r : rows) text += r + "\n";
    write_text(dir_.file("areas.csv"), text);
    return pump_with("pump.json", [](nlohmann::json& j) {
      j.erase("ports");
      j["area_file"] = "areas.csv";  // relative to the pump file
    });
  }
  std::string csv() const { return dir_.file("areas.csv"); }
};

TEST_F(AreaFile, ValidTableIsAccepted) {
  const RunResult r = geometry(pump_with_areas(area_rows()));
  EXPECT_EQ(r.exit_code, 0) << describe(r);
}

TEST_F(AreaFile, NegativeAreaNamesTheLine) {
  std::vector<std::string> rows = area_rows();
  rows[13] = "3,180,5.6,-6.0,0";  // line 14: dc 3 at phi 180
  const std::string p = pump_with_areas(rows);
  expect_bad_input(geometry(p), {csv(), "line 14", "negative", "A_HP_mm2"});
  expect_bad_input(simulate(case_for_pump("case.json", p)), {csv(), "line 14", "negative"});
}

TEST_F(AreaFile, NonPeriodicTableNamesTheLine) {
  std::vector<std::string> rows = area_rows();
  rows[25] = "5,360,5.6,0,120";  // line 26: dc 5's 360 row differs from its 0 row (150 mm^2)
  expect_bad_input(geometry(pump_with_areas(rows)), {csv(), "line 26", "not periodic"});
}

TEST_F(AreaFile, NonNumericCellNamesTheLineAndColumn) {
  std::vector<std::string> rows = area_rows();
  rows[7] = "2,90,5.6,0,abc";  // line 8
  expect_bad_input(geometry(pump_with_areas(rows)), {csv(), "line 8", "A_LP_mm2", "abc"});
}

TEST_F(AreaFile, MissingRowAndWrongHeader) {
  std::vector<std::string> rows = area_rows();
  rows.erase(rows.begin() + 12);  // dc 3 at phi 90
  expect_bad_input(geometry(pump_with_areas(rows)), {csv(), "missing row for dc 3"});
  rows = area_rows();
  rows[0] = "dc,phi,beta,hp,lp";
  expect_bad_input(geometry(pump_with_areas(rows)), {csv(), "line 1", "header"});
}

TEST_F(AreaFile, MissingAreaFileAndBothAreaSources) {
  const std::string p = pump_with("pump.json", [](nlohmann::json& j) {
    j.erase("ports");
    j["area_file"] = "nowhere.csv";
  });
  expect_bad_input(geometry(p), {dir_.file("nowhere.csv"), "cannot open area file"});
  const std::string both =
      pump_with("both.json", [](nlohmann::json& j) { j["area_file"] = "areas.csv"; });
  expect_bad_input(geometry(both), {both, "exactly one of 'ports'", "'area_file'"});
}

// --- Inputs the engine does not reject yet (engine bugs; see the notes on each) -----------------

// A vane wider than its chamber leaves a non-positive DC volume: that is a bad geometry (exit 2
// naming vane_width_mm), not a solver failure. Observed: exit 3, "integration failed at t = 0 s
// (... The right-hand side routine failed at the first call.); state: ..." (no shaft angle);
// PumpGeometry::IsValid does not check that the DC volume stays positive.
TEST_F(BadInput, VaneWiderThanItsChamberIsBadGeometry) {
  const std::string p =
      pump_with("pump.json", [](nlohmann::json& j) { j["geometry"]["vane_width_mm"] = 20; });
  expect_bad_input(geometry(p), {p, "vane_width_mm"});
  expect_bad_input(simulate(case_for_pump("case.json", p)), {p, "vane_width_mm"});
}

// V_D = V0 + dV_D/dbeta * beta (6.9) must stay positive over the stroke. Here it is 1 - 100 beta
// cc, negative above 0.57 deg. Observed: accepted. (The shipped reference pump has the same flaw:
// 8 - 100 * 0.0977 = -1.77 cc at beta_max.)
TEST_F(BadInput, ControlChamberVolumeNegativeWithinTheStroke) {
  const std::string p = pump_with(
      "pump.json", [](nlohmann::json& j) { j["adjustment"]["control_chamber"]["V0_cc"] = 1.0; });
  expect_bad_input(geometry(p), {p, "control_chamber"});
}

// A control pressure of 100 kbar is far outside the oil model (0.9-1000 bar) and the p_out_bar
// range (<= 500 bar), yet the p_D_bar table is not range-checked. Observed at 463af3a: exit 0
// after the stator swung to beta = -540 deg through its end stop, with
// "displacement_cc_per_rev": null (NaN); at 2098c86: no answer within 20 s.
TEST_F(BadInput, ControlPressureTableOutsideTheOilRange) {
  const std::string f = case_with("case.json", [](nlohmann::json& c) {
    c["model"] = {{"stator", {{"mode", "free"}, {"p_D_bar", {{0, 1e5}}}}},
                  {"run", {{"duration_s", 0.002}}}};
  });
  const RunResult r = run_vdvp({"simulate", f, "--json"}, 5);
  EXPECT_EQ(r.out.find("null"), std::string::npos) << "NaN in the summary\n" << describe(r);
  expect_bad_input(r, {f, "model.stator.p_D_bar"});
}

// An absurd but well-formed run either fails as a solver failure (exit 3, message naming time,
// shaft angle and state, no NaN) or ends with a physical result: stator within its stops (6.2),
// control pressure between vacuum and the oil model's 1000 bar, every value finite.
void expect_physical_or_solver_failure(const RunResult& r) {
  ASSERT_FALSE(r.timed_out) << describe(r);
  EXPECT_EQ(r.out.find("null"), std::string::npos) << "NaN in the summary\n" << describe(r);
  EXPECT_EQ(r.err.find("nan"), std::string::npos) << describe(r);
  if (r.exit_code != 0) {
    EXPECT_EQ(r.exit_code, 3) << describe(r);
    for (const char* s : {"t = ", "shaft", "state"})
      EXPECT_NE(r.err.find(s), std::string::npos) << s << "\n" << describe(r);
    return;
  }
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const double beta = j["beta_deg"].get<double>(), p_d = j["p_d_mean_bar"].get<double>();
  EXPECT_GE(beta, -0.1) << "far beyond the beta_min = 0 stop";
  EXPECT_LE(beta, 5.6 + 0.1) << "far beyond the beta_max = 5.6 deg stop";
  EXPECT_LE(j["displacement_cc_per_rev"].get<double>(), 25.0 * 1.01);
  EXPECT_GE(p_d, -1.01325) << "control pressure below vacuum";
  EXPECT_LE(p_d, 1000.0) << "control pressure beyond the oil model";
}

// The control chamber volume is made positive over the stroke in both flow tests, so only the
// flow is absurd.
void positive_control_chamber(nlohmann::json& pump) {
  pump["adjustment"]["control_chamber"]["V0_cc"] = 12.0;
}

// Drawing 10^4 L/min out of the closed control chamber. Observed at 463af3a: exit 0 with
// p_d_mean_bar = -22066 (negative absolute pressure), beta = 129 deg and a null displacement; at
// 2098c86: exit 0, p_d_mean_bar = -67138, beta = 376 deg. The control and spring chambers have
// no pressure floor, and the stop stiffness does not keep the stator near its stops.
TEST_F(BadInput, AbsurdControlOutflowStaysPhysicalOrFails) {
  const std::string p = pump_with("pump.json", positive_control_chamber);
  const std::string f = case_with("case.json", [&](nlohmann::json& c) {
    c["pump"] = p;
    c["model"] = {{"stator", {{"mode", "free"}, {"Q_D_lpm", {{0, -1e4}}}}},
                  {"run", {{"duration_s", 0.002}}}};
  });
  expect_physical_or_solver_failure(run_vdvp({"simulate", f, "--json"}, 5));
}

// 100 L/min into the control chamber pushes the stator onto its beta_min stop and the pressure
// up. Observed at 463af3a: no answer within 6 min; at 2098c86: exit 0 in 0.7 s with beta = -18 deg,
// displacement_cc_per_rev = 79.9 and p_d_mean_bar = 3244.
TEST_F(BadInput, ControlChamberFilledAgainstTheStopStaysPhysicalOrFails) {
  const std::string p = pump_with("pump.json", positive_control_chamber);
  const std::string f = case_with("case.json", [&](nlohmann::json& c) {
    c["pump"] = p;
    c["model"] = {{"stator", {{"mode", "free"}, {"Q_D_lpm", {{0, 100}}}}},
                  {"run", {{"duration_s", 0.05}}}};
  });
  expect_physical_or_solver_failure(run_vdvp({"simulate", f, "--json"}, 5));
}

// Stops of 1 N m/rad (the smallest k_stop_Nm_per_rad accepted) against 900 bar of control
// pressure (inside the oil range). Observed at ebaefba: exit 0 in 0.4 s with beta = -84 deg.
TEST_F(BadInput, SoftStopsStayPhysicalOrFail) {
  const std::string p =
      pump_with("pump.json", [](nlohmann::json& j) { j["adjustment"]["k_stop_Nm_per_rad"] = 1.0; });
  const std::string f = case_with("case.json", [&](nlohmann::json& c) {
    c["pump"] = p;
    c["model"] = {{"stator", {{"mode", "free"}, {"p_D_bar", {{0, 900}}}}},
                  {"run", {{"duration_s", 0.02}}}};
  });
  expect_physical_or_solver_failure(run_vdvp({"simulate", f, "--json"}, 5));
}

// --- Runs that must end promptly (exit 3 or a finite result). They used to run for minutes; the
// physical-range check and the step/wall-time budgets now end them.

void expect_prompt_end(const RunResult& r) {
  ASSERT_FALSE(r.timed_out) << "no answer within 10 s (the run has no step or time budget)";
  if (r.exit_code == 0) {
    EXPECT_EQ(r.out.find("null"), std::string::npos) << describe(r);
    return;
  }
  EXPECT_EQ(r.exit_code, 3) << describe(r);
  for (const char* s : {"t = ", "shaft", "state"})
    EXPECT_NE(r.err.find(s), std::string::npos) << s << "\n" << describe(r);
  EXPECT_EQ(r.err.find("nan"), std::string::npos) << describe(r);
}

// A closed outlet valve: the delivery pressure runs away and the run fails with its state.
TEST_F(BadInput, DeadheadedOutletEndsPromptly) {
  const std::string f = case_with("case.json", [](nlohmann::json& c) {
    c["model"] = {{"outlet", {{"type", "load_line"}, {"R_line_bar_per_lpm", 1e6}}},
                  {"run", {{"min_revolutions", 1}, {"max_revolutions", 3}}}};
  });
  expect_prompt_end(run_vdvp({"simulate", f, "--json"}, 10));
}

// Below 100 rpm the model is outside what it was built for (and a run took minutes): refused.
TEST_F(BadInput, VeryLowSpeedIsOutOfRange) {
  const std::string f =
      case_with("case.json", [](nlohmann::json& c) { c["operating_point"]["speed_rpm"] = 30; });
  expect_bad_input(run_vdvp({"simulate", f, "--json"}, 10), {f, "speed_rpm", "100"});
}

// --- Values that could only fail in the solver are refused when the pump is read (issue 11) ---

// tau_rc_m3 = 0 leaves the holding pressure (8.2) undefined: it was exit 3 from the integrator.
TEST_F(BadInput, ZeroControlChamberArmIsRefusedAtLoad) {
  const std::string p =
      pump_with("pump.json", [](nlohmann::json& j) { j["adjustment"]["tau_rc_m3"] = 0; });
  expect_bad_input(simulate(case_for_pump("case.json", p)),
                   {p, "adjustment.tau_rc_m3", "1e-08 <= |value| <= 0.01"});
}

// A 1e300 mm^2 groove never finished; an absurd load orifice is refused the same way.
TEST_F(BadInput, AbsurdAreasAreRefusedAtLoad) {
  const std::string p = pump_with(
      "pump.json", [](nlohmann::json& j) { j["ports"]["relief_grooves"][0]["area_mm2"] = 1e300; });
  expect_bad_input(simulate(case_for_pump("case.json", p)),
                   {p, "ports.relief_grooves[0].area_mm2", "out of range", "1000"});
  expect_bad_input(geometry(p), {p, "relief_grooves[0].area_mm2"});
  const std::string q =
      pump_with("pump2.json", [](nlohmann::json& j) { j["lines"]["A_load_mm2"] = 1e6; });
  expect_bad_input(simulate(case_for_pump("case2.json", q)), {q, "lines.A_load_mm2", "<= 100000"});
}

// 500 bar gauge passed (the oil model goes to 1000 bar); no vane pump is rated that high.
TEST_F(BadInput, OutletPressureAboveAnyVanePumpRating) {
  const std::string f =
      case_with("case.json", [](nlohmann::json& c) { c["operating_point"]["p_out_bar"] = 500; });
  expect_bad_input(simulate(f), {f, "operating_point.p_out_bar", "<= 250"});
}

// Two 180 deg chambers bridge both kidneys at once: it returned Q_A -43.9 L/min with exit 0.
TEST_F(BadInput, ChamberSpanningBothPortsIsRefusedAtLoad) {
  const std::string p = pump_with("pump.json", [](nlohmann::json& j) {
    j["geometry"]["dc_spans_deg"] = {180, 180};
  });
  expect_bad_input(simulate(case_for_pump("case.json", p)),
                   {p, "geometry.dc_spans_deg", "dc_spans_deg[0] = 180", "both at once",
                    "ports.delivery.end_deg"});
  expect_bad_input(geometry(p), {p, "dc_spans_deg", "land"});
  // Lands narrower than a chamber: the suction port opened 10 deg earlier leaves a 40 deg land
  // after delivery, less than the 49.1 deg open arc of a 53.3 deg chamber.
  const std::string q = pump_with("pump2.json", [](nlohmann::json& j) {
    j["ports"]["suction"]["start_deg"] = 285;
    j["ports"]["relief_grooves"][1]["tip_angle_deg"] = 283;
  });
  expect_bad_input(simulate(case_for_pump("case2.json", q)),
                   {q, "dc_spans_deg[0] = 53.3", "40 deg land", "ports.suction.start_deg"});
}

// 1e400 overflows a double: nlohmann's bare "number overflow" (exit 1) now names file and key.
TEST_F(BadInput, NumberOverflowNamesFileKeyAndLine) {
  std::string text = base_case().dump(2);
  const std::string from = "\"p_out_bar\": 5.2";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "\"p_out_bar\": 1e400");
  write_text(dir_.file("case.json"), text);
  expect_bad_input(
      simulate(dir_.file("case.json")),
      {dir_.file("case.json") + ":", "operating_point.p_out_bar", "1e400", "range of a double"});
  const std::string p = pump_with("pump.json", [](nlohmann::json&) {});
  std::string pt = read_text(p);
  const std::string r = "\"R_mm\": 29.0";
  ASSERT_NE(pt.find(r), std::string::npos);
  pt.replace(pt.find(r), r.size(), "\"R_mm\": -1e999");
  write_text(p, pt);
  expect_bad_input(geometry(p), {p, "geometry.R_mm", "-1e999"});
}

}  // namespace
}  // namespace vdvp::cli::testing

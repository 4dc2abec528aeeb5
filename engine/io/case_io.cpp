#include "engine/io/case_io.hpp"

#include <algorithm>
#include <filesystem>
#include <numbers>

#include "common/error.hpp"
#include "common/json.hpp"
#include "common/units.hpp"
#include "engine/io/input_ranges.hpp"
#include "engine/io/parameters_io.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/line_load.hpp"

namespace vdvp::engine {

namespace {

TimeTable parse_table(const nlohmann::json& j, const std::string& where, double scale) {
  if (!j.is_array() || j.size() < 1)
    throw InputError(where, "expected an array of [t_s, value] pairs");
  TimeTable t;
  for (size_t i = 0; i < j.size(); ++i) {
    const auto& row = j[i];
    const std::string w = where + "[" + std::to_string(i) + "]";
    if (!row.is_array() || row.size() != 2 || !row[0].is_number() || !row[1].is_number())
      throw InputError(w, "expected [t_s, value]");
    const double ti = row[0].get<double>();
    if (!t.t.empty() && !(ti > t.t.back())) throw InputError(w, "times must increase strictly");
    t.t.push_back(ti);
    t.v.push_back(row[1].get<double>() * scale);
  }
  return t;
}

// One of today's loads: fixed_pressure (3.24), load_line (3.25), impedance (8.23); with
// allow_line also a line with a relief valve in front of one of them.
void parse_outlet(const JsonReader& o, Case& c, bool allow_line) {
  OutletModel& out = c.outlet;
  const std::string type = o.string("type");
  OutletModel::Kind kind = OutletModel::Kind::kFixedPressure;
  if (type == "fixed_pressure") {
    o.only({"type", "note"});
  } else if (type == "load_line") {
    o.only({"type", "R_line_bar_per_lpm", "note"});
    kind = OutletModel::Kind::kLoadLine;
    out.b = o.number_in("R_line_bar_per_lpm", 1e-9, 1e6) * units::kPaPerBar / units::kM3sPerLpm;
  } else if (type == "impedance") {
    o.only({"type", "a_bar_per_lpm2", "b_bar_per_lpm", "note"});
    kind = OutletModel::Kind::kImpedance;
    out.a = o.number_in("a_bar_per_lpm2", 0, 1e6) * units::kPaPerBar /
            (units::kM3sPerLpm * units::kM3sPerLpm);
    out.b = o.number_in("b_bar_per_lpm", 0, 1e6) * units::kPaPerBar / units::kM3sPerLpm;
    if (out.a <= 0 && out.b <= 0)
      throw InputError(o.where(), "an impedance needs a_bar_per_lpm2 > 0 or b_bar_per_lpm > 0");
  } else if (type == "line" && allow_line) {
    o.only({"type", "volume_cc", "relief", "load", "note"});
    out.line.volume = units::cc_to_m3(o.number_in("volume_cc", 1e-3, 1e6));
    if (o.has("relief")) {
      const JsonReader rv = o.object("relief");
      ReliefValve& v = out.line.relief;
      std::vector<double> p = read_parameters(rv, relief_parameters());
      v.p_crack = units::bar_to_pa(p[0]);
      v.p_full = units::bar_to_pa(p[1]);
      v.q_full = units::lpm_to_m3_per_s(p[2]);
      v.tau = p[3];
      if (!(v.p_full > v.p_crack))
        throw InputError(rv.path("full_flow_bar"),
                         "must exceed crack_bar (" + std::to_string(p[0]) + " bar)");
      c.pump->oil->check_range(v.p_full + kAtmosphere, c.op.temperature_C,
                               rv.path("full_flow_bar"));
      out.line.has_relief = true;
    }
    parse_outlet(o.object("load"), c, false);
    out.load_kind = out.kind;
    out.kind = OutletModel::Kind::kLine;
    return;
  } else {
    throw InputError(o.path("type"), std::string("expected fixed_pressure, load_line, impedance") +
                                         (allow_line ? " or line" : "") + ", got \"" + type + "\"");
  }
  out.kind = kind;
}
}  // namespace

Case parse_case(const nlohmann::json& j, const std::string& where, const std::string& base_dir) {
  JsonReader r(j, where);
  r.only({"pump", "operating_point", "model", "name", "note", "label", "files_sha256"});
  // files_sha256 is written by the study resolver (studies/json_io.hpp) for the case key only.
  if (r.has("files_sha256")) {
    const JsonReader h = r.object("files_sha256");
    for (const auto& [ptr, hex] : h.raw().items())
      if (!hex.is_string() || hex.get<std::string>().size() != 64)
        throw InputError(h.path(ptr.c_str()), "expected a SHA-256 hex digest");
  }
  Case c;
  c.where = where;
  if (!r.has("pump"))
    throw InputError(r.path("pump"), "missing required key (a path or an object)");
  const auto& pj = j.at("pump");
  if (pj.is_string()) {
    std::filesystem::path f = pj.get<std::string>();
    if (f.is_relative()) f = std::filesystem::path(base_dir) / f;
    c.pump = std::make_shared<Pump>(load_pump(f.string()));
  } else {
    c.pump = std::make_shared<Pump>(parse_pump(pj, r.path("pump"), base_dir));
  }
  const PumpGeometry& g = c.pump->geometry;

  const JsonReader op = r.object("operating_point");
  op.only({"speed_rpm", "p_out_bar", "displacement_fraction", "beta_deg", "temperature_C",
           "air_fraction", "note"});
  c.op.speed_rpm = ranged_number(op, "speed_rpm", "operating_point.speed_rpm");
  c.op.omega = c.op.speed_rpm * 2 * std::numbers::pi / 60.0;
  c.op.p_out = ranged_number(op, "p_out_bar", "operating_point.p_out_bar") * units::kPaPerBar;
  if (op.has("displacement_fraction") == op.has("beta_deg"))
    throw InputError(op.where(),
                     "give exactly one of displacement_fraction (0..1 of beta_max) or beta_deg");
  if (op.has("displacement_fraction")) {
    c.op.beta = g.beta_min + ranged_number(op, "displacement_fraction",
                                           "operating_point.displacement_fraction") *
                                 (g.beta_max - g.beta_min);
  } else {
    c.op.beta =
        op.number_in("beta_deg", g.beta_min / units::kRadPerDeg, g.beta_max / units::kRadPerDeg) *
        units::kRadPerDeg;
  }
  c.op.temperature_C = ranged_number(op, "temperature_C", "operating_point.temperature_C");
  const double air = op.number("air_fraction");
  if (!(air >= 0.0 && air < 0.5))
    throw InputError(op.path("air_fraction"),
                     "expected a volume fraction in [0, 0.5), got " + std::to_string(air));
  c.op.air_fraction = air;
  c.pump->oil->check_range(kAtmosphere, c.op.temperature_C, op.path("temperature_C"));
  c.pump->oil->check_range(c.op.p_out + kAtmosphere, c.op.temperature_C, op.path("p_out_bar"));

  if (r.has("model")) {
    const JsonReader m = r.object("model");
    m.only({"outlet", "stator", "solver", "run", "tables", "note"});
    if (m.has("outlet")) parse_outlet(m.object("outlet"), c, true);
    if (m.has("stator")) {
      const JsonReader s = m.object("stator");
      const std::string mode = s.string("mode");
      if (mode == "locked") {
        s.only({"mode", "note"});
      } else if (mode == "free") {
        s.only({"mode", "p_D_bar", "Q_D_lpm", "p_D0_bar", "note"});
        if (s.has("p_D_bar") == s.has("Q_D_lpm"))
          throw InputError(
              s.where(),
              "a free stator needs exactly one drive: p_D_bar or Q_D_lpm ([[t_s, value], ...])");
        if (s.has("p_D_bar")) {
          c.stator.kind = StatorMode::Kind::kFreePressure;
          c.stator.drive = parse_table(j.at("model").at("stator").at("p_D_bar"), s.path("p_D_bar"),
                                       units::kPaPerBar);
          for (double v : c.stator.drive.v)
            c.pump->oil->check_range(v + kAtmosphere, c.op.temperature_C, s.path("p_D_bar"));
        } else {
          c.stator.kind = StatorMode::Kind::kFreeFlow;
          c.stator.drive = parse_table(j.at("model").at("stator").at("Q_D_lpm"), s.path("Q_D_lpm"),
                                       units::kM3sPerLpm);
          c.stator.p_D0 =
              ranged_number(s, "p_D0_bar", "model.stator.p_D0_bar", 0.0) * units::kPaPerBar;
          for (double v : c.stator.drive.v)
            if (std::abs(v) > 1e4 * units::kM3sPerLpm)
              throw InputError(s.path("Q_D_lpm"),
                               "control flow beyond +/-10000 L/min is not physical");
        }
      } else {
        throw InputError(s.path("mode"), "expected locked or free, got \"" + mode + "\"");
      }
    }
    if (m.has("solver")) {
      const JsonReader s = m.object("solver");
      s.only(
          {"rtol", "atol_Pa", "max_step_deg", "max_order", "jacobian", "orifice_density", "note"});
      c.solver.rtol = s.number_in("rtol", 1e-12, 0.1, c.solver.rtol);
      c.solver.atol_pressure = s.number_in("atol_Pa", 1e-9, 1e5, c.solver.atol_pressure);
      c.solver.max_step_deg = s.number_in("max_step_deg", 1e-4, 360, c.solver.max_step_deg);
      c.solver.max_order = s.integer("max_order", 1, 5, c.solver.max_order);
      const std::string jac = s.string("jacobian", "analytic");
      if (jac != "analytic" && jac != "fd")
        throw InputError(s.path("jacobian"), "expected analytic or fd, got \"" + jac + "\"");
      c.solver.analytic_jacobian = jac == "analytic";
      const std::string od = s.string("orifice_density", "upstream");
      if (od != "upstream" && od != "text")
        throw InputError(s.path("orifice_density"),
                         "expected upstream or text, got \"" + od + "\"");
      c.solver.orifice_density =
          od == "upstream" ? OrificeDensity::kUpstream : OrificeDensity::kText;
    }
    if (m.has("run")) {
      const JsonReader s = m.object("run");
      s.only({"min_revolutions", "max_revolutions", "steady_tol", "average_revolutions",
              "duration_s", "output_dphi_deg", "max_steps", "max_wall_s", "note"});
      c.run.max_steps = s.integer("max_steps", 1000, 2000000000, static_cast<int>(c.run.max_steps));
      c.run.max_wall_s = s.number_in("max_wall_s", 0.01, 1e6, c.run.max_wall_s);
      c.run.average_revolutions =
          s.integer("average_revolutions", 1, 1000, c.run.average_revolutions);
      c.run.min_revolutions = s.integer("min_revolutions", 1, 100000, c.run.min_revolutions);
      c.run.max_revolutions = s.integer("max_revolutions", 1, 100000, c.run.max_revolutions);
      if (c.run.max_revolutions < c.run.min_revolutions)
        throw InputError(s.path("max_revolutions"), "must be >= min_revolutions");
      c.run.steady_tol = s.number_in("steady_tol", 1e-12, 1.0, c.run.steady_tol);
      c.run.duration_s = s.number_in("duration_s", 0.0, 1e4, 0.0);
      c.run.output_dphi_deg = s.number_in("output_dphi_deg", 0.01, 10, c.run.output_dphi_deg);
      const double n = 360.0 / c.run.output_dphi_deg;
      if (std::abs(n - std::round(n)) > 1e-9)
        throw InputError(s.path("output_dphi_deg"), "must divide 360");
    }
    if (m.has("tables")) {
      const JsonReader s = m.object("tables");
      s.only({"dphi_deg", "n_beta", "note"});
      c.run.tables.dphi_deg = s.number_in("dphi_deg", 1e-3, 10, c.run.tables.dphi_deg);
      c.run.tables.n_beta = s.integer("n_beta", 2, 100000, c.run.tables.n_beta);
      if (const std::string e = c.run.tables.IsValid(); !e.empty()) throw InputError(s.where(), e);
    }
  }
  return c;
}

Case load_case(const std::string& path) {
  return parse_case(read_json_file(path, "case file"), path,
                    std::filesystem::path(path).parent_path().string());
}

}  // namespace vdvp::engine

#include "control/io/scenario_io.hpp"

#include <cmath>
#include <cstdint>
#include <sstream>

#include "common/error.hpp"
#include "common/json.hpp"

namespace vdvp::control {

namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

// An axis of values, each inside [lo, hi]; at least one value, none repeated.
std::vector<double> axis(const JsonReader& r, const char* key, double lo, double hi,
                         const char* what) {
  if (!r.has(key)) return {};
  const std::vector<double> v = r.numbers(key);
  if (v.empty()) throw InputError(r.path(key), "expected at least one value");
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!(v[i] >= lo && v[i] <= hi))
      throw InputError(
          r.path(key) + "[" + std::to_string(i) + "]",
          std::string(what) + " " + fmt(v[i]) + " is outside " + fmt(lo) + ".." + fmt(hi));
    for (std::size_t k = 0; k < i; ++k)
      if (v[k] == v[i])
        throw InputError(r.path(key) + "[" + std::to_string(i) + "]",
                         "value " + fmt(v[i]) + " given twice");
  }
  return v;
}

// A [lo, hi] pair inside [min, max]; keeps the default when absent.
void range(const JsonReader& r, const char* key, double min, double max, double& lo, double& hi) {
  if (!r.has(key)) return;
  const std::vector<double> v = r.numbers(key);
  if (v.size() != 2)
    throw InputError(r.path(key),
                     "expected [lo, hi], got " + std::to_string(v.size()) + " numbers");
  if (!(v[0] <= v[1]))
    throw InputError(r.path(key), "inverted range " + fmt(v[0]) + ".." + fmt(v[1]));
  if (!(v[0] >= min && v[1] <= max))
    throw InputError(r.path(key), "range " + fmt(v[0]) + ".." + fmt(v[1]) + " is outside " +
                                      fmt(min) + ".." + fmt(max));
  lo = v[0];
  hi = v[1];
}

}  // namespace

ScenarioSet parse_scenarios(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected an object");
  const JsonReader r(j, where);
  r.only({"worst_case_corners", "grid", "list", "monte_carlo", "note"});
  const ScenarioLimits L;
  ScenarioSet set;
  // "grid": "worst_case" is the same as "worst_case_corners": true.
  const bool grid_named = r.has("grid") && j.at("grid").is_string();
  if (grid_named && j.at("grid") != "worst_case")
    throw InputError(r.path("grid"), "expected \"worst_case\" or an object of axes");
  const bool corners = r.boolean("worst_case_corners", false) || grid_named;
  if (corners && r.has("grid") && !grid_named)
    throw InputError(r.path("grid"),
                     "give either \"worst_case_corners\": true or a \"grid\", not both");
  if (corners) set.grid = scenario_grid(worst_case_axes());
  if (r.has("grid") && !grid_named) {
    const JsonReader g = r.object("grid");
    g.only({"temperature_C", "air_fraction", "spring_rate_factor", "tau_rc_factor", "v_d0_factor"});
    ScenarioAxes ax;
    ax.temperature_C = axis(g, "temperature_C", L.t_lo, L.t_hi, "temperature [degC]");
    ax.air_fraction = axis(g, "air_fraction", L.air_lo, L.air_hi, "air fraction");
    ax.spring_rate_factor =
        axis(g, "spring_rate_factor", L.spring_lo, L.spring_hi, "spring-rate factor");
    ax.tau_rc_factor = axis(g, "tau_rc_factor", L.tau_lo, L.tau_hi, "tau_RC factor");
    ax.v_d0_factor = axis(g, "v_d0_factor", L.vd0_lo, L.vd0_hi, "V_D0 factor");
    set.grid = scenario_grid(ax);
  }
  // Named scenarios, one axis or several at their chosen values, after the grid's.
  if (r.has("list"))
    for (const JsonReader& e : r.objects("list")) {
      e.only({"name", "temperature_C", "air_fraction", "spring_rate_factor", "tau_rc_factor",
              "v_d0_factor", "note"});
      Scenario sc;
      sc.name = e.string("name");
      sc.temperature_C = e.number("temperature_C", std::nan(""));
      sc.air_fraction = e.number("air_fraction", std::nan(""));
      sc.spring_rate_factor = e.number("spring_rate_factor", 1.0);
      sc.tau_rc_factor = e.number("tau_rc_factor", 1.0);
      sc.v_d0_factor = e.number("v_d0_factor", 1.0);
      check_scenario(sc, where + ": " + sc.name);
      set.grid.push_back(sc);
    }
  if (r.has("monte_carlo")) {
    const JsonReader m = r.object("monte_carlo");
    m.only({"samples", "seed", "note", "temperature_C", "air_fraction", "spring_rate_spread",
            "tau_rc_factor", "v_d0_factor"});
    if (!m.has("samples")) throw InputError(m.path("samples"), "missing (the number of draws)");
    set.monte_carlo_samples = m.integer("samples", 0, 1000000, 0);
    if (m.has("seed")) {
      const nlohmann::json& v = m.raw().at("seed");
      if (!v.is_number_unsigned())
        throw InputError(m.path("seed"), "expected a whole number >= 0, got " + v.dump());
      set.seed = v.get<std::uint64_t>();
    }
    MonteCarloRanges& mr = set.ranges;
    range(m, "temperature_C", L.t_lo, L.t_hi, mr.t_lo, mr.t_hi);
    range(m, "air_fraction", L.air_lo, L.air_hi, mr.air_lo, mr.air_hi);
    range(m, "tau_rc_factor", L.tau_lo, L.tau_hi, mr.tau_lo, mr.tau_hi);
    range(m, "v_d0_factor", L.vd0_lo, L.vd0_hi, mr.vd0_lo, mr.vd0_hi);
    if (m.has("spring_rate_spread"))
      mr.spring_spread = m.number_in("spring_rate_spread", 0.0, L.spring_hi - 1.0);
  }
  return set;
}

ScenarioSet load_scenarios(const std::string& path) {
  return parse_scenarios(read_json_file(path, "scenario file"), path + ": scenarios");
}

}  // namespace vdvp::control

#include "control/io/duty_cycle_io.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "common/csv.hpp"
#include "common/error.hpp"
#include "common/json.hpp"
#include "common/units.hpp"
#include "engine/surrogate.hpp"

namespace vdvp::control {

namespace {

constexpr double kTimeTol = 1e-9;  // [s] an event "at" a sample time

std::string num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

int idx(Column c) { return static_cast<int>(c); }

// Does some column of `cols` step at t (a hold column's value changes at the sample t)?
bool steps_at(const DutyCycle& d, std::initializer_list<Column> cols, double t) {
  for (Column c : cols)
    for (double s : d.step_times(c))
      if (std::abs(s - t) <= kTimeTol) return true;
  return false;
}

// Value just before and at t of a column.
std::pair<double, double> around(const DutyCycle& d, Column c, double t) {
  return {d.value(c, t - 1e-6), d.value(c, t)};
}

// The load's flow at the reference pressure, to give a flow step its direction.
double demand_at(const DutyCycle& d, double t) {
  if (d.flow_demand()) return d.value(Column::kQDemand, t);
  return load_flow(d.value(Column::kLoadA, t), d.value(Column::kLoadB, t),
                   d.value(Column::kPRef, t));
}

void check_direction(const std::string& where, Direction dir, double before, double after,
                     const char* what) {
  if (dir == Direction::kAny) return;
  const bool up = after > before;
  if (after == before || up != (dir == Direction::kUp))
    throw InputError(where, std::string("direction \"") + direction_name(dir) + "\" but " + what +
                                " goes from " + num(before) + " to " + num(after));
}

void read_header(const JsonReader& r, DutyCycle& d, bool& has_rule) {
  r.only({"name", "description", "provenance", "source", "pump", "temperature_C", "air_fraction",
          "p_tank_bar_abs", "warmup_s", "max_gap_s", "q_demand_rule", "columns", "limits", "events",
          "segments"});
  CycleMeta& m = d.meta;
  m.name = r.string("name");
  m.description = r.string("description", "");
  const std::string prov = r.string("provenance");
  const auto p = provenance_from_name(prov);
  if (!p)
    throw InputError(r.path("provenance"),
                     "\"" + prov + "\" is not one of synthetic, reconstructed, measured");
  m.provenance = *p;
  m.source = r.string("source");
  m.pump_id = r.string("pump");
  m.temperature_C = r.number_in("temperature_C", -40, 200);
  m.air_fraction = r.number_in("air_fraction", 0, 0.5);
  m.p_tank_abs_Pa = units::bar_to_pa(r.number_in("p_tank_bar_abs", 0.1, 50));
  m.warmup_s = r.number_in("warmup_s", 0, 1e6);
  m.max_gap_s = r.number_in("max_gap_s", 1e-6, 1e6);
  has_rule = r.has("q_demand_rule");
  if (has_rule) {
    const std::string rule = r.string("q_demand_rule");
    if (rule != "flow_sink")
      throw InputError(r.path("q_demand_rule"),
                       "\"" + rule +
                           "\" is not a known rule (flow_sink: the load draws q_demand "
                           "whatever the pressure)");
  }
}

// The sidecar's "columns": unit and interpolation of each CSV column.
void read_columns(const JsonReader& r, const CsvTable& csv, DutyCycle& d,
                  std::array<bool, kColumnCount>& declared) {
  const JsonReader cols = r.object("columns");
  declared.fill(false);
  bool has_t = false;
  for (const auto& [key, val] : cols.raw().items()) {
    const JsonReader c(val, cols.path(key.c_str()));
    if (key == "t_s") {
      c.only({"unit"});
      const std::string u = c.string("unit");
      if (u != "s") throw InputError(c.path("unit"), "\"" + u + "\" is not the unit of t_s (s)");
      has_t = true;
      continue;
    }
    const auto col = column_from_key(key);
    if (!col)
      throw InputError(c.where(),
                       "unknown column (known: t_s, speed_rpm, p_ref_bar, "
                       "load_a_bar_per_lpm2, load_b_bar_per_lpm, q_demand_lpm, cmd_V, "
                       "p_a_measured_bar, beta_measured_deg)");
    c.only({"unit", "interpolation"});
    const std::string u = c.string("unit");
    if (u != column_unit(*col))
      throw InputError(c.path("unit"),
                       "\"" + u + "\" is not the unit of " + key + " (" + column_unit(*col) + ")");
    const std::string in = c.string("interpolation");
    const auto i = interpolation_from_name(in);
    if (!i) throw InputError(c.path("interpolation"), "\"" + in + "\" is not hold or linear");
    d.interpolation[idx(*col)] = *i;
    declared[idx(*col)] = true;
    if (csv.find(key) < 0)
      throw InputError(c.where(), "declared, but " + csv.path + " has no such column");
  }
  if (!has_t) throw InputError(cols.path("t_s"), "missing required key");
  const std::string hdr = csv.path + ":" + std::to_string(csv.header_line);
  for (size_t k = 0; k < csv.header.size(); ++k) {
    const std::string& h = csv.header[k];
    if (h == "t_s") continue;
    if (!column_from_key(h)) throw InputError(hdr, csv.column_label(k) + " is not a known column");
    if (!declared[idx(*column_from_key(h))])
      throw InputError(cols.path(h.c_str()), "column of " + csv.path + " not declared");
  }
  if (csv.find("t_s") < 0) throw InputError(hdr, "missing column \"t_s\"");
  for (Column c : {Column::kSpeed, Column::kPRef})
    if (csv.find(column_key(c)) < 0)
      throw InputError(hdr, std::string("missing column \"") + column_key(c) + "\"");
  const bool a = csv.find("load_a_bar_per_lpm2") >= 0, b = csv.find("load_b_bar_per_lpm") >= 0,
             q = csv.find("q_demand_lpm") >= 0;
  if (a != b)
    throw InputError(hdr, std::string("missing column \"") +
                              (a ? "load_b_bar_per_lpm" : "load_a_bar_per_lpm2") +
                              "\" (the load is p = a Q^2 + b Q: give both)");
  if (!a && !q)
    throw InputError(hdr,
                     "missing load columns: give load_a_bar_per_lpm2 and load_b_bar_per_lpm, or "
                     "q_demand_lpm");
  if (a && q)
    throw InputError(hdr, "both a load (load_a, load_b) and q_demand_lpm: give one of them");
}

void read_samples(const CsvTable& csv, const CycleReadOptions& o, DutyCycle& d) {
  if (csv.rows.size() < 2)
    throw InputError(csv.path, "a duty cycle needs at least two samples, got " +
                                   std::to_string(csv.rows.size()));
  const int it = csv.find("t_s");
  std::array<int, kColumnCount> col{};
  for (int c = 0; c < kColumnCount; ++c) col[c] = csv.find(column_key(static_cast<Column>(c)));
  const CycleRange& rg = o.range;
  for (const CsvRow& row : csv.rows) {
    const std::string at = csv.where(row);
    const double t = csv_number(csv, row, it);
    if (!d.t.empty()) {
      const double prev = d.t.back();
      if (t == prev) throw InputError(at, "time " + num(t) + " s repeats the previous sample's");
      if (t < prev)
        throw InputError(at, "time " + num(t) + " s is before the previous sample's " + num(prev) +
                                 " s (time must increase)");
      if (t - prev > d.meta.max_gap_s * (1 + 1e-9))
        throw InputError(at, "gap of " + num(t - prev) + " s after " + num(prev) +
                                 " s exceeds max_gap_s = " + num(d.meta.max_gap_s) + " s");
    }
    d.t.push_back(t);
    for (int c = 0; c < kColumnCount; ++c) {
      if (col[c] < 0) continue;
      const Column cc = static_cast<Column>(c);
      const double v = csv_number(csv, row, col[c]);
      const std::string lbl = csv.column_label(col[c]);
      if (cc == Column::kSpeed && (v < rg.speed_min_rpm || v > rg.speed_max_rpm))
        throw InputError(at, lbl + ": " + num(v) + " rpm at t = " + num(t) + " s is outside " +
                                 num(rg.speed_min_rpm) + "-" + num(rg.speed_max_rpm) + " rpm, " +
                                 rg.source);
      if (cc == Column::kPRef && (v < rg.p_min_bar || v > rg.p_max_bar))
        throw InputError(at, lbl + ": " + num(v) + " bar at t = " + num(t) + " s is outside " +
                                 num(rg.p_min_bar) + "-" + num(rg.p_max_bar) + " bar, " +
                                 rg.source);
      if ((cc == Column::kLoadA || cc == Column::kLoadB || cc == Column::kQDemand) && v < 0)
        throw InputError(at, lbl + ": " + num(v) + " is negative");
      d.values[c].push_back(v * column_si_per_unit(cc));
    }
    if (col[idx(Column::kLoadA)] >= 0 && d.values[idx(Column::kLoadA)].back() == 0 &&
        d.values[idx(Column::kLoadB)].back() == 0)
      throw InputError(at, "load_a and load_b are both zero (no load)");
  }
}

void read_limits(const JsonReader& r, DutyCycle& d) {
  if (!r.has("limits")) return;
  const JsonReader l = r.object("limits");
  l.only({"p_floor_bar", "below_ref_margin_bar", "tracking_bands"});
  d.limits.p_floor_Pa = units::bar_to_pa(l.number_in("p_floor_bar", -1, 1000, 0));
  d.limits.below_ref_margin_Pa =
      units::bar_to_pa(l.number_in("below_ref_margin_bar", 0, 1000, 0.5));
  if (!l.has("tracking_bands")) return;
  double last = -1;
  for (const JsonReader& b : l.objects("tracking_bands")) {
    b.only({"speed_max_rpm", "band_bar"});
    const double n = b.number_in("speed_max_rpm", 0, 1e5);
    if (n <= last) throw InputError(b.path("speed_max_rpm"), "bands must have increasing speeds");
    last = n;
    d.limits.tracking_bands.push_back(
        {units::rpm_to_rad_per_s(n), units::bar_to_pa(b.number_in("band_bar", 0, 1000))});
  }
}

void read_events(const JsonReader& r, DutyCycle& d) {
  if (!r.has("events")) return;
  for (const JsonReader& e : r.objects("events")) {
    e.only({"t_start_s", "t_end_s", "kind", "direction", "label", "targets"});
    CycleEvent ev;
    ev.t_start_s = e.number("t_start_s");
    ev.t_end_s = e.number("t_end_s");
    ev.label = e.string("label", "");
    if (ev.t_start_s < d.t_begin() - kTimeTol || ev.t_start_s > d.t_end() + kTimeTol)
      throw InputError(e.path("t_start_s"), num(ev.t_start_s) + " s is outside the cycle (" +
                                                num(d.t_begin()) + "-" + num(d.t_end()) + " s)");
    if (ev.t_end_s < d.t_begin() - kTimeTol || ev.t_end_s > d.t_end() + kTimeTol)
      throw InputError(e.path("t_end_s"), num(ev.t_end_s) + " s is outside the cycle (" +
                                              num(d.t_begin()) + "-" + num(d.t_end()) + " s)");
    if (ev.t_end_s <= ev.t_start_s)
      throw InputError(e.path("t_end_s"),
                       num(ev.t_end_s) + " s is not after t_start_s = " + num(ev.t_start_s) + " s");
    const std::string kind = e.string("kind");
    const auto k = event_kind_from_name(kind);
    if (!k)
      throw InputError(e.path("kind"),
                       "\"" + kind + "\" is not one of p_ref_step, flow_step, speed_transient");
    ev.kind = *k;
    const std::string dir = e.string("direction", "any");
    const auto dn = direction_from_name(dir);
    if (!dn) throw InputError(e.path("direction"), "\"" + dir + "\" is not up, down or any");
    ev.direction = *dn;
    const double t0 = ev.t_start_s;
    if (ev.kind == EventKind::kPRefStep) {
      if (!steps_at(d, {Column::kPRef}, t0))
        throw InputError(e.path("t_start_s"),
                         num(t0) + " s is not a step of the hold column p_ref_bar");
      const auto [b, a] = around(d, Column::kPRef, t0);
      check_direction(e.path("direction"), ev.direction, units::pa_to_bar(b), units::pa_to_bar(a),
                      "p_ref_bar");
    } else if (ev.kind == EventKind::kFlowStep) {
      if (!steps_at(d, {Column::kLoadA, Column::kLoadB, Column::kQDemand}, t0))
        throw InputError(e.path("t_start_s"),
                         num(t0) +
                             " s is not a step of a hold load column (load_a, load_b or "
                             "q_demand)");
      check_direction(e.path("direction"), ev.direction,
                      units::m3_per_s_to_lpm(demand_at(d, t0 - 1e-6)),
                      units::m3_per_s_to_lpm(demand_at(d, t0)), "the load's flow [L/min]");
    } else {
      const double n0 = units::rad_per_s_to_rpm(d.value(Column::kSpeed, t0));
      const double n1 = units::rad_per_s_to_rpm(d.value(Column::kSpeed, ev.t_end_s));
      if (n0 == n1)
        throw InputError(e.where(),
                         "speed_transient but the speed is " + num(n0) + " rpm at both ends");
      check_direction(e.path("direction"), ev.direction, n0, n1, "speed_rpm");
    }
    if (e.has("targets")) {
      const JsonReader t = e.object("targets");
      t.only({"rise_time_s", "delay_s", "overshoot_bar", "error_band_bar"});
      if (t.has("rise_time_s")) ev.targets.rise_time_s = t.number_in("rise_time_s", 0, 1e3);
      if (t.has("delay_s")) ev.targets.delay_s = t.number_in("delay_s", 0, 1e3);
      if (t.has("overshoot_bar"))
        ev.targets.overshoot_Pa = units::bar_to_pa(t.number_in("overshoot_bar", 0, 1e3));
      if (t.has("error_band_bar"))
        ev.targets.error_band_Pa = units::bar_to_pa(t.number_in("error_band_bar", 0, 1e3));
    }
    d.events.push_back(std::move(ev));
  }
}

void read_segments(const JsonReader& r, DutyCycle& d) {
  if (!r.has("segments")) return;
  for (const JsonReader& s : r.objects("segments")) {
    s.only({"name", "t_start_s", "t_end_s", "what"});
    CycleSegment g;
    g.name = s.string("name");
    g.what = s.string("what", "");
    g.t_start_s = s.number_in("t_start_s", d.t_begin(), d.t_end());
    g.t_end_s = s.number_in("t_end_s", d.t_begin(), d.t_end());
    if (g.t_end_s <= g.t_start_s) throw InputError(s.path("t_end_s"), "not after t_start_s");
    d.segments.push_back(std::move(g));
  }
}

}  // namespace

CycleRange range_from_surrogates(const engine::PlantSurrogates& s, const std::string& source,
                                 const CycleRange& fallback) {
  CycleRange r = fallback;
  const double* lo = s.box_min_si();
  const double* hi = s.box_max_si();
  if (std::isfinite(lo[0])) r.speed_min_rpm = units::rad_per_s_to_rpm(lo[0]);
  if (std::isfinite(hi[0])) r.speed_max_rpm = units::rad_per_s_to_rpm(hi[0]);
  if (std::isfinite(lo[1])) r.p_min_bar = units::pa_to_bar(lo[1]);
  if (std::isfinite(hi[1])) r.p_max_bar = units::pa_to_bar(hi[1]);
  r.source = "the training box of " + source;
  return r;
}

std::string sidecar_path(const std::string& csv_path) {
  const std::string ext = ".csv";
  if (csv_path.size() > ext.size() &&
      csv_path.compare(csv_path.size() - ext.size(), ext.size(), ext) == 0)
    return csv_path.substr(0, csv_path.size() - ext.size()) + ".json";
  return csv_path + ".json";
}

DutyCycle parse_duty_cycle(const std::string& csv_text, const std::string& csv_where,
                           const std::string& json_text, const std::string& json_where,
                           const CycleReadOptions& options) {
  const CsvTable csv = parse_csv_text(csv_text, csv_where);
  const nlohmann::json j = parse_json_text(json_text, json_where);
  const JsonReader r(j, json_where);
  DutyCycle d;
  bool has_rule = false;
  read_header(r, d, has_rule);
  if (!options.expected_pump.empty() && d.meta.pump_id != options.expected_pump)
    throw InputError(r.path("pump"), "cycle for pump \"" + d.meta.pump_id + "\", expected \"" +
                                         options.expected_pump + "\"");
  std::array<bool, kColumnCount> declared{};
  read_columns(r, csv, d, declared);
  if (declared[idx(Column::kQDemand)] && !has_rule)
    throw InputError(r.path("q_demand_rule"), "missing required key (q_demand_lpm is given)");
  read_samples(csv, options, d);
  if (d.meta.warmup_s >= d.t_end() - d.t_begin())
    throw InputError(r.path("warmup_s"), num(d.meta.warmup_s) + " s covers the whole cycle (" +
                                             num(d.t_end() - d.t_begin()) + " s)");
  read_limits(r, d);
  read_events(r, d);
  read_segments(r, d);
  return d;
}

DutyCycle read_duty_cycle(const std::string& csv_path, const CycleReadOptions& options) {
  auto slurp = [](const std::string& p, const char* what) {
    std::ifstream in(p, std::ios::binary);
    if (!in) throw InputError(p, std::string("cannot open ") + what);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  };
  const std::string side = sidecar_path(csv_path);
  return parse_duty_cycle(slurp(csv_path, "the duty-cycle CSV"), csv_path,
                          slurp(side, "the duty-cycle sidecar (header, limits, events)"), side,
                          options);
}

}  // namespace vdvp::control

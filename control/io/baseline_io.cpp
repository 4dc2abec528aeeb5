#include "control/io/baseline_io.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "common/error.hpp"

namespace vdvp::control {

namespace {

std::string resolve(const std::string& base_dir, const std::string& p) {
  std::filesystem::path f(p);
  if (f.is_relative() && !base_dir.empty()) f = std::filesystem::path(base_dir) / f;
  return f.lexically_normal().string();
}

// One of the allowed strings; InputError naming the key otherwise.
std::string choice(const JsonReader& r, const char* key, const std::string& fallback,
                   std::initializer_list<const char*> allowed) {
  const std::string v = r.string(key, fallback);
  std::string list;
  for (const char* a : allowed) {
    if (v == a) return v;
    list += std::string(list.empty() ? "" : ", ") + "\"" + a + "\"";
  }
  throw InputError(r.path(key), "\"" + v + "\" is not one of " + list);
}

}  // namespace

BaselineParams parse_baseline_params(const JsonReader& r, const std::string& base_dir) {
  r.only({"type",           "note",           "k_a",
          "k1_lpm_per_bar", "p_tank_abs_bar", "switch_gain_per_bar",
          "delay_s",        "g2_hz",          "g2_zeta",
          "g3a_hz",         "g3a_zeta",       "g3b_hz",
          "g3b_zeta",       "g3f_hz",         "gf_hz",
          "g1_hz",          "g1_zeta",        "g1_pole_hz",
          "cmd_source",     "schedules",      "schedule_set"});
  const std::string type = r.string("type");
  if (type != "baseline") throw InputError(r.path("type"), "\"" + type + "\" is not \"baseline\"");
  BaselineParams p;
  p.k_a = r.number_in("k_a", 1e-6, 1e3, p.k_a);
  p.k1_lpm_per_bar = r.number_in("k1_lpm_per_bar", 1e-9, 1e3, p.k1_lpm_per_bar);
  p.p_tank_bar = r.number_in("p_tank_abs_bar", 0.0, 10.0, p.p_tank_bar);
  p.switch_gain_per_bar = r.number_in("switch_gain_per_bar", 1e-3, 1e6, p.switch_gain_per_bar);
  p.delay_s = r.number_in("delay_s", 0.0, 10.0, p.delay_s);
  p.g2_hz = r.number_in("g2_hz", 1e-3, 1e5, p.g2_hz);
  p.g2_zeta = r.number_in("g2_zeta", 1e-4, 100.0, p.g2_zeta);
  p.g3a_hz = r.number_in("g3a_hz", 1e-3, 1e5, p.g3a_hz);
  p.g3a_zeta = r.number_in("g3a_zeta", 1e-4, 100.0, p.g3a_zeta);
  p.g3b_hz = r.number_in("g3b_hz", 1e-3, 1e5, p.g3b_hz);
  p.g3b_zeta = r.number_in("g3b_zeta", 1e-4, 100.0, p.g3b_zeta);
  p.g3f_hz = r.number_in("g3f_hz", 1e-3, 1e5, p.g3f_hz);
  p.gf_hz = r.number_in("gf_hz", 1e-3, 1e5, p.gf_hz);
  p.g1_hz = r.number_in("g1_hz", 1e-3, 1e5, p.g1_hz);
  p.g1_zeta = r.number_in("g1_zeta", 1e-4, 100.0, p.g1_zeta);
  p.g1_pole_hz = r.number_in("g1_pole_hz", 1e-3, 1e5, p.g1_pole_hz);
  const std::string src = choice(r, "cmd_source", "p_ref", {"p_ref", "cycle_cmd"});
  p.cmd_source = src == "p_ref" ? CmdSource::kPRef : CmdSource::kCycleCmd;
  p.schedules_path = resolve(base_dir, r.string("schedules", "baseline-schedules.csv"));
  p.pump_off = choice(r, "schedule_set", "pump_on", {"pump_on", "pump_off"}) == "pump_off";
  if (const std::string bad = p.IsValid(); !bad.empty()) throw InputError(r.where(), bad);
  return p;
}

BaselineSchedules baseline_schedules_from_csv(const CsvTable& t) {
  static const char* const kRequired[] = {"p_abs_bar",
                                          "k2",
                                          "k3a",
                                          "k3b_bar_per_v",
                                          "k_o_bar",
                                          "k3a_pump_off",
                                          "k3b_pump_off_bar_per_v"};
  static const char* const kOptional[] = {"p_d_hold_abs_bar", "q_se_d_lpm"};
  for (size_t c = 0; c < t.header.size(); ++c) {
    bool known = false;
    for (const char* k : kRequired) known = known || t.header[c] == k;
    for (const char* k : kOptional) known = known || t.header[c] == k;
    if (!known)
      throw InputError(t.path + ":" + std::to_string(t.header_line),
                       t.column_label(c) + " is not a baseline schedule column");
  }
  std::vector<int> col;
  for (const char* k : kRequired) {
    const int i = t.find(k);
    if (i < 0)
      throw InputError(t.path + ":" + std::to_string(t.header_line),
                       std::string("missing column \"") + k + "\"");
    col.push_back(i);
  }
  if (t.rows.size() < 2) throw InputError(t.path, "a schedule needs at least 2 rows");
  std::vector<std::vector<double>> v(col.size());
  for (const auto& row : t.rows) {
    for (size_t k = 0; k < col.size(); ++k) v[k].push_back(csv_number(t, row, col[k]));
    const size_t n = v[0].size();
    if (n > 1 && !(v[0][n - 1] > v[0][n - 2]))
      throw InputError(t.where(row), "p_abs_bar must increase strictly (" +
                                         std::to_string(v[0][n - 1]) + " after " +
                                         std::to_string(v[0][n - 2]) + ")");
    for (size_t k : {1, 2, 5})
      if (!(v[k].back() > 0))
        throw InputError(t.where(row), t.column_label(col[k]) + " must be > 0");
    for (size_t k : {3, 6})
      if (!(v[k].back() >= 0))
        throw InputError(t.where(row), t.column_label(col[k]) + " must be >= 0");
  }
  if (v[0].front() > kOperatingPMinBar || v[0].back() < kOperatingPMaxBar)
    throw InputError(t.path, "p_abs_bar spans " + std::to_string(v[0].front()) + ".." +
                                 std::to_string(v[0].back()) +
                                 " bar; the schedules must cover the operating range 5..18 bar");
  BaselineSchedules s;
  s.source = t.path;
  s.k2 = ScheduleTable(v[0], v[1], t.path + ": k2");
  s.k3a = ScheduleTable(v[0], v[2], t.path + ": k3a");
  s.k3b = ScheduleTable(v[0], v[3], t.path + ": k3b_bar_per_v");
  s.k_o = ScheduleTable(v[0], v[4], t.path + ": k_o_bar");
  s.k3a_pump_off = ScheduleTable(v[0], v[5], t.path + ": k3a_pump_off");
  s.k3b_pump_off = ScheduleTable(v[0], v[6], t.path + ": k3b_pump_off_bar_per_v");
  return s;
}

BaselineSchedules read_baseline_schedules(const std::string& path) {
  return baseline_schedules_from_csv(read_csv_file(path, "baseline schedules"));
}

std::string baseline_schedules_csv(const BaselineSchedules& s, const std::string& comment,
                                   const ReconstructionInputs* inputs) {
  std::ostringstream o;
  std::istringstream c(comment);
  for (std::string line; std::getline(c, line);) o << "# " << line << "\n";
  o << "p_abs_bar,k2,k3a,k3b_bar_per_v,k_o_bar,k3a_pump_off,k3b_pump_off_bar_per_v";
  if (inputs) o << ",p_d_hold_abs_bar,q_se_d_lpm";
  o << "\n";
  char buf[64];
  auto num = [&](double x) {
    std::snprintf(buf, sizeof buf, "%.10g", x);
    return std::string(buf);
  };
  const auto& x = s.k2.x();
  for (size_t i = 0; i < x.size(); ++i) {
    o << num(x[i]) << "," << num(s.k2.y()[i]) << "," << num(s.k3a.y()[i]) << ","
      << num(s.k3b.y()[i]) << "," << num(s.k_o.y()[i]) << "," << num(s.k3a_pump_off.y()[i]) << ","
      << num(s.k3b_pump_off.y()[i]);
    if (inputs)
      o << "," << num(reconstructed_p_d_hold_bar(*inputs, x[i])) << ","
        << num(reconstructed_q_se_lpm(*inputs, x[i]));
    o << "\n";
  }
  return o.str();
}

}  // namespace vdvp::control

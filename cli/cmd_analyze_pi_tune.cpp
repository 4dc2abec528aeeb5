// vdvp analyze pi-tune: the text's PI tuning procedure (Sec. 8.2.3, L1779-1785) for any PI
// system over a duty cycle's operating points (control/pi_tuning.hpp): the gains of least
// predicted response time with gain margin >= 6 dB and phase margin >= 45 deg at every point,
// the margins per point, and the system's own gains assessed beside them. --write puts the gains
// into a copy of the system file with the command that produced them, so shipped systems are
// re-derived by one command. Registered as a subcommand of `vdvp analyze` (cli/cmd_analyze.cpp).
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/duty_inputs.hpp"
#include "common/error.hpp"
#include "control/pi_tuning.hpp"

namespace vdvp::cli {

namespace {

using nlohmann::json;

struct PiTuneArgs {
  DutyInputPaths in;
  std::string model = "linearised", write;
  double target_ms = 20, gm_db = 6, pm_deg = 45;
  std::vector<double> at_times;  // the cycle's state at these times instead of its events
  bool json = false;
};

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json loop_json(const control::LoopAssessment& a) {
  return {{"label", a.label},
          {"speed_rpm", a.speed_rpm},
          {"p_ref_bar", a.p_ref_bar},
          {"edge", a.edge},
          {"gain_margin_db", num(a.gain_margin_db)},
          {"phase_margin_deg", num(a.phase_margin_deg)},
          {"crossover_hz", num(a.crossover_hz)},
          {"phase_crossover_hz", num(a.phase_crossover_hz)},
          {"bandwidth_hz", num(a.bandwidth_hz)},
          {"rise_time_ms", num(1e3 * a.rise_time_s)},
          {"step_rise_ms", num(1e3 * a.step_rise_s)},
          {"closed_loop_stable", a.closed_loop_stable},
          {"meets", a.meets}};
}

struct Worst {
  double gm = INFINITY, pm = INFINITY, rise = 0;
  bool meets = true;
};
Worst worst_of(const std::vector<control::LoopAssessment>& v) {
  Worst w;
  for (const auto& a : v) {
    w.gm = std::min(w.gm, a.gain_margin_db);
    w.pm = std::min(w.pm, a.phase_margin_deg);
    w.rise = std::max(w.rise, a.rise_time_s);
    w.meets = w.meets && a.meets;
  }
  return w;
}

// The system file with the tuned gains and how they were made.
void write_system(const PiTuneArgs& a, const control::PiTuning& t, const std::string& command) {
  std::ifstream in(a.in.system);
  if (!in) throw InputError(a.in.system, "cannot read the system file");
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(in);  // the file's key order kept
  nlohmann::ordered_json& c = j["controller"];
  c["kp"] = t.kp;
  c["ki_per_s"] = t.ki;
  c.erase("source");
  const Worst w = worst_of(t.loops);
  c["tuning"] = {
      {"command", command},
      {"procedure",
       "Sec. 8.2.3 (L1779-1785): least predicted response time on the linearised loop "
       "(control/pi_tuning.hpp), gain margin >= " +
           std::to_string(static_cast<int>(a.gm_db)) +
           " dB and phase margin >= " + std::to_string(static_cast<int>(a.pm_deg)) +
           " deg at every operating point of the cycle's events"},
      {"model", control::tuning_model_name(t.model)},
      {"target_ms", a.target_ms},
      {"rise_time_ms", 1e3 * t.rise_time_s},
      {"worst_gain_margin_db", w.gm},
      {"worst_phase_margin_deg", w.pm},
      {"loops", t.loops.size()},
      {"text_gains",
       "the text's Eq. 8.20 gains (kp 5, ki_per_s 10) are kept in the system of the same name "
       "ending -text (studies/control/*-text.json)"}};
  std::ofstream out(a.write);
  if (!out) throw InputError(a.write, "cannot write the tuned system file");
  out << j.dump(2) << "\n";
  if (!out) throw InputError(a.write, "writing the tuned system file failed");
}

int run_pi_tune(const PiTuneArgs& a, const std::string& command) {
  if (!(a.target_ms >= 0 && std::isfinite(a.target_ms)))
    throw InputError("--target-ms", "expected a finite time >= 0");
  const auto pi_only = [&](const control::DutySystem& sys) {
    if (sys.controller != control::ControllerKind::kPi)
      throw InputError(a.in.system, std::string("\"controller\": pi-tune tunes a PI system, not ") +
                                        control::controller_name(sys.controller));
  };
  const DutyInputs in =
      load_duty_inputs(a.in, pi_only, "so there are no operating points to tune at");
  const control::DutySystem& sys = in.system;
  const control::DutyCycle& cycle = in.cycle;
  control::PiTuningOptions o;
  o.target_rise_s = 1e-3 * a.target_ms;
  o.gain_margin_db_min = a.gm_db;
  o.phase_margin_deg_min = a.pm_deg;
  const control::TuningModel model =
      a.model == "text" ? control::TuningModel::kText : control::TuningModel::kLinearised;
  std::vector<control::TuningPoint> points = control::cycle_tuning_points(cycle);
  if (!a.at_times.empty()) {
    points.clear();
    for (double t : a.at_times) {
      if (!(t >= cycle.t_begin() && t <= cycle.t_end()))
        throw InputError("--at-time", "t = " + std::to_string(t) + " s is outside the cycle");
      points.push_back(control::cycle_tuning_point(cycle, t));
    }
  }
  const control::PiTuning t = control::tune_system_pi(sys, points, model, o);
  // The system's own gains on the same loops.
  std::vector<control::SkippedPoint> sk;
  const std::vector<control::TuningLoop> loops = control::pi_tuning_loops(sys, points, model, &sk);
  std::vector<control::LoopAssessment> own;
  for (const auto& l : loops) own.push_back(control::assess_pi(l, sys.pi.kp, sys.pi.ki, o));
  const Worst wo = worst_of(own), wt = worst_of(t.loops);
  if (!a.write.empty()) write_system(a, t, command);

  if (a.json) {
    json j;
    j["system"] = sys.name;
    j["cycle"] = cycle.meta.name;
    j["model"] = control::tuning_model_name(t.model);
    j["feasible"] = t.feasible;
    j["kp"] = t.kp;
    j["ki_per_s"] = t.ki;
    j["target_ms"] = a.target_ms;
    j["target_met"] = t.target_met;
    j["rise_time_ms"] = 1e3 * t.rise_time_s;
    j["gain_margin_db_min"] = a.gm_db;
    j["phase_margin_deg_min"] = a.pm_deg;
    j["worst_gain_margin_db"] = num(wt.gm);
    j["worst_phase_margin_deg"] = num(wt.pm);
    j["binding"] = t.binding;
    j["evaluations"] = t.evaluations;
    json pts = json::array();
    for (const auto& l : t.loops) pts.push_back(loop_json(l));
    j["points"] = pts;
    json skipped = json::array();
    for (const auto& s : t.skipped)
      skipped.push_back({{"t_s", s.t_s},
                         {"speed_rpm", s.speed_rpm},
                         {"p_ref_bar", s.p_ref_bar},
                         {"reason", s.reason}});
    j["skipped"] = skipped;
    json cur = json::array();
    for (const auto& l : own) cur.push_back(loop_json(l));
    j["system_gains"] = {{"kp", sys.pi.kp},
                         {"ki_per_s", sys.pi.ki},
                         {"meets", wo.meets},
                         {"worst_gain_margin_db", num(wo.gm)},
                         {"worst_phase_margin_deg", num(wo.pm)},
                         {"rise_time_ms", num(1e3 * wo.rise)},
                         {"points", cur}};
    if (!a.write.empty()) j["wrote"] = a.write;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::ostringstream o2;
  o2 << std::fixed << std::setprecision(3);
  o2 << "PI tuning of " << sys.name << " over " << cycle.meta.name << " (" << t.loops.size()
     << " loops at " << points.size() - t.skipped.size() << " points, model "
     << control::tuning_model_name(t.model) << ")\n";
  o2 << "  kp " << t.kp << " /bar, ki_per_s " << t.ki << " /(bar s)"
     << (t.feasible ? "" : "   NOT FEASIBLE: no gains in the box meet the margins everywhere")
     << "\n";
  o2 << std::setprecision(1);
  o2 << "  predicted rise (7.13-7.14, worst) " << 1e3 * t.rise_time_s << " ms, target "
     << a.target_ms << " ms " << (t.target_met ? "met" : "not met") << "; worst GM " << wt.gm
     << " dB, worst PM " << wt.pm << " deg (binding: " << t.binding << ")\n";
  o2 << "  the system's own gains (kp " << std::defaultfloat << std::setprecision(4) << sys.pi.kp
     << ", ki " << sys.pi.ki << std::fixed << std::setprecision(1) << "): worst GM " << wo.gm
     << " dB, PM " << wo.pm << " deg, " << (wo.meets ? "meet" : "do not meet") << " the margins\n";
  o2 << "  point                                    edge     GM dB  PM deg  f_c Hz  f_BW Hz  "
        "t_r ms  step ms\n";
  for (const auto& l : t.loops) {
    o2 << "  " << std::left << std::setw(40) << l.label << " " << std::setw(6) << l.edge
       << std::right << std::setw(8) << l.gain_margin_db << std::setw(8) << l.phase_margin_deg
       << std::setw(8) << l.crossover_hz << std::setw(9) << l.bandwidth_hz << std::setw(8)
       << 1e3 * l.rise_time_s << std::setw(9) << 1e3 * l.step_rise_s << (l.meets ? "" : "  MISSES")
       << "\n";
  }
  for (const auto& s : t.skipped)
    o2 << "  skipped t " << s.t_s << " s (" << s.speed_rpm << " rpm, " << s.p_ref_bar
       << " bar): " << s.reason << "\n";
  if (!a.write.empty()) o2 << "wrote " << a.write << "\n";
  std::cout << o2.str();
  return 0;
}

}  // namespace

// Adds `pi-tune` under `vdvp analyze`; the returned function runs it.
std::function<int()> add_analyze_pi_tune(CLI::App& analyze) {
  auto a = std::make_shared<PiTuneArgs>();
  CLI::App* s = analyze.add_subcommand(
      "pi-tune",
      "PI gains by the text's procedure (Sec. 8.2.3): least response time with gain margin "
      ">= 6 dB and phase margin >= 45 deg at every operating point of a cycle");
  add_duty_input_options(*s, a->in, "PI control system JSON (studies/control/*.json)",
                         "duty cycle CSV with its JSON sidecar (its events give the "
                         "operating points)");
  s->add_option("--target-ms", a->target_ms,
                "target response time [ms] (default 20, the text's; 0: as fast as the margins "
                "allow)");
  s->add_option("--model", a->model,
                "linear model: linearised (control/pi_loop, default) or text (8.21 + 8.22 + 8.7)")
      ->check(CLI::IsMember({"linearised", "text"}));
  s->add_option("--at-time", a->at_times,
                "tune at the cycle's state at these times [s] (repeatable) instead of at its "
                "events' points");
  s->add_option("--gain-margin-db", a->gm_db, "least gain margin [dB] (default 6)");
  s->add_option("--phase-margin-deg", a->pm_deg, "least phase margin [deg] (default 45)");
  s->add_option("--write", a->write,
                "write SYSTEM with the tuned gains (and the command) to this file; may be SYSTEM");
  s->add_flag("--json", a->json,
              "print {kp, ki_per_s, feasible, target_ms, target_met, rise_time_ms, "
              "worst_gain_margin_db, worst_phase_margin_deg, points: [...], skipped: [...], "
              "system_gains: {...}}");
  return [a, s]() {
    std::string cmd = "vdvp analyze pi-tune " + a->in.system + " --cycle " + a->in.cycle;
    if (s->count("--target-ms")) {
      std::ostringstream t;
      t << a->target_ms;
      cmd += " --target-ms " + t.str();
    }
    if (a->model != "linearised") cmd += " --model " + a->model;
    for (double t : a->at_times) {
      std::ostringstream x;
      x << t;
      cmd += " --at-time " + x.str();
    }
    if (!a->write.empty()) cmd += " --write " + a->write;
    return run_pi_tune(*a, cmd);
  };
}

}  // namespace vdvp::cli

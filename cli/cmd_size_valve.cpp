// vdvp size-valve STUDY.json --db FILE: the control valve a pump needs for a duty cycle (issue 10):
// the least flow gain and bandwidth meeting every event's targets on the simplified plant, robust
// over the study's scenarios, verified on the full model; every run stored in the database.
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "common/error.hpp"
#include "studies/sizing.hpp"
#include "studies/sizing_study.hpp"

namespace vdvp::cli {
namespace {

struct Args {
  std::string study;
  studies::SizingRunOptions opt;
  bool json = false;
};

std::string num(const nlohmann::json& v, int precision = 3) {
  if (!v.is_number()) return "-";
  std::ostringstream s;
  s.precision(precision);
  s << v.get<double>();
  return s.str();
}

std::string binding_text(const nlohmann::json& b) {
  std::string s = b["name"].get<std::string>();
  if (!b["event_label"].is_null())
    s += " at event " + std::to_string(b["event"].get<int>()) + " (" +
         b["event_label"].get<std::string>() + ")";
  s += ", scenario " + b["scenario"].get<std::string>() + ": " + num(b["value"]) + " " +
       b["unit"].get<std::string>() + " against " + num(b["limit"]);
  if (!b["met"].get<bool>()) s += ", missed by " + num(b["missed_by"]);
  return s;
}

void print_answer(const char* what, const nlohmann::json& a) {
  std::cout << what << ": ";
  if (!a["feasible"].get<bool>()) std::cout << "INFEASIBLE, closest ";
  std::cout << num(a["flow_gain_lpm_per_bar"]) << " (L/min)/bar ("
            << num(a["rated_flow_lpm_at_5bar"]) << " L/min at 5 bar per edge), "
            << num(a["bandwidth_hz_100"]) << " Hz at +-100 %, " << num(a["bandwidth_hz_50"])
            << " Hz at +-50 % (small-signal " << num(a["small_signal_bandwidth_hz"]) << " Hz, slew "
            << num(a["slew_limit_strokes_per_s"])
            << " strokes/s)\n  binding: " << binding_text(a["binding_constraint"]) << "\n";
  // What sets the size (fails one tolerance below) against the answer's own largest constraint
  // (with per-valve PI tuning: the phase margin the gains sit on).
  if (a.contains("active_constraint") && a["active_constraint"] != a["binding_constraint"])
    std::cout << "  active at the answer: " << binding_text(a["active_constraint"]) << "\n";
}

void print_text(const nlohmann::json& j) {
  print_answer("nominal", j);
  print_answer("robust ", j["robust"]);
  if (j["robust"].contains("monte_carlo"))
    std::cout << "  Monte Carlo: the robust valve meets every constraint in "
              << j["robust"]["monte_carlo"]["robust"]["meets_all"] << " of "
              << j["robust"]["monte_carlo"]["robust"]["samples"]
              << " samples (the nominal valve in "
              << j["robust"]["monte_carlo"]["nominal"]["meets_all"] << ")\n";
  const auto& d = j["dissertation"];
  std::cout << "dissertation (Sec. 8.1): " << num(d["flow_gain_lpm_per_bar"]) << " (L/min)/bar ("
            << num(d["rated_flow_lpm_at_5bar"]) << " L/min at 5 bar), "
            << num(d["bandwidth_hz_100"]) << " Hz at +-100 %, " << num(d["bandwidth_hz_50"])
            << " Hz at +-50 %\n";
  if (j["requirement"].contains("rated_flow_lpm_at_5bar"))
    std::cout << "8.1-8.4 requirement: " << num(j["requirement"]["flow_gain_lpm_per_bar"])
              << " (L/min)/bar, " << num(j["requirement"]["rated_flow_lpm_at_5bar"])
              << " L/min at 5 bar (event " << j["requirement"]["governing_label"].get<std::string>()
              << ")\n";
  if (j["nlp_bound"].contains("rated_flow_lpm_at_5bar"))
    std::cout << "NLP bound (Ipopt): " << num(j["nlp_bound"]["rated_flow_lpm_at_5bar"])
              << " L/min at 5 bar\n";
  if (j["baseline"].contains("evaluation"))
    std::cout << "baseline system " << j["baseline"]["system"].get<std::string>() << ": "
              << (j["baseline"]["evaluation"]["feasible"].get<bool>() ? "meets" : "misses")
              << " the constraints; binding "
              << binding_text(j["baseline"]["evaluation"]["binding_constraint"]) << "\n";
  std::cout << "full-model verification over the whole cycle: "
            << (j["verified_full_model"].get<bool>() ? "meets every constraint" : "FAILS");
  if (j["full_model"].contains("binding_constraint"))
    std::cout << " (binding " << binding_text(j["full_model"]["binding_constraint"]) << ")";
  std::cout << "\n"
            << j["evaluations"] << " duty cases (" << j["simulations_this_run"]
            << " simulated now, the rest from the database) in " << num(j["wall_s"]) << " s\n";
  for (const char* k : {"least_bandwidth_vs_flow_gain", "response_time_vs_bandwidth"})
    if (!j["curves"][k].is_null())
      std::cout << "curve " << k << ": " << j["curves"][k].get<std::string>() << "\n";
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<Args>();
  sub.add_option("STUDY", a->study, "sizing study JSON (studies/sizing/README.md)")->required();
  sub.add_option("--db", a->opt.db_path, "results database (SQLite; created if absent)")
      ->required();
  sub.add_option("--threads", a->opt.threads, "worker threads, 0 = all cores")
      ->check(CLI::Range(0, 4096));
  sub.add_option(
      "--curves-dir", a->opt.curves_dir,
      "where the trade-off curve CSVs go (default: the database's directory); with it, the "
      "--json result is also written there as sizing.json");
  sub.add_flag("--json", a->json,
               "print the result as one JSON object: feasible, flow_gain_lpm_per_bar, "
               "rated_flow_lpm_at_5bar, bandwidth_hz_100, bandwidth_hz_50, binding_constraint, "
               "robust, evaluations, verified_full_model, ...");
  return [a]() {
    const studies::SizingStudy st = studies::load_sizing_study(a->study);
    a->opt.quiet = verbosity().quiet;
    const studies::SizingResult r = studies::run_sizing(st, a->opt);
    const nlohmann::json j = studies::sizing_result_json(r);
    // The result beside its curves, so `vdvp report --sizing DIR` can mark the answers on them.
    if (!a->opt.curves_dir.empty()) {
      const std::string path = a->opt.curves_dir + "/sizing.json";
      std::ofstream out(path);
      if (!out || !(out << j.dump(2) << "\n"))
        throw InputError(path, "cannot write the sizing result next to the curves");
    }
    if (a->json)
      std::cout << j.dump(2) << "\n";
    else
      print_text(j);
    if (r.interrupted) {
      std::cerr << "vdvp size-valve: interrupted; run the same command again to continue from "
                << a->opt.db_path << "\n";
      return 130;
    }
    return 0;  // an infeasible requirement is a result (feasible: false), not a failure
  };
}

const Registrar reg{{"size-valve", setup,
                     "size the control valve for a duty cycle: least flow gain and bandwidth "
                     "meeting every event's targets, nominal and robust, stored in the database"}};

}  // namespace
}  // namespace vdvp::cli

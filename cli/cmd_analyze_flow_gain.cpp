// vdvp analyze flow-gain: the Sec. 8.1 valve-size requirement of a control system over a duty
// cycle (8.1-8.4 per event, control/flow_gain.hpp) with the Ipopt lower bound of each event beside
// it (control/nlp_bound.hpp), as text, JSON, and a CSV of K_v(t) and beta(t) for the
// Fig. 75-76 plots. Registered as a subcommand of `vdvp analyze` (cli/cmd_analyze.cpp).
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
#include "common/units.hpp"
#include "control/flow_gain.hpp"
#include "control/nlp_bound.hpp"

namespace vdvp::cli {

namespace {

using nlohmann::json;

// Sec. 8.1 (L1700): 5 (L/min)/bar, "about 25 L/min at 5 bar per metering edge".
constexpr double kTextFlowGain = 5.0, kTextRatedFlow = 25.0;

struct FlowGainArgs {
  DutyInputPaths in;
  std::string desired = "steady", csv;
  double margin = 1.0;
  int nlp_nodes = 40;
  bool json = false;
};

double lpm(double q) { return units::m3_per_s_to_lpm(q); }
double bar(double p) { return units::pa_to_bar(p); }
double deg(double b) { return units::rad_to_deg(b); }

json bound_json(const control::NlpBound& b) {
  return {{"feasible", b.feasible},
          {"message", b.message},
          {"rated_flow_lpm_at_5bar", b.rated_flow_lpm_at_5bar},
          {"flow_gain_lpm_per_bar", b.flow_gain_lpm_per_bar},
          {"nodes", b.nodes},
          {"iterations", b.iterations},
          {"rise_time_s", b.rise_time_s}};
}

void write_trace_csv(const std::string& path, const control::FlowGainReport& r) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot write the --csv file");
  out << "event,t_s,beta_deg,beta_dot_deg_per_s,p_a_bar,p_d_bar,dp_bar,q_lpm,direction,"
         "k_v_lpm_per_bar,rated_flow_lpm_at_5bar\n";
  out << std::setprecision(8);
  auto v = [&](double x) -> std::ostream& {
    if (std::isfinite(x))
      out << x;
    else
      out << "nan";
    return out;
  };
  for (const control::EventFlowGain& e : r.events) {
    const control::FlowGainTrace& t = e.trace;
    for (std::size_t i = 0; i < t.t_s.size(); ++i) {
      out << e.event << "," << t.t_s[i] << "," << deg(t.beta_rad[i]) << ","
          << deg(t.beta_dot_rad_s[i]) << "," << bar(t.p_a_Pa[i]) << "," << bar(t.p_d_Pa[i]) << ",";
      v(bar(t.dp_Pa[i])) << ",";
      out << lpm(t.q_m3_s[i]) << "," << t.direction[i] << ",";
      v(lpm(t.k_v_m3_per_s_Pa[i]) * units::kPaPerBar) << ",";
      v(lpm(t.rated_flow_m3_s[i])) << "\n";
    }
  }
  if (!out) throw InputError(path, "writing the --csv file failed");
}

const char* direction_word(int d) { return d > 0 ? "fill" : d < 0 ? "drain" : "-"; }

int run_flow_gain(const FlowGainArgs& a) {
  if (!(a.margin >= 1.0 && std::isfinite(a.margin)))
    throw InputError("--margin", "expected a finite factor >= 1, got " + std::to_string(a.margin));
  if (a.nlp_nodes != 0 && a.nlp_nodes < 2)
    throw InputError("--nlp-nodes", "expected 0 (no bound) or at least 2 nodes");
  const DutyInputs in = load_duty_inputs(a.in, {},
                                         "so there is nothing to size the valve against (expected "
                                         "an events table, control-notes Sec. 4)");
  const control::DutySystem& sys = in.system;
  const control::DutyCycle& cycle = in.cycle;
  control::FlowGainOptions o;
  o.desired =
      a.desired == "model" ? control::DesiredBeta::kModel : control::DesiredBeta::kSteadyInverse;
  o.margin = a.margin;
  const control::FlowGainReport r = control::flow_gain_requirement(sys, cycle, o);

  std::vector<control::NlpBound> bounds;
  control::NlpBound refined;
  control::NlpBoundOptions bo;
  bo.nodes = a.nlp_nodes;
  if (a.nlp_nodes > 0) {
    for (std::size_t k = 0; k < cycle.events.size(); ++k)
      bounds.push_back(control::nlp_bound(sys, cycle, k, bo));
    control::NlpBoundOptions b2 = bo;
    b2.nodes = 2 * bo.nodes;
    refined = control::nlp_bound(sys, cycle, r.governing, b2);
  }
  // The bound's governing event: the largest feasible bound.
  std::size_t bound_gov = 0;
  bool bounds_feasible = !bounds.empty();
  for (std::size_t k = 0; k < bounds.size(); ++k) {
    if (!bounds[k].feasible) bounds_feasible = false;
    if (bounds[k].rated_flow_lpm_at_5bar > bounds[bound_gov].rated_flow_lpm_at_5bar) bound_gov = k;
  }
  if (!a.csv.empty()) write_trace_csv(a.csv, r);

  if (a.json) {
    json j;
    j["system"] = sys.name;
    j["cycle"] = cycle.meta.name;
    j["desired"] = control::desired_beta_name(r.desired);
    j["margin"] = r.margin;
    j["rated_dp_bar"] = bar(r.rated_dp_Pa);
    j["density_kg_per_m3"] = r.rho;
    j["rate_feasible"] = r.rate_feasible;
    j["governing_event"] = r.governing;
    j["governing_linear_event"] = r.governing_linear;
    j["first_infeasible_event"] = r.rate_feasible ? json(nullptr) : json(r.first_infeasible);
    j["flow_gain_lpm_per_bar"] = r.flow_gain_lpm_per_bar;
    j["rated_flow_lpm_at_5bar"] = r.rated_flow_lpm_at_5bar;
    // The text's conversion (L1700) of the linear gain: K_v x 5 bar.
    j["linear_rated_flow_lpm_at_5bar"] = r.flow_gain_lpm_per_bar * 5.0;
    j["dissertation"] = {{"flow_gain_lpm_per_bar", kTextFlowGain},
                         {"rated_flow_lpm_at_5bar", kTextRatedFlow}};
    json ev = json::array();
    for (const control::EventFlowGain& e : r.events) {
      json x = {{"event", e.event},
                {"t_s", e.t_s},
                {"kind", e.kind},
                {"label", e.label},
                {"rate_feasible", e.rate_feasible},
                {"flow_gain_lpm_per_bar", e.flow_gain_lpm_per_bar},
                {"rated_flow_lpm_at_5bar", e.rated_flow_lpm_at_5bar},
                {"t_at_max_s", e.t_at_max_s},
                {"direction", e.direction},
                {"t_at_max_rated_s", e.t_at_max_rated_s},
                {"direction_rated", e.direction_rated},
                {"q_at_max_lpm", lpm(e.q_at_max_m3_s)},
                {"dp_at_max_bar", bar(e.dp_at_max_Pa)},
                {"rise_time_s", e.rise_time_s},
                {"beta0_deg", deg(e.beta0_rad)},
                {"beta1_deg", deg(e.beta1_rad)}};
      x["infeasible_at_s"] = e.rate_feasible ? json(nullptr) : json(e.infeasible_at_s);
      if (!bounds.empty()) x["nlp_bound"] = bound_json(bounds[e.event]);
      ev.push_back(x);
    }
    j["events"] = ev;
    if (!bounds.empty()) {
      json nb = bound_json(bounds[bound_gov]);
      nb["event"] = bound_gov;
      nb["feasible"] = bounds_feasible;
      j["nlp_bound"] = nb;
      json rf = bound_json(refined);
      rf["event"] = r.governing;
      j["nlp_bound_refined"] = rf;
    }
    j["notes"] = json::array(
        {"flow_gain_lpm_per_bar: the largest 8.4 linear gain |Q|/dp over the rate-feasible "
         "events x margin; rated_flow_lpm_at_5bar: the largest orifice-law rated flow per edge "
         "(|Q| sqrt(5 bar / dp)) x margin; direction +1 fills D from A, -1 drains D to tank",
         "nlp_bound: the smallest rated flow any trajectory needs (Ipopt, trapezoidal "
         "collocation), no margin; nlp_bound_refined: the governing event at twice the nodes"});
    std::cout << j.dump(2) << "\n";
    return 0;
  }

  std::ostringstream o2;
  o2 << std::fixed;
  o2 << "Flow-gain requirement (Sec. 8.1, 8.1-8.4) of " << sys.name << " over " << cycle.meta.name
     << ", desired beta: "
     << (r.desired == control::DesiredBeta::kModel ? "model-predicted" : "steady inverse")
     << ", density " << std::setprecision(1) << r.rho << " kg/m^3\n";
  o2 << "  ev      t_s  kind             dir  K_v (L/min)/bar  Q_N L/min@5bar   at t_s  "
        "dp bar  bound L/min@5bar\n";
  for (const control::EventFlowGain& e : r.events) {
    o2 << std::setw(4) << e.event << std::setw(9) << std::setprecision(2) << e.t_s << "  "
       << std::left << std::setw(16) << e.kind << std::right << std::setw(6)
       << direction_word(e.direction);
    if (e.rate_feasible)
      o2 << std::setw(17) << std::setprecision(3) << e.flow_gain_lpm_per_bar << std::setw(16)
         << e.rated_flow_lpm_at_5bar << std::setw(9) << e.t_at_max_s << std::setw(8)
         << bar(e.dp_at_max_Pa);
    else
      o2 << "  rate-infeasible: dp (8.1) vanishes at " << std::setprecision(3) << e.infeasible_at_s
         << " s";
    if (!bounds.empty()) {
      const control::NlpBound& b = bounds[e.event];
      if (b.feasible)
        o2 << std::setw(18) << std::setprecision(3) << b.rated_flow_lpm_at_5bar;
      else
        o2 << "  bound infeasible";
    }
    o2 << "   " << e.label << "\n";
  }
  const control::EventFlowGain& g = r.events[r.governing];
  o2 << std::setprecision(3);
  o2 << "governing event " << r.governing << " (" << g.label << "), margin " << r.margin << ":\n";
  o2 << "  linear gain (8.4) " << r.flow_gain_lpm_per_bar << " (L/min)/bar (event "
     << r.governing_linear << "; x 5 bar = " << 5.0 * r.flow_gain_lpm_per_bar << " L/min)\n";
  o2 << "  orifice law " << r.rated_flow_lpm_at_5bar << " L/min at 5 bar per edge\n";
  if (!r.rate_feasible)
    o2 << "  some event is rate-infeasible (above); figures are over the rest\n";
  if (!bounds.empty())
    o2 << "  NLP bound (no margin) " << bounds[bound_gov].rated_flow_lpm_at_5bar
       << " L/min at 5 bar (event " << bound_gov << "); governing event at " << refined.nodes
       << " nodes: " << refined.rated_flow_lpm_at_5bar << "\n";
  o2 << "  dissertation (L1700): " << kTextFlowGain << " (L/min)/bar, " << kTextRatedFlow
     << " L/min at 5 bar\n";
  if (!a.csv.empty()) o2 << "wrote " << a.csv << "\n";
  std::cout << o2.str();
  return 0;
}

}  // namespace

// Adds `flow-gain` under `vdvp analyze`; the returned function runs it.
std::function<int()> add_analyze_flow_gain(CLI::App& analyze) {
  auto a = std::make_shared<FlowGainArgs>();
  CLI::App* s = analyze.add_subcommand(
      "flow-gain",
      "valve flow-gain requirement over a duty cycle (Sec. 8.1, Eq. 8.1-8.4) and "
      "the NLP lower bound per event");
  add_duty_input_options(*s, a->in, "control system JSON (studies/control/*.json)",
                         "duty cycle CSV with its JSON sidecar (events required)");
  s->add_option("--desired", a->desired,
                "desired beta(t): steady (the steady inverse rate-limited by each event's rise "
                "time, default) or model (beta of the system simulated over the cycle)")
      ->check(CLI::IsMember({"steady", "model"}));
  s->add_option("--margin", a->margin, "factor >= 1 applied to the requirement (default 1)");
  s->add_option("--nlp-nodes", a->nlp_nodes,
                "collocation nodes of the NLP bound per event (default 40; 0: no bound)");
  s->add_flag("--json", a->json,
              "print {flow_gain_lpm_per_bar, rated_flow_lpm_at_5bar, margin, governing_event, "
              "rate_feasible, events: [...], nlp_bound: {...}, dissertation: {...}}");
  s->add_option("--csv", a->csv,
                "write K_v(t) and beta(t) per event: event, t_s, beta_deg, ..., k_v_lpm_per_bar, "
                "rated_flow_lpm_at_5bar");
  return [a]() { return run_flow_gain(*a); };
}

}  // namespace vdvp::cli

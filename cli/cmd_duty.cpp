// vdvp duty SYSTEM.json --cycle FILE.csv: a control system (baseline block, PI or FBLZ) over a
// duty cycle on the simplified or the full plant, with the per-event and per-cycle metrics.
#include <iostream>
#include <limits>
#include <memory>

#include "cli/commands.hpp"
#include "cli/duty_inputs.hpp"
#include "common/units.hpp"
#include "control/duty_run.hpp"
#include "studies/sim_output.hpp"

namespace vdvp::cli {
namespace {

struct DutyArgs {
  DutyInputPaths in;
  std::string plant = "simplified", timeseries;
  bool json = false, allow_oscillation = false;
  double from = std::numeric_limits<double>::quiet_NaN();
  double to = std::numeric_limits<double>::quiet_NaN();
};

std::string fmt(const std::optional<double>& v, double scale, const char* unit) {
  if (!v) return "-";
  std::ostringstream s;
  s.precision(4);
  s << *v * scale << " " << unit;
  return s.str();
}

void print_text(const control::DutySystem& sys, const control::DutyRunOptions& o,
                const control::DutyRunResult& r) {
  const control::CycleMetrics& m = r.metrics;
  std::cout << sys.name << " (" << control::controller_name(sys.controller) << ") on the "
            << control::plant_name(o.plant) << " plant: " << r.simulated_s << " s simulated in "
            << r.wall_time_s << " s (" << r.real_time_factor << "x real time)\n";
  for (const control::EventMetrics& e : m.events)
    std::cout << "  t = " << e.t_s << " s " << control::event_kind_name(e.kind) << " " << e.label
              << ": delay " << fmt(e.delay_s, 1e3, "ms") << ", rise "
              << fmt(e.rise_time_s, 1e3, "ms") << ", overshoot "
              << fmt(e.overshoot_Pa, 1.0 / units::kPaPerBar, "bar") << ", settling "
              << fmt(e.settling_s, 1e3, "ms") << "\n";
  std::cout << "  median response time " << fmt(m.response_time_median_s, 1e3, "ms")
            << ", RMS error " << m.rms_error_Pa / units::kPaPerBar << " bar, max error "
            << m.max_error_Pa / units::kPaPerBar << " bar\n";
  std::cout << "  sustained oscillation (p_A 10-100 Hz): RMS "
            << m.oscillation_rms_Pa / units::kPaPerBar << " bar, largest over 0.5 s "
            << m.oscillation_peak_rms_Pa / units::kPaPerBar << " bar at "
            << m.oscillation_peak_from_s << "-" << m.oscillation_peak_to_s << " s (limit "
            << sys.oscillation_limit_Pa / units::kPaPerBar << " bar)\n";
  if (!m.spool_within.empty())
    std::cout << "  spool within +-20 %: " << 100 * m.spool_within[0]
              << " % of the time, +-50 %: " << 100 * m.spool_within[1] << " %\n";
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<DutyArgs>();
  add_duty_input_options(sub, a->in,
                         "control system JSON (studies/control/*.json): pump, surrogates, plant, "
                         "valve, controller {type: baseline | pi | fblz}",
                         "duty cycle CSV with its JSON sidecar (studies/cycles/)");
  sub.add_option("--plant", a->plant, "plant: simplified (8.13-8.16, default) or full (Ch. 3, 6)")
      ->check(CLI::IsMember({"simplified", "full"}));
  sub.add_flag("--json", a->json,
               "print the metrics as one JSON object: events, response_time_median_s, "
               "rms_error_bar, max_error_bar, spool_within_20, spool_within_50, real_time_factor, "
               "oscillation_rms_bar, oscillation_peak_rms_bar");
  sub.add_option("--timeseries", a->timeseries,
                 "write the run as CSV: t_s, speed_rpm, p_ref_bar, p_a_bar (gauge), beta_deg, "
                 "p_d_bar, q_d_lpm, q_a_lpm, x_v");
  sub.add_flag("--allow-oscillation", a->allow_oscillation,
               "report a sustained oscillation above the system's limit (oscillation_rms_bar) "
               "instead of failing with exit 3");
  sub.add_option("--from", a->from, "start the run at this cycle time [s] (default: its start)");
  sub.add_option("--to", a->to, "end the run at this cycle time [s] (default: its end)");
  return [a]() {
    const DutyInputs in = load_duty_inputs(a->in, {});
    const control::DutySystem& sys = in.system;
    const control::DutyCycle& cycle = in.cycle;
    control::DutyRunOptions o;
    o.plant = a->plant == "full" ? control::PlantKind::kFull : control::PlantKind::kSimplified;
    o.t_from = a->from;
    o.t_to = a->to;
    o.fail_on_oscillation = !a->allow_oscillation;
    const control::DutyRunResult r = control::run_duty(sys, cycle, o);
    if (!a->timeseries.empty()) {
      const auto& cols = r.trace.columns;
      std::vector<std::vector<double>> rows(cols.front().size(), std::vector<double>(cols.size()));
      for (std::size_t i = 0; i < rows.size(); ++i)
        for (std::size_t k = 0; k < cols.size(); ++k) rows[i][k] = cols[k][i];
      studies::write_csv(a->timeseries, r.trace.names, rows);
    }
    if (a->json)
      std::cout << control::duty_result_json(sys, o, r).dump(2) << "\n";
    else
      print_text(sys, o, r);
    return 0;
  };
}

const Registrar reg{{"duty", setup,
                     "run a control system (baseline, PI, FBLZ) over a duty cycle and report "
                     "response times, tracking errors and spool use"}};

}  // namespace
}  // namespace vdvp::cli

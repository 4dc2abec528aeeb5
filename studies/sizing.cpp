#include "studies/sizing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "common/error.hpp"
#include "common/json.hpp"
#include "common/units.hpp"
#include "control/eh_valve.hpp"
#include "control/flow_gain.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/io/scenario_io.hpp"
#include "control/metrics.hpp"
#include "control/nlp_bound.hpp"
#include "control/pi_loop.hpp"
#include "control/pi_tuning.hpp"
#include "control/scenario.hpp"
#include "results/store.hpp"
#include "solvers/nlopt_min.hpp"
#include "studies/batch.hpp"
#include "studies/canonical.hpp"
#include "studies/design.hpp"
#include "studies/duty_evaluator.hpp"
#include "studies/json_io.hpp"
#include "studies/sim_output.hpp"
#include "studies/sizing_search.hpp"

namespace vdvp::studies {
namespace {

using nlohmann::json;
constexpr double kRatedDpBar = 5.0;  // the rating of every candidate: per edge at 5 bar

// --- the duty case of a candidate ------------------------------------------------------

void set_path(json& j, const std::string& dotted, const json& v) {
  json* at = &j;
  std::size_t from = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', from);
    const std::string part =
        dotted.substr(from, dot == std::string::npos ? dotted.npos : dot - from);
    if (dot == std::string::npos) {
      (*at)[part] = v;
      return;
    }
    at = &(*at)[part];
    from = dot + 1;
  }
}

// Band error of each event of the run after its target time (the check of the cycle's
// error_band target as control/metrics applies it: the zero-phase-filtered p_A against p_ref).
void add_band_errors(const control::DutyCycle& full, const control::DutyRunOptions& o,
                     const control::DutyRunResult& r, CaseOutcome& out) {
  const auto& names = r.trace.names;
  const auto col = [&](const char* n) -> const std::vector<double>& {
    const auto it = std::find(names.begin(), names.end(), n);
    return r.trace.columns[static_cast<std::size_t>(it - names.begin())];
  };
  const std::vector<double>& t = col("t_s");
  const std::vector<double>& pa = col("p_a_bar");
  const double dt = o.metrics.dt_s;
  const std::size_t n =
      static_cast<std::size_t>(std::floor((t.back() - t.front()) / dt + 1e-9)) + 1;
  std::vector<double> g(n), p(n);
  std::size_t j = 0;
  for (std::size_t k = 0; k < n; ++k) {
    g[k] = t.front() + static_cast<double>(k) * dt;
    while (j + 2 < t.size() && t[j + 1] < g[k]) ++j;
    const double w = std::clamp((g[k] - t[j]) / (t[j + 1] - t[j]), 0.0, 1.0);
    p[k] = pa[j] + w * (pa[j + 1] - pa[j]);
  }
  const std::vector<double> pf = control::zero_phase_lowpass(p, dt, o.metrics.filter_hz);
  int i = 0;
  for (const control::CycleEvent& e : full.events) {
    if (!(e.t_start_s >= t.front() - 1e-9 && e.t_end_s <= t.back() + 1e-9)) continue;
    double from = e.t_start_s;
    if (e.kind == control::EventKind::kPRefStep)
      from += e.targets.rise_time_s.value_or(0) + e.targets.delay_s.value_or(0);
    double worst = 0;
    for (std::size_t k = 0; k < n; ++k)
      // [from, t_end): at t_end the next step's reference already holds (a hold column takes
      // its new value at the step time), which is no tracking error of this event.
      if (g[k] >= from - 1e-12 && g[k] < e.t_end_s - 1e-9)
        worst = std::max(
            worst, std::abs(full.value(control::Column::kPRef, g[k]) / units::kPaPerBar - pf[k]));
    out.scalars.emplace_back(kDutyEventPrefix + std::to_string(i) + "_band_error_bar", worst);
    ++i;
  }
}

// A scenario as it goes into a case's key (the contract's fields; NaN: the cycle's).
json scenario_json(const control::Scenario& sc) {
  auto n = [](double v) { return std::isnan(v) ? json(nullptr) : json(v); };
  return {{"name", sc.name},
          {"temperature_C", n(sc.temperature_C)},
          {"air_fraction", n(sc.air_fraction)},
          {"spring_rate_factor", sc.spring_rate_factor},
          {"tau_rc_factor", sc.tau_rc_factor},
          {"v_d0_factor", sc.v_d0_factor}};
}
control::Scenario scenario_from_json(const json& j) {
  auto n = [&](const char* k, double d) {
    return j.contains(k) && j[k].is_number() ? j[k].get<double>() : d;
  };
  control::Scenario sc;
  sc.name = j.value("name", "scenario");
  sc.temperature_C = n("temperature_C", kSizingNaN);
  sc.air_fraction = n("air_fraction", kSizingNaN);
  sc.spring_rate_factor = n("spring_rate_factor", 1.0);
  sc.tau_rc_factor = n("tau_rc_factor", 1.0);
  sc.v_d0_factor = n("v_d0_factor", 1.0);
  return sc;
}

void apply_scenario_json(control::DutySystem& sys, control::DutyCycle& cycle, const json& j) {
  sys = control::apply_scenario(sys, scenario_from_json(j), &cycle);
}

// A sizing case: a resolved duty case, optionally with "scenario" (applied to the system and the
// cycle before the run). The duty scalars plus event<i>_band_error_bar.
Evaluator sizing_case_evaluator() {
  return [](const DesignPoint& point) {
    json c = point.resolved_case;
    json scenario = c.contains("scenario") ? c["scenario"] : json();
    c.erase("scenario");
    PreparedDuty p = prepare_duty_case(c, "case " + std::to_string(point.index));
    if (!scenario.is_null()) apply_scenario_json(p.system, p.cycle, scenario);
    const control::DutyRunResult r = control::run_duty(p.system, p.cycle, p.options);
    CaseOutcome out = duty_outcome(r);
    add_band_errors(p.cycle, p.options, r, out);
    return out;
  };
}

double scalar(const std::vector<std::pair<std::string, double>>& s, const std::string& k) {
  for (const auto& [n, v] : s)
    if (n == k) return v;
  return kSizingNaN;
}
bool has_scalar(const std::vector<std::pair<std::string, double>>& s, const std::string& k) {
  for (const auto& kv : s)
    if (kv.first == k) return true;
  return false;
}

ConstraintValue make(const std::string& name, double value, double limit, double scale,
                     const std::string& unit, const std::string& scenario, int event = -1,
                     const std::string& label = "") {
  ConstraintValue c;
  c.name = name;
  c.value = value;
  c.limit = limit;
  c.unit = unit;
  c.scenario = scenario;
  c.event = event;
  c.event_label = label;
  // Undefined (the response never reached the level): missed by the whole limit.
  c.normalised = std::isnan(value) ? 1.0 : (value - limit) / scale;
  return c;
}

}  // namespace

std::string sizing_model_version() { return duty_model_version() + "+sizing-2"; }

std::vector<ConstraintValue> duty_constraints(const SizingConstraints& k,
                                              const control::DutyCycle& cycle, double from_s,
                                              double to_s,
                                              const std::vector<std::pair<std::string, double>>& s,
                                              const std::string& scenario) {
  std::vector<ConstraintValue> out;
  int i = 0;
  for (std::size_t e = 0; e < cycle.events.size(); ++e) {
    const control::CycleEvent& ev = cycle.events[e];
    if (!(ev.t_start_s >= from_s && ev.t_end_s <= to_s)) continue;
    const std::string p = kDutyEventPrefix + std::to_string(i++) + "_";
    const int idx = static_cast<int>(e);
    if (!k.event_targets) continue;
    if (!k.events.empty() && std::find(k.events.begin(), k.events.end(), idx) == k.events.end())
      continue;
    const control::EventTargets& T = ev.targets;
    if (ev.kind == control::EventKind::kPRefStep) {
      if (T.rise_time_s)
        out.push_back(make("rise_time", scalar(s, p + "rise_time_s"), *T.rise_time_s,
                           *T.rise_time_s, "s", scenario, idx, ev.label));
      if (T.delay_s)
        out.push_back(make("delay", scalar(s, p + "delay_s"), *T.delay_s, *T.delay_s, "s", scenario,
                           idx, ev.label));
      const double os = scalar(s, p + "overshoot_bar");
      if (T.overshoot_Pa && !std::isnan(os)) {  // undefined: no crossing, the rise says so
        const double lim = *T.overshoot_Pa / units::kPaPerBar;
        out.push_back(make("overshoot", os, lim, lim, "bar", scenario, idx, ev.label));
      }
    }
    if (T.error_band_Pa && has_scalar(s, p + "band_error_bar")) {
      const double lim = *T.error_band_Pa / units::kPaPerBar;
      out.push_back(make("error_band", scalar(s, p + "band_error_bar"), lim, lim, "bar", scenario,
                         idx, ev.label));
    }
  }
  const double window = to_s - from_s;
  (void)window;
  // Times outside a limit cannot go below zero: none at all counts as a whole scale inside, so
  // an untouched floor does not pose as the active constraint.
  auto time_limit = [&](const char* name, const char* key, double lim) {
    ConstraintValue c = make(name, scalar(s, key), lim, std::max(lim, 0.05), "s", scenario);
    if (c.value == 0) c.normalised = std::min(c.normalised, -1.0);
    out.push_back(c);
  };
  time_limit("tracking_band", "time_outside_band_s", k.max_time_outside_band_s);
  time_limit("pressure_floor", "time_below_floor_s", k.max_time_below_floor_s);
  if (k.oscillation_rms_bar_max) {
    // The largest 0.5 s RMS of the band-passed p_A: a limit cycle anywhere in the window counts.
    const double v = scalar(s, "oscillation_peak_rms_bar");
    out.push_back(make("oscillation", v, *k.oscillation_rms_bar_max,
                       std::max(*k.oscillation_rms_bar_max, 1e-3), "bar", scenario));
  }
  return out;
}

json constraint_json(const ConstraintValue& c) {
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json j = {{"name", c.name},          {"scenario", c.scenario}, {"value", num(c.value)},
            {"limit", num(c.limit)},   {"unit", c.unit},         {"normalised", num(c.normalised)},
            {"met", c.normalised <= 0}};
  j["event"] = c.event >= 0 ? json(c.event) : json(nullptr);
  j["event_label"] = c.event >= 0 ? json(c.event_label) : json(nullptr);
  // By how much it is missed, in its unit (0 when met).
  j["missed_by"] = std::isfinite(c.value) && std::isfinite(c.limit)
                       ? json(std::max(0.0, c.value - c.limit))
                       : json(nullptr);
  if (!c.message.empty()) j["message"] = c.message;
  return j;
}

namespace {

// --- evaluating candidates through the batch engine and the store -----------------------

struct Interrupted {};

class CandidateEvaluator {
 public:
  CandidateEvaluator(const SizingStudy& study, const SizingRunOptions& options)
      : study_(study), options_(options), store_(options.db_path) {
    // The run windows, each resolved once (files hashed into every key).
    const std::vector<SizingStudy::Window> windows =
        study.windows.empty() ? std::vector<SizingStudy::Window>{{kSizingNaN, kSizingNaN}}
                              : study.windows;
    for (const SizingStudy::Window& w : windows) {
      json b = study.base_duty;
      if (!std::isnan(w.from_s)) {
        b["from_s"] = w.from_s;
        b["to_s"] = w.to_s;
      }
      bases_.push_back(resolve_duty_base(b, study.path));
      check_duty_case(bases_.back(), study.path);
    }
    for (const json& b : bases_) {
      json f = b;
      f["plant"] = "full";
      full_windows_.push_back(f);
    }
    // The ripple mode of the simplified runs only (the full model has its own ripple), so the
    // verification's cases keep their keys.
    if (!study.ripple.empty())
      for (json& b : bases_) b["system"]["plant"]["ripple"] = study.ripple;
    full_ = resolve_duty_base(
        [&] {
          json b = study.base_duty;
          b["plant"] = "full";
          return b;
        }(),
        study.path);
    const PreparedDuty p = prepare_duty_case(bases_.front(), study.path);
    system_ = p.system;
    cycle_ = p.cycle;
    for (const json& b : bases_) {
      windows_.push_back({b.contains("from_s") ? b["from_s"].get<double>() : cycle_.t_begin(),
                          b.contains("to_s") ? b["to_s"].get<double>() : cycle_.t_end()});
    }
    prefix_ = "sizing:" + study.name + ":" +
              case_key(study.definition, sizing_model_version()).substr(0, 12);
    preload();
  }

  const control::DutySystem& system() const { return system_; }
  const control::DutyCycle& cycle() const { return cycle_; }
  int64_t evaluations() const { return static_cast<int64_t>(used_.size()); }
  int64_t simulated() const { return simulated_; }

  // The candidates' worst constraints over `scenarios` (null: the nominal run) on the run
  // windows; `full_plant`: on the full model, over the run windows or (`whole_cycle`) the cycle.
  std::vector<CandidateEvaluation> evaluate(const std::vector<ValveCandidate>& given,
                                            const std::vector<json>& scenarios,
                                            const std::string& stage, bool full_plant = false,
                                            bool whole_cycle = false) {
    const std::vector<ValveCandidate> cands = with_tuned_gains(given);
    const bool full = full_plant && whole_cycle;
    std::vector<BatchJob> jobs;
    struct Slot {
      std::size_t cand, window;
      std::string scenario;
      std::string key;
    };
    std::vector<Slot> slots;
    std::vector<json> inputs;
    for (std::size_t c = 0; c < cands.size(); ++c)
      for (const json& sc : scenarios) {
        const std::size_t nw = full ? 1 : bases_.size();
        for (std::size_t w = 0; w < nw; ++w) {
          json in = apply(full ? full_ : full_plant ? full_windows_[w] : bases_[w], cands[c]);
          if (!sc.is_null()) in["scenario"] = sc;
          const std::string key = case_key(in, sizing_model_version());
          slots.push_back({c, w, sc.is_null() ? "nominal" : sc.value("name", "scenario"), key});
          used_.insert(key);
          if (!cache_.count(key) && !queued(jobs, key)) {
            std::vector<std::pair<std::string, double>> f = factors(cands[c]);
            BatchJob j = make_job(static_cast<int64_t>(jobs.size()), in, f, sizing_model_version());
            jobs.push_back(std::move(j));
          }
        }
      }
    if (!jobs.empty()) run(jobs, stage);
    std::vector<CandidateEvaluation> out(cands.size());
    for (std::size_t c = 0; c < cands.size(); ++c) out[c].valve = cands[c];
    std::vector<std::vector<double>> rises(cands.size());
    for (const Slot& s : slots) {
      const CaseOutcome& o = cache_.at(s.key);
      CandidateEvaluation& e = out[s.cand];
      if (o.status != "done") {
        ConstraintValue f = make("run_failed", 1, 0, 1, "", s.scenario);
        f.normalised = 10.0;  // a run that fails (an unstable loop) misses everything
        f.message = o.error;
        e.constraints.push_back(f);
        continue;
      }
      const double t0 = full ? cycle_.t_begin() : windows_[s.window].first;
      const double t1 = full ? cycle_.t_end() : windows_[s.window].second;
      for (ConstraintValue& k :
           duty_constraints(study_.constraints, cycle_, t0, t1, o.scalars, s.scenario)) {
        if (full && k.name == "tracking_band") e.whole_cycle_outside_band_s = k.value;
        if (k.name == "rise_time" && s.scenario == scenarios_front_name(scenarios) &&
            std::isfinite(k.value))
          rises[s.cand].push_back(k.value);
        e.constraints.push_back(std::move(k));
      }
    }
    for (std::size_t c = 0; c < cands.size(); ++c) {
      CandidateEvaluation& e = out[c];
      for (ConstraintValue& k : static_constraints(cands[c])) e.constraints.push_back(k);
      e.binding = *std::max_element(e.constraints.begin(), e.constraints.end(),
                                    [](const ConstraintValue& a, const ConstraintValue& b) {
                                      return a.normalised < b.normalised;
                                    });
      e.feasible = e.binding.normalised <= 0;
      if (!rises[c].empty()) {
        std::sort(rises[c].begin(), rises[c].end());
        const std::size_t n = rises[c].size();
        e.response_time_s = n % 2 ? rises[c][n / 2] : 0.5 * (rises[c][n / 2 - 1] + rises[c][n / 2]);
      }
    }
    return out;
  }

  // The full-model verification's cases of one valve, the whole cycle and every run window, in
  // one batch (the whole cycle first: the longest case starts first and the windows share the
  // other threads); evaluate(..., true[, true]) then reads them from the cache.
  void prefetch_full_model(const ValveCandidate& given, const std::string& stage) {
    const ValveCandidate c = with_tuned_gains({given}).front();
    std::vector<BatchJob> jobs;
    std::vector<json> bases{full_};
    bases.insert(bases.end(), full_windows_.begin(), full_windows_.end());
    for (const json& b : bases) {
      const json in = apply(b, c);
      const std::string key = case_key(in, sizing_model_version());
      if (cache_.count(key) || queued(jobs, key)) continue;
      jobs.push_back(
          make_job(static_cast<int64_t>(jobs.size()), in, factors(c), sizing_model_version()));
    }
    if (!jobs.empty()) run(jobs, stage);
  }

  // Static constraints of a candidate (no simulation): the 8.1-8.4 bound and the loop margins.
  std::vector<ConstraintValue> static_constraints(const ValveCandidate& c) const {
    std::vector<ConstraintValue> out;
    if (study_.constraints.flow_gain_margin > 0 && requirement_lpm_ > 0) {
      const double lim = study_.constraints.flow_gain_margin * requirement_lpm_;
      ConstraintValue k =
          make("static_flow_gain", lim, c.rated_flow_lpm_at_5bar, lim, "L/min at 5 bar", "nominal");
      k.message = "Q_N >= margin x the 8.1-8.4 requirement";
      k.value = c.rated_flow_lpm_at_5bar;
      k.limit = lim;
      out.push_back(k);
    }
    for (ConstraintValue& k : margin_constraints(c)) out.push_back(std::move(k));
    return out;
  }

  void set_requirement(double lpm) { requirement_lpm_ = lpm; }

  // The candidates with the PI gains of the text's procedure for each valve ("pi_tuning"):
  // deterministic in the valve, so the cases' keys (which hold the gains) repeat on a re-run.
  std::vector<ValveCandidate> with_tuned_gains(std::vector<ValveCandidate> cands) {
    if (!study_.pi_tuning) return cands;
    for (ValveCandidate& c : cands) {
      char kb[96];
      std::snprintf(kb, sizeof kb, "%.17g %.17g %.17g", c.rated_flow_lpm_at_5bar, c.bandwidth_hz,
                    c.slew_limit_strokes_per_s);
      const std::string k = kb;
      auto it = tuned_.find(k);
      if (it == tuned_.end()) {
        ValveCandidate v = c;
        v.kp = v.ki_per_s = kSizingNaN;
        const control::DutySystem s = candidate_system(v);
        control::PiTuningOptions o;
        o.target_rise_s = 1e-3 * study_.pi_tuning->target_ms;
        o.gain_margin_db_min = study_.constraints.gain_margin_db_min.value_or(6.0);
        o.phase_margin_deg_min = study_.constraints.phase_margin_deg_min.value_or(45.0);
        std::pair<double, double> g{kSizingNaN, kSizingNaN};
        try {
          const control::PiTuning t =
              control::tune_system_pi(s, tuning_points(), control::TuningModel::kLinearised, o);
          g = {t.kp, t.ki};
        } catch (const InputError&) {
          // No steady point to tune at: the system's own gains (the margins report it).
        }
        it = tuned_.emplace(k, g).first;
      }
      c.kp = it->second.first;
      c.ki_per_s = it->second.second;
    }
    return cands;
  }

  // The operating points the gains are tuned at: before and after each of pi_tuning.events (by
  // default each constrained reference step), the latter as margin_constraints takes it (speed and
  // load at the step, the new reference).
  std::vector<control::TuningPoint> tuning_points() const {
    std::vector<control::TuningPoint> pts;
    const std::vector<int>& chosen = study_.pi_tuning && !study_.pi_tuning->events.empty()
                                         ? study_.pi_tuning->events
                                         : study_.constraints.events;
    for (std::size_t e = 0; e < cycle_.events.size(); ++e) {
      const control::CycleEvent& ev = cycle_.events[e];
      if (ev.kind != control::EventKind::kPRefStep) continue;
      if (!chosen.empty() &&
          std::find(chosen.begin(), chosen.end(), static_cast<int>(e)) == chosen.end())
        continue;
      pts.push_back(
          control::cycle_tuning_point(cycle_, std::max(cycle_.t_begin(), ev.t_start_s - 1e-6)));
      control::TuningPoint after = control::cycle_tuning_point(cycle_, ev.t_start_s);
      after.p_ref_bar = units::pa_to_bar(cycle_.value(control::Column::kPRef, ev.t_end_s - 1e-6));
      pts.push_back(after);
    }
    return pts;
  }

  // The system's valve and controller with a candidate's values.
  control::DutySystem candidate_system(const ValveCandidate& c) const {
    control::DutySystem s = system_;
    const double rho = s.pump->oil->density(cycle_.meta.p_tank_abs_Pa, cycle_.meta.temperature_C);
    (void)rho;
    s.valve.area = control::metering_area(units::lpm_to_m3_per_s(c.rated_flow_lpm_at_5bar),
                                          units::bar_to_pa(kRatedDpBar), rating_density());
    s.valve.spool_f_hz = c.bandwidth_hz;
    if (!std::isnan(c.slew_limit_strokes_per_s)) s.valve.slew_rate = c.slew_limit_strokes_per_s;
    if (!std::isnan(c.kp)) s.pi.kp = c.kp;
    if (!std::isnan(c.ki_per_s)) s.pi.ki = c.ki_per_s;
    return s;
  }

  double rating_density() const {
    const json& m = bases_.front()["system"]["valve"]["metering"];
    return m.value("rating_density_kg_per_m3", 850.0);
  }

  // The system's own valve as a candidate (rated at 5 bar by the orifice law).
  ValveCandidate baseline() const {
    ValveCandidate c;
    c.label = "baseline";
    c.rated_flow_lpm_at_5bar = units::m3_per_s_to_lpm(control::metering_flow(
        system_.valve.area, units::bar_to_pa(kRatedDpBar), rating_density()));
    c.bandwidth_hz = system_.valve.spool_f_hz;
    c.slew_limit_strokes_per_s = system_.valve.slew_rate;
    return c;
  }

 private:
  static std::string scenarios_front_name(const std::vector<json>& sc) {
    return sc.empty() || sc.front().is_null() ? "nominal" : sc.front().value("name", "scenario");
  }

  std::vector<ConstraintValue> margin_constraints(const ValveCandidate& c) const;

  static bool queued(const std::vector<BatchJob>& jobs, const std::string& key) {
    for (const BatchJob& j : jobs)
      if (j.key == key) return true;
    return false;
  }

  json apply(const json& base, const ValveCandidate& c) const {
    json in = base;
    json& m = in["system"]["valve"]["metering"];
    m.erase("flow_gain_lpm_per_bar");
    m["rated_flow_lpm"] = c.rated_flow_lpm_at_5bar;
    m["rated_pressure_drop_bar"] = kRatedDpBar;
    set_path(in, "system.valve.spool.natural_frequency_hz", c.bandwidth_hz);
    if (!std::isnan(c.slew_limit_strokes_per_s))
      set_path(in, "system.valve.spool.slew_rate_stroke_per_s", c.slew_limit_strokes_per_s);
    if (!std::isnan(c.kp)) set_path(in, "system.controller.kp", c.kp);
    if (!std::isnan(c.ki_per_s)) set_path(in, "system.controller.ki_per_s", c.ki_per_s);
    return in;
  }

  static std::vector<std::pair<std::string, double>> factors(const ValveCandidate& c) {
    std::vector<std::pair<std::string, double>> f = {
        {"rated_flow_lpm_at_5bar", c.rated_flow_lpm_at_5bar}, {"bandwidth_hz", c.bandwidth_hz}};
    f.emplace_back("slew_limit_strokes_per_s", c.slew_limit_strokes_per_s);
    f.emplace_back("kp", c.kp);
    f.emplace_back("ki_per_s", c.ki_per_s);
    return f;
  }

  void preload() {
    // Every sizing batch's cases: a key is the content of the case, so a case another sizing
    // study (or an earlier version of this one) ran is the same run.
    for (const std::string& name : store_.study_names()) {
      if (name.rfind("sizing:", 0) != 0) continue;
      for (const results::CaseRow& row : store_.list_cases(name)) {
        const bool invalid = row.status == "invalid";  // an input error, stored apart
        if (row.status != "done" && row.status != "failed" && !invalid) continue;
        CaseOutcome o;
        o.status = invalid ? "failed" : row.status;
        o.exit_class = row.exit_class;
        o.error = row.error;
        for (const auto& [k, v] : row.scalars) o.scalars.emplace_back(k, v ? *v : kSizingNaN);
        cache_[row.key] = std::move(o);
      }
    }
  }

  void run(std::vector<BatchJob>& jobs, const std::string& stage) {
    bool stop = false;
    if (options_.stop_after_new >= 0) {
      const int64_t left = std::max<int64_t>(0, options_.stop_after_new - simulated_);
      if (static_cast<int64_t>(jobs.size()) > left) {
        jobs.resize(static_cast<std::size_t>(left));
        stop = true;
      }
      if (jobs.empty()) throw Interrupted{};
    }
    std::string ids;
    for (const BatchJob& j : jobs) ids += j.key;
    const std::string name = prefix_ + "/" + stage + "-" + sha256_hex(ids).substr(0, 12);
    results::RunSpec rs;
    rs.threads = options_.threads;
    const results::RunPlan plan = store_batch(store_, name, jobs, sizing_model_version(), rs, false,
                                              json{{"sizing", study_.name}, {"stage", stage}});
    StoreSinkOptions so;
    so.recall = true;
    so.study = name;
    MemorySink memory(jobs.size());
    BatchSummary sum;
    {
      StoreSink to_store(store_, plan, so);
      ChainSink both({&to_store, &memory});
      BatchOptions bo;
      bo.name = "size-valve " + stage;
      bo.threads = options_.threads;
      bo.quiet = options_.quiet || !stderr_is_interactive();
      bo.progress.mode = bo.quiet ? ProgressMode::quiet : ProgressMode::live;
      sum = run_batch(jobs, sizing_case_evaluator(), both, bo);
    }
    store_.finish_run(plan.run_id, sum.interrupted, sum.done, sum.failed);
    simulated_ += sum.done + sum.failed;
    for (std::size_t i = 0; i < jobs.size(); ++i)
      if (memory.outcomes()[i]) cache_[jobs[i].key] = *memory.outcomes()[i];
    if (sum.interrupted || stop) throw Interrupted{};
  }

  const SizingStudy& study_;
  SizingRunOptions options_;
  results::Store store_;
  std::vector<json> bases_, full_windows_;
  json full_;
  std::vector<std::pair<double, double>> windows_;
  control::DutySystem system_;
  control::DutyCycle cycle_;
  std::string prefix_;
  std::map<std::string, CaseOutcome> cache_;
  std::map<std::string, std::pair<double, double>> tuned_;  // valve -> (kp, ki), "pi_tuning"
  std::set<std::string> used_;
  int64_t simulated_ = 0;
  double requirement_lpm_ = 0;
};

std::vector<ConstraintValue> CandidateEvaluator::margin_constraints(const ValveCandidate& c) const {
  std::vector<ConstraintValue> out;
  const SizingConstraints& k = study_.constraints;
  if (!k.gain_margin_db_min && !k.phase_margin_deg_min) return out;
  const control::DutySystem s = candidate_system(c);
  // The operating points of the constrained reference steps: the speed and the reference the
  // loop settles at after each step.
  double worst_gm = 1e300, worst_pm = 1e300;
  std::string at_gm, at_pm;
  int ev_gm = -1, ev_pm = -1;
  for (std::size_t e = 0; e < cycle_.events.size(); ++e) {
    const control::CycleEvent& ev = cycle_.events[e];
    if (ev.kind != control::EventKind::kPRefStep) continue;
    if (!k.events.empty() &&
        std::find(k.events.begin(), k.events.end(), static_cast<int>(e)) == k.events.end())
      continue;
    const double w = cycle_.value(control::Column::kSpeed, ev.t_start_s);
    const double p = cycle_.value(control::Column::kPRef, ev.t_start_s);
    control::PiLoopOptions po;
    po.load_a = cycle_.value(control::Column::kLoadA, ev.t_start_s);
    po.load_b = cycle_.value(control::Column::kLoadB, ev.t_start_s);
    po.temperature_C = cycle_.meta.temperature_C;
    po.air_fraction = cycle_.meta.air_fraction;
    po.p_tank_abs_Pa = cycle_.meta.p_tank_abs_Pa;
    // The loop after the step: at the new reference.
    const double p_after = cycle_.value(control::Column::kPRef, ev.t_end_s - 1e-6);
    (void)p;
    control::PiLoopMargins m;
    try {
      m = control::pi_loop_margins(s, units::rad_per_s_to_rpm(w), p_after / units::kPaPerBar, po);
    } catch (const control::NoSteadyPoint& err) {
      // No steady point to linearise at (e.g. the holding pressure at or below tank): no valve
      // has margins there, a violated requirement of this event, not bad input (issue 10, 6).
      ConstraintValue v =
          make("no_steady_point", 1.0, 0.0, 1.0, "-", "nominal", static_cast<int>(e), ev.label);
      v.message = err.what();
      out.push_back(std::move(v));
      continue;
    }
    if (m.gain_margin_db < worst_gm) {
      worst_gm = m.gain_margin_db;
      at_gm = ev.label;
      ev_gm = static_cast<int>(e);
    }
    if (m.phase_margin_deg < worst_pm) {
      worst_pm = m.phase_margin_deg;
      at_pm = ev.label;
      ev_pm = static_cast<int>(e);
    }
  }
  if (k.gain_margin_db_min && ev_gm >= 0) {
    ConstraintValue v = make("gain_margin", worst_gm, *k.gain_margin_db_min, *k.gain_margin_db_min,
                             "dB", "nominal", ev_gm, at_gm);
    v.normalised = (*k.gain_margin_db_min - worst_gm) / *k.gain_margin_db_min;  // a lower bound
    out.push_back(v);
  }
  if (k.phase_margin_deg_min && ev_pm >= 0) {
    ConstraintValue v = make("phase_margin", worst_pm, *k.phase_margin_deg_min,
                             *k.phase_margin_deg_min, "deg", "nominal", ev_pm, at_pm);
    v.normalised = (*k.phase_margin_deg_min - worst_pm) / *k.phase_margin_deg_min;
    out.push_back(v);
  }
  return out;
}

double spool_bw(const control::EhValveParams& p, double amplitude) {
  try {
    return control::spool_bandwidth_hz(p, amplitude, 0.5, 2000.0);
  } catch (const InputError&) {
    return kSizingNaN;
  }
}

json valve_json(const ValveCandidate& c) {
  auto n = [](double v) { return std::isnan(v) ? json(nullptr) : json(v); };
  json j = {{"rated_flow_lpm_at_5bar", c.rated_flow_lpm_at_5bar},
            {"small_signal_bandwidth_hz", c.bandwidth_hz},
            {"slew_limit_strokes_per_s", n(c.slew_limit_strokes_per_s)},
            {"kp", n(c.kp)},
            {"ki_per_s", n(c.ki_per_s)}};
  if (!c.label.empty()) j["label"] = c.label;
  return j;
}

json evaluation_json(const CandidateEvaluation& e, bool all) {
  json j = {
      {"feasible", e.feasible},
      {"binding_constraint", constraint_json(e.binding)},
      {"response_time_s", std::isnan(e.response_time_s) ? json(nullptr) : json(e.response_time_s)}};
  if (all) {
    json v = json::array();
    for (const ConstraintValue& c : e.constraints)
      if (c.normalised > 0) v.push_back(constraint_json(c));
    j["violations"] = v;
  }
  return j;
}

struct Run {
  const SizingStudy& st;
  const SizingRunOptions& o;
  CandidateEvaluator ev;
  SizingResult r;
  std::vector<json> nominal{json()};
  std::vector<json> grid;  // scenarios of the robust worst case (the nominal one first)
  std::vector<json> mc;    // Monte Carlo sample
  SearchBox box;
  double q_floor = 0;
  json stages = json::array();

  Run(const SizingStudy& s, const SizingRunOptions& opt) : st(s), o(opt), ev(s, opt) {}

  SizingOracle oracle(const std::vector<json>& sc) {
    return [this, sc](const std::vector<ValveCandidate>& c, const std::string& stage) {
      return ev.evaluate(c, sc, stage);
    };
  }

  SizingAnswer answer(const CandidateEvaluation& e, const std::vector<json>& sc) {
    SizingAnswer a;
    a.feasible = e.feasible;
    a.valve = e.valve;
    a.evaluation = e;
    a.flow_gain_lpm_per_bar = e.valve.rated_flow_lpm_at_5bar / kRatedDpBar;
    const control::DutySystem sys = ev.candidate_system(e.valve);
    a.bandwidth_hz_100 = spool_bw(sys.valve, 1.0);
    a.bandwidth_hz_50 = spool_bw(sys.valve, 0.5);
    for (const json& j : sc) a.scenarios.push_back(j.is_null() ? "nominal" : j.value("name", "?"));
    return a;
  }

  // What sets the size of a feasible answer (SizingAnswer::flow_limit, bandwidth_limit): the
  // worst violated constraint one tolerance below it on each axis. With "pi_tuning" the loop
  // margins are held by the tuning (the gains sit on the phase margin for every valve), so they
  // are the tuning's active bound, not a limit of the valve, and are left out here.
  void limits(SizingAnswer& a, const std::vector<json>& sc, SearchBox b) {
    if (!a.feasible || st.objective == SizingObjective::kCatalogue) return;
    b.kp = a.valve.kp;
    b.ki_per_s = a.valve.ki_per_s;
    const double q = a.valve.rated_flow_lpm_at_5bar;
    const double s = b.f.hi > b.f.lo ? (a.valve.bandwidth_hz - b.f.lo) / (b.f.hi - b.f.lo) : 1.0;
    const double q_down = std::max(b.q.lo, q - b.q_tol);
    const double s_down = std::max(0.0, s - bandwidth_s_tolerance(b));
    std::vector<ValveCandidate> c;
    if (q_down < q) c.push_back(candidate_at(b, q_down, s));
    if (s_down < s) c.push_back(candidate_at(b, q, s_down));
    const std::vector<CandidateEvaluation> e =
        c.empty() ? std::vector<CandidateEvaluation>{} : ev.evaluate(c, sc, "limits");
    auto worst = [&](const CandidateEvaluation& x) {
      SizingAnswer::SizeLimit l;
      l.below_valve = x.valve;
      l.below.normalised = -1e300;
      for (const ConstraintValue& k : x.constraints) {
        if (st.pi_tuning && (k.name == "gain_margin" || k.name == "phase_margin")) continue;
        if (k.normalised > l.below.normalised) l.below = k;
      }
      l.at_answer = l.below;  // a constraint the answer does not have (a failed run): as below
      for (const ConstraintValue& k : a.evaluation.constraints)
        if (k.name == l.below.name && k.event == l.below.event && k.scenario == l.below.scenario) {
          l.at_answer = k;
          break;
        }
      return l;
    };
    auto bound = [](const char* what) {
      SizingAnswer::SizeLimit l;
      l.at_answer.name = "box_lower_bound";
      l.at_answer.message = std::string("the answer sits on the box's lower bound of ") + what;
      return l;
    };
    std::size_t i = 0;
    a.flow_limit = q_down < q ? worst(e[i++]) : bound("decision.rated_flow_lpm_at_5bar");
    a.bandwidth_limit = s_down < s ? worst(e[i++]) : bound("decision.bandwidth_hz");
  }

  double cost(const ValveCandidate& c) {
    const double f100 = spool_bw(ev.candidate_system(c).valve, 1.0);
    return std::pow(c.rated_flow_lpm_at_5bar / st.cost_q0_lpm, st.cost_a) *
           std::pow((std::isnan(f100) ? c.bandwidth_hz : f100) / st.cost_f0_hz, st.cost_b);
  }

  // Lexicographic order of feasible candidates (least flow, then least small-signal bandwidth).
  static bool lex_less(const CandidateEvaluation& a, const CandidateEvaluation& b) {
    if (a.valve.rated_flow_lpm_at_5bar != b.valve.rated_flow_lpm_at_5bar)
      return a.valve.rated_flow_lpm_at_5bar < b.valve.rated_flow_lpm_at_5bar;
    return a.valve.bandwidth_hz < b.valve.bandwidth_hz;
  }

  ValveCandidate from_unit(const double* u) const {
    ValveCandidate c = candidate_at(
        box, st.rated_flow_lpm.lo + u[0] * (st.rated_flow_lpm.hi - st.rated_flow_lpm.lo), u[1]);
    int k = 2;
    if (st.kp) c.kp = st.kp->lo + u[k++] * (st.kp->hi - st.kp->lo);
    if (st.ki_per_s) c.ki_per_s = st.ki_per_s->lo + u[k++] * (st.ki_per_s->hi - st.ki_per_s->lo);
    return c;
  }
  std::vector<double> to_unit(const ValveCandidate& c, double s) const {
    auto u = [](double v, const SizingBounds& b) {
      return b.fixed() ? 0.0 : (v - b.lo) / (b.hi - b.lo);
    };
    std::vector<double> x = {u(c.rated_flow_lpm_at_5bar, st.rated_flow_lpm), s};
    if (st.kp) x.push_back(std::isnan(c.kp) ? 0.5 : u(c.kp, *st.kp));
    if (st.ki_per_s) x.push_back(std::isnan(c.ki_per_s) ? 0.5 : u(c.ki_per_s, *st.ki_per_s));
    return x;
  }

  // An NLopt stage over the unit box: minimise `objective` subject to the worst normalised
  // constraint <= 0 (native for COBYLA/ISRES/ORIG_DIRECT, a penalty otherwise). Returns the best
  // feasible candidate it evaluated (NLopt's own x is not trusted on a kinked problem).
  std::optional<CandidateEvaluation> nlopt_stage(
      const std::string& algorithm, const std::vector<double>& x0, int max_eval, double step,
      const std::function<double(const ValveCandidate&)>& objective, const std::string& stage,
      json& report) {
    const int n = static_cast<int>(x0.size());
    std::map<std::vector<double>, CandidateEvaluation> seen;
    auto eval = [&](const double* u) -> const CandidateEvaluation& {
      std::vector<double> key(u, u + n);
      auto it = seen.find(key);
      if (it != seen.end()) return it->second;
      return seen.emplace(key, oracle(nominal)({from_unit(u)}, stage).front()).first->second;
    };
    const bool native = algorithm == "LN_COBYLA" || algorithm == "GN_ISRES" ||
                        algorithm == "GN_ORIG_DIRECT" || algorithm == "GN_ORIG_DIRECT_L" ||
                        algorithm.rfind("AUGLAG", 0) == 0;
    solvers::MinProblem p;
    p.num_params = n;
    p.x0 = x0;
    p.lower.assign(static_cast<std::size_t>(n), 0.0);
    p.upper.assign(static_cast<std::size_t>(n), 1.0);
    if (native) {
      p.objective = [&](const double* u, double*) { return objective(from_unit(u)); };
      p.inequality.push_back([&](const double* u) { return eval(u).binding.normalised; });
    } else {
      p.objective = [&](const double* u, double*) {
        return objective(from_unit(u)) + 100.0 * std::max(0.0, eval(u).binding.normalised);
      };
    }
    solvers::MinOptions mo;
    mo.algorithm = algorithm;
    if (algorithm.rfind("AUGLAG", 0) == 0) mo.local_algorithm = "LN_COBYLA";
    mo.max_evaluations = std::max(1, max_eval);
    mo.xtol_rel = 1e-3;
    mo.ftol_rel = 1e-4;
    mo.initial_step.assign(static_cast<std::size_t>(n), step);
    const solvers::MinResult res = solvers::minimize_bounded(p, mo);
    std::optional<CandidateEvaluation> best;
    for (const auto& [u, e] : seen)
      if (e.feasible && (!best || objective(e.valve) < objective(best->valve))) best = e;
    report = {{"stage", stage},
              {"algorithm", algorithm},
              {"status", solvers::to_string(res.status)},
              {"candidates", static_cast<int64_t>(seen.size())},
              {"found_feasible", best.has_value()}};
    if (best) report["best"] = valve_json(best->valve);
    return best;
  }

  int remaining() const {
    return std::max<int>(0, st.optimiser.max_evaluations - static_cast<int>(candidates_));
  }
  int64_t candidates_ = 0;

  CandidateEvaluation stage1(std::vector<CandidateEvaluation>& sample) {
    std::vector<Range> ranges = {{st.rated_flow_lpm.lo, st.rated_flow_lpm.hi}, {0.0, 1.0}};
    if (st.kp) ranges.push_back({st.kp->lo, st.kp->hi});
    if (st.ki_per_s) ranges.push_back({st.ki_per_s->lo, st.ki_per_s->hi});
    std::vector<ValveCandidate> c;
    if (st.optimiser.batch_size > 0)
      for (const std::vector<double>& pt :
           latin_hypercube(ranges, st.optimiser.batch_size, st.optimiser.seed)) {
        ValveCandidate v = candidate_at(box, pt[0], pt[1]);
        std::size_t k = 2;
        if (st.kp) v.kp = pt[k++];
        if (st.ki_per_s) v.ki_per_s = pt[k++];
        c.push_back(v);
      }
    sample = c.empty() ? std::vector<CandidateEvaluation>{} : ev.evaluate(c, nominal, "lhs");
    candidates_ += static_cast<int64_t>(c.size());
    int feasible = 0;
    const CandidateEvaluation* best = nullptr;
    for (const CandidateEvaluation& e : sample)
      if (e.feasible) {
        ++feasible;
        if (!best || lex_less(e, *best)) best = &e;
      }
    stages.push_back({{"stage", "1: latin hypercube"},
                      {"candidates", static_cast<int64_t>(c.size())},
                      {"feasible", feasible},
                      {"seed", st.optimiser.seed}});
    r.monotonicity = check_monotonicity(sample);
    if (best) return *best;
    // None feasible: the least-violating point (its gains seed the bisection).
    for (const CandidateEvaluation& e : sample)
      if (!best || e.binding.normalised < best->binding.normalised) best = &e;
    return best ? *best : CandidateEvaluation{};
  }
};

}  // namespace

namespace {
// A catalogue row as a candidate of the search.
ValveCandidate catalogue_candidate(const CatalogueValve& v) {
  ValveCandidate c;
  c.label = v.name;
  c.rated_flow_lpm_at_5bar = v.rated_flow_lpm_at_5bar;
  c.bandwidth_hz = v.bandwidth_hz;
  c.slew_limit_strokes_per_s = v.slew_limit_strokes_per_s;
  return c;
}
}  // namespace

SizingResult run_sizing(const SizingStudy& st, const SizingRunOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  Run run(st, o);
  SizingResult& r = run.r;
  r.study = st.name;
  r.objective = st.objective;

  // The 8.1-8.4 requirement and the Ipopt bound (helper "flowgain"): the static constraint and
  // the figures reported beside the answer.
  try {
    control::FlowGainOptions fo;
    fo.margin = st.constraints.flow_gain_margin > 0 ? st.constraints.flow_gain_margin : 1.0;
    // Over the constrained events only (the ones left out are beyond any valve).
    control::DutyCycle req_cycle = run.ev.cycle();
    if (!st.constraints.events.empty()) {
      req_cycle.events.clear();
      for (int e : st.constraints.events)
        req_cycle.events.push_back(run.ev.cycle().events[static_cast<std::size_t>(e)]);
    }
    const control::FlowGainReport rep =
        control::flow_gain_requirement(run.ev.system(), req_cycle, fo);
    const control::EventFlowGain& g = rep.events[rep.governing];
    const int governing =
        st.constraints.events.empty() ? static_cast<int>(g.event) : st.constraints.events[g.event];
    r.requirement = {{"flow_gain_lpm_per_bar", rep.flow_gain_lpm_per_bar},
                     {"rated_flow_lpm_at_5bar", rep.rated_flow_lpm_at_5bar},
                     {"margin", rep.margin},
                     {"governing_event", governing},
                     {"governing_label", g.label},
                     {"rate_feasible", rep.rate_feasible}};
    run.ev.set_requirement(rep.rated_flow_lpm_at_5bar / rep.margin);
    if (st.constraints.flow_gain_margin > 0)
      run.q_floor = std::min(st.rated_flow_lpm.hi,
                             std::max(st.rated_flow_lpm.lo, rep.rated_flow_lpm_at_5bar));
    try {
      const control::NlpBound b = control::nlp_bound(run.ev.system(), req_cycle, g.event, {});
      r.nlp_bound = {{"feasible", b.feasible},
                     {"message", b.message},
                     {"event", governing},
                     {"rated_flow_lpm_at_5bar", b.rated_flow_lpm_at_5bar},
                     {"flow_gain_lpm_per_bar", b.flow_gain_lpm_per_bar}};
    } catch (const std::exception& e) {
      r.nlp_bound = {{"feasible", false}, {"message", e.what()}};
    }
  } catch (const std::exception& e) {
    if (st.constraints.flow_gain_margin > 0) throw;
    r.requirement = {{"error", e.what()}};
  }
  run.q_floor = std::max(run.q_floor, st.rated_flow_lpm.lo);

  // Scenarios: the worst-case grid, the named list and the Monte Carlo sample.
  if (!st.scenarios.is_null()) {
    const control::ScenarioSet set =
        control::parse_scenarios(st.scenarios, st.path + ": scenarios");
    run.grid.push_back(json());
    for (const control::Scenario& sc : set.grid)
      if (sc.name != "nominal") run.grid.push_back(scenario_json(sc));
    for (const control::Scenario& sc : control::monte_carlo_scenarios(set))
      run.mc.push_back(scenario_json(sc));
  }

  run.box.q = st.rated_flow_lpm;
  run.box.f = st.bandwidth_hz;
  run.box.slew = st.slew_limit;
  run.box.q_tol = st.optimiser.flow_tolerance_lpm;
  run.box.f_tol = st.optimiser.bandwidth_tolerance_hz;

  try {
    // The system as given, for comparison.
    {
      const ValveCandidate b = run.ev.baseline();
      const CandidateEvaluation e = run.ev.evaluate({b}, run.nominal, "baseline").front();
      const SizingAnswer a = run.answer(e, run.nominal);
      r.baseline = {{"system", run.ev.system().name},
                    {"valve", valve_json(b)},
                    {"flow_gain_lpm_per_bar", a.flow_gain_lpm_per_bar},
                    {"bandwidth_hz_100", a.bandwidth_hz_100},
                    {"bandwidth_hz_50", a.bandwidth_hz_50},
                    {"evaluation", evaluation_json(e, true)}};
    }
    std::vector<CandidateEvaluation> sample;
    CandidateEvaluation best1;
    if (st.objective != SizingObjective::kCatalogue) best1 = run.stage1(sample);
    // The gains the bisection holds: the stage-1 best (feasible, else least violating).
    if (st.kp) run.box.kp = sample.empty() ? 0.5 * (st.kp->lo + st.kp->hi) : best1.valve.kp;
    if (st.ki_per_s)
      run.box.ki_per_s =
          sample.empty() ? 0.5 * (st.ki_per_s->lo + st.ki_per_s->hi) : best1.valve.ki_per_s;

    CandidateEvaluation nominal_best;
    double s_nom = 1.0;
    if (st.objective == SizingObjective::kCatalogue) {
      std::vector<ValveCandidate> rows;
      for (const CatalogueValve& v : st.catalogue) rows.push_back(catalogue_candidate(v));
      const std::vector<CandidateEvaluation> e = run.ev.evaluate(rows, run.nominal, "catalogue");
      json list = json::array();
      const CandidateEvaluation* best = nullptr;
      for (std::size_t i = 0; i < e.size(); ++i) {
        json row = evaluation_json(e[i], false);
        row["valve"] = valve_json(e[i].valve);
        row["provenance"] = st.catalogue[i].provenance;
        list.push_back(row);
        if (e[i].feasible
                ? (!best || !best->feasible || run.cost(e[i].valve) < run.cost(best->valve))
                : (!best ||
                   (!best->feasible && e[i].binding.normalised < best->binding.normalised)))
          best = &e[i];
      }
      run.stages.push_back({{"stage", "catalogue: every row"}, {"valves", list}});
      nominal_best = *best;
    } else if (st.objective == SizingObjective::kLexicographic) {
      auto s_of = [&](const ValveCandidate& c) {
        return st.bandwidth_hz.hi > st.bandwidth_hz.lo
                   ? (c.bandwidth_hz - st.bandwidth_hz.lo) /
                         (st.bandwidth_hz.hi - st.bandwidth_hz.lo)
                   : 1.0;
      };
      // "Least flow gain, then least bandwidth" scalarised for NLopt: the bandwidth's weight is
      // below the flow tolerance's, so it only orders candidates of (nearly) equal flow.
      auto J = [&](const ValveCandidate& c) {
        return (c.rated_flow_lpm_at_5bar - st.rated_flow_lpm.lo) /
                   std::max(1e-9, st.rated_flow_lpm.hi - st.rated_flow_lpm.lo) +
               1e-3 * s_of(c);
      };
      LexicographicResult lex;
      if (st.optimiser.global == "bisection") {
        lex = lexicographic_bisection(run.box, run.oracle(run.nominal), run.q_floor, 0.0, sample);
        run.candidates_ += lex.candidates;
        run.stages.push_back(
            {{"stage", "2: bracketed bisection (flow at the top bandwidth, then bandwidth)"},
             {"candidates", lex.candidates},
             {"feasible", lex.feasible},
             {"trace", lex.trace}});
      } else {
        // An NLopt global stage from the stage-1 best instead (the algorithm comparison).
        json rep;
        std::vector<double> x0 =
            sample.empty() ? std::vector<double>(2 + (st.kp ? 1 : 0) + (st.ki_per_s ? 1 : 0), 0.5)
                           : run.to_unit(best1.valve, s_of(best1.valve));
        for (double& x : x0) x = std::clamp(x, 0.0, 1.0);
        const auto g = run.nlopt_stage(st.optimiser.global, x0, std::max(1, run.remaining()), 0.25,
                                       J, "global", rep);
        run.candidates_ += rep["candidates"].get<int64_t>();
        run.stages.push_back(rep);
        std::optional<CandidateEvaluation> best = g;
        if (best1.feasible && (!best || J(best1.valve) < J(best->valve))) best = best1;
        lex.feasible = best.has_value();
        lex.best = best ? *best : best1;
        lex.s = s_of(lex.best.valve);
        lex.q = lex.best.valve.rated_flow_lpm_at_5bar;
      }
      nominal_best = lex.best;
      s_nom = lex.s;
      if (lex.feasible && st.optimiser.polish != "none" && run.remaining() > 0) {
        json rep;
        const auto pol = run.nlopt_stage(
            st.optimiser.polish, run.to_unit(lex.best.valve, lex.s), std::min(run.remaining(), 12),
            std::max(0.02, 2 * st.optimiser.flow_tolerance_lpm /
                               std::max(1e-9, st.rated_flow_lpm.hi - st.rated_flow_lpm.lo)),
            J, "polish", rep);
        run.candidates_ += rep["candidates"].get<int64_t>();
        const bool better = pol && J(pol->valve) < J(lex.best.valve) - 1e-12;
        rep["improved"] = better;
        run.stages.push_back(rep);
        if (better) {
          nominal_best = *pol;
          s_nom = s_of(pol->valve);
        }
      }
    } else {  // cost
      auto C = [&](const ValveCandidate& c) { return run.cost(c); };
      std::optional<CandidateEvaluation> best;
      if (best1.feasible) best = best1;
      for (const CandidateEvaluation& e : sample)
        if (e.feasible && (!best || C(e.valve) < C(best->valve))) best = e;
      if (st.optimiser.global == "bisection") {
        std::vector<double> qs =
            linspace(run.q_floor, st.rated_flow_lpm.hi, std::max(2, st.curves.flow_points));
        const std::vector<double> s = least_bandwidth(run.box, run.oracle(run.nominal), qs);
        for (std::size_t i = 0; i < qs.size(); ++i) {
          if (std::isnan(s[i])) continue;
          const CandidateEvaluation e =
              run.ev.evaluate({candidate_at(run.box, qs[i], s[i])}, run.nominal, "curve").front();
          if (e.feasible && (!best || C(e.valve) < C(best->valve))) best = e;
        }
        run.stages.push_back(
            {{"stage", "2: least bandwidth per flow (bisection), least cost on it"},
             {"flows", qs.size()}});
      } else {
        json rep;
        std::vector<double> x0 =
            best ? run.to_unit(best->valve,
                               (best->valve.bandwidth_hz - st.bandwidth_hz.lo) /
                                   std::max(1e-9, st.bandwidth_hz.hi - st.bandwidth_hz.lo))
                 : std::vector<double>(2 + (st.kp ? 1 : 0) + (st.ki_per_s ? 1 : 0), 0.5);
        for (double& x : x0) x = std::clamp(x, 0.0, 1.0);
        const auto g = run.nlopt_stage(st.optimiser.global, x0, std::max(1, run.remaining() / 2),
                                       0.25, C, "global", rep);
        run.candidates_ += rep["candidates"].get<int64_t>();
        run.stages.push_back(rep);
        if (g && (!best || C(g->valve) < C(best->valve))) best = g;
      }
      if (best && st.optimiser.polish != "none" && run.remaining() > 0) {
        json rep;
        const double s0 = st.bandwidth_hz.hi > st.bandwidth_hz.lo
                              ? (best->valve.bandwidth_hz - st.bandwidth_hz.lo) /
                                    (st.bandwidth_hz.hi - st.bandwidth_hz.lo)
                              : 1.0;
        const auto pol = run.nlopt_stage(st.optimiser.polish, run.to_unit(best->valve, s0),
                                         std::min(run.remaining(), 15), 0.05, C, "polish", rep);
        run.candidates_ += rep["candidates"].get<int64_t>();
        run.stages.push_back(rep);
        if (pol && C(pol->valve) < C(best->valve)) best = pol;
      }
      if (best) {
        nominal_best = *best;
      } else {
        // Nothing feasible: report the least-violating candidate seen.
        nominal_best = sample.empty() ? CandidateEvaluation{} : sample.front();
        for (const CandidateEvaluation& e : sample)
          if (e.binding.normalised < nominal_best.binding.normalised) nominal_best = e;
      }
      if (st.bandwidth_hz.hi > st.bandwidth_hz.lo)
        s_nom = (nominal_best.valve.bandwidth_hz - st.bandwidth_hz.lo) /
                (st.bandwidth_hz.hi - st.bandwidth_hz.lo);
    }
    r.nominal = run.answer(nominal_best, run.nominal);
    run.limits(r.nominal, run.nominal, run.box);

    // Robust: the worst case over the grid, from the nominal answer up (never smaller).
    if (o.robust && run.grid.size() > 1) {
      CandidateEvaluation rb;
      if (st.objective == SizingObjective::kCatalogue) {
        std::vector<ValveCandidate> rows;
        for (const CatalogueValve& v : st.catalogue) {
          const ValveCandidate c = catalogue_candidate(v);
          CandidateEvaluation as_row;
          as_row.valve = c;
          if (!r.nominal.feasible || !Run::lex_less(as_row, r.nominal.evaluation) ||
              c.rated_flow_lpm_at_5bar >= r.nominal.valve.rated_flow_lpm_at_5bar)
            rows.push_back(c);
        }
        const std::vector<CandidateEvaluation> e = run.ev.evaluate(rows, run.grid, "robust");
        const CandidateEvaluation* best = nullptr;
        for (const CandidateEvaluation& x : e)
          if (x.feasible
                  ? (!best || !best->feasible || run.cost(x.valve) < run.cost(best->valve))
                  : (!best || (!best->feasible && x.binding.normalised < best->binding.normalised)))
            best = &x;
        rb = best ? *best : r.nominal.evaluation;
      } else {
        const double q0 = r.nominal.feasible ? r.nominal.valve.rated_flow_lpm_at_5bar : run.q_floor;
        SearchBox rbox = run.box;
        rbox.kp = r.nominal.valve.kp;
        rbox.ki_per_s = r.nominal.valve.ki_per_s;
        const LexicographicResult lex = lexicographic_bisection(
            rbox, run.oracle(run.grid), q0, r.nominal.feasible ? s_nom : 0.0, {});
        run.stages.push_back(
            {{"stage", "robust: bisection over the scenario grid from the nominal answer"},
             {"candidates", lex.candidates},
             {"scenarios", run.grid.size()},
             {"feasible", lex.feasible},
             {"trace", lex.trace}});
        rb = lex.best;
      }
      r.robust = run.answer(rb, run.grid);
      run.limits(r.robust, run.grid, run.box);
    } else {
      r.robust = r.nominal;
    }

    // Monte Carlo: the probability that the chosen valves meet every constraint.
    if (o.robust && !run.mc.empty()) {
      json mcj = json::object();
      for (const auto& [name, a] :
           {std::pair<std::string, const SizingAnswer*>{"robust", &r.robust},
            {"nominal", &r.nominal}}) {
        run.ev.evaluate({a->valve}, run.mc, "monte-carlo");
        int ok = 0;
        json worst = nullptr;
        double worst_v = -1e300;
        for (const json& sc : run.mc) {
          const CandidateEvaluation e = run.ev.evaluate({a->valve}, {sc}, "monte-carlo").front();
          ok += e.feasible ? 1 : 0;
          if (e.binding.normalised > worst_v) {
            worst_v = e.binding.normalised;
            worst = constraint_json(e.binding);
          }
        }
        mcj[name] = {{"samples", run.mc.size()},
                     {"meets_all", ok},
                     {"probability_meets_all", double(ok) / double(run.mc.size())},
                     {"worst", worst}};
      }
      r.monte_carlo = mcj;
    }

    // Trade-off curves (nominal).
    const std::string dir = o.curves_dir.empty()
                                ? std::filesystem::path(o.db_path).parent_path().string()
                                : o.curves_dir;
    const std::string stem = (dir.empty() ? std::string() : dir + "/") + "size-valve-" + st.name;
    if (st.objective != SizingObjective::kCatalogue && st.curves.flow_points >= 2) {
      const double q_lo =
          r.nominal.feasible ? r.nominal.valve.rated_flow_lpm_at_5bar : st.rated_flow_lpm.lo;
      SearchBox cbox = run.box;
      cbox.kp = r.nominal.valve.kp;
      cbox.ki_per_s = r.nominal.valve.ki_per_s;
      cbox.f_tol = 2 * run.box.f_tol;  // the curve is a picture: half the answer's resolution
      const std::vector<double> qs = linspace(q_lo, st.rated_flow_lpm.hi, st.curves.flow_points);
      const std::vector<double> s = least_bandwidth(cbox, run.oracle(run.nominal), qs);
      std::vector<std::vector<double>> rows;
      for (std::size_t i = 0; i < qs.size(); ++i) {
        const ValveCandidate c = candidate_at(cbox, qs[i], std::isnan(s[i]) ? 1.0 : s[i]);
        const control::DutySystem sys = run.ev.candidate_system(c);
        rows.push_back(
            {qs[i], qs[i] / kRatedDpBar, std::isnan(s[i]) ? kSizingNaN : c.bandwidth_hz,
             std::isnan(s[i]) ? kSizingNaN : spool_bw(sys.valve, 1.0),
             std::isnan(s[i]) ? kSizingNaN : spool_bw(sys.valve, 0.5),
             std::isnan(c.slew_limit_strokes_per_s) ? kSizingNaN : c.slew_limit_strokes_per_s,
             std::isnan(s[i]) ? 0.0 : 1.0});
      }
      r.curve_flow_csv = stem + "-least-bandwidth.csv";
      write_csv(
          r.curve_flow_csv,
          {"rated_flow_lpm_at_5bar", "flow_gain_lpm_per_bar", "least_small_signal_bandwidth_hz",
           "bandwidth_hz_100", "bandwidth_hz_50", "slew_limit_strokes_per_s", "feasible"},
          rows);
    }
    if (st.objective != SizingObjective::kCatalogue && st.curves.bandwidth_points >= 2) {
      std::vector<ValveCandidate> c;
      SearchBox cbox = run.box;
      cbox.kp = r.nominal.valve.kp;
      cbox.ki_per_s = r.nominal.valve.ki_per_s;
      for (double s : linspace(0.0, 1.0, st.curves.bandwidth_points))
        c.push_back(candidate_at(cbox, r.nominal.valve.rated_flow_lpm_at_5bar, s));
      const std::vector<CandidateEvaluation> e = run.ev.evaluate(c, run.nominal, "curve");
      std::vector<std::vector<double>> rows;
      for (const CandidateEvaluation& x : e) {
        const control::DutySystem sys = run.ev.candidate_system(x.valve);
        rows.push_back({x.valve.bandwidth_hz, spool_bw(sys.valve, 1.0), spool_bw(sys.valve, 0.5),
                        x.response_time_s, x.feasible ? 1.0 : 0.0, x.binding.normalised});
      }
      r.curve_bandwidth_csv = stem + "-response-vs-bandwidth.csv";
      write_csv(r.curve_bandwidth_csv,
                {"small_signal_bandwidth_hz", "bandwidth_hz_100", "bandwidth_hz_50",
                 "response_time_median_s", "feasible", "worst_normalised_violation"},
                rows);
    }

    // The recommendation verified on the full model: the study's constraints on its run
    // windows (verified_full_model), and once over the whole cycle, reported (that includes the
    // events the study leaves out).
    if (st.verify_full_model) {
      const SizingAnswer& a = r.robust.feasible ? r.robust : r.nominal;
      run.ev.prefetch_full_model(a.valve, "full-model");
      const CandidateEvaluation e =
          run.ev.evaluate({a.valve}, run.nominal, "full-model", true).front();
      r.verified_full_model = e.feasible;
      r.full_model = evaluation_json(e, true);
      r.full_model["valve"] = valve_json(a.valve);
      const CandidateEvaluation w =
          run.ev.evaluate({a.valve}, run.nominal, "full-model-cycle", true, true).front();
      r.full_model["whole_cycle"] = evaluation_json(w, true);
      r.full_model["whole_cycle"]["time_outside_band_s"] = std::isnan(w.whole_cycle_outside_band_s)
                                                               ? json(nullptr)
                                                               : json(w.whole_cycle_outside_band_s);
    }
  } catch (const Interrupted&) {
    r.interrupted = true;
  }
  r.stages = run.stages;
  r.evaluations = run.ev.evaluations();
  r.simulations_this_run = run.ev.simulated();
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return r;
}

namespace {

json answer_json(const SizingAnswer& a) {
  auto n = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  // The constraint that sets the valve's size: the one that fails first below the answer's
  // flow; the largest constraint of the answer itself when that is not computed (infeasible:
  // the one missed by most).
  const bool limited = a.feasible && !a.flow_limit.at_answer.name.empty();
  const ConstraintValue& binding = limited ? a.flow_limit.at_answer : a.evaluation.binding;
  auto limit_json = [&](const SizingAnswer::SizeLimit& l) {
    if (l.at_answer.name.empty()) return json(nullptr);
    json j = constraint_json(l.at_answer);
    if (!l.below.name.empty())
      j["below_answer"] = {{"valve", valve_json(l.below_valve)},
                           {"value", n(l.below.value)},
                           {"normalised", n(l.below.normalised)},
                           {"met", l.below.normalised <= 0}};
    return j;
  };
  json j = {{"feasible", a.feasible},
            {"flow_gain_lpm_per_bar", a.flow_gain_lpm_per_bar},
            {"flow_gain_both_ways_lpm_per_bar",
             {{"a_to_d", a.flow_gain_lpm_per_bar}, {"d_to_tank", a.flow_gain_lpm_per_bar}}},
            {"rated_flow_lpm_at_5bar", a.valve.rated_flow_lpm_at_5bar},
            {"bandwidth_hz_100", n(a.bandwidth_hz_100)},
            {"bandwidth_hz_50", n(a.bandwidth_hz_50)},
            {"small_signal_bandwidth_hz", a.valve.bandwidth_hz},
            {"slew_limit_strokes_per_s", n(a.valve.slew_limit_strokes_per_s)},
            {"kp", n(a.valve.kp)},
            {"ki_per_s", n(a.valve.ki_per_s)},
            {"binding_constraint", limited ? limit_json(a.flow_limit) : constraint_json(binding)},
            {"binding_scenario", binding.scenario},
            // The answer's own largest constraint (with pi_tuning: the phase margin the tuned
            // gains sit on), and what fails first when the bandwidth is reduced.
            {"active_constraint", constraint_json(a.evaluation.binding)},
            {"bandwidth_binding_constraint", limit_json(a.bandwidth_limit)},
            {"response_time_s", n(a.evaluation.response_time_s)},
            {"scenarios", a.scenarios}};
  if (!a.valve.label.empty()) j["label"] = a.valve.label;
  json v = json::array();
  for (const ConstraintValue& c : a.evaluation.constraints)
    if (c.normalised > 0) v.push_back(constraint_json(c));
  j["violations"] = v;
  return j;
}

}  // namespace

json sizing_result_json(const SizingResult& r) {
  json j = answer_json(r.nominal);
  j["study"] = r.study;
  j["objective"] = objective_name(r.objective);
  j["interrupted"] = r.interrupted;
  j["robust"] = answer_json(r.robust);
  if (!r.monte_carlo.is_null()) j["robust"]["monte_carlo"] = r.monte_carlo;
  j["evaluations"] = r.evaluations;
  j["simulations_this_run"] = r.simulations_this_run;
  j["verified_full_model"] = r.verified_full_model;
  j["full_model"] = r.full_model;
  j["requirement"] = r.requirement;
  j["nlp_bound"] = r.nlp_bound;
  j["baseline"] = r.baseline;
  j["dissertation"] = {{"flow_gain_lpm_per_bar", 5.0},
                       {"rated_flow_lpm_at_5bar", 25.0},
                       {"bandwidth_hz_100", 20.0},
                       {"bandwidth_hz_50", 60.0},
                       {"source", "Sec. 8.1 (L1700-1702); control-notes.md 1D"}};
  j["monotonicity"] = r.monotonicity;
  j["stages"] = r.stages;
  j["curves"] = {{"least_bandwidth_vs_flow_gain",
                  r.curve_flow_csv.empty() ? json(nullptr) : json(r.curve_flow_csv)},
                 {"response_time_vs_bandwidth",
                  r.curve_bandwidth_csv.empty() ? json(nullptr) : json(r.curve_bandwidth_csv)}};
  j["wall_s"] = r.wall_s;
  return j;
}

}  // namespace vdvp::studies

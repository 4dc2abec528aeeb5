#include "studies/sizing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/eh_valve.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/metrics.hpp"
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
    const std::string part = dotted.substr(from, dot == std::string::npos ? dotted.npos : dot - from);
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
  const std::size_t n = static_cast<std::size_t>(std::floor((t.back() - t.front()) / dt + 1e-9)) + 1;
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
      if (g[k] >= from - 1e-12 && g[k] <= e.t_end_s + 1e-12)
        worst = std::max(worst, std::abs(full.value(control::Column::kPRef, g[k]) / units::kPaPerBar -
                                         pf[k]));
    out.scalars.emplace_back(kDutyEventPrefix + std::to_string(i) + "_band_error_bar", worst);
    ++i;
  }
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

std::string sizing_model_version() { return duty_model_version() + "+sizing-1"; }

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
    const control::EventTargets& T = ev.targets;
    if (ev.kind == control::EventKind::kPRefStep) {
      if (T.rise_time_s)
        out.push_back(make("rise_time", scalar(s, p + "rise_time_s"), *T.rise_time_s,
                           *T.rise_time_s, "s", scenario, idx, ev.label));
      if (T.delay_s)
        out.push_back(make("delay", scalar(s, p + "delay_s"), *T.delay_s, *T.delay_s, "s",
                           scenario, idx, ev.label));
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
  out.push_back(make("tracking_band", scalar(s, "time_outside_band_s"), k.max_time_outside_band_s,
                     std::max(k.max_time_outside_band_s, 0.05), "s", scenario));
  out.push_back(make("pressure_floor", scalar(s, "time_below_floor_s"), k.max_time_below_floor_s,
                     std::max(k.max_time_below_floor_s, 0.05), "s", scenario));
  if (k.oscillation_rms_bar_max) {
    const double v = scalar(s, "oscillation_rms_bar");
    out.push_back(make("oscillation", v, *k.oscillation_rms_bar_max,
                       std::max(*k.oscillation_rms_bar_max, 1e-3), "bar", scenario));
  }
  return out;
}

json constraint_json(const ConstraintValue& c) {
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json j = {{"name", c.name},         {"scenario", c.scenario}, {"value", num(c.value)},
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
    prefix_ = "sizing:" + study.name + ":" + case_key(study.definition, sizing_model_version()).substr(0, 12);
    preload();
  }

  const control::DutySystem& system() const { return system_; }
  const control::DutyCycle& cycle() const { return cycle_; }
  int64_t evaluations() const { return static_cast<int64_t>(used_.size()); }
  int64_t simulated() const { return simulated_; }

  // The candidates' worst constraints over `scenarios` (each a scenario JSON or null for the
  // nominal run), on the run windows (or, `full`, the full model over the whole cycle).
  std::vector<CandidateEvaluation> evaluate(const std::vector<ValveCandidate>& cands,
                                            const std::vector<json>& scenarios,
                                            const std::string& stage, bool full = false) {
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
          json in = apply(full ? full_ : bases_[w], cands[c]);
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
      for (ConstraintValue& k : duty_constraints(study_.constraints, cycle_, t0, t1, o.scalars,
                                                 s.scenario)) {
        if (k.name == "rise_time" && s.scenario == scenarios_front_name(scenarios) &&
            std::isfinite(k.value))
          rises[s.cand].push_back(k.value);
        e.constraints.push_back(std::move(k));
      }
    }
    for (std::size_t c = 0; c < cands.size(); ++c) {
      CandidateEvaluation& e = out[c];
      for (ConstraintValue& k : static_constraints(cands[c])) e.constraints.push_back(k);
      e.binding = *std::max_element(
          e.constraints.begin(), e.constraints.end(),
          [](const ConstraintValue& a, const ConstraintValue& b) { return a.normalised < b.normalised; });
      e.feasible = e.binding.normalised <= 0;
      if (!rises[c].empty()) {
        std::sort(rises[c].begin(), rises[c].end());
        const std::size_t n = rises[c].size();
        e.response_time_s = n % 2 ? rises[c][n / 2] : 0.5 * (rises[c][n / 2 - 1] + rises[c][n / 2]);
      }
    }
    return out;
  }

  // Static constraints of a candidate (no simulation): the 8.1-8.4 bound and the loop margins.
  std::vector<ConstraintValue> static_constraints(const ValveCandidate& c) const {
    std::vector<ConstraintValue> out;
    if (study_.constraints.flow_gain_margin > 0 && requirement_lpm_ > 0) {
      const double lim = study_.constraints.flow_gain_margin * requirement_lpm_;
      ConstraintValue k = make("static_flow_gain", lim, c.rated_flow_lpm_at_5bar, lim,
                               "L/min at 5 bar", "nominal");
      k.message = "Q_N >= margin x the 8.1-8.4 requirement";
      k.value = c.rated_flow_lpm_at_5bar;
      k.limit = lim;
      out.push_back(k);
    }
    for (ConstraintValue& k : margin_constraints(c)) out.push_back(std::move(k));
    return out;
  }

  void set_requirement(double lpm) { requirement_lpm_ = lpm; }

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
    c.rated_flow_lpm_at_5bar = units::m3_per_s_to_lpm(
        control::metering_flow(system_.valve.area, units::bar_to_pa(kRatedDpBar), rating_density()));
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
    for (const std::string& name : store_.study_names()) {
      if (name.rfind(prefix_, 0) != 0) continue;
      for (const results::CaseRow& row : store_.list_cases(name)) {
        if (row.status != "done" && row.status != "failed") continue;
        CaseOutcome o;
        o.status = row.status;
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
    const results::RunPlan plan =
        store_batch(store_, name, jobs, sizing_model_version(), rs, false,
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
  std::vector<json> bases_;
  json full_;
  std::vector<std::pair<double, double>> windows_;
  control::DutySystem system_;
  control::DutyCycle cycle_;
  std::string prefix_;
  std::map<std::string, CaseOutcome> cache_;
  std::set<std::string> used_;
  int64_t simulated_ = 0;
  double requirement_lpm_ = 0;
};

}  // namespace
}  // namespace vdvp::studies

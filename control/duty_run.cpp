#include "control/duty_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/baseline_block.hpp"
#include "control/eh_valve.hpp"
#include "control/fblz.hpp"
#include "control/full_plant.hpp"
#include "control/pi_controller.hpp"
#include "control/simplified_plant.hpp"
#include "engine/simulate.hpp"
#include "engine/system.hpp"

namespace vdvp::control {

const char* controller_name(ControllerKind k) {
  switch (k) {
    case ControllerKind::kBaseline:
      return "baseline";
    case ControllerKind::kPi:
      return "pi";
    case ControllerKind::kFblz:
      return "fblz";
  }
  return "?";
}

const char* plant_name(PlantKind k) { return k == PlantKind::kFull ? "full" : "simplified"; }

namespace {

// The cycle restricted to [t0, t1]: events outside it are dropped, so the metrics cover what ran.
DutyCycle window(const DutyCycle& c, double t0, double t1) {
  DutyCycle w = c;
  w.events.clear();
  for (const CycleEvent& e : c.events)
    if (e.t_start_s >= t0 && e.t_end_s <= t1) w.events.push_back(e);
  w.meta.warmup_s = std::max(0.0, c.t_begin() + c.meta.warmup_s - t0);
  return w;
}

// Where a run starts: the plant at rest at the cycle's first speed, reference and load (the
// displacement that delivers the load's flow at the reference, the control pressure holding it).
struct Start {
  double t0 = 0, omega = 0, p_ref = 0, a = 0, b = 0, beta = 0, p_d = 0, p_a = 0;
};

SimplifiedPlantParams simplified_params(const DutySystem& s, const DutyCycle& cycle) {
  if (!s.surrogates)
    throw InputError(s.where,
                     "the simplified plant needs \"surrogates\" (a coefficient file of "
                     "vdvp fit surrogate)");
  SimplifiedPlantParams p;
  p.pump = s.pump;
  p.surrogates = *s.surrogates;
  p.surrogate_source = s.surrogate_source;
  p.temperature_C = cycle.meta.temperature_C;
  p.air_fraction = cycle.meta.air_fraction;
  p.options = s.plant;
  return p;
}

Start plant_start(const SimplifiedPlantParams& p, const DutyCycle& cycle, double t0) {
  Start st;
  st.t0 = t0;
  st.omega = cycle.value(Column::kSpeed, t0);
  st.p_ref = cycle.value(Column::kPRef, t0);
  st.a = cycle.value(Column::kLoadA, t0);
  st.b = cycle.value(Column::kLoadB, t0);
  // The steady displacement at the first sample at or before t0 (and the box pre-check of the
  // whole cycle: InputError naming the cycle when it leaves the surrogates' box).
  const SteadyDisplacement ss = steady_displacement(cycle, p.surrogates, p.surrogate_source);
  std::size_t i = 0;
  while (i + 1 < cycle.t.size() && cycle.t[i + 1] <= t0) ++i;
  st.beta = ss.beta_rad[i];
  const PlantSteadyState s = plant_steady_state(p, st.omega, st.beta, st.a, st.b);
  st.p_d = s.p_d_gauge;
  st.p_a = s.p_a_gauge;
  return st;
}

// Range of trace column k over [a, b]: "lo..hi".
std::string range_over(const DutyTrace& d, std::size_t k, double a, double b, int prec) {
  double lo = 1e300, hi = -1e300;
  for (std::size_t i = 0; i < d.columns[0].size(); ++i)
    if (d.columns[0][i] >= a && d.columns[0][i] <= b) {
      lo = std::min(lo, d.columns[k][i]);
      hi = std::max(hi, d.columns[k][i]);
    }
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << lo << ".." << hi;
  return s.str();
}

std::string oscillation_message(const DutySystem& sys, const DutyRunOptions& o,
                                const DutyRunResult& r) {
  const CycleMetrics& m = r.metrics;
  const DutyTrace& d = r.trace;
  const double a = m.oscillation_peak_from_s, b = m.oscillation_peak_to_s;
  auto index = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(d.names.begin(), d.names.end(), name) -
                                    d.names.begin());
  };
  std::ostringstream s;
  s.precision(3);
  s << sys.where << ": the controller does not settle on the " << plant_name(o.plant)
    << " plant: sustained oscillation of p_A, RMS " << m.oscillation_peak_rms_Pa / units::kPaPerBar
    << " bar in the 10-100 Hz band over t = " << std::fixed << a << "-" << b
    << " s, above the limit oscillation_rms_bar = " << std::defaultfloat
    << sys.oscillation_limit_Pa / units::kPaPerBar << " bar; state there: beta "
    << range_over(d, index("beta_deg"), a, b, 3) << " deg, p_A "
    << range_over(d, index("p_a_bar"), a, b, 2) << " bar";
  const std::size_t kx = index("x_v");
  if (kx < d.names.size()) {
    double on_stops = 0;
    int n = 0;
    for (std::size_t i = 0; i < d.columns[0].size(); ++i)
      if (d.columns[0][i] >= a && d.columns[0][i] <= b) {
        ++n;
        if (std::abs(d.columns[kx][i]) >= 0.99) ++on_stops;
      }
    s << ", x_v " << range_over(d, kx, a, b, 2) << " (on its stops " << std::fixed
      << std::setprecision(0) << (n > 0 ? 100 * on_stops / n : 0.0) << " % of the time)";
  }
  return s.str();
}

}  // namespace

DutyRunResult run_duty(const DutySystem& sys, const DutyCycle& full_cycle,
                       const DutyRunOptions& o) {
  if (!sys.pump) throw InputError(sys.where, "no pump");
  const double t0 = std::isnan(o.t_from) ? full_cycle.t_begin() : o.t_from;
  const double t1 = std::isnan(o.t_to) ? full_cycle.t_end() : o.t_to;
  if (!(t0 >= full_cycle.t_begin() && t1 <= full_cycle.t_end() && t1 > t0))
    throw InputError(sys.where, "run window [" + std::to_string(t0) + ", " + std::to_string(t1) +
                                    "] s lies outside the cycle");
  const DutyCycle cycle = window(full_cycle, t0, t1);
  const double rho = sys.pump->oil->density(cycle.meta.p_tank_abs_Pa, cycle.meta.temperature_C);

  engine::SystemBuilder b(sys.where + " on the " + plant_name(o.plant) + " plant");
  b.add(std::make_unique<CycleSource>(cycle, "cycle"));
  const PlantInputs in;
  PlantSignals plant;
  Start st;
  SimplifiedPlantParams sp;
  std::optional<engine::Case> full_case;
  if (o.plant == PlantKind::kSimplified) {
    sp = simplified_params(sys, cycle);
    st = plant_start(sp, cycle, t0);
    sp.beta0 = st.beta;
    sp.p_d0_gauge = st.p_d;
    sp.p_a0_gauge = st.p_a;
    plant = add_simplified_plant(b, sp, in);
  } else {
    // The full model starts where the simplified plant would be at rest (the surrogates give
    // the steady displacement and holding pressure cheaply).
    if (sys.surrogates) {
      st = plant_start(simplified_params(sys, cycle), cycle, t0);
    } else {
      throw InputError(sys.where,
                       "the full plant starts from the surrogates' steady state: "
                       "give \"surrogates\"");
    }
    engine::Case c;
    c.pump = sys.pump;
    c.where = sys.where;
    c.op.omega = st.omega;
    c.op.speed_rpm = units::rad_per_s_to_rpm(st.omega);
    c.op.p_out = st.p_ref;
    c.op.beta = st.beta;
    c.op.temperature_C = cycle.meta.temperature_C;
    c.op.air_fraction = cycle.meta.air_fraction;
    c.outlet.kind = engine::OutletModel::Kind::kImpedance;  // a, b come from the cycle
    c.outlet.a = st.a;
    c.outlet.b = st.b;
    c.stator.kind = engine::StatorMode::Kind::kFreeFlow;
    c.stator.p_D0 = st.p_d;
    plant = add_full_plant(b, c, engine::build_geometry_tables(c),
                           engine::build_area_table(*c.pump, c.run.tables), in, sys.plant.pivot);
    full_case = c;
  }

  std::string x_v, q_d;
  // M_1M for a controller that models the mean moment only (the simplified plant's surrogate).
  const std::string plant_m1_mean =
      o.plant == PlantKind::kSimplified ? sp.prefix + "_surrogates.m1_mean" : "";
  switch (sys.controller) {
    case ControllerKind::kPi: {
      const PiSignals pi = add_pi_controller(b, "pi", sys.pi, "cycle.p_ref", plant.p_a_gauge);
      const EhValveSignals v = add_eh_valve(b, "valve", sys.valve, rho, pi.u_v, plant);
      x_v = v.x_v;
      q_d = v.q_d;
      break;
    }
    case ControllerKind::kBaseline: {
      BaselineSources src;
      src.p_ref_gauge_pa = cycle.p_ref_function();
      src.cmd_v = cycle.signal(Column::kCmd);
      BaselineStart start;
      start.t0 = t0;
      start.p_a_gauge_pa = st.p_a;
      const BaselineSignals bs =
          add_baseline_block(b, sys.baseline, sys.schedules, plant, src, start);
      q_d = bs.q_d;
      break;
    }
    case ControllerKind::kFblz: {
      // The valve's command input is left open for the controller (Fig. 87); the controller
      // measures the spool's position and rate (9.1).
      FblzParams fp = sys.fblz;
      fp.valve.rho = rho;
      const EhValveSignals v = add_eh_valve(b, "valve", sys.valve, rho, "", plant);
      const FblzOutputs f = add_fblz_controller(b, fp, plant, "cycle.p_ref", in,
                                                {v.x_spool, v.v_spool, v.command}, plant_m1_mean);
      (void)f;
      x_v = v.x_v;
      q_d = v.q_d;
      break;
    }
  }
  std::unique_ptr<engine::System> system = b.build();

  engine::TransientOptions to;
  to.t0 = t0;
  to.t_end = t1;
  to.dt_out = o.dt_out;
  to.ode.rtol = o.rtol;
  to.stop_times = cycle.step_times();
  if (sys.controller == ControllerKind::kBaseline)  // the reference reaches V3 after the delay
    for (double ts : cycle.step_times()) to.stop_times.push_back(ts + sys.baseline.delay_s);
  if (full_case) {
    // The full model's step limit in shaft angle (Case::solver), at the cycle's top speed.
    double w_max = 0;
    for (double w : cycle.values[static_cast<int>(Column::kSpeed)]) w_max = std::max(w_max, w);
    to.ode.max_step = units::deg_to_rad(full_case->solver.max_step_deg) / w_max;
    to.ode.rtol = std::max(o.rtol, full_case->solver.rtol);
  }
  std::vector<std::string> outputs = {"cycle.omega",   "cycle.p_ref", plant.p_a_gauge, plant.beta,
                                      plant.p_d_gauge, q_d,           plant.q_a};
  if (!x_v.empty()) outputs.push_back(x_v);
  std::vector<int> out_idx;
  for (const std::string& s : outputs) out_idx.push_back(system->signal(s));
  std::vector<std::vector<double>> values(outputs.size());
  for (auto& v : values) v.reserve(static_cast<std::size_t>((t1 - t0) / o.dt_out) + 2);

  // One evaluation of the system per sample, read by the trace and the box check alike. The
  // plant's state against the surrogates' box at every sample: a transient may leave the
  // fitted box by a little (the time is reported), beyond the wider box the surrogates
  // extrapolate too far to be believed and the run stops (exit 2 naming the time and state).
  std::unique_ptr<SurrogateBox> box, hard_box;
  std::unique_ptr<PlantStateCheck> check;
  double outside_s = 0, last_t = t0;
  bool was_outside = false;
  if (o.plant == PlantKind::kSimplified && o.check_box) {
    box = std::make_unique<SurrogateBox>(sp.surrogates, sp.surrogate_source, 0.01);
    hard_box = std::make_unique<SurrogateBox>(sp.surrogates, sp.surrogate_source, o.box_margin);
    check = std::make_unique<PlantStateCheck>(*system, plant, in, sp, *hard_box);
  }
  auto on_sample = [&](double t, const double* y) {
    if (!system->observe(t, y))
      throw SolverError((check ? sys.where + ": non-finite " : "non-finite output ") +
                        system->non_finite_signal() + " at t = " + std::to_string(t) + " s");
    if (check) {
      (*check)(t);
      if (was_outside) outside_s += t - last_t;
      was_outside = !box->inside(check->omega(), check->p_a_gauge(), check->beta());
      last_t = t;
    }
    for (std::size_t k = 0; k < out_idx.size(); ++k) values[k].push_back(system->value(out_idx[k]));
  };
  engine::TransientResult tr = engine::run_transient(*system, to, {}, on_sample);
  tr.names = outputs;
  tr.values = std::move(values);

  DutyRunResult r;
  r.solver = tr.solver;
  r.outside_box_s = outside_s;
  r.wall_time_s = tr.wall_time_s;
  r.simulated_s = tr.t.back() - tr.t.front();
  r.real_time_factor = r.wall_time_s > 0 ? r.simulated_s / r.wall_time_s : 0.0;
  DutyTrace& d = r.trace;
  auto col = [&](const std::string& name, int k, double scale) {
    d.names.push_back(name);
    std::vector<double> v = tr.values[k];
    for (double& x : v) x *= scale;
    d.columns.push_back(std::move(v));
  };
  d.names.push_back("t_s");
  d.columns.push_back(tr.t);
  col("speed_rpm", 0, units::rad_per_s_to_rpm(1.0));
  col("p_ref_bar", 1, 1.0 / units::kPaPerBar);
  col("p_a_bar", 2, 1.0 / units::kPaPerBar);
  col("beta_deg", 3, units::rad_to_deg(1.0));
  col("p_d_bar", 4, 1.0 / units::kPaPerBar);
  col("q_d_lpm", 5, 1.0 / units::kM3sPerLpm);
  col("q_a_lpm", 6, 1.0 / units::kM3sPerLpm);
  if (!x_v.empty()) col("x_v", 7, 1.0);

  CycleTrace ct;
  ct.t = tr.t;
  ct.p_a = tr.values[2];
  if (!x_v.empty()) ct.x_v = tr.values[7];
  MetricsOptions mo = o.metrics;
  if (mo.ripple_per_rev == 0) mo.ripple_per_rev = sys.pump->geometry.n_dc();
  r.metrics = compute_metrics(cycle, ct, mo);
  if (o.fail_on_oscillation && r.metrics.oscillation_peak_rms_Pa > sys.oscillation_limit_Pa)
    throw SolverError(oscillation_message(sys, o, r));
  return r;
}

nlohmann::json duty_result_json(const DutySystem& sys, const DutyRunOptions& o,
                                const DutyRunResult& r) {
  nlohmann::json j = metrics_to_json(r.metrics, o.metrics);
  j["real_time_factor"] = r.real_time_factor;
  j["system"] = sys.name;
  j["controller"] = controller_name(sys.controller);
  j["plant"] = plant_name(o.plant);
  j["oscillation_limit_bar"] = sys.oscillation_limit_Pa / units::kPaPerBar;
  j["simulated_s"] = r.simulated_s;
  j["outside_surrogate_box_s"] = r.outside_box_s;
  j["wall_time_s"] = r.wall_time_s;
  j["solver"] = {{"steps", r.solver.steps},
                 {"rhs_evals", r.solver.rhs_evals},
                 {"jac_evals", r.solver.jac_evals},
                 {"failures", r.solver.failures()}};
  return j;
}

}  // namespace vdvp::control

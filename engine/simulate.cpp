#include "engine/simulate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <numbers>
#include <sstream>
#include <unsupported/Eigen/FFT>

#include "common/error.hpp"
#include "common/units.hpp"
#include "engine/pump_summary.hpp"

namespace vdvp::engine {

namespace {
constexpr double kPi = std::numbers::pi;
constexpr int kWindowSteps = 8;        // steady-test window steps per revolution
constexpr double kMomentFloor = 0.01;  // N m: the smallest scale of a moment's change
constexpr int kStored = kQuadCount;    // history slot of the stored mass (after the quadratures)
constexpr double kStoredShare = 0.05;  // scale of the stored mass: 5 % of the mass drawn
// A fresh Jacobian every 5 steps (CVODE: 51). With the chambers' masses as states the Jacobian
// carries dp/dm = K/m, which moves with every pressure swing; a stale one let a port opening's
// Newton iterates settle 150 Pa off in p_HP (a q_A ripple 6 % too large at 600 rpm / 13.7 bar /
// 47 %) and cost failed steps. Every 5: 11 % fewer steps and right-hand sides over the DOE, 3 %
// fewer instructions per revolution with the extra Jacobians, and that case within 0.1 %.
constexpr int kJacobianSteps = 5;

SignalStats stats_of(const std::vector<Observables>& s, double Observables::*m, double period) {
  std::vector<double> x;
  x.reserve(s.size());
  for (const auto& o : s) x.push_back(o.*m);
  SignalStats st;
  double lo = x[0], hi = x[0], sum = 0;
  for (double v : x) lo = std::min(lo, v), hi = std::max(hi, v), sum += v;
  st.mean = sum / x.size();
  st.amplitude = 0.5 * (hi - lo);
  st.frequency_hz = dominant_harmonic(x) / period;
  return st;
}

std::string where_in_run(const Case& c, double t) {
  double phi = std::fmod(c.op.omega * t * 180 / kPi, 360.0);
  std::ostringstream m;
  m.precision(6);
  m << "t = " << t << " s, shaft angle " << phi << " deg";
  return m.str();
}

// A run that leaves the physical range (stator through its stops, pressures beyond any oil
// model) is a run failure with the offending state, never a result. Checked on the sampled state
// every output step; p_d_gauge is the control pressure (a state, or for a locked stator the
// holding pressure, which is checked once the last revolution is observed).
void check_physical(const Case& c, const FullPumpModel& model, double t, const double* y,
                    double p_d_gauge) {
  const PumpGeometry& g = c.pump->geometry;
  const double margin = 0.5 * kPi / 180;
  const int n_dc = model.n_dc();
  const double beta = model.free_stator() ? y[model.i_beta()] : c.op.beta;
  bool finite = true;
  for (int i = 0; i < model.size(); ++i) finite = finite && std::isfinite(y[i]);
  const bool overran = beta < g.beta_min - margin || beta > g.beta_max + margin;
  constexpr double kPressureBound = 2000e5;
  // The hot path compares masses with the bound's density; only a failing state is inverted.
  if (finite && !overran && p_d_gauge + kAtmosphere <= kPressureBound &&
      model.pressures_below(t, y, kPressureBound))
    return;
  std::vector<double> p(n_dc + 2);
  model.pressures(t, y, p.data());
  const int i_hp = model.i_hp(), i_lp = model.i_lp();
  double p_max = std::max(p[i_hp], p[i_lp]);
  for (int i = 0; i < n_dc; ++i) {
    finite = finite && std::isfinite(p[i]);
    p_max = std::max(p_max, p[i]);
  }
  finite = finite && std::isfinite(p[i_hp]) && std::isfinite(p[i_lp]);
  p_max = std::max(p_max, p_d_gauge + kAtmosphere);
  const bool too_high = !(p_max <= kPressureBound);
  std::ostringstream m;
  m.precision(6);
  if (!finite) m << "non-finite state; ";
  if (overran)
    m << "the stator overran its end stops: beta = " << beta * 180 / kPi << " deg (stops "
      << g.beta_min * 180 / kPi << ".." << g.beta_max * 180 / kPi << " deg); ";
  if (too_high) m << "a pressure reached " << p_max / 1e5 << " bar; ";
  m << "offending state: p_HP = " << p[i_hp] / 1e5 << " bar, p_LP = " << p[i_lp] / 1e5
    << " bar, p_D = " << p_d_gauge / 1e5 << " bar gauge, beta = " << beta * 180 / kPi << " deg ["
    << where_in_run(c, t) << "]";
  throw SolverError(m.str());
}

// The control pressure in a sampled state without evaluating the model (0 for a locked stator;
// its holding pressure is checked on the observed last revolution).
double sampled_p_d_gauge(const Case& c, const FullPumpModel& model, double t, const double* y) {
  if (model.i_pd() >= 0) return y[model.i_pd()] - kAtmosphere;
  if (c.stator.kind == StatorMode::Kind::kFreePressure) return c.stator.drive.at(t);
  return 0.0;
}

// The steady test's error estimate for one monitor from its last three window means x: the last
// change d plus the remainder of a geometric decay at the observed rate rho (d rho / (1 - rho)),
// relative to |x| floored at scale (of_value), or to scale alone for a monitor whose steady value
// is zero. A rate of 1/2 or more is no decay the
// extrapolation can trust (scatter or a slow drift): the remainder is then the larger change.
double steady_error(const std::vector<std::vector<double>>& history, int i, double scale,
                    bool of_value = true) {
  const size_t n = history.size();
  const double x = history[n - 1][i];
  const double d = std::abs(x - history[n - 2][i]);
  const double d_prev = std::abs(history[n - 2][i] - history[n - 3][i]);
  const double rho = d_prev > 0 ? d / d_prev : 0.0;
  const double rest = rho < 0.5 ? d * rho / (1 - rho) : std::max(d, d_prev);
  return (d + rest) / (of_value ? std::max(std::abs(x), scale) : scale);
}

// A finished case's final state moved to this case's operating point: the port and DC pressures
// keep their place between p_LP and p_HP, with p_HP (and a line behind it) shifted by the change
// of the outlet pressure; everything else is taken as it is.
void warm_state(const FullPumpModel& model, const WarmStart& w, double* y) {
  const int n_dc = model.n_dc();
  std::copy(w.state.begin(), w.state.end(), y);
  std::vector<double> p = w.pressures;
  const double dp = model.case_().op.p_out - w.op.p_out;
  const double hp = w.pressures[model.i_hp()], lp = w.pressures[model.i_lp()];
  const double hp_new = std::max(hp + dp, lp + 1.0);
  const double span = hp - lp, span_new = hp_new - lp;
  if (span > 0)
    for (int i = 0; i < n_dc; ++i)
      p[i] = std::max(lp + (w.pressures[i] - lp) * span_new / span, 1e3);
  p[model.i_hp()] = hp_new;
  model.set_pressures(0.0, p.data(), y);
  if (model.i_line() >= 0) y[model.i_line()] += dp;  // the line's pressure moves with the outlet
}

}  // namespace

int dominant_harmonic(const std::vector<double>& x) {
  // One FFT (Eigen's kissfft: any length, here 360 / output_dphi_deg samples) instead of an
  // O(n^2) DFT: with 720 samples the DFT cost 3 % of a whole run.
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> X;
  fft.fwd(X, x);
  const int n = static_cast<int>(x.size());
  int best = 0;
  double best_mag = -1;
  for (int k = 1; k <= n / 2; ++k) {
    const double mag = std::norm(X[k]);
    if (mag > best_mag) best_mag = mag, best = k;
  }
  return best;
}

std::shared_ptr<const GeometryTables> build_geometry_tables(const Case& c) {
  if (c.stator.kind == StatorMode::Kind::kLocked)
    return std::make_shared<GeometryTables>(c.pump->geometry, c.run.tables, c.op.beta, c.op.beta);
  return std::make_shared<GeometryTables>(c.pump->geometry, c.run.tables);
}

std::shared_ptr<const AreaTable> build_area_table(const Pump& p, const TableOptions& o) {
  if (!p.has_port_plate) return p.area_file;
  const PumpGeometry& g = p.geometry;
  std::vector<double> levels;
  for (double f : kAreaLevels) levels.push_back(g.beta_min + f * (g.beta_max - g.beta_min));
  const StatorFrame frame{g.l, g.L, g.R, g.beta_max};
  const int n_phi = static_cast<int>(std::lround(360.0 / o.dphi_deg));
  return std::make_shared<AreaTable>(generate_areas(p.ports, frame, g.alpha, n_phi, levels));
}

SimulationResult simulate(const Case& c, const SimulateOptions& opt,
                          std::shared_ptr<const GeometryTables> geo,
                          std::shared_ptr<const AreaTable> areas) {
  const auto t_start = std::chrono::steady_clock::now();
  SimulationResult res;
  if (!geo) geo = build_geometry_tables(c);
  if (!areas) areas = build_area_table(*c.pump, c.run.tables);
  res.table_build_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  FullPumpModel model(c, geo, areas);
  const int n = model.size();
  const double period = 2 * kPi / c.op.omega;
  const int n_out = static_cast<int>(std::lround(360.0 / c.run.output_dphi_deg));
  const double dt_out = period / n_out;

  solvers::OdeOptions oo;
  oo.rtol = c.solver.rtol;
  oo.atol = model.abs_tolerances();
  oo.max_step = c.solver.max_step_deg / 360.0 * period;
  oo.max_order = c.solver.max_order;
  oo.use_analytic_jacobian = c.solver.analytic_jacobian;
  oo.jacobian_update_steps = kJacobianSteps;
  oo.max_steps = 2000000;
  solvers::CvodeIntegrator cv(model, oo);
  std::vector<double> y(n);
  model.initial_state(y.data());
  if (opt.warm_start && !model.free_stator() &&
      static_cast<int>(opt.warm_start->state.size()) == n &&
      static_cast<int>(opt.warm_start->pressures.size()) == model.n_dc() + 2)
    warm_state(model, *opt.warm_start, y.data());
  cv.reset(0.0, y.data());

  const bool free = model.free_stator();
  const double t_end_free = c.run.duration_s;
  int max_revs = c.run.max_revolutions;
  if (free && t_end_free > 0) max_revs = static_cast<int>(std::ceil(t_end_free / period - 1e-9));

  // The steady test moves a one-revolution window in steps of a window step (an eighth of a
  // revolution where the output grid allows): at periodic steady state the mean over any one
  // revolution is the same, so once the start-up transient has left the window the means agree
  // and the run can stop between whole revolutions. The transient lasts a fraction of a revolution
  // (every DC meets its ports once), so the first window that excludes it closes after ~1.3
  // revolutions, where comparing whole revolutions needed three (the first one discarded).
  const int per_check = n_out % kWindowSteps == 0 ? n_out / kWindowSteps : n_out;
  const int checks_per_rev = n_out / per_check;
  const long max_samples = static_cast<long>(max_revs) * n_out;
  const long min_samples = static_cast<long>(c.run.min_revolutions) * n_out;
  // Sampled states of the last revolution (a ring of n_out); only they become observables.
  std::vector<double> samples(static_cast<size_t>(n_out) * n);
  std::vector<Observables> rev(n_out);
  std::vector<double> q_now(kQuadCount, 0.0), means(kQuadCount, 0.0);
  std::vector<std::vector<double>> q_at(1, std::vector<double>(kQuadCount, 0.0));  // per step
  std::vector<std::vector<double>> y_at(1, y);  // the state at every window step
  std::vector<std::vector<double>> history;     // one-revolution window means at every step
  const double q_scale = 1e-3 * units::kM3sPerLpm;
  long s_end = 0;
  for (long s = 1; s <= max_samples; ++s) {
    const double t = static_cast<double>(s) * dt_out;
    try {
      while (cv.time() < t) {
        cv.one_step(t + period);
        if (cv.steps() > c.run.max_steps)
          throw SolverError("step budget of " + std::to_string(c.run.max_steps) +
                            " steps exhausted (run.max_steps)");
      }
    } catch (const SolverError& e) {
      throw SolverError(std::string(e.what()) + " [" + where_in_run(c, cv.time()) + "]");
    }
    double* ys = &samples[static_cast<size_t>((s - 1) % n_out) * n];
    cv.interpolate(t, ys);
    check_physical(c, model, t, ys, sampled_p_d_gauge(c, model, t, ys));
    if (opt.keep_timeseries) {
      Observables o;
      model.observe(t, ys, o);
      res.timeseries.push_back(std::move(o));
    }
    s_end = s;
    if (s % n_out == 0) {
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      if (wall > c.run.max_wall_s)
        throw SolverError("wall-time budget of " + std::to_string(c.run.max_wall_s) +
                          " s exhausted after " + std::to_string(s / n_out) +
                          " revolutions (run.max_wall_s) [" + where_in_run(c, cv.time()) + "]");
    }
    if (s % per_check != 0) continue;
    // Exact window means from the quadratures.
    cv.interpolate_quadrature(t, q_now.data());
    model.integrals(ys, q_now.data());
    q_at.push_back(q_now);
    y_at.emplace_back(ys, ys + n);
    const size_t k = q_at.size() - 1;
    if (k < static_cast<size_t>(checks_per_rev)) continue;
    std::vector<double> w(kQuadCount + 1);
    for (int i = 0; i < kQuadCount; ++i) w[i] = (q_now[i] - q_at[k - checks_per_rev][i]) / period;
    // The mass stored in the volumes over the window (out - in - floor): zero once periodic.
    w[kStored] = w[kQuadMassOut] - w[kQuadMassIn] - w[kQuadMassFloor];
    history.push_back(std::move(w));
    if (history.size() < 3) continue;
    // M_1 = M_DC + M_vo (3.82) can cross zero (55 degC / 1 % air); its change is measured on the
    // size of its parts, which does not vanish there, never on its own mean alone.
    const std::vector<double>& h = history.back();
    const double m_scale = std::max({std::abs(h[kQuadMdc]), std::abs(h[kQuadMvo]), kMomentFloor});
    // The stored mass is held to kStoredShare steady_tol of the mass drawn: a window that still
    // fills or empties the volumes is not periodic yet (600 rpm, 20 %: out - in was 5e-4 of in
    // at 1.25 revolutions, 2e-6 over a periodic revolution). mass_balance_error carries the
    // storage term itself (mass_stored_rate), so it measures conservation either way.
    const double stored_scale = kStoredShare * std::abs(h[kQuadMassIn]);
    res.last_change =
        std::max({steady_error(history, kQuadQa, q_scale), steady_error(history, kQuadM1, m_scale),
                  steady_error(history, kStored, std::max(stored_scale, 1e-300), false)});
    if (!free && s >= min_samples && res.last_change < c.run.steady_tol) {
      res.steady = true;
      break;
    }
  }
  res.revolutions = static_cast<double>(s_end) / n_out;
  const double t_end = static_cast<double>(s_end) * dt_out;
  {
    // Means over the last whole revolutions, up to average_revolutions of them, as many as fit
    // after the first revolution (the transient) and at least one.
    const long k = static_cast<long>(q_at.size()) - 1;
    const long fit = (k - checks_per_rev) / checks_per_rev;
    const long b = std::max(1L, std::min<long>(c.run.average_revolutions, fit));
    for (int i = 0; i < kQuadCount; ++i)
      means[i] = (q_at[k][i] - q_at[k - b * checks_per_rev][i]) / (b * period);
    // The storage term of the mass balance over the same window, from the states at its ends.
    const long k0 = k - b * checks_per_rev;
    Observables o0, o1;
    model.observe(static_cast<double>(k0 * per_check) * dt_out, y_at[k0].data(), o0);
    model.observe(static_cast<double>(k * per_check) * dt_out, y_at[k].data(), o1);
    res.mass_stored_rate = (o1.mass_stored - o0.mass_stored) / (b * period);
  }
  if (free) res.steady = res.last_change < c.run.steady_tol;
  // The last revolution's samples in time order (the ring starts at the oldest).
  for (int j = 0; j < n_out; ++j) {
    const long sj = s_end - n_out + 1 + j;
    const double t = static_cast<double>(sj) * dt_out;
    const double* yj = &samples[static_cast<size_t>((sj - 1) % n_out) * n];
    if (opt.keep_timeseries)
      rev[j] = res.timeseries[res.timeseries.size() - n_out + j];
    else
      model.observe(t, yj, rev[j]);
    // A locked stator's holding pressure is known only now; a free one's p_D was checked.
    if (!model.free_stator()) check_physical(c, model, t, yj, rev[j].p_d_gauge);
  }

  // Order the last revolution by the profile angle: DC 1 measured CW from its ODC at beta_max.
  const double theta_max = eccentricity(c.pump->geometry, c.pump->geometry.beta_max).theta;
  std::vector<std::pair<double, int>> order;
  for (int j = 0; j < n_out; ++j) {
    double a = std::fmod(rev[j].phi - theta_max, 2 * kPi);
    if (a < 0) a += 2 * kPi;
    order.push_back({a * 180 / kPi, j});
  }
  std::sort(order.begin(), order.end());
  for (const auto& [a, j] : order) {
    res.profile_phi_deg.push_back(a);
    res.last_revolution.push_back(rev[j]);
  }

  {
    const double at_floor = c.pump->flow.p_floor + c.pump->flow.floor_band;
    std::vector<int> n_floor(static_cast<size_t>(model.n_dc()), 0);
    res.p_peak = rev.front().p_hp;
    for (const Observables& o : rev) {
      res.p_peak = std::max(res.p_peak, o.p_hp);
      for (size_t i = 0; i < o.p_dc.size(); ++i) {
        res.p_peak = std::max(res.p_peak, o.p_dc[i]);
        if (o.p_dc[i] <= at_floor) ++n_floor[i];
      }
    }
    const int worst = *std::max_element(n_floor.begin(), n_floor.end());
    res.dc_floor_share = static_cast<double>(worst) / n_out;
  }
  res.q_a = stats_of(rev, &Observables::q_a, period);
  res.m_1 = stats_of(rev, &Observables::m_1, period);
  res.q_a.mean = means[kQuadQa];
  res.m_1.mean = means[kQuadM1];
  res.m_dc_mean = means[kQuadMdc];
  res.m_vo_mean = means[kQuadMvo];
  res.m_p_mean = means[kQuadMp];
  res.m_p_text_mean = means[kQuadMpText];
  res.mass_in_mean = means[kQuadMassIn];
  res.mass_out_mean = means[kQuadMassOut];
  res.mass_floor_mean = means[kQuadMassFloor];
  res.p_hp_mean = means[kQuadPhp];
  res.p_lp_mean = means[kQuadPlp];
  res.p_a_mean = means[kQuadPa];
  res.q_in_mean = means[kQuadQin];
  res.q_delivery_mean = means[kQuadQdelivery];
  res.q_suction_mean = means[kQuadQsuction];
  res.q_floor_mean = means[kQuadQfloor];
  res.q_kin_mean = means[kQuadQkin];
  res.p_d_mean = means[kQuadPd];
  res.beta_mean = means[kQuadBeta];
  res.beta_final = rev.back().beta;
  res.displacement = displacement(c.pump->geometry, res.beta_mean);
  const double n_rev_s = c.op.omega / (2 * kPi);
  res.q_theoretical = n_rev_s * res.displacement;
  // (5.2)-(5.4) with n in rad/s for the torque (erratum of 5.3) and V_p the displacement at the
  // operating beta, so part-displacement efficiencies are comparable (Table 3 does the same).
  res.eta_v = res.q_theoretical > 0 ? res.q_a.mean / res.q_theoretical : 0;
  const double hyd_power = res.q_a.mean * (res.p_hp_mean - res.p_lp_mean);
  res.eta_t = res.m_p_mean > 0 ? hyd_power / (c.op.omega * res.m_p_mean) : 0;
  res.eta_m = res.eta_v > 0 ? res.eta_t / res.eta_v : 0;
  res.eta_t_text = res.m_p_text_mean > 0 ? hyd_power / (c.op.omega * res.m_p_text_mean) : 0;
  res.eta_m_text = res.eta_v > 0 ? res.eta_t_text / res.eta_v : 0;
  // Sec. 6.4 / (8.21) with the inertia the vanes and oil add to I_S at the mean beta.
  res.stator_natural_hz = stator_natural_frequency_hz(*c.pump, case_fluid(c).rho, res.beta_mean);
  res.solver = cv.stats();
  res.final_state.resize(n);
  cv.interpolate(t_end, res.final_state.data());
  res.final_pressures.resize(model.n_dc() + 2);
  model.pressures(t_end, res.final_state.data(), res.final_pressures.data());
  for (const auto& [k, v] : res.scalars(c))
    if (!std::isfinite(v))
      throw SolverError("the run produced a non-finite " + k +
                        " (t = " + std::to_string(cv.time()) +
                        " s, beta = " + std::to_string(res.beta_final * 180 / kPi) + " deg)");
  res.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return res;
}

std::vector<std::pair<std::string, double>> SimulationResult::scalars(const Case& c) const {
  const double deg = 180 / kPi;
  // Echoes of what the model holds fixed are the case's own values, not revolution means that
  // carry the integrator's rounding (5.600000000000105 deg for 5.6).
  const bool locked = c.stator.kind == StatorMode::Kind::kLocked;
  const double beta_mean = locked ? c.op.beta : this->beta_mean;
  const double p_a_mean = c.outlet.kind == OutletModel::Kind::kFixedPressure
                              ? c.op.p_out + kAtmosphere
                              : this->p_a_mean;
  return {
      {"displacement_cc_per_rev", displacement * 1e6},
      {"speed_rpm", c.op.speed_rpm},
      {"p_out_bar", (p_a_mean - kAtmosphere) / units::kPaPerBar},
      {"beta_deg", beta_mean * deg},
      {"displacement_fraction", (beta_mean - c.pump->geometry.beta_min) /
                                    (c.pump->geometry.beta_max - c.pump->geometry.beta_min)},
      {"temperature_C", c.op.temperature_C},
      {"air_fraction", c.op.air_fraction},
      {"q_a_mean_lpm", q_a.mean / units::kM3sPerLpm},
      {"q_a_amplitude_lpm", q_a.amplitude / units::kM3sPerLpm},
      {"q_a_frequency_hz", q_a.frequency_hz},
      {"q_theoretical_lpm", q_theoretical / units::kM3sPerLpm},
      {"q_kinematic_lpm", q_kin_mean / units::kM3sPerLpm},
      {"q_in_mean_lpm", q_in_mean / units::kM3sPerLpm},
      {"q_floor_lpm", q_floor_mean / units::kM3sPerLpm},
      {"dc_floor_share", dc_floor_share},
      {"p_peak_bar", (p_peak - kAtmosphere) / units::kPaPerBar},
      {"m1_mean_nm", m_1.mean},
      {"m1_amplitude_nm", m_1.amplitude},
      {"m1_frequency_hz", m_1.frequency_hz},
      {"m_dc_mean_nm", m_dc_mean},
      {"m_vo_mean_nm", m_vo_mean},
      {"torque_mean_nm", m_p_mean},
      {"torque_text_nm", m_p_text_mean},
      {"p_hp_mean_bar", (p_hp_mean - kAtmosphere) / units::kPaPerBar},
      {"p_lp_mean_bar", (p_lp_mean - kAtmosphere) / units::kPaPerBar},
      {"p_d_mean_bar", p_d_mean / units::kPaPerBar},
      {"eta_v", eta_v},
      {"eta_m", eta_m},
      {"eta_t", eta_t},
      {"eta_m_text", eta_m_text},
      {"eta_t_text", eta_t_text},
      {"mass_balance_error",
       mass_in_mean > 0
           ? (mass_out_mean + mass_stored_rate - mass_in_mean - mass_floor_mean) / mass_in_mean
           : 0.0},
      {"stator_natural_hz", stator_natural_hz},
      {"revolutions", static_cast<double>(revolutions)},
      {"steady", steady ? 1.0 : 0.0},
      {"wall_time_s", wall_time_s},
  };
}

}  // namespace vdvp::engine

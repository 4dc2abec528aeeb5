#include "control/pi_tuning.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/eh_valve.hpp"
#include "control/simplified_plant.hpp"
#include "engine/stator.hpp"
#include "solvers/lti.hpp"

namespace vdvp::control {

using solvers::FrequencyResponse;
using solvers::TransferFunction;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kLn9 = std::log(9.0);

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

// A loop's plant tabulated once on a frequency grid; every candidate's loop is the PI times it.
struct FastLoop {
  const TuningLoop* loop = nullptr;
  FrequencyResponse h;
  std::vector<double> w, log_mag, phase;  // plant: ln|P|, continuous arg P [rad]
  explicit FastLoop(const TuningLoop& l) : loop(&l), h(l.plant) {
    solvers::FrequencyRange r = h.resolve({});
    // Low enough for the PI corner at the smallest K_i/K_p of any box worth searching.
    r.omega_min = std::min(r.omega_min, 1e-2);
    // The solver's bracketing grid (200 points per decade plus points around lightly damped
    // roots) thinned to 40 per decade away from the roots: crossings are refined on the exact
    // response, the grid only has to bracket them.
    const std::vector<double> g = h.grid(r);
    const double uniform = std::log(10.0) / 200;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const bool local = i > 0 && std::log(g[i] / g[i - 1]) < 0.5 * uniform;
      if (i == 0 || i + 1 == g.size() || local || std::log(g[i] / w.back()) >= 5 * uniform * 0.999)
        w.push_back(g[i]);
    }
    log_mag.reserve(w.size());
    phase.reserve(w.size());
    for (double x : w) {
      log_mag.push_back(std::log(h.magnitude(x)));
      phase.push_back(h.phase_rad(x));
    }
  }
};

struct Score {
  double violation = 0;  // 0: meets the margins on every loop; else the worst shortfall share
  double rise = kInf;    // worst predicted rise time
  double slack = -kInf;  // least margin slack share over the loops
  int worst_loop = -1;
};

// Margins, closed-loop bandwidth and stability of L = (kp + ki/s) P on the grid.
struct FastResult {
  double gm_db = kInf, pm_deg = kInf, rise = kInf;
  bool stable = false;
};

bool closed_loop_stable(const TransferFunction& p, double kp, double ki) {
  // 1 + (kp s + ki)/s N/D = 0  <=>  s D + (kp s + ki) N = 0 (D + kp N without the integrator).
  const solvers::Polynomial c =
      ki > 0 ? solvers::poly_add(solvers::poly_multiply({1.0, 0.0}, p.den()),
                                 solvers::poly_multiply({kp, ki}, p.num()))
             : solvers::poly_add(p.den(), solvers::poly_multiply({kp}, p.num()));
  for (const auto& r : solvers::polynomial_roots(c))
    if (!(r.real() < 0)) return false;
  return true;
}

// L(jw) = C(jw) P(jw) exactly: ln|L| and the continuous arg L.
void loop_at(const FastLoop& f, double kp, double ki, double w, double& lm, double& ph) {
  const std::complex<double> c(kp, -ki / w);
  lm = std::log(f.h.magnitude(w)) + std::log(std::abs(c));
  ph = f.h.phase_rad(w) + std::atan2(-ki / w, kp);
}

// The root of g between grid points a < b (g(a), g(b) of opposite signs), bisected on log w.
template <class G>
double refine(G g, double a, double b) {
  double ga = g(a);
  for (int it = 0; it < 60 && b / a > 1 + 1e-12; ++it) {
    const double m = std::sqrt(a * b), gm = g(m);
    if ((gm > 0) == (ga > 0))
      a = m, ga = gm;
    else
      b = m;
  }
  return std::sqrt(a * b);
}

FastResult fast_assess(const FastLoop& f, double kp, double ki) {
  FastResult r;
  const std::size_t n = f.w.size();
  const double pi = units::kPi;
  double prev_lm = 0, prev_ph = 0, t_ref = 0;
  bool have_bw = false;
  auto closed = [&](double lm, double ph) {
    const std::complex<double> L = std::polar(std::exp(lm), ph);
    return std::abs(L / (1.0 + L));
  };
  for (std::size_t i = 0; i < n; ++i) {
    const double w = f.w[i];
    const std::complex<double> c(kp, -ki / w);
    const double lm = f.log_mag[i] + std::log(std::abs(c));
    const double ph = f.phase[i] + std::atan2(-ki / w, kp);
    const double t = have_bw ? 0.0 : closed(lm, ph);
    if (i == 0) {
      // |T(0)| as solvers::bandwidth takes it: 1 with the integrator (or a plant's), else
      // L(0)/(1 + L(0)).
      const double p0 = f.h.dc_gain();
      t_ref = (ki > 0 || std::isinf(p0)) ? 1.0 : std::abs(kp * p0 / (1.0 + kp * p0));
      if (t < t_ref * std::pow(10.0, -3.0 / 20)) {  // below the grid: at least this slow
        have_bw = true;
        r.rise = kLn9 / w;
      }
    } else {
      const double wa = f.w[i - 1];
      if ((prev_lm > 0) != (lm > 0)) {  // gain crossover
        const double wx = refine(
            [&](double x) {
              double a, b;
              loop_at(f, kp, ki, x, a, b);
              return a;
            },
            wa, w);
        double a, phx;
        loop_at(f, kp, ki, wx, a, phx);
        double m = std::fmod(phx + pi, 2 * pi);  // 180 + arg L wrapped to (-180, 180]
        if (m <= -pi) m += 2 * pi;
        if (m > pi) m -= 2 * pi;
        r.pm_deg = std::min(r.pm_deg, units::rad_to_deg(m));
      }
      // Phase crossovers: arg L through an odd multiple of -180 deg.
      const double k0 = std::floor((prev_ph + pi) / (2 * pi)),
                   k1 = std::floor((ph + pi) / (2 * pi));
      if (k0 != k1) {
        const double target = 2 * pi * std::max(k0, k1) - pi;
        const double wx = refine(
            [&](double x) {
              double a, b;
              loop_at(f, kp, ki, x, a, b);
              return b - target;
            },
            wa, w);
        double lmx, b;
        loop_at(f, kp, ki, wx, lmx, b);
        r.gm_db = std::min(r.gm_db, -20.0 * lmx / std::log(10.0));
      }
      const double level = t_ref * std::pow(10.0, -3.0 / 20);  // as solvers::bandwidth
      if (!have_bw && t < level) {
        have_bw = true;
        const double wx = refine(
            [&](double x) {
              double a, b;
              loop_at(f, kp, ki, x, a, b);
              return closed(a, b) - level;
            },
            wa, w);
        r.rise = kLn9 / wx;  // 7.13-7.14
      }
    }
    prev_lm = lm;
    prev_ph = ph;
  }
  r.stable = closed_loop_stable(f.loop->plant, kp, ki);
  return r;
}

// The candidate's score; with `best` given, stops as soon as the candidate cannot beat it
// (returns a violation of +inf then). `first`: the loop to look at first (the best's binding).
Score score(const std::vector<FastLoop>& loops, double kp, double ki, const PiTuningOptions& o,
            const Score* best = nullptr, int first = 0) {
  Score s;
  s.rise = 0;
  s.slack = kInf;
  const std::size_t n = loops.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = (k + static_cast<std::size_t>(std::max(first, 0))) % n;
    const FastResult r = fast_assess(loops[i], kp, ki);
    const double gs = (r.gm_db - o.gain_margin_db_min) / o.gain_margin_db_min;
    const double ps = (r.pm_deg - o.phase_margin_deg_min) / o.phase_margin_deg_min;
    double sl = std::min(gs, ps);
    if (!r.stable) sl = std::min(sl, -10.0);
    if (sl < s.slack) {
      s.slack = sl;
      s.worst_loop = static_cast<int>(i);
    }
    s.rise = std::max(s.rise, r.rise);
    if (best) {
      const bool worse =
          best->violation == 0
              ? (s.slack < 0 || std::max(s.rise, o.target_rise_s) >
                                    std::max(best->rise, o.target_rise_s) * (1 + 1e-9))
              : -s.slack > best->violation;
      if (worse) {
        s.violation = kInf;
        return s;
      }
    }
  }
  s.violation = std::max(0.0, -s.slack);
  return s;
}

// a better than b.
bool better(const Score& a, const Score& b, double target) {
  if ((a.violation > 0) != (b.violation > 0)) return a.violation == 0;
  if (a.violation > 0) return a.violation < b.violation;
  const double ra = std::max(a.rise, target), rb = std::max(b.rise, target);
  if (std::abs(ra - rb) > 1e-9 * std::max(ra, rb)) return ra < rb;
  return a.slack > b.slack;
}

}  // namespace

const char* tuning_model_name(TuningModel m) {
  return m == TuningModel::kText ? "text" : "linearised";
}

LoopAssessment assess_pi(const TuningLoop& loop, double kp, double ki, const PiTuningOptions& o) {
  LoopAssessment a;
  a.label = loop.label;
  a.edge = loop.edge;
  a.speed_rpm = loop.speed_rpm;
  a.p_ref_bar = loop.p_ref_bar;
  const TransferFunction c = ki > 0 ? TransferFunction::pi(kp, ki) : TransferFunction::gain(kp);
  const TransferFunction L = c * loop.plant;
  const FrequencyResponse h(L);
  const solvers::Margins mg = solvers::margins(h);
  if (const auto pm = mg.min_phase_margin()) {
    a.phase_margin_deg = pm->phase_margin_deg;
    a.crossover_hz = pm->omega / (2 * units::kPi);
  }
  if (const auto gm = mg.min_gain_margin()) {
    a.gain_margin_db = 20 * std::log10(gm->gain_margin);
    a.phase_crossover_hz = gm->omega / (2 * units::kPi);
  }
  const TransferFunction T = L.feedback();
  a.closed_loop_stable = true;
  for (const auto& p : solvers::poles(T))
    if (!(p.real() < 0)) a.closed_loop_stable = false;
  if (a.closed_loop_stable) {
    const FrequencyResponse ht(T);
    if (const auto bw = solvers::bandwidth(ht)) {
      a.bandwidth_hz = *bw / (2 * units::kPi);
      a.rise_time_s = kLn9 / *bw;  // 7.13-7.14
    }
    try {
      a.step_rise_s = solvers::rise_time(solvers::StepResponse(T));
    } catch (const InputError&) {
      a.step_rise_s = kNaN;
    }
  }
  a.meets = a.closed_loop_stable && a.gain_margin_db >= o.gain_margin_db_min - 1e-9 &&
            a.phase_margin_deg >= o.phase_margin_deg_min - 1e-9;
  return a;
}

PiTuning tune_pi(const std::vector<TuningLoop>& loops, const PiTuningOptions& o) {
  if (loops.empty()) throw InputError("pi tuning", "no loop to tune (no operating point)");
  if (!(o.kp_min > 0 && o.kp_max >= o.kp_min))
    throw InputError("pi tuning", "the K_p box needs 0 < kp_min <= kp_max");
  const bool p_only = o.ki_max == 0;
  if (!p_only && !(o.ki_min > 0 && o.ki_max >= o.ki_min))
    throw InputError("pi tuning", "the K_i box needs 0 < ki_min <= ki_max (or ki_max = 0)");
  if (o.grid < 3 || o.zooms < 0) throw InputError("pi tuning", "grid >= 3 and zooms >= 0");
  std::vector<FastLoop> fast;
  fast.reserve(loops.size());
  for (const TuningLoop& l : loops) fast.emplace_back(l);

  const double x0 = std::log10(o.kp_min), x1 = std::log10(o.kp_max);
  const double y0 = p_only ? 0 : std::log10(o.ki_min), y1 = p_only ? 0 : std::log10(o.ki_max);
  PiTuning t;
  bool have_best = false;
  Score best;
  best.violation = kInf;
  auto eval = [&](double x, double y) {
    ++t.evaluations;
    return score(fast, std::pow(10.0, x), p_only ? 0.0 : std::pow(10.0, y), o,
                 have_best ? &best : nullptr, best.worst_loop);
  };
  double bx = x0, by = y0;
  const int ny = p_only ? 1 : o.grid;
  for (int i = 0; i < o.grid; ++i)
    for (int j = 0; j < ny; ++j) {
      const double x = x0 + (x1 - x0) * i / (o.grid - 1);
      const double y = p_only ? 0 : y0 + (y1 - y0) * j / (o.grid - 1);
      const Score s = eval(x, y);
      if (!have_best || better(s, best, o.target_rise_s))
        best = s, bx = x, by = y, have_best = true;
    }
  double dx = (x1 - x0) / (o.grid - 1), dy = p_only ? 0 : (y1 - y0) / (o.grid - 1);
  for (int z = 0; z < o.zooms; ++z) {
    dx /= 2;
    dy /= 2;
    const double cx = bx, cy = by;
    for (int i = -2; i <= 2; ++i)
      for (int j = p_only ? 0 : -2; j <= (p_only ? 0 : 2); ++j) {
        if (i == 0 && j == 0) continue;
        const double x = std::clamp(cx + i * dx, x0, x1), y = std::clamp(cy + j * dy, y0, y1);
        const Score s = eval(x, y);
        if (better(s, best, o.target_rise_s)) best = s, bx = x, by = y;
      }
  }
  t.kp = std::pow(10.0, bx);
  t.ki = p_only ? 0.0 : std::pow(10.0, by);
  t.target_rise_s = o.target_rise_s;
  t.feasible = true;
  t.rise_time_s = 0;
  double least = kInf;
  for (const TuningLoop& l : loops) {
    LoopAssessment a = assess_pi(l, t.kp, t.ki, o);
    t.feasible = t.feasible && a.meets;
    t.rise_time_s = std::max(t.rise_time_s, a.rise_time_s);
    const double sl =
        std::min((a.gain_margin_db - o.gain_margin_db_min) / o.gain_margin_db_min,
                 (a.phase_margin_deg - o.phase_margin_deg_min) / o.phase_margin_deg_min);
    if (sl < least) least = sl, t.binding = a.label + (a.edge.empty() ? "" : " " + a.edge);
    t.loops.push_back(std::move(a));
  }
  t.target_met = t.feasible && t.rise_time_s <= o.target_rise_s * (1 + 1e-6);
  return t;
}

// --- the system's loops ---------------------------------------------------------------------

TuningPoint cycle_tuning_point(const DutyCycle& c, double t) {
  TuningPoint p;
  p.t_s = t;
  p.speed_rpm = units::rad_per_s_to_rpm(c.value(Column::kSpeed, t));
  p.p_ref_bar = units::pa_to_bar(c.value(Column::kPRef, t));
  p.loop.temperature_C = c.meta.temperature_C;
  p.loop.air_fraction = c.meta.air_fraction;
  p.loop.p_tank_abs_Pa = c.meta.p_tank_abs_Pa;
  if (c.has(Column::kLoadA)) p.loop.load_a = c.value(Column::kLoadA, t);
  if (c.has(Column::kLoadB)) p.loop.load_b = c.value(Column::kLoadB, t);
  p.flow_demand = c.flow_demand() && c.value(Column::kQDemand, t) > 0;
  return p;
}

std::vector<TuningPoint> cycle_tuning_points(const DutyCycle& c) {
  std::vector<double> times;
  const double eps = 1e-6;
  for (const CycleEvent& e : c.events) {
    times.push_back(std::max(c.t_begin(), e.t_start_s - eps));
    times.push_back(std::min(c.t_end(), e.t_end_s - eps));
  }
  std::sort(times.begin(), times.end());
  std::vector<TuningPoint> out;
  for (double t : times) {
    const TuningPoint p = cycle_tuning_point(c, t);
    auto same = [&](const TuningPoint& q) {
      auto eq = [](double a, double b) {
        return (std::isnan(a) && std::isnan(b)) || std::abs(a - b) <= 1e-9 * (1 + std::abs(a));
      };
      return eq(q.speed_rpm, p.speed_rpm) && eq(q.p_ref_bar, p.p_ref_bar) &&
             eq(q.loop.load_a, p.loop.load_a) && eq(q.loop.load_b, p.loop.load_b) &&
             q.flow_demand == p.flow_demand;
    };
    if (std::none_of(out.begin(), out.end(), same)) out.push_back(p);
  }
  return out;
}

TransferFunction linearised_plant(const PiLoopModel& m) {
  return m.valve_tf * m.plant_tf * (m.k_deadband / units::kPaPerBar);
}

TransferFunction text_plant(const DutySystem& sys, double speed_rpm, double p_ref_bar,
                            const PiLoopOptions& o, double dp_nominal_Pa) {
  const PiLoopPoint pt = pi_loop_point(sys, speed_rpm, p_ref_bar, o);
  const engine::AdjustmentSystem& adj = sys.pump->adjustment;
  // kbar: the mean of the 6.7 spring rate over the stator's travel.
  const double b0 = sys.pump->geometry.beta_min, b1 = sys.pump->geometry.beta_max;
  double kbar = 0;
  const int n = 200;
  for (int i = 0; i < n; ++i) kbar += adj.spring.rate(b0 + (b1 - b0) * (i + 0.5) / n) / n;
  const double cs = adj.C_S / adj.I_S, w2 = adj.b_L * adj.b_L * kbar / adj.I_S;
  // 8.21: beta*/Q_D*.
  const TransferFunction stator({1.0 / adj.dVD_dbeta, cs / adj.dVD_dbeta}, {1.0, cs, w2}, "8.21");
  // 8.22: Q_D*/x_v*.
  const double kq = -sys.valve.area * std::sqrt(2.0 * dp_nominal_Pa / pt.rho);
  // p_A per beta along the load line at the point (8.15 with 8.19).
  const DeliverySolution d =
      solve_delivery_pressure(*sys.surrogates, pt.omega, pt.beta, pt.load_a, pt.load_b, pt.p_a);
  if (!d.ok) throw SolverError(sys.where + ": pi tuning: no p_A solves 8.15 at the point");
  return small_signal_tf(sys.valve) * stator * (kq * d.dp_dbeta / units::kPaPerBar);
}

std::vector<TuningLoop> pi_tuning_loops(const DutySystem& sys, const std::vector<TuningPoint>& pts,
                                        TuningModel model, std::vector<SkippedPoint>* skipped) {
  std::vector<TuningLoop> out;
  for (const TuningPoint& p : pts) {
    const std::string at = fmt(p.speed_rpm) + " rpm " + fmt(p.p_ref_bar) + " bar";
    try {
      if (p.flow_demand)
        throw InputError(sys.where, "the cycle draws a flow demand at t = " + fmt(p.t_s) +
                                        " s: no load law to linearise about");
      const PiLoopPoint pt = pi_loop_point(sys, p.speed_rpm, p.p_ref_bar, p.loop);
      const std::string lab = at + " (t " + fmt(p.t_s) + " s)";
      if (model == TuningModel::kText) {
        out.push_back({lab, text_plant(sys, p.speed_rpm, p.p_ref_bar, p.loop), p.speed_rpm,
                       p.p_ref_bar, "text"});
        continue;
      }
      const std::vector<MeteringEdge> edges =
          pt.x_v0 != 0.0 ? std::vector<MeteringEdge>{MeteringEdge::kOpen}
                         : std::vector<MeteringEdge>{MeteringEdge::kFill, MeteringEdge::kDrain};
      for (MeteringEdge e : edges) {
        const PiLoopModel m = pi_loop_model(sys, p.speed_rpm, p.p_ref_bar, e, p.loop);
        if (m.k_x == 0.0) continue;  // no flow gain on this edge (p_D at tank): no loop to tune
        out.push_back({lab, linearised_plant(m), p.speed_rpm, p.p_ref_bar, metering_edge_name(e)});
      }
    } catch (const InputError& e) {
      if (!skipped) throw;
      skipped->push_back({p.t_s, p.speed_rpm, p.p_ref_bar, e.what()});
    }
  }
  return out;
}

PiTuning tune_system_pi(const DutySystem& sys, const std::vector<TuningPoint>& pts,
                        TuningModel model, const PiTuningOptions& o) {
  std::vector<SkippedPoint> skipped;
  const std::vector<TuningLoop> loops = pi_tuning_loops(sys, pts, model, &skipped);
  if (loops.empty())
    throw InputError(sys.where, "pi tuning: none of the " + std::to_string(pts.size()) +
                                    " operating points has a steady state to linearise about" +
                                    (skipped.empty() ? "" : " (first: " + skipped[0].reason + ")"));
  PiTuning t = tune_pi(loops, o);
  t.model = model;
  t.skipped = std::move(skipped);
  return t;
}

PiTuning tune_system_pi(const DutySystem& sys, const DutyCycle& cycle, TuningModel model,
                        const PiTuningOptions& o) {
  if (cycle.events.empty())
    throw InputError(cycle.meta.name, "pi tuning: the cycle has no events to take points from");
  return tune_system_pi(sys, cycle_tuning_points(cycle), model, o);
}

}  // namespace vdvp::control

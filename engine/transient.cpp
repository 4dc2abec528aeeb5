#include "engine/transient.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/error.hpp"

namespace vdvp::engine {

std::string TransientOptions::IsValid() const {
  if (!std::isfinite(t0)) return "t0 must be finite";
  if (!(t_end > t0)) return "t_end must exceed t0";
  if (!(dt_out > 0) || !((t_end - t0) / dt_out < 1e8))
    return "dt_out must be > 0 and give at most 1e8 samples";
  if (max_steps < 1) return "max_steps must be >= 1";
  return "";
}

TransientResult run_transient(System& sys, const TransientOptions& o, std::vector<double> y0,
                              const std::function<void(double, const double*)>& on_sample) {
  if (const std::string e = o.IsValid(); !e.empty()) throw InputError("transient run", e);
  const auto start = std::chrono::steady_clock::now();
  const int n = sys.size();
  if (y0.empty()) {
    y0.assign(n, 0.0);
    sys.initial_state(y0.data());
  }
  if (static_cast<int>(y0.size()) != n)
    throw InputError("transient run", "initial state has " + std::to_string(y0.size()) +
                                          " entries, the system " + std::to_string(n));
  std::vector<int> idx;
  TransientResult r;
  for (const auto& s : o.outputs) {
    idx.push_back(sys.signal(s));
    r.names.push_back(s);
  }
  r.values.assign(idx.size(), {});
  solvers::OdeOptions oo = o.ode;
  if (o.system_tolerances) oo.atol = sys.abs_tolerances();
  solvers::CvodeIntegrator cv(sys, oo);
  cv.reset(o.t0, y0.data());
  std::vector<double> stops;
  for (double ts : o.stop_times)
    if (ts > o.t0 && ts < o.t_end) stops.push_back(ts);
  std::sort(stops.begin(), stops.end());
  stops.erase(std::unique(stops.begin(), stops.end()), stops.end());
  auto next_stop = stops.begin();
  cv.set_stop_time(next_stop != stops.end() ? *next_stop : o.t_end);
  std::vector<double> y(n);
  auto record = [&](double t) {
    if (t == o.t0)
      y = y0;  // no step taken yet: nothing to interpolate
    else
      cv.interpolate(t, y.data());
    if (on_sample) on_sample(t, y.data());
    r.t.push_back(t);
    if (!idx.empty()) {
      if (!sys.observe(t, y.data()))
        throw SolverError("non-finite output " + sys.non_finite_signal() +
                          " at t = " + std::to_string(t) + " s");
      for (size_t k = 0; k < idx.size(); ++k) r.values[k].push_back(sys.value(idx[k]));
    }
  };
  record(o.t0);
  const long n_out = static_cast<long>(std::floor((o.t_end - o.t0) / o.dt_out + 1e-9));
  auto sample_time = [&](long k) { return k <= n_out ? o.t0 + k * o.dt_out : o.t_end; };
  // The end time is a sample of its own unless the grid already ends there.
  auto last_is_duplicate = [&](long k) {
    return k == n_out + 1 &&
           sample_time(k) - r.t.back() <= 1e-12 * std::max(1.0, std::abs(sample_time(k)));
  };
  long k = 1;
  while (k <= n_out + 1 && !last_is_duplicate(k)) {
    const double t = sample_time(k);
    if (cv.time() >= t) {
      record(t);
      ++k;
      continue;
    }
    if (cv.terminated()) {
      record(cv.time());
      r.terminated = true;
      break;
    }
    const double stop = next_stop != stops.end() ? *next_stop : o.t_end;
    cv.one_step(stop);
    if (cv.steps() > o.max_steps)
      throw SolverError("step budget of " + std::to_string(o.max_steps) +
                        " steps exhausted at t = " + std::to_string(cv.time()) + " s");
    if (next_stop != stops.end() && cv.time() >= stop && !cv.terminated()) {
      // Samples up to the jump interpolate in the step that ended on it, before the restart.
      for (; k <= n_out + 1 && !last_is_duplicate(k) && sample_time(k) <= cv.time(); ++k)
        record(sample_time(k));
      cv.reinit(cv.time(), cv.state());  // the input jumps here: a new initial-value problem
      ++next_stop;
      cv.set_stop_time(next_stop != stops.end() ? *next_stop : o.t_end);
    }
  }
  r.events = cv.event_log();
  r.events_dropped = cv.events_dropped();
  r.solver = cv.stats();
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace vdvp::engine

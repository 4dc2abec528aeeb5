#pragma once
// The transient driver: a composed system (or any solvers::OdeSystem) over a time span, outputs
// sampled at a fixed interval, events located and logged. Inputs are components of the system
// (time tables, sources). The periodic-steady-state driver of the full model is engine/simulate.
#include <functional>
#include <string>
#include <vector>

#include "engine/system.hpp"
#include "solvers/ode.hpp"

namespace vdvp::engine {

struct TransientOptions {
  double t0 = 0.0;
  double t_end = 0.0;                // > t0
  double dt_out = 1e-3;              // output interval [s]
  std::vector<std::string> outputs;  // signals to record ("component.name"); empty: none
  solvers::OdeOptions ode;
  bool system_tolerances = true;  // atol from the system's states (else ode.atol)
  long max_steps = 5000000;       // whole-run step budget
  // Times where an exogenous input jumps (a held reference, a load segment): the integrator
  // stops exactly there and restarts, so no step straddles the jump. Sorted or not.
  std::vector<double> stop_times;
  std::string IsValid() const;  // "" when valid
};

struct TransientResult {
  std::vector<double> t;                    // sample times, t0 + k dt_out (and an end time)
  std::vector<std::string> names;           // recorded signals
  std::vector<std::vector<double>> values;  // values[signal][sample]
  std::vector<solvers::EventRecord> events;
  long events_dropped = 0;
  bool terminated = false;  // a terminal event ended the run before t_end
  solvers::OdeStats solver;
  double wall_time_s = 0;
};

// Runs `sys` from y0 (empty: sys.initial_state) and records `outputs` at every sample; `on_sample`
// (optional) sees every sampled state, e.g. to check a physical range.
TransientResult run_transient(System& sys, const TransientOptions& o, std::vector<double> y0 = {},
                              const std::function<void(double, const double*)>& on_sample = {});

}  // namespace vdvp::engine

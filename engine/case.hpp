#pragma once
// One simulation case: a pump, an operating point and the model options (Sec. 3.8 outlet
// variants, Ch. 6 stator modes, solver and run settings). SI inside.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "engine/geometry_tables.hpp"
#include "engine/pump.hpp"

namespace vdvp::engine {

struct OperatingPoint {
  double speed_rpm = 1500;
  double omega = 0;      // shaft speed [rad/s]
  double p_out = 5.2e5;  // outlet pressure, gauge [Pa]
  double beta = 0;       // stator angle [rad] (locked value, or initial value when free)
  double temperature_C = 40;
  double air_fraction = 0.0;
};

// A pressure relief valve on the outlet line: closed below p_crack, its opening x grows linearly
// to fully open at p_full, where it passes q_full; the flow is an orifice of opening x,
// q = q_full x sqrt((p - p_tank) / (p_full - p_tank)). tau > 0: the poppet follows with a
// first-order lag.
struct ReliefValve {
  double p_crack = 0;  // gauge [Pa]
  double p_full = 0;   // gauge [Pa]
  double q_full = 0;   // [m^3/s]
  double tau = 0;      // [s]
};

// An outlet line between the load orifice and the load: a volume with the oil and air
// compliance of the case, optionally a relief valve.
struct OutletLine {
  double volume = 0;  // [m^3]
  bool has_relief = false;
  ReliefValve relief;
};

struct OutletModel {
  // kFixedPressure: p_A = p_out through A_load (3.24); kLoadLine: p_A = R_Line Q_A (3.25);
  // kImpedance: p_A = a Q_A^2 + b Q_A (8.23). Gauge pressures.
  enum class Kind { kFixedPressure, kLoadLine, kImpedance, kLine };
  Kind kind = Kind::kFixedPressure;
  double a = 0;  // Pa/(m^3/s)^2
  double b = 0;  // Pa/(m^3/s)
  // kLine: the load behind the line is `load_kind` with a and b above.
  Kind load_kind = Kind::kFixedPressure;
  OutletLine line;
};

// Piecewise-linear table of (t [s], value [SI]); held constant outside its range.
struct TimeTable {
  std::vector<double> t, v;
  double at(double time) const;
  bool empty() const { return t.empty(); }
};

struct StatorMode {
  // kLocked: beta fixed (Sec. 8.2.2 DOE); kFreePressure: p_D(t) given; kFreeFlow: Q_D(t) given
  // and the control chamber pressure follows (6.8).
  enum class Kind { kLocked, kFreePressure, kFreeFlow };
  Kind kind = Kind::kLocked;
  TimeTable drive;  // gauge Pa for kFreePressure, m^3/s for kFreeFlow
  double p_D0 = 0;  // initial control pressure for kFreeFlow, gauge [Pa]
};

// How an orifice flow enters the volumes on its two sides (Sec. 3.5, 3.7). kText: the same
// volume flow in both, each at its own density, as (3.1) with (3.19-3.20) print it: mass is not
// conserved where the pressures differ (0.35-1.9 %). kUpstream: the flow carries the upstream
// density (the density of the 3.21 bulk modulus, d ln rho / dp = 1 / K_mix), so the receiving
// volume gains the mass the other loses. README "Orifice density".
enum class OrificeDensity { kUpstream, kText };

struct SolverSettings {
  double rtol = 1e-5;          // measured: mean Q_A, M_1 within 0.1 % of 100x tighter (benchmark)
  double atol_pressure = 5.0;  // Pa
  double max_step_deg = 2.0;   // shaft degrees
  int max_order = 5;
  bool analytic_jacobian = true;
  OrificeDensity orifice_density = OrificeDensity::kUpstream;
};

struct RunSettings {
  // Simulated revolutions before the steady test may stop the run. The test compares means over
  // a one-revolution window moved in eighths of a revolution, so it can stop at 1.25 (engine/
  // simulate.cpp); a higher value forces a longer run.
  int min_revolutions = 1;
  int max_revolutions = 60;
  // Steady when the change of the one-revolution means of Q_A and M_1 over a window step, plus
  // its extrapolated remainder, is below this (relative; engine/simulate.cpp).
  double steady_tol = 1e-3;
  int average_revolutions = 3;  // results are means over up to this many last revolutions, as
                                // many as fit after the first

  double duration_s = 0;         // free stator: simulate this long (0: until steady)
  double output_dphi_deg = 0.5;  // profile and time-series resolution
  long max_steps = 3000000;      // integrator step budget for the whole run
  double max_wall_s = 600;       // wall-time budget; a run past it is a run failure (exit 3)
  TableOptions tables;
};

struct Case {
  std::shared_ptr<const Pump> pump;
  OperatingPoint op;
  OutletModel outlet;
  StatorMode stator;
  SolverSettings solver;
  RunSettings run;
  std::string where;  // file name for messages
};

// Reading a case file: engine/io/case_io.hpp.

// Model version: part of every result key; bump when results of the same input change.
inline constexpr const char* kModelVersion = "vdvp-full-3";

}  // namespace vdvp::engine

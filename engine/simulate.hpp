#pragma once
// Runs one case of the full model: revolution by revolution until periodic steady state (locked
// stator) or for a given duration (free stator), sampling at fixed shaft-angle steps.
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/case.hpp"
#include "engine/full_model.hpp"
#include "solvers/ode.hpp"

namespace vdvp::engine {

struct SignalStats {
  double mean = 0, amplitude = 0, frequency_hz = 0;  // amplitude = half peak-to-peak
};

struct SimulationResult {
  // Per-revolution statistics over the last revolution.
  SignalStats q_a, m_1;
  // m_p_mean: energy-consistent torque; m_p_text_mean: (3.41) as printed (Table 2 comparison).
  double m_dc_mean = 0, m_vo_mean = 0, m_p_mean = 0, m_p_text_mean = 0;
  double p_hp_mean = 0, p_lp_mean = 0, p_a_mean = 0;
  double q_in_mean = 0, q_delivery_mean = 0, q_suction_mean = 0, q_floor_mean = 0, q_kin_mean = 0;
  double p_d_mean = 0;  // gauge; locked stator: the p_D that holds it (8.2)
  // Validity monitors over the last revolution's samples: the largest share of the revolution
  // any one DC spends at the Sec. 5.3 floor (p <= p_floor + floor_band, where the make-up source
  // acts), and the highest delivery-side pressure (any DC or the delivery port) [Pa abs].
  double dc_floor_share = 0;
  double p_peak = 0;
  double beta_mean = 0, beta_final = 0;
  double displacement = 0;   // geometric displacement at the mean beta [m^3/rev]
  double q_theoretical = 0;  // n V_p [m^3/s]
  // Mass flows over the density at tank pressure, from the tank, to the outlet, floor make-up.
  double mass_in_mean = 0, mass_out_mean = 0, mass_floor_mean = 0;
  // Change of the mass stored in the DCs and ports over the averaging window, per second (over
  // the tank density): the balance's storage term, ~0 once periodic.
  double mass_stored_rate = 0;
  double eta_v = 0, eta_t = 0, eta_m = 0;  // (5.2)-(5.4) with m_p_mean
  double eta_t_text = 0, eta_m_text = 0;   // (5.3)-(5.4) with m_p_text_mean
  double stator_natural_hz = 0;            // with the vane and oil inertia (see scalars)
  // Simulated time in shaft revolutions. The steady test moves a one-revolution window in
  // eighths of a revolution, so a run may end between whole revolutions (e.g. 1.625).
  double revolutions = 0;
  bool steady = false;
  // Relative change of the steady-state monitors' window means over the last window step plus its
  // extrapolated remainder (the steady test's error estimate).
  double last_change = 0;
  std::vector<double> final_state;      // the state at the end of the run (WarmStart)
  std::vector<double> final_pressures;  // its DC and port pressures (FullPumpModel::pressures)
  solvers::OdeStats solver;
  double wall_time_s = 0;
  double table_build_s = 0;
  std::vector<Observables> last_revolution;  // samples, ordered by the profile angle
  std::vector<double> profile_phi_deg;       // DC 1 angle measured CW from its ODC at beta_max
  std::vector<Observables> timeseries;       // every sample, when requested

  // Contract scalars (DESIGN.md "Interface contract") in engineering units.
  std::vector<std::pair<std::string, double>> scalars(const Case& c) const;
};

// The state a finished run ended in (at a whole revolution, so at shaft angle 0) and the
// operating point it ran at: a starting point for a neighbouring case.
struct WarmStart {
  std::vector<double> state;
  std::vector<double> pressures;  // SimulationResult::final_pressures
  OperatingPoint op;
};

struct SimulateOptions {
  bool keep_timeseries = false;
  // Start from a finished case instead of the port pressures (FullPumpModel::initial_state):
  // its pressures shifted to this case's outlet pressure. Ignored unless its state has this
  // model's size and the stator locked (a free one starts from its given beta). Results then
  // depend on the source case, within the steady tolerance.
  std::optional<WarmStart> warm_start;
};

// Tables for a case: the two beta rows around a locked stator, the whole stroke for a free one.
std::shared_ptr<const GeometryTables> build_geometry_tables(const Case& c);
// Area files generated from the port plate at kAreaLevels (or the pump's CSV area file).
std::shared_ptr<const AreaTable> build_area_table(const Pump& p, const TableOptions& o);

SimulationResult simulate(const Case& c, const SimulateOptions& opt = {},
                          std::shared_ptr<const GeometryTables> geo = nullptr,
                          std::shared_ptr<const AreaTable> areas = nullptr);

// Dominant non-zero harmonic of a uniformly sampled periodic signal: returns its index k
// (frequency = k / period).
int dominant_harmonic(const std::vector<double>& x);

}  // namespace vdvp::engine

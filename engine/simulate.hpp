#pragma once
// Runs one case of the full model: revolution by revolution until periodic steady state (locked
// stator) or for a given duration (free stator), sampling at fixed shaft-angle steps.
#include <memory>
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
  double m_dc_mean = 0, m_vo_mean = 0, m_p_mean = 0, m_p_energy_mean = 0;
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
  double eta_v = 0, eta_t = 0, eta_m = 0, eta_t_energy = 0;  // (5.2)-(5.4)
  int revolutions = 0;
  bool steady = false;
  double last_change = 0;  // relative change of the steady-state monitors in the last revolution
  solvers::OdeStats solver;
  double wall_time_s = 0;
  double table_build_s = 0;
  std::vector<Observables> last_revolution;  // samples, ordered by the profile angle
  std::vector<double> profile_phi_deg;       // DC 1 angle measured CW from its ODC at beta_max
  std::vector<Observables> timeseries;       // every sample, when requested

  // Contract scalars (DESIGN.md "Interface contract") in engineering units.
  std::vector<std::pair<std::string, double>> scalars(const Case& c) const;
};

struct SimulateOptions {
  bool keep_timeseries = false;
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

#pragma once
// Turning one simulation result into what users and scripts read: the summary JSON of the
// interface contract, and the profile / time-series CSV files.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/case.hpp"
#include "engine/simulate.hpp"

namespace vdvp::studies {

// A validity warning of one result (issue 11): a stable `code` and a message with the figures.
struct ValidityWarning {
  std::string code;     // floor_makeup, not_steady, cavitation, peak_pressure, efficiency_range,
                        // operating_range
  std::string message;  // what was found, with the figure and the limit
};

// The limits (README "Warnings"): floor make-up above 0.5 % of Q_A; a DC at the pressure floor
// over more than 5 % of the revolution; a delivery-side peak above 5x the outlet pressure (at
// least 1 bar gauge); an efficiency outside (0, 1]; a point outside the pump's operating_range;
// a case meant to reach periodic steady state (locked stator, or no duration) that did not.
inline constexpr double kFloorMakeupShare = 0.005;
inline constexpr double kCavitationShare = 0.05;
inline constexpr double kPeakPressureFactor = 5.0;
std::vector<ValidityWarning> validity_warnings(const engine::Case& c,
                                               const engine::SimulationResult& r);
// [{"code": ..., "message": ...}, ...] (an empty array when there are none).
nlohmann::json warnings_json(const std::vector<ValidityWarning>& w);

// Contract keys of `vdvp simulate --json` (DESIGN.md) plus the solver statistics and
// "warnings" (warnings_json of validity_warnings).
// A CSV of rows under the header `cols` (10 significant digits); InputError when it cannot be
// opened.
void write_csv(const std::string& path, const std::vector<std::string>& cols,
               const std::vector<std::vector<double>>& rows);
nlohmann::json summary_json(const engine::Case& c, const engine::SimulationResult& r);
// Human-readable summary for the terminal.
std::string summary_text(const engine::Case& c, const engine::SimulationResult& r);

// Column names and rows of a phi-resolved profile (last revolution) or time series.
std::vector<std::string> sample_columns(int n_dc, bool with_time);
std::vector<double> sample_row(const engine::Observables& o, double phi_deg, bool with_time);
void write_profile_csv(const std::string& path, const engine::SimulationResult& r, int n_dc);
void write_timeseries_csv(const std::string& path, const engine::SimulationResult& r, int n_dc,
                          double theta_max);

}  // namespace vdvp::studies

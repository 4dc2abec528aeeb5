#pragma once
// Turning one simulation result into what users and scripts read: the summary JSON of the
// interface contract, and the profile / time-series CSV files.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/case.hpp"
#include "engine/simulate.hpp"

namespace vdvp::studies {

// Contract keys of `vdvp simulate --json` (DESIGN.md) plus the solver statistics.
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

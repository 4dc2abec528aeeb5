#pragma once
// Duty-cycle files: a CSV of samples (common/csv.hpp) with a JSON sidecar of the same name
// (".json" for ".csv") holding the header, the limits and the events. The format is described in
// studies/cycles/README.md. Every bad input is an InputError (exit 2) naming the file and the line
// (CSV) or the key (JSON): time not strictly increasing, gaps above the header's max_gap_s,
// non-finite values, speeds or reference pressures outside the pump's range, missing or unknown
// columns, units that differ from the column's, unknown interpolation, events outside the cycle or
// not at a step of the column they claim.
#include <string>

#include "control/duty_cycle.hpp"

namespace vdvp::engine {
class PlantSurrogates;
}

namespace vdvp::control {

// The range the cycle's speed and reference pressure must stay in. The pump JSON carries no
// operating range, so it is configured: by default the reference pump's fitted range (the
// simplified plant's DOE box, studies/doe/surrogate.json: 600-5500 rpm, 5-18 bar), or taken
// from a coefficient file's training box with range_from_surrogates().
struct CycleRange {
  double speed_min_rpm = 600, speed_max_rpm = 5500;
  double p_min_bar = 5, p_max_bar = 18;  // gauge
  std::string source = "the reference pump's fitted range (studies/doe/surrogate.json)";
};

// The speed and pressure bounds of the surrogates' training box (unbounded sides keep `fallback`).
CycleRange range_from_surrogates(const engine::PlantSurrogates& s, const std::string& source,
                                 const CycleRange& fallback = {});

struct CycleReadOptions {
  CycleRange range;
  std::string expected_pump;  // when set, the header's "pump" must equal it
};

// The sidecar of a cycle CSV: "x.csv" -> "x.json" (any other name gets ".json" appended).
std::string sidecar_path(const std::string& csv_path);

// Reads FILE.csv and its sidecar into a checked DutyCycle (values in SI).
DutyCycle read_duty_cycle(const std::string& csv_path, const CycleReadOptions& options = {});
// The same from text (tests): `csv_where` and `json_where` name the two sources in messages.
DutyCycle parse_duty_cycle(const std::string& csv_text, const std::string& csv_where,
                           const std::string& json_text, const std::string& json_where,
                           const CycleReadOptions& options = {});

}  // namespace vdvp::control

#pragma once
// Readers of the baseline valve block's inputs (Ch. 7): its controller section
// {"type": "baseline", ...} of a system file and the schedules CSV
// (studies/control/baseline-schedules.csv). InputError names the file and the key or line.
#include <string>

#include "common/csv.hpp"
#include "common/json.hpp"
#include "control/baseline_params.hpp"
#include "control/baseline_schedules.hpp"

namespace vdvp::control {

// The controller section. Keys (all optional but "type"; defaults from the text, see
// BaselineParams): type = "baseline", note, k_a, k1_lpm_per_bar, p_tank_abs_bar,
// switch_gain_per_bar, delay_s, g2_hz, g2_zeta, g3a_hz, g3a_zeta, g3b_hz, g3b_zeta, g3f_hz,
// gf_hz, g1_hz, g1_zeta, g1_pole_hz, cmd_source ("p_ref" | "cycle_cmd"), schedules (CSV path,
// relative to base_dir; default "baseline-schedules.csv"), schedule_set ("pump_on" | "pump_off").
BaselineParams parse_baseline_params(const JsonReader& r, const std::string& base_dir);

// Columns (any order, a '#' comment block above the header): p_abs_bar (strictly increasing,
// spanning at least 5..18 bar), k2, k3a, k3b_bar_per_v, k_o_bar, k3a_pump_off,
// k3b_pump_off_bar_per_v; optional provenance columns p_d_hold_abs_bar, q_se_d_lpm (read, not
// used). Gains must be > 0 (K3B >= 0).
BaselineSchedules baseline_schedules_from_csv(const CsvTable& t);
BaselineSchedules read_baseline_schedules(const std::string& path);
// The schedules as that CSV, `comment` (lines without '#') written as the header comment. The
// provenance columns are written when `inputs` is given.
std::string baseline_schedules_csv(const BaselineSchedules& s, const std::string& comment,
                                   const ReconstructionInputs* inputs = nullptr);

}  // namespace vdvp::control

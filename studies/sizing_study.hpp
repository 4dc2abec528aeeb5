#pragma once
// The valve-sizing study file (issue 10 items 3-6): which control system and cycle, the decision
// variables with their bounds, the objective, the constraints, the scenarios and the optimiser's
// settings. Strict JSON, the unit in every key; the schema with an example is in
// studies/sizing/README.md.
//
//   {"name": "reference", "system": "../control/pi-20hz.json",
//    "cycle": "../cycles/transmission.csv", "plant": "simplified",
//    "windows": [{"from_s": 8.0, "to_s": 13.1}, ...],      // default: the whole cycle
//    "decision": {"rated_flow_lpm_at_5bar": {"min": 2, "max": 60},
//                 "bandwidth_hz": {"min": 5, "max": 120},  // small-signal spool f (8.6)
//                 "slew_limit_strokes_per_s": {"min": 60, "max": 760},  // optional
//                 "kp": {...}, "ki_per_s": {...}},         // optional PI gains
//    "pi_tuning": {"target_ms": 20},                      // or: PI retuned per candidate
//    "objective": {"type": "lexicographic"} | {"type": "cost", "q0_lpm": 25, "f0_hz": 20,
//                 "a": 1, "b": 1} | {"type": "catalogue", "file": "catalogue.csv"},
//    "constraints": {...}, "scenarios": {...}, "optimiser": {...}, "curves": {...},
//    "verify_full_model": true}
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace vdvp::studies {

struct SizingBounds {
  double lo = 0, hi = 0;
  bool fixed() const { return lo == hi; }
};

enum class SizingObjective { kLexicographic, kCost, kCatalogue };
const char* objective_name(SizingObjective o);  // "lexicographic", "cost", "catalogue"

// One row of a valve catalogue (CSV columns name, rated_flow_lpm_at_5bar, bandwidth_hz,
// slew_limit_strokes_per_s (0: none), provenance).
struct CatalogueValve {
  std::string name, provenance;
  double rated_flow_lpm_at_5bar = 0, bandwidth_hz = 0, slew_limit_strokes_per_s = 0;
};

struct SizingConstraints {
  bool event_targets = true;  // rise time, delay and overshoot from the cycle's events
  // The events (indices into the cycle's events table) whose targets are constraints; empty:
  // every event. A target no valve can meet (the pump's own limits) is left out here, stated.
  std::vector<int> events;
  double max_time_outside_band_s = 0;  // tracking band of the cycle's limits (steady windows)
  double max_time_below_floor_s = 0;   // pressure floor of the cycle's limits
  // No sustained oscillation: the largest 0.5 s RMS of the band-passed p_A (issue 9,
  // oscillation_peak_rms_bar) at most this [bar]; unset: not constrained.
  std::optional<double> oscillation_rms_bar_max;
  // Linearised PI loop margins (control/pi_loop); unset: not constrained.
  std::optional<double> gain_margin_db_min, phase_margin_deg_min;
  // Static bound Q_N >= margin * requirement (control/flow_gain, 8.1-8.4); 0: not constrained.
  double flow_gain_margin = 0;
};

struct SizingOptimiser {
  uint64_t seed = 1;
  int batch_size = 16;                  // stage 1: LHS points through the batch engine
  std::string global = "bisection";     // stage 2: "bisection" or an NLopt GN_/LN_ name
  std::string polish = "LN_COBYLA";     // stage 3: an NLopt LN_ name or "none"
  int max_evaluations = 200;            // candidates, all stages
  double flow_tolerance_lpm = 0.5;      // bisection / polish resolution on Q_N
  double bandwidth_tolerance_hz = 1.0;  // on the small-signal bandwidth
};

struct SizingCurves {
  int flow_points = 5;       // least bandwidth against flow gain
  int bandwidth_points = 5;  // response time against bandwidth at the chosen flow gain
};

// "pi_tuning": retune the PI per candidate valve by the text's procedure (control/pi_tuning.hpp)
// at the constrained reference steps' operating points, with the constraints' margins (6 dB /
// 45 deg when unset): the gains depend on the valve, so each candidate runs with its own.
// Excludes "decision.kp" / "decision.ki_per_s".
struct SizingPiTuning {
  double target_ms = 20;
  // The reference steps (indices into the cycle's events, p_ref steps) whose points the gains
  // are tuned at; empty: every constrained reference step. The margin constraints still hold at
  // every constrained step, so a loop tuned at fewer points must keep its margins elsewhere too.
  std::vector<int> events;
};

struct SizingStudy {
  std::string path, name, description;
  nlohmann::json base_duty;  // {"system", "cycle", "plant"} as the duty evaluator takes it
  // The simplified plant's 7/rev ripple for the sizing runs (control/simplified_plant.hpp
  // RippleMode): "stepped", "harmonic", or "" (the system file's own). The full-model
  // verification does not read it.
  std::string ripple;
  struct Window {
    double from_s = 0, to_s = 0;
  };
  std::vector<Window> windows;  // empty: the whole cycle
  SizingBounds rated_flow_lpm, bandwidth_hz;
  std::optional<SizingBounds> slew_limit, kp, ki_per_s;
  std::optional<SizingPiTuning> pi_tuning;
  SizingObjective objective = SizingObjective::kLexicographic;
  double cost_q0_lpm = 25, cost_f0_hz = 20, cost_a = 1, cost_b = 1;
  std::string catalogue_path;
  std::vector<CatalogueValve> catalogue;
  SizingConstraints constraints;
  nlohmann::json scenarios;  // the raw "scenarios" section (null: nominal only)
  SizingOptimiser optimiser;
  SizingCurves curves;
  bool verify_full_model = true;
  nlohmann::json definition;  // the file as read (provenance, part of the batch names)
};

// Reads and checks a sizing study. InputError naming the file and key: unknown keys, inverted or
// empty bounds, a cycle without events (or no event with targets while event_targets is on), a
// window outside the cycle, a catalogue with missing columns or bad rows.
SizingStudy load_sizing_study(const std::string& path);
SizingStudy parse_sizing_study(const nlohmann::json& j, const std::string& path);

// The catalogue CSV (columns above; "#" comment lines allowed).
std::vector<CatalogueValve> read_valve_catalogue(const std::string& path);

}  // namespace vdvp::studies

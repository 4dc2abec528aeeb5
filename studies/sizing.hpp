#pragma once
// Simulation-based valve sizing (issue 10 items 3, 5, 6; control-notes.md Sec. 4). A candidate
// valve (rated flow per edge at 5 bar, small-signal spool bandwidth, slew limit, optionally the
// PI gains) is a set of duty cases of the batch engine, one per run window and scenario, with the
// candidate's values as factors of the resolved case; every case goes into the study database
// under its key, so a re-run reads what is stored and an interrupted sizing continues to the
// same answer. Constraints are numbers normalised to their limit, (value - limit) / scale,
// positive when violated, with the event and scenario they belong to.
//
// Stages (default lexicographic objective "least flow gain, then least bandwidth", Sec. 8.1):
// (1) a seeded Latin hypercube over the box through the batch engine (TBB), which also checks
//     the monotonicity the bisection relies on; (2) a bracketed bisection on Q_N at the top of the
//     bandwidth range, then on the bandwidth at that Q_N (the bandwidth axis moves the
//     small-signal frequency and the slew limit together); (3) a local NLopt polish (LN_COBYLA
//     by default) of the scalarised problem. The cost objective runs an NLopt global stage
//     instead; a catalogue evaluates every row. The robust answer repeats (2) over the scenario
//     grid from the nominal answer up, so it is never smaller, and a Monte Carlo sample estimates
//     the probability that the chosen valve meets every constraint.
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "control/duty_cycle.hpp"
#include "studies/sizing_study.hpp"

namespace vdvp::studies {

inline constexpr double kSizingNaN = std::numeric_limits<double>::quiet_NaN();

struct ValveCandidate {
  double rated_flow_lpm_at_5bar = 0;
  double bandwidth_hz = 0;                        // small-signal spool frequency (8.6)
  double slew_limit_strokes_per_s = kSizingNaN;   // NaN: the system valve's; 0: none
  double kp = kSizingNaN, ki_per_s = kSizingNaN;  // NaN: the system's controller
  std::string label;                              // catalogue row, "baseline", ...
};

// One evaluated constraint. normalised = (value - limit) / scale: <= 0 met, > 0 missed by that
// share of the scale (the limit, or 50 ms for time-outside limits of 0).
struct ConstraintValue {
  std::string name;  // rise_time, delay, overshoot, error_band, tracking_band, pressure_floor,
                     // oscillation, gain_margin, phase_margin, static_flow_gain, run_failed,
                     // no_steady_point (a constrained step whose loop has no steady point)
  int event = -1;    // index in the cycle's events table, -1 for cycle-wide constraints
  std::string event_label, scenario = "nominal", unit, message;
  double value = 0, limit = 0, normalised = 0;
};

struct CandidateEvaluation {
  ValveCandidate valve;
  bool feasible = false;
  ConstraintValue binding;  // the largest normalised value (the active one when feasible)
  std::vector<ConstraintValue> constraints;
  double response_time_s = kSizingNaN;  // median 10-90 % rise over the constrained steps
  // Full-model verification over the whole cycle: the time outside the tracking band there,
  // reported, not constrained (it includes the events the study leaves out).
  double whole_cycle_outside_band_s = kSizingNaN;
};

struct SizingAnswer {
  bool feasible = false;
  ValveCandidate valve;
  double flow_gain_lpm_per_bar = 0;  // 8.4 secant gain at 5 bar per edge, both directions
  double bandwidth_hz_100 = kSizingNaN, bandwidth_hz_50 = kSizingNaN;  // simulated sine, -3 dB
  CandidateEvaluation evaluation;  // worst over the scenarios it was sized against
  std::vector<std::string> scenarios;
  // What limits the size (a feasible answer of the flow/bandwidth search): the worst violated
  // constraint of the candidate one flow tolerance below the answer (same bandwidth), and of the
  // one one bandwidth tolerance below it (same flow). evaluation.binding is the answer's largest
  // constraint, which with "pi_tuning" is the phase margin the tuned gains sit on by
  // construction, not what the size is set by.
  struct SizeLimit {
    ConstraintValue at_answer;  // that constraint at the answer (met); name "" when not computed,
                                // "box_lower_bound" when the answer sits on the box's bound
    ConstraintValue below;      // the same constraint at the smaller candidate (missed)
    ValveCandidate below_valve;
  };
  SizeLimit flow_limit, bandwidth_limit;
};

struct SizingRunOptions {
  std::string db_path = "vdvp.db";
  int threads = 0;
  bool quiet = false;
  std::string curves_dir;       // "" = next to the database
  int64_t stop_after_new = -1;  // stop (interrupted) after this many new simulations (tests)
  bool robust = true;           // run the robust stage when the study has scenarios
};

struct SizingResult {
  std::string study;
  SizingObjective objective = SizingObjective::kLexicographic;
  bool interrupted = false;
  SizingAnswer nominal, robust;
  int64_t evaluations = 0;           // distinct duty cases the answer rests on (stored)
  int64_t simulations_this_run = 0;  // of those, evaluated now (the rest read from the store)
  bool verified_full_model = false;
  nlohmann::json full_model;  // the verification's constraints
  nlohmann::json baseline;    // the study's system as given, same constraints
  nlohmann::json requirement = nullptr, nlp_bound = nullptr, margins = nullptr;
  nlohmann::json monotonicity, stages, monte_carlo;
  std::string curve_flow_csv, curve_bandwidth_csv;
  double wall_s = 0;
};

// Runs the sizing. InputError for bad input (exit 2), SolverError when a verification run fails.
SizingResult run_sizing(const SizingStudy& study, const SizingRunOptions& options);

// The CLI's JSON (issue 10 item 5 keys) and the dissertation's figures beside them.
nlohmann::json sizing_result_json(const SizingResult& r);
nlohmann::json constraint_json(const ConstraintValue& c);

// The constraint numbers of one duty case's stored scalars (window [from_s, to_s] of `cycle`),
// exposed for tests: the events of the window are those inside it, in the cycle's order.
std::vector<ConstraintValue> duty_constraints(const SizingConstraints& k,
                                              const control::DutyCycle& cycle, double from_s,
                                              double to_s,
                                              const std::vector<std::pair<std::string, double>>& s,
                                              const std::string& scenario);

// The model version sizing cases are keyed with.
std::string sizing_model_version();

}  // namespace vdvp::studies

#pragma once
// The search core of valve sizing (studies/sizing.hpp), apart from how a candidate is evaluated:
// an oracle maps a batch of candidates to their constraint evaluations (the duty cases through
// the batch engine in run_sizing, a constructed problem in tests).
//
// The lexicographic default ("least flow gain, then least bandwidth", Sec. 8.1) is solved by
// bracketed bisection, which is honest when feasibility is monotone along each axis: more
// bandwidth never hurts (checked by check_monotonicity on the stage-1 sample), while more flow
// gain can (a bigger valve raises the PI loop gain until it limit-cycles), so the flow axis is
// first scanned at the top bandwidth and the bisection runs below the first feasible point only.
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "studies/sizing.hpp"

namespace vdvp::studies {

// The box; the bandwidth axis s in [0, 1] moves the small-signal frequency and (when it is a
// decision variable) the slew limit together from their lower to their upper bounds.
struct SearchBox {
  SizingBounds q, f;
  std::optional<SizingBounds> slew;
  double q_tol = 0.5, f_tol = 1.0;
  int line_points = 6;                            // flow scan at the top bandwidth
  double kp = kSizingNaN, ki_per_s = kSizingNaN;  // controller held during the bisection
};
ValveCandidate candidate_at(const SearchBox& box, double q, double s);
double bandwidth_s_tolerance(const SearchBox& box);

using SizingOracle = std::function<std::vector<CandidateEvaluation>(
    const std::vector<ValveCandidate>&, const std::string& stage)>;

struct LexicographicResult {
  bool feasible = false;
  double q = 0, s = 1;
  CandidateEvaluation best;  // the answer, or (infeasible) the least-violating candidate seen
  int candidates = 0;        // oracle calls' candidates
  nlohmann::json trace;      // [{stage, q, s, feasible, binding}]
};

// Least q in [q_floor, q.hi] feasible at the top bandwidth, then least s in [s_floor, 1] at it
// (s_floor applies only when q == q_floor: the robust search starts at the nominal answer).
// `known` are evaluated candidates (stage 1) that may tighten the flow bracket.
LexicographicResult lexicographic_bisection(const SearchBox& box, const SizingOracle& oracle,
                                            double q_floor, double s_floor,
                                            const std::vector<CandidateEvaluation>& known);

// For each q, the least s meeting the constraints (bisection run for all q at once: one oracle
// batch per round); NaN when even s = 1 fails.
std::vector<double> least_bandwidth(const SearchBox& box, const SizingOracle& oracle,
                                    const std::vector<double>& qs);

// Pairs (a, b) of the sample where a has at least b's flow, bandwidth and slew (same gains) but
// a fails and b is feasible: each contradicts monotone feasibility.
nlohmann::json check_monotonicity(const std::vector<CandidateEvaluation>& sample);

}  // namespace vdvp::studies

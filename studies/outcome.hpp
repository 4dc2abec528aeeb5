#pragma once
// What evaluating one design point produces, and the evaluator signature the runner calls.
// The runner (local or MPI) is the one place that catches: whatever an evaluator throws is
// recorded as a failed case (InputError -> bad_input, SolverError -> solver_failure, anything
// else -> other) and the sweep goes on.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "results/profile_blob.hpp"
#include "studies/study.hpp"

namespace vdvp::studies {

// phi-resolved output; stored as a BLOB (layout in results/README.md).
using Profile = results::Profile;

struct CaseOutcome {
  std::string status = "done";    // "done" | "failed"
  std::string exit_class = "ok";  // "ok" | "bad_input" | "solver_failure" | "other"
  std::string error;              // message when failed
  double wall_time_s = 0;         // the runner overwrites it with its own measurement
  nlohmann::json solver;          // {"steps","rhs_evals","jac_evals","failures"}
  std::vector<std::pair<std::string, double>> scalars;  // contract keys, e.g. q_a_mean_lpm
  std::vector<Profile> profiles;                        // stored only if the study records profiles
  // Validity warnings of the result, [{"code","message"}] (studies/sim_output.hpp); null when
  // the evaluator gives none (a failure, or an evaluator without warnings).
  nlohmann::json warnings;
};

// Must be thread-safe and deterministic for a given point.
using Evaluator = std::function<CaseOutcome(const DesignPoint&)>;

// Exact, binary-safe transport of an outcome (CBOR via nlohmann::json): doubles keep every
// bit, NaN and infinities survive. Used between MPI ranks.
std::vector<uint8_t> encode_outcome(const CaseOutcome& o);
CaseOutcome decode_outcome(const std::vector<uint8_t>& bytes);  // throws on malformed input

}  // namespace vdvp::studies

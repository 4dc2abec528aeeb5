#pragma once
// Test hook: a cheap, deterministic stand-in for the pump model, so the runner, the store,
// kill/resume and MPI can be tested in seconds. Not a model of anything. `vdvp sweep` uses it
// instead of the engine when VDVP_TEST_EVALUATOR=synthetic (see results/README.md).
#include <cstdint>
#include <string>

#include "studies/outcome.hpp"

namespace vdvp::studies {

struct SyntheticOptions {
  double sleep_ms = 0;     // per case; every 4th case (index % 4 == 3) sleeps 4x (mixed load)
  int64_t fail_every = 0;  // > 0: points with index % fail_every == fail_every - 1 fail
  std::string fail_kind = "solver";  // solver | input | other | status (returned, not thrown)
  bool profiles = false;             // emit one small profile per case
  bool IsValid(std::string* error) const;
};

inline constexpr const char* kSyntheticModelVersion = "synthetic-1";

// Scalars from the factor values v_0..v_{n-1}: syn_sum = sum (i+1) v_i,
// syn_prod = prod (1 + v_i / 1000), syn_sin = sum sin(v_i), and syn_n = n.
Evaluator synthetic_evaluator(const SyntheticOptions& options = {});

// True when VDVP_TEST_EVALUATOR=synthetic; options from VDVP_TEST_SLEEP_MS,
// VDVP_TEST_FAIL_EVERY, VDVP_TEST_FAIL_KIND, VDVP_TEST_PROFILES (throws InputError on junk).
bool synthetic_requested();
SyntheticOptions synthetic_options_from_env();

}  // namespace vdvp::studies

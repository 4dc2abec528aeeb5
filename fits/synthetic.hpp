#pragma once
// Deterministic pseudo-random numbers for synthetic data and tests (SplitMix64 with a
// Box-Muller normal): the same seed gives the same stream on every platform and library,
// which std::normal_distribution does not promise.
#include <cstdint>

namespace vdvp::fits {

class Prng {
 public:
  explicit Prng(uint64_t seed) : state_(seed) {}
  uint64_t next();
  double uniform();                      // (0, 1), never 0
  double uniform(double lo, double hi);  // (lo, hi)
  double normal();                       // standard normal

 private:
  uint64_t state_;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace vdvp::fits

#pragma once
// The project's one seeded generator, used by the DOE designs (studies/) and the synthetic data
// (fits/). Implemented here with our own mappings to [0, 1), integers and normals, so a seed
// gives the same stream on every platform, compiler and library version (std::*_distribution
// output is implementation-defined). The stream is part of the reproducibility contract: the
// DOE case keys and the shipped files in fits/data/ depend on it.
#include <cstdint>

namespace vdvp {

// SplitMix64 (Steele, Lea, Flood 2014); advances `state` and returns the next output.
uint64_t splitmix64(uint64_t& state);

// xoshiro256** 1.0 (Blackman & Vigna, 2018); the 256-bit state is filled from four successive
// splitmix64 outputs of the seed, as the authors recommend.
class Rng {
 public:
  explicit Rng(uint64_t seed);
  uint64_t next();
  double uniform();                      // [0, 1): the top 53 bits of next() times 2^-53
  double uniform(double lo, double hi);  // lo + (hi - lo) * uniform()
  uint64_t below(uint64_t n);            // uniform integer in [0, n), n >= 1; unbiased
  // Standard normal by Box-Muller: two uniforms give two normals; the second is kept for the
  // next call.
  double normal();

 private:
  uint64_t s_[4];
  bool have_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace vdvp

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

// Box-Muller: two uniforms in (0, 1] x [0, 1) give two standard normals; returns the first and
// stores the second in *second.
double box_muller(double u1, double u2, double* second);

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

// The raw SplitMix64 stream, kept because the shipped synthetic data in fits/data/ were drawn
// from it (changing the stream changes those files and the fits recovered from them): uniforms
// in the open interval (0, 1) and Box-Muller normals. New code uses Rng.
class SplitMix64Stream {
 public:
  explicit SplitMix64Stream(uint64_t seed) : state_(seed) {}
  uint64_t next() { return splitmix64(state_); }
  double uniform();                      // (0, 1), never 0
  double uniform(double lo, double hi);  // (lo, hi)
  double normal();

 private:
  uint64_t state_;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace vdvp

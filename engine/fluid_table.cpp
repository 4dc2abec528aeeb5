#include "engine/fluid_table.hpp"

#include <bit>
#include <cmath>
#include <cstdint>

namespace vdvp::engine {
namespace {

// Node k sits at 2^(kFirstOctave + k / M) (1 + (k % M) / M), M cells per octave.
double node_pressure(int k) {
  const int M = FluidTable::kCellsPerOctave;
  return std::ldexp(1.0 + static_cast<double>(k % M) / M, FluidTable::kFirstOctave + k / M);
}

}  // namespace

FluidTable::FluidTable(const CaseFluid& f) : f_(f) {
  const int n = (kEndOctave - kFirstOctave) * kCellsPerOctave + 1;
  nodes_.resize(n);
  for (int k = 0; k < n; ++k) {
    const CaseFluid::Point q = f.point(node_pressure(k));
    nodes_[k] = {q.K, q.K_dp, q.rho_hat, q.rho_hat / q.K};
  }
}

}  // namespace vdvp::engine

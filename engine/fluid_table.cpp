#include "engine/fluid_table.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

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
    nodes_[k] = {q.K, q.K_dp, q.rho_hat, q.rho_hat / q.K, node_pressure(k)};
  }
  cells_.resize(n);
  for (int k = 0; k + 1 < n; ++k) {
    const Node& a = nodes_[k];
    const Node& b = nodes_[k + 1];
    const double h = b.p - a.p;
    cells_[k] = {
        a.R, h * a.dR, 3 * (b.R - a.R) - h * (2 * a.dR + b.dR), 2 * (a.R - b.R) + h * (a.dR + b.dR),
        a.K, h * a.dK, 3 * (b.K - a.K) - h * (2 * a.dK + b.dK), 2 * (a.K - b.K) + h * (a.dK + b.dK),
        a.p, h};
  }
  cells_[n - 1] = {nodes_[n - 1].R, 0, 0, 0, nodes_[n - 1].K, 0, 0, 0, nodes_[n - 1].p, 0};
}

int FluidTable::bisect(double R) const {
  const auto it = std::upper_bound(cells_.begin(), cells_.end(), R,
                                   [](double r, const Cell& c) { return r < c.R0; });
  return static_cast<int>(it - cells_.begin()) - 1;  // cells_[0].R0 <= R < cells_.back().R0
}

FluidTable::Inverse FluidTable::invert_point(double R) const {
  Inverse r{std::numeric_limits<double>::quiet_NaN(), 0.0};
  if (!(R > 0) || !std::isfinite(R)) return r;
  // Newton's method on ln rho_hat(p) = ln R (d ln rho_hat / dp = 1 / K) from the table's edge;
  // below 1 kPa point() holds K, so ln rho_hat is linear there and one step is exact. Stops at a
  // few ulps: the last bits of log() would never settle a tighter test.
  double p = R < nodes_[0].R ? 1e3 : nodes_.back().p;
  for (int it = 0; it < 50; ++it) {
    const CaseFluid::Point q = f_.point(p);
    const double dp = q.K * std::log(R / q.rho_hat);
    p += dp;
    if (!std::isfinite(p)) return r;
    if (std::abs(dp) <= 1e-13 * std::abs(p) + 1e-9) {
      r.p = p;
      r.K = f_.point(p).K;
      return r;
    }
  }
  return r;  // no convergence: NaN, the step is retried smaller
}

}  // namespace vdvp::engine

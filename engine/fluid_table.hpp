#pragma once
// The chamber fluid of one case (CaseFluid::point: K_mix, dK_mix/dp and rho_hat of Eq. 3.21-3.22
// with the Tait oil) tabulated against pressure for the right-hand side, where nine volumes need
// it on every evaluation: a log1p, a log and an exp per volume were a fifth of a step. Cubic
// Hermite in each cell with the exact slopes at the nodes (dK/dp, and d rho_hat/dp =
// rho_hat / K, the definition of rho_hat), so K and rho_hat stay consistent to the interpolation
// error: below 3e-11 relative with 128 cells per octave (tests/engine/test_fluid_table.cpp). K_dp
// is the derivative of the interpolated K, as the Jacobian wants. Outside [2^10, 2^28) Pa (below
// the 1 kPa clamp of point(), above the 2000 bar state bound) it is point() itself.
#include <bit>
#include <cstdint>
#include <vector>

#include "engine/pump_components.hpp"

namespace vdvp::engine {

class FluidTable {
 public:
  static constexpr int kCellsPerOctave = 128;
  static constexpr int kFirstOctave = 10, kEndOctave = 28;  // [2^10, 2^28) Pa

  explicit FluidTable(const CaseFluid& f);

  CaseFluid::Point at(double p_abs) const;  // inline below: the right-hand side's hot path

  // The inverse of at(): the pressure whose rho_hat is R (the chambers' states are masses, their
  // pressures follow from mass over volume), with K and K_dp there; point.rho_hat is R itself.
  // hint is where the search for the cell starts (the last cell of the same volume) and is
  // updated; the result does not depend on it. Outside the table it inverts point() by Newton's
  // method; p is NaN for R <= 0 or not finite (no pressure has that density).
  struct Inverse {
    double p, K;
  };
  Inverse from_density(double R, int& hint) const;  // inline below

 private:
  static constexpr int kMantissaBits = 52, kCellBits = 7;  // 2^kCellBits cells per octave
  static_assert((1 << kCellBits) == kCellsPerOctave);
  struct Node {
    double K, dK, R, dR;  // values and d/dp at the node
    double p;             // the node's pressure
  };
  // A cell's cubics in power form, R(t) = R0 + t (R1 + t (R2 + t R3)) and K(t) likewise, t in
  // [0, 1) over [p0, p0 + h): the same Hermite interpolants as at(), fewer operations to invert.
  struct Cell {
    double R0, R1, R2, R3, K0, K1, K2, K3, p0, h;
  };
  Inverse invert_point(double R) const;  // from_density() outside the table
  int bisect(double R) const;            // the cell k with R in [cells_[k].R0, cells_[k + 1].R0)
  CaseFluid f_;
  std::vector<Node> nodes_;  // (kEndOctave - kFirstOctave) * kCellsPerOctave + 1
  std::vector<Cell> cells_;  // one per node but the last; cells_.back().R0 is the last node's R
};

inline CaseFluid::Point FluidTable::at(double p) const {
  const uint64_t bits = std::bit_cast<uint64_t>(p);
  const int e = static_cast<int>((bits >> kMantissaBits) & 0x7ff) - 1023;
  if (!(e >= kFirstOctave && e < kEndOctave)) return f_.point(p);  // also NaN, negative
  // The cell from the top mantissa bits, the position in it from the rest (both exact).
  constexpr int kRest = kMantissaBits - kCellBits;
  const uint64_t mant = bits & ((uint64_t{1} << kMantissaBits) - 1);
  const int k = (e - kFirstOctave) * kCellsPerOctave + static_cast<int>(mant >> kRest);
  const double t = static_cast<double>(mant & ((uint64_t{1} << kRest) - 1)) * 0x1p-45;
  static_assert(kRest == 45);
  const double h = std::bit_cast<double>(static_cast<uint64_t>(e - kCellBits + 1023)
                                         << kMantissaBits);  // cell width 2^(e - 7) Pa
  const Node& a = nodes_[k];
  const Node& b = nodes_[k + 1];
  const double t2 = t * t, t3 = t2 * t;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = 3 * t2 - 2 * t3,
               h11 = t3 - t2;
  CaseFluid::Point r;
  r.K = h00 * a.K + h01 * b.K + h * (h10 * a.dK + h11 * b.dK);
  r.rho_hat = h00 * a.R + h01 * b.R + h * (h10 * a.dR + h11 * b.dR);
  // d/dp of the K interpolant: the basis derivatives over h.
  const double d00 = 6 * (t2 - t), d10 = 3 * t2 - 4 * t + 1, d11 = 3 * t2 - 2 * t;
  const double inv_h = std::bit_cast<double>(static_cast<uint64_t>(kCellBits - e + 1023)
                                             << kMantissaBits);  // exact: a power of two
  r.K_dp = d00 * (a.K - b.K) * inv_h + d10 * a.dK + d11 * b.dK;
  return r;
}

inline FluidTable::Inverse FluidTable::from_density(double R, int& hint) const {
  const int last = static_cast<int>(cells_.size()) - 1;  // the closing entry: R0 only
  if (!(R >= cells_[0].R0 && R < cells_[last].R0)) return invert_point(R);
  // rho_hat rises with p (d rho_hat/dp = rho_hat / K > 0): the hint's cell or a neighbour (a
  // step of the integrator moves a pressure by a cell or two), else bisection.
  int k = hint < 0 ? 0 : (hint >= last ? last - 1 : hint);
  if (R < cells_[k].R0) {
    k = (k > 0 && R >= cells_[k - 1].R0) ? k - 1 : bisect(R);
  } else if (R >= cells_[k + 1].R0) {
    k = (k + 2 <= last && R < cells_[k + 2].R0) ? k + 1 : bisect(R);
  }
  hint = k;
  const Cell& c = cells_[k];
  // Newton's method on the cell's cubic from the chord. The cubic departs from the chord by
  // e ~ h/p < 1 % of the cell, and each step squares the error times e: 2e-3, 3e-8, 1e-17, so
  // two steps reach round-off (tests/engine/test_fluid_table.cpp).
  const double r = R - c.R0;
  double t = r / (c.R1 + c.R2 + c.R3);
  for (int it = 0; it < 2; ++it) {
    const double f = t * (c.R1 + t * (c.R2 + t * c.R3)) - r;
    const double df = c.R1 + t * (2 * c.R2 + t * 3 * c.R3);
    t -= f / df;
  }
  return {c.p0 + t * c.h, c.K0 + t * (c.K1 + t * (c.K2 + t * c.K3))};
}

}  // namespace vdvp::engine

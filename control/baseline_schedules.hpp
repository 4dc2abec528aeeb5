#pragma once
// Gain schedules of the baseline valve block (Ch. 7): K2(p_A) of V2 (Fig. 58), K3A(p_B) and K3B
// of V3 (Fig. 60), the offset K_O(p_A) of V1 (Fig. 66), and the "pump off" set (Fig. 64, L1494).
// The figures are not printed as numbers; the shipped table studies/control/
// baseline-schedules.csv is a reconstruction (control-notes Sec. 3, studies/control/README.md).
// Like the block itself, the schedules work in bar absolute (tank at 1 bar, nomenclature L133).
#include <string>
#include <vector>

#include "engine/adjustment.hpp"

namespace vdvp::control {

// y(x) from a table: monotone piecewise-cubic Hermite interpolation (Fritsch-Carlson), so the
// schedule and its derivative are continuous and no overshoot is invented between the nodes;
// held constant beyond the ends (derivative 0 there).
class ScheduleTable {
 public:
  ScheduleTable() = default;
  // x strictly increasing, at least 2 finite points; InputError naming `what` otherwise.
  ScheduleTable(std::vector<double> x, std::vector<double> y, const std::string& what);
  double value(double x) const;
  double derivative(double x) const;
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }
  ScheduleTable scaled(double factor) const;  // y * factor on the same nodes
  bool empty() const { return x_.empty(); }

 private:
  size_t interval(double x) const;
  std::vector<double> x_, y_, m_;  // nodes, values, Hermite slopes
};

// Factors of the "pump off" V3 gains (L1494, Fig. 64): K3A x 0.58, K3B x 0.40.
inline constexpr double kPumpOffK3aFactor = 0.58;
inline constexpr double kPumpOffK3bFactor = 0.40;

// The operating range of the block's secant gain product P = K2 K3A (control-notes Sec. 0.1,
// Sec. 7.4): p_A from 5 to 18 bar.
inline constexpr double kOperatingPMinBar = 5.0;
inline constexpr double kOperatingPMaxBar = 18.0;

struct GainRange {
  double p_min = 0, p_max = 0;            // smallest and largest P over the range
  double p_a_at_min = 0, p_a_at_max = 0;  // where they occur [bar abs]
};

struct BaselineSchedules {
  std::string source;  // file (or "reconstructed") for messages and provenance
  ScheduleTable k2;    // K2(p_A) [-], argument p_A [bar abs] (7.2, Fig. 58)
  ScheduleTable k3a;   // K3A(p_B) [-], argument p_B [bar abs] (7.3, Fig. 60)
  ScheduleTable k3b;   // K3B(p_B) [bar/V] (7.4, Fig. 60); constant in the reconstruction
  ScheduleTable k_o;   // K_O(p_A) [bar] (7.9, Fig. 66); negative values allowed
  ScheduleTable k3a_pump_off, k3b_pump_off;  // the "pump off" set (L1494), same arguments

  // The static V2 map p_B,ss = K2(p_A) p_A and its derivative [bar, bar/bar].
  double p_b_static(double p_a_bar) const { return k2.value(p_a_bar) * p_a_bar; }
  double p_b_static_dpa(double p_a_bar) const;
  // The static V3 pressure part K3A(p_B) p_B and its derivative.
  double p_c0_static(double p_b_bar) const { return k3a.value(p_b_bar) * p_b_bar; }
  double p_c0_static_dpb(double p_b_bar) const;
  // The secant gain product P = K2(p_A) K3A(K2(p_A) p_A) the linear analysis uses (7.11).
  double gain_product(double p_a_bar) const;
  // The tangent (incremental) counterpart, d(K3A p_B)/dp_B * dp_B/dp_A at rest: the option of
  // control-notes Sec. 1A. Zero wherever V2 and V3 hold their outputs (reconstruction: nearly
  // everywhere), so the tangent G_A has no right-half-plane zero.
  double gain_product_tangent(double p_a_bar) const;
  // min and max of P over [lo, hi] bar abs, sampled every 0.01 bar (and at the nodes).
  GainRange gain_range(double lo_bar = kOperatingPMinBar, double hi_bar = kOperatingPMaxBar) const;
  // The same schedules with the "pump off" V3 gains in place of K3A, K3B (L1494).
  BaselineSchedules pump_off() const;
};

// --- the reconstruction of control-notes Sec. 3 (what the shipped CSV holds) ---

// K2 = min(1, 10 bar / p_A) at the nodes (V2 reduces to about 10 bar, L1445). Put on the table,
// the monotone cubic interpolation rounds the corner over the one interval above 10 bar with a
// continuous slope: that is the "smooth min" of control-notes Sec. 3, and it keeps the nodes exact
// so P = K2 K3A is 10 bar / p_A there (2.0 at 5 bar, 0.5556 at 18 bar).
double reconstructed_k2(double p_a_bar);
// K3A(p_B) = 10 bar / p_B: 2.0 at 5 bar, 1.0 at 10 bar (Fig. 60, control-notes Sec. 3), so V3's
// static pressure K3A p_B stays at 10 bar (see studies/control/README.md for why not a 2.0
// plateau below 5 bar). Above 10 bar (reached only transiently: p_B <= 10 bar at rest) it goes on
// as 10/p_B, so the corner of K2 leaves no kink in K3A p_B. Defined for p_B > 0.
double reconstructed_k3a(double p_b_bar);
// V1 balances the pivot leakage with its switch half open (sigma = 0.5 in corrected 7.9):
// K_O = p_A + p_tank - 2 p_D,hold - 2 Q_SE,D / K1 [bar], with p_D,hold [bar abs], Q_SE,D [L/min]
// and K1 [(L/min)/bar].
double balance_offset_bar(double p_a_bar, double p_d_hold_bar, double q_se_lpm,
                          double k1_lpm_per_bar, double p_tank_bar = 1.0);

// What the K_O balance needs at each node, and the grid.
struct ReconstructionInputs {
  std::vector<double> p_bar;  // nodes [bar abs]
  // p_D,hold(p_A),gauge [bar] = hold_gauge_at_zero_bar + hold_slope * p_A,gauge [bar]: a
  // straight-line fit of locked-stator full-model runs (studies/control/README.md).
  double hold_gauge_at_zero_bar = 0, hold_slope = 0;
  // The pivot leakage out of D at p_D,hold (6.14), spring chamber at tank pressure.
  engine::LeakageModel leakage;
  double mu_Pa_s = 0;
  double k1_lpm_per_bar = 0.114;
  double k3b_bar_per_v = 1.0;
  double p_tank_bar = 1.0;
};
// p_D,hold [bar abs] and Q_SE,D [L/min] at p_A [bar abs].
double reconstructed_p_d_hold_bar(const ReconstructionInputs& in, double p_a_bar);
double reconstructed_q_se_lpm(const ReconstructionInputs& in, double p_a_bar);
BaselineSchedules reconstruct_schedules(const ReconstructionInputs& in);
// The inputs behind the shipped CSV: nodes 1..5 bar abs every 0.05 bar, then to 30 bar every
// 0.25 bar; the p_D,hold line fitted
// to locked-stator runs of the reference pump (`vdvp simulate`, 1500 rpm, half displacement,
// 50 degC, 3 % air, p_out 1..28 bar: p_D,hold,g = 2.9032 - 0.11511 p_A,g bar, residual
// < 0.007 bar; 700-3000 rpm move it by < 0.05 bar); its pivot leakage at viscosity mu.
ReconstructionInputs reference_reconstruction_inputs(const engine::LeakageModel& leakage,
                                                     double mu_Pa_s);

}  // namespace vdvp::control

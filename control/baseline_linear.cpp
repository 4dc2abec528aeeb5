#include "control/baseline_linear.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "common/error.hpp"

namespace vdvp::control {
namespace {

using solvers::TransferFunction;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

double hz(double omega) { return omega / kTwoPi; }

// Half power, the -3 dB of the notes' recomputed 1.845 Hz (exactly 3.0 dB gives 1.842 Hz).
const double kHalfPowerDb = 10.0 * std::log10(2.0);

}  // namespace

BaselineTfs printed_tfs() {
  return {
      TransferFunction({2.28027e5}, {1.0, 573.026, 2.28027e5}),     // G2 (7.2)
      TransferFunction({2.2207e5}, {1.0, 659.7339, 2.2207e5}),      // G3A (7.3)
      TransferFunction({246.7397}, {1.0, 28.2743, 246.7397}),       // G3B (7.4)
      TransferFunction({94.2478}, {1.0, 94.2478}),                  // G3f (7.5)
      TransferFunction({314.159}, {1.0, 314.159}),                  // G_f (7.7)
      TransferFunction({1.823e8}, {1.0, 986.5, 2.349e5, 1.823e8}),  // G1 (7.8)
  };
}

BaselineTfs tfs_from(const BaselineParams& p) {
  using TF = TransferFunction;
  return {TF::second_order(p.g2_hz, p.g2_zeta),
          TF::second_order(p.g3a_hz, p.g3a_zeta),
          TF::second_order(p.g3b_hz, p.g3b_zeta),
          TF::first_order(p.g3f_hz),
          TF::first_order(p.gf_hz),
          TF::second_order(p.g1_hz, p.g1_zeta) * TF::first_order(p.g1_pole_hz)};
}

BaselineSchedules reconstructed_gain_schedules() {
  // Only the node list is taken from the inputs; leakage and viscosity feed K_O alone.
  const ReconstructionInputs in = reference_reconstruction_inputs(engine::LeakageModel{}, 0.0);
  std::vector<double> k2, k3a, k3b;
  for (double p : in.p_bar) {
    k2.push_back(reconstructed_k2(p));
    k3a.push_back(reconstructed_k3a(p));
    k3b.push_back(in.k3b_bar_per_v);
  }
  BaselineSchedules s;
  s.source = "reconstructed (built in)";
  s.k2 = ScheduleTable(in.p_bar, k2, "reconstructed K2");
  s.k3a = ScheduleTable(in.p_bar, k3a, "reconstructed K3A");
  s.k3b = ScheduleTable(in.p_bar, k3b, "reconstructed K3B");
  s.k3a_pump_off = s.k3a.scaled(kPumpOffK3aFactor);
  s.k3b_pump_off = s.k3b.scaled(kPumpOffK3bFactor);
  return s;
}

LinearGains operating_gains(const BaselineSchedules& s, double p_a_bar, Linearisation mode) {
  if (!(p_a_bar > 0.0) || !std::isfinite(p_a_bar))
    throw InputError("operating_gains", "p_A must be a positive absolute pressure in bar");
  const double p_b = s.p_b_static(p_a_bar);
  LinearGains g;
  g.k3b = s.k3b.value(p_b);
  if (mode == Linearisation::kSecant) {
    g.k2 = s.k2.value(p_a_bar);
    g.k3a = s.k3a.value(p_b);
    return g;
  }
  g.k2 = s.p_b_static_dpa(p_a_bar);
  g.k3a = s.p_c0_static_dpb(p_b);
  if (s.k3b.derivative(p_b) != 0.0)
    throw InputError(s.source, "tangent linearisation at p_A = " + std::to_string(p_a_bar) +
                                   " bar: K3B varies with p_B there, which adds a delayed "
                                   "p_B -> p_C path that G_A (7.11) cannot hold");
  return g;
}

GainRange gain_product_range(const BaselineSchedules& s, Linearisation mode, double lo_bar,
                             double hi_bar) {
  if (mode == Linearisation::kSecant) return s.gain_range(lo_bar, hi_bar);
  if (!(hi_bar > lo_bar) || !(lo_bar > 0.0))
    throw InputError("gain_product_range", "needs 0 < lo < hi [bar abs]");
  GainRange r;
  r.p_min = std::numeric_limits<double>::infinity();
  r.p_max = -std::numeric_limits<double>::infinity();
  const int n = static_cast<int>(std::ceil((hi_bar - lo_bar) / 0.01));
  for (int i = 0; i <= n; ++i) {
    const double p_a = std::min(hi_bar, lo_bar + 0.01 * i);
    const double p = operating_gains(s, p_a, mode).p_gain();
    if (p < r.p_min) {
      r.p_min = p;
      r.p_a_at_min = p_a;
    }
    if (p > r.p_max) {
      r.p_max = p;
      r.p_a_at_max = p_a;
    }
  }
  return r;
}

double max_k3b(const BaselineSchedules& s, double lo_bar, double hi_bar) {
  double k = 0.0;
  const int n = static_cast<int>(std::ceil((hi_bar - lo_bar) / 0.01));
  for (int i = 0; i <= n; ++i)
    k = std::max(k, s.k3b.value(s.p_b_static(std::min(hi_bar, lo_bar + 0.01 * i))));
  return k;
}

BaselineLinear linearise(const LinearGains& g, const BaselineParams& p, const BaselineTfs& t) {
  BaselineLinear lin;
  lin.gains = g;
  // 7.11: the p_A feedback through G_f against the pilot path through V2 and V3.
  lin.g_a = g_a(g.p_gain(), p, t);
  // 7.12: CMD acts through G3B (delay kept apart, exact) and the pilot line filter.
  lin.g_cmd = t.g1 * t.g3f * t.g3b * (p.k1_lpm_per_bar * p.k_a * g.k3b);
  lin.g_cmd_delay_s = p.delay_s;
  return lin;
}

TransferFunction g_a(double p_gain, const BaselineParams& p, const BaselineTfs& t) {
  if (!std::isfinite(p_gain)) throw InputError("g_a", "the gain product P must be finite");
  return t.g1 * (t.gf - t.g3f * t.g3a * t.g2 * (p.k_a * p_gain)) * p.k1_lpm_per_bar;
}

GCmdAnalysis analyse_g_cmd(const BaselineLinear& lin) {
  const solvers::FrequencyResponse h(lin.g_cmd, lin.g_cmd_delay_s);
  GCmdAnalysis a;
  a.dc_gain = h.dc_gain();
  const std::optional<double> bw = solvers::bandwidth(h, kHalfPowerDb);
  if (!bw) throw SolverError("analyse_g_cmd: |G_CMD| never falls 3 dB below its DC gain");
  a.bandwidth_hz = hz(*bw);
  a.rise_time_s = std::log(9.0) / (kTwoPi * a.bandwidth_hz);  // 7.13-7.14
  a.step_rise_time_s = solvers::rise_time(solvers::StepResponse(lin.g_cmd, lin.g_cmd_delay_s));
  const solvers::Margins m = solvers::margins(h);
  if (const auto gm = m.min_gain_margin()) {
    a.gain_margin = gm->gain_margin;
    a.gain_margin_hz = hz(gm->omega);
  }
  if (const auto pm = m.min_phase_margin()) {
    a.phase_margin_deg = pm->phase_margin_deg;
    a.phase_margin_hz = hz(pm->omega);
  }
  if (const auto r = solvers::resonance(h)) {
    a.resonance_hz = hz(r->omega);
    a.resonance_magnitude = r->magnitude;
  }
  return a;
}

GaAnalysis analyse_g_a(const BaselineLinear& lin) {
  const solvers::FrequencyResponse h(lin.g_a);
  GaAnalysis a;
  a.p_gain = lin.gains.p_gain();
  a.dc_gain = h.dc_gain();
  const auto peak = solvers::resonance(h);
  if (peak) {
    a.resonance_hz = hz(peak->omega);
    a.resonance_magnitude = peak->magnitude;
  }
  // At P = 1/K_A the DC gain vanishes and "twice the DC gain" is no band.
  if (a.dc_gain != 0.0) {
    for (const solvers::Band& b : solvers::bands_above(h, 2.0 * std::abs(a.dc_gain))) {
      a.bands_2x_hz.emplace_back(hz(b.omega_lo), hz(b.omega_hi));
      if (peak && b.omega_lo <= peak->omega && peak->omega <= b.omega_hi)
        a.band_2x_hz = a.bands_2x_hz.back();
    }
  }
  const solvers::Margins m = solvers::margins(h);
  for (const auto& c : m.gain_crossovers) a.crossovers.push_back({hz(c.omega), c.phase_margin_deg});
  for (const auto& c : m.phase_crossovers)
    a.phase_crossovers.push_back({hz(c.omega), c.gain_margin});
  for (const std::complex<double>& z : h.zeros())
    if (z.real() > 0.0) {
      a.rhp_zeros.push_back(z);
      a.rhp_zeros_hz.push_back(hz(std::abs(z)));
    }
  return a;
}

}  // namespace vdvp::control

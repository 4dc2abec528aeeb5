#include "control/baseline_schedules.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.hpp"
#include "common/units.hpp"

namespace vdvp::control {

ScheduleTable::ScheduleTable(std::vector<double> x, std::vector<double> y, const std::string& what)
    : x_(std::move(x)), y_(std::move(y)) {
  if (x_.size() != y_.size()) throw InputError(what, "nodes and values differ in number");
  if (x_.size() < 2) throw InputError(what, "a schedule needs at least 2 nodes");
  for (size_t i = 0; i < x_.size(); ++i) {
    if (!std::isfinite(x_[i]) || !std::isfinite(y_[i]))
      throw InputError(what, "node " + std::to_string(i + 1) + " is not finite");
    if (i > 0 && !(x_[i] > x_[i - 1]))
      throw InputError(what, "nodes must increase strictly (node " + std::to_string(i + 1) + ")");
  }
  // Fritsch-Carlson slopes: harmonic means of the secants, zero at a local extremum.
  const size_t n = x_.size();
  std::vector<double> d(n - 1);
  for (size_t i = 0; i + 1 < n; ++i) d[i] = (y_[i + 1] - y_[i]) / (x_[i + 1] - x_[i]);
  m_.assign(n, 0.0);
  m_[0] = d[0];
  m_[n - 1] = d[n - 2];
  for (size_t i = 1; i + 1 < n; ++i) {
    if (d[i - 1] * d[i] <= 0) continue;
    const double h0 = x_[i] - x_[i - 1], h1 = x_[i + 1] - x_[i];
    const double w1 = 2 * h1 + h0, w2 = h1 + 2 * h0;
    m_[i] = (w1 + w2) / (w1 / d[i - 1] + w2 / d[i]);
  }
  // End slopes: keep monotone (Fritsch-Carlson limit 3 |d|).
  for (size_t e : {size_t{0}, n - 1}) {
    const double de = e == 0 ? d[0] : d[n - 2];
    if (de == 0 || m_[e] * de < 0)
      m_[e] = 0;
    else if (std::abs(m_[e]) > 3 * std::abs(de))
      m_[e] = 3 * de;
  }
}

size_t ScheduleTable::interval(double x) const {
  const auto it = std::upper_bound(x_.begin(), x_.end(), x);
  const size_t k = static_cast<size_t>(it - x_.begin());
  return std::clamp<size_t>(k, 1, x_.size() - 1) - 1;
}

double ScheduleTable::value(double x) const {
  if (x <= x_.front()) return y_.front();
  if (x >= x_.back()) return y_.back();
  const size_t i = interval(x);
  const double h = x_[i + 1] - x_[i], t = (x - x_[i]) / h, t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * y_[i] + (t3 - 2 * t2 + t) * h * m_[i] +
         (-2 * t3 + 3 * t2) * y_[i + 1] + (t3 - t2) * h * m_[i + 1];
}

double ScheduleTable::derivative(double x) const {
  if (x <= x_.front() || x >= x_.back()) return 0.0;
  const size_t i = interval(x);
  const double h = x_[i + 1] - x_[i], t = (x - x_[i]) / h, t2 = t * t;
  return ((6 * t2 - 6 * t) * y_[i] + (-6 * t2 + 6 * t) * y_[i + 1]) / h +
         (3 * t2 - 4 * t + 1) * m_[i] + (3 * t2 - 2 * t) * m_[i + 1];
}

ScheduleTable ScheduleTable::scaled(double factor) const {
  std::vector<double> y = y_;
  for (double& v : y) v *= factor;
  return ScheduleTable(x_, std::move(y), "scaled schedule");
}

double BaselineSchedules::p_b_static_dpa(double p_a_bar) const {
  return k2.value(p_a_bar) + k2.derivative(p_a_bar) * p_a_bar;
}

double BaselineSchedules::p_c0_static_dpb(double p_b_bar) const {
  return k3a.value(p_b_bar) + k3a.derivative(p_b_bar) * p_b_bar;
}

double BaselineSchedules::gain_product(double p_a_bar) const {
  return k2.value(p_a_bar) * k3a.value(p_b_static(p_a_bar));
}

double BaselineSchedules::gain_product_tangent(double p_a_bar) const {
  return p_c0_static_dpb(p_b_static(p_a_bar)) * p_b_static_dpa(p_a_bar);
}

GainRange BaselineSchedules::gain_range(double lo_bar, double hi_bar) const {
  std::vector<double> at;
  const int n = std::max(1, static_cast<int>(std::ceil((hi_bar - lo_bar) / 0.01)));
  for (int i = 0; i <= n; ++i) at.push_back(lo_bar + (hi_bar - lo_bar) * i / n);
  for (double x : k2.x())
    if (x > lo_bar && x < hi_bar) at.push_back(x);
  GainRange r;
  r.p_min = std::numeric_limits<double>::infinity();
  r.p_max = -r.p_min;
  for (double p : at) {
    const double g = gain_product(p);
    if (g < r.p_min) r.p_min = g, r.p_a_at_min = p;
    if (g > r.p_max) r.p_max = g, r.p_a_at_max = p;
  }
  return r;
}

BaselineSchedules BaselineSchedules::pump_off() const {
  BaselineSchedules s = *this;
  s.k3a = k3a_pump_off;
  s.k3b = k3b_pump_off;
  s.source = source + " (pump off)";
  return s;
}

double reconstructed_k2(double p_a_bar) { return p_a_bar > 10.0 ? 10.0 / p_a_bar : 1.0; }

double reconstructed_k3a(double p_b_bar) { return 10.0 / p_b_bar; }

double balance_offset_bar(double p_a_bar, double p_d_hold_bar, double q_se_lpm,
                          double k1_lpm_per_bar, double p_tank_bar) {
  // sigma = 1/2 in corrected 7.9: K1/2 [(p_A - p_D - K_O) + (p_tank - p_D)] = Q_SE,D.
  return p_a_bar + p_tank_bar - 2 * p_d_hold_bar - 2 * q_se_lpm / k1_lpm_per_bar;
}

double reconstructed_p_d_hold_bar(const ReconstructionInputs& in, double p_a_bar) {
  const double p_a_gauge = p_a_bar - in.p_tank_bar;
  return in.p_tank_bar + in.hold_gauge_at_zero_bar + in.hold_slope * p_a_gauge;
}

double reconstructed_q_se_lpm(const ReconstructionInputs& in, double p_a_bar) {
  const double dp = units::bar_to_pa(reconstructed_p_d_hold_bar(in, p_a_bar) - in.p_tank_bar);
  return units::m3_per_s_to_lpm(in.leakage.pivot_flow(dp, in.mu_Pa_s));  // (6.14)
}

BaselineSchedules reconstruct_schedules(const ReconstructionInputs& in) {
  std::vector<double> k2, k3a, k3b, k_o;
  for (double p : in.p_bar) {
    k2.push_back(reconstructed_k2(p));
    k3a.push_back(reconstructed_k3a(p));
    k3b.push_back(in.k3b_bar_per_v);
    k_o.push_back(balance_offset_bar(p, reconstructed_p_d_hold_bar(in, p),
                                     reconstructed_q_se_lpm(in, p), in.k1_lpm_per_bar,
                                     in.p_tank_bar));
  }
  BaselineSchedules s;
  s.source = "reconstructed";
  s.k2 = ScheduleTable(in.p_bar, k2, "reconstructed K2");
  s.k3a = ScheduleTable(in.p_bar, k3a, "reconstructed K3A");
  s.k3b = ScheduleTable(in.p_bar, k3b, "reconstructed K3B");
  s.k_o = ScheduleTable(in.p_bar, k_o, "reconstructed K_O");
  s.k3a_pump_off = s.k3a.scaled(kPumpOffK3aFactor);
  s.k3b_pump_off = s.k3b.scaled(kPumpOffK3bFactor);
  return s;
}

ReconstructionInputs reference_reconstruction_inputs(const engine::LeakageModel& leakage,
                                                     double mu_Pa_s) {
  ReconstructionInputs in;
  // Finer below 5 bar, where 10/p_B curves most (the interpolation stays within 1e-3 bar of
  // K3A p_B = 10 bar).
  for (int i = 0; i < 80; ++i) in.p_bar.push_back(1.0 + 0.05 * i);
  for (int i = 0; i <= 100; ++i) in.p_bar.push_back(5.0 + 0.25 * i);
  in.hold_gauge_at_zero_bar = 2.9032;
  in.hold_slope = -0.11511;
  in.leakage = leakage;
  in.mu_Pa_s = mu_Pa_s;
  return in;
}

}  // namespace vdvp::control

#pragma once
// A constructed system and event for the valve-sizing tests (test_flow_gain, test_nlp_bound)
// whose 8.1-8.4 answer is closed form: constant M_1M, Q_A* = c1 beta (no pressure or speed
// dependence), the linear load p = b Q, a linear spring, a solid pivot, constant speed, and one
// reference step with a rise-time target. Then beta_ss = p_ref / (b c1), the desired beta is a
// ramp at (beta_1 - beta_0) / T, p_A = b c1 beta and p_D* = (M_spring + M_1 - C_S beta')/|tau_RC|.
#include <cmath>
#include <memory>
#include <string>

#include "common/units.hpp"
#include "control/duty_cycle.hpp"
#include "control/duty_system.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/surrogate.hpp"

namespace vdvp::control::sizing_fixture {

inline constexpr double kC1 = 5.0;  // Q_A* [L/min per deg]
inline constexpr double kB = 0.5;   // load [bar per L/min]
inline constexpr double kRpm = 2000.0;
inline constexpr double kStepAt = 1.0;  // [s]
inline constexpr double kRise = 0.1;    // T_k [s]

// Q_A* = c1 beta_deg, M_1M = m1 [N m], M_1A = 0, as polynomials of the 8.17-8.19 variables.
inline engine::PlantSurrogates surrogates(double m1) {
  auto model = [](const std::string& name, const std::string& unit, std::vector<std::vector<int>> t,
                  std::vector<double> c) {
    engine::PolynomialSpec s;
    s.name = name;
    s.response = name;
    s.response_unit = unit;
    s.variables = {{"speed_rpm", "rpm", 1}, {"p_out_bar", "bar", 1}, {"beta_deg", "deg", 1}};
    engine::PolynomialModel m(s, std::move(t), {0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}, std::move(c),
                              name);
    m.box_min = {500, 0, 0.5};
    m.box_max = {6000, 25, 5.5};
    return m;
  };
  engine::SurrogateModel s;
  s.set_source("constructed.json");
  s.add(model("m1_mean", "N m", {{0, 0, 0}}, {m1}));
  s.add(model("m1_amplitude", "N m", {{0, 0, 0}}, {0.0}));
  s.add(model("q_a", "L/min", {{0, 0, 1}}, {kC1}));
  return engine::PlantSurrogates(s);
}

// The reference pump with a linear spring of rate k [N/m].
inline DutySystem system(double m1, double k_spring = 28.59e3) {
  engine::Pump p =
      engine::load_pump(std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json");
  p.adjustment.spring.kind = engine::SpringModel::Kind::kLinear;
  p.adjustment.spring.k_linear = k_spring;
  p.adjustment.tau_rc = p.adjustment.dVD_dbeta = -1e-4;
  DutySystem s;
  s.where = "constructed system";
  s.name = "constructed";
  s.pump = std::make_shared<const engine::Pump>(p);
  s.surrogates = surrogates(m1);
  s.surrogate_source = "constructed.json";
  return s;
}

// 2000 rpm, p = b Q, p_ref p0 -> p1 at 1 s with a rise-time target of 0.1 s (event window
// [1, 1.5] s). events = false: the same cycle without its event.
inline DutyCycle cycle(double p0_bar, double p1_bar, bool events = true) {
  DutyCycle c;
  c.meta.name = "constructed";
  c.t = {0.0, kStepAt, 2.0};
  c.values[static_cast<int>(Column::kSpeed)].assign(3, units::rpm_to_rad_per_s(kRpm));
  c.values[static_cast<int>(Column::kPRef)] = {units::bar_to_pa(p0_bar), units::bar_to_pa(p1_bar),
                                               units::bar_to_pa(p1_bar)};
  c.values[static_cast<int>(Column::kLoadA)].assign(3, 0.0);
  c.values[static_cast<int>(Column::kLoadB)].assign(3, kB * units::kPaPerBar / units::kM3sPerLpm);
  c.interpolation[static_cast<int>(Column::kSpeed)] = Interpolation::kLinear;
  for (Column k : {Column::kPRef, Column::kLoadA, Column::kLoadB})
    c.interpolation[static_cast<int>(k)] = Interpolation::kHold;
  if (events) {
    CycleEvent e;
    e.t_start_s = kStepAt;
    e.t_end_s = kStepAt + 0.5;
    e.kind = EventKind::kPRefStep;
    e.direction = p1_bar > p0_bar ? Direction::kUp : Direction::kDown;
    e.label = "constructed step";
    e.targets.rise_time_s = kRise;
    c.events.push_back(e);
  }
  return c;
}

// Steady beta [rad] at a reference [bar]: Q = p / b = c1 beta_deg.
inline double beta_ss(double p_bar) { return units::deg_to_rad(p_bar / kB / kC1); }

// p_D* of 8.2 for this system, closed form [Pa gauge].
inline double p_d_star(const DutySystem& s, double m1, double beta, double beta_dot) {
  const engine::AdjustmentSystem& a = s.pump->adjustment;
  const double ms = a.spring.k_linear * a.b_L * (a.l_f - (a.b_L * std::sin(beta) + a.l_0));
  return (ms + m1 - a.C_S * beta_dot) / -a.tau_rc;
}

}  // namespace vdvp::control::sizing_fixture

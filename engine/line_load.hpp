#pragma once
// An outlet line with a pressure relief valve in front of any of today's loads, written as a new
// component without touching the chamber or stator components. The pump's load orifice (3.24)
// now discharges into the line, whose pressure p_A is a state: V/K_mix dp_A/dt = Q_A - Q_relief -
// Q_load, K_mix of Eq. 3.21 (oil and entrained air). The load behind it takes Q_load(p_A): the
// load line (3.25) Q = p_A / R or the impedance (8.23) solved for Q. A fixed-pressure load is an
// ideal pressure source (the transmission's regulator): it holds p_A = p_out, so the line's volume
// has no effect and the relief valve sees p_out.
#include <vector>

#include "engine/case.hpp"
#include "engine/component.hpp"
#include "engine/pump_components.hpp"

namespace vdvp::engine {

// The relief valve's parameters, declared once: crack_bar, full_flow_bar, full_flow_lpm, lag_s.
const std::vector<ParameterDecl>& relief_parameters();

// Static opening (0..1) and flow [m^3/s] of the relief valve at a line pressure [Pa abs].
double relief_opening(const ReliefValve& v, double p_abs);
double relief_flow(const ReliefValve& v, double opening, double p_abs, double p_tank);

class LineLoad final : public Component {
 public:
  // Input p_hp; outputs q_a, p_a, q_relief, q_load, g_a = d q_a / d p_hp, p_a_gauge; states p_line
  // (unless the load holds the pressure) and the poppet opening x (when the valve has a lag).
  // LoadCoefficients::kInputs: the load behind the line is p = a Q|Q| + b Q with a, b from the
  // inputs "load_a" [Pa/(m^3/s)^2] and "load_b" [Pa/(m^3/s)] (a duty cycle's load).
  LineLoad(std::string name, const Case& c, const CaseFluid& f,
           LoadCoefficients coefficients = LoadCoefficients::kCase);
  void initial_state(double* x) const override;
  bool evaluate_outputs(const Context& c, Scratch* s, double* y) const override;
  bool derivatives(const Context& c, Scratch* s, double* xdot) const override;
  bool event_functions(const Context& c, Scratch* s, double* g) const override;
  enum Out { kQa, kPa, kQrelief, kQload, kGa, kPaGauge, kOutCount };

 private:
  double line_pressure(const Context& c) const;
  double opening(const Context& c, double p) const;
  double load_flow(double p_abs, double a, double b) const;
  OutletModel m_;
  CaseFluid f_;
  double a_load_, p_out_, p_tank_, p_init_;
  bool pinned_;  // a fixed-pressure load holds the line
  bool inputs_;  // a and b are inputs
  int i_p_ = -1, i_x_ = -1;
};

}  // namespace vdvp::engine

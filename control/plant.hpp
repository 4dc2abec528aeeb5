#pragma once
// What every plant (the simplified plant of 8.13-8.16, the full model of Ch. 3 and 6) presents to
// the valves and controllers wired to it: the names of its signals inside the composed system.
// Valves and controllers connect to these names only, so any controller runs on either plant.
//
// Signs and units: SI; flow into the control chamber D positive; M_1 in the engine's sign
// (positive increases beta, as 6.1; 8.14 prints the opposite, converted at the surrogate boundary).
#include <string>

namespace vdvp::control {

struct PlantSignals {
  std::string beta, beta_dot;  // [rad], [rad/s]
  std::string p_a_gauge;       // delivery line / load pressure [Pa gauge]
  std::string p_d_gauge;       // control chamber pressure [Pa gauge]
  std::string q_a;             // delivered flow [m^3/s]
  std::string m1_star;         // internal moment [N m]
  std::string k_mix_d;         // bulk modulus in the control chamber at p_D abs (3.21) [Pa]
  std::string v_d;             // control chamber volume [m^3]
  std::string q_d_input;       // the input the valve's flow into D connects to [m^3/s]
};

// Signals the plant reads from the duty cycle (control/duty_cycle.hpp: component "cycle").
struct PlantInputs {
  std::string omega = "cycle.omega";        // shaft speed [rad/s]
  std::string load_a = "cycle.load_a";      // p = a Q^2 + b Q: a [Pa/(m^3/s)^2]
  std::string load_b = "cycle.load_b";      // b [Pa/(m^3/s)]
  std::string q_demand = "cycle.q_demand";  // a flow demand instead of a, b [m^3/s]
};

}  // namespace vdvp::control

#pragma once
// The baseline valve block of Ch. 7 in the time domain: V2 (7.2), V3 (7.3-7.5) with the 30 ms
// delay on CMD, V1 (7.7-7.9, sign corrected per control-notes Sec. 0.2) and the transmission
// controller that turns p_ref into CMD through the block's inverted steady-state map.
//
// Units: inside, the block works as the text does -- pressures in bar ABSOLUTE (tank 1 bar,
// L133), flows in L/min, CMD in V -- because its tanh switch (the "10" of 7.9), K1, K_O and the
// schedules are stated in those units. Only its boundary is SI: it reads the plant's gauge
// pressures [Pa] (p_abs_bar = p_gauge_Pa / 1e5 + p_tank_bar, the tank being the gauge datum) and
// writes q_d [m^3/s], flow into the control chamber D positive.
//
// The scheduled gains are applied at the input of each unity-gain transfer function (a static map
// such as p_B,ss = K2(p_A) p_A, then G2), so a time-varying gain stays well defined
// (control-notes Sec. 1A). Every transfer function runs as an engine::LinearBlock.
#include <functional>
#include <optional>
#include <string>

#include "control/baseline_params.hpp"
#include "control/baseline_schedules.hpp"
#include "control/plant.hpp"
#include "engine/component.hpp"
#include "engine/system.hpp"
#include "solvers/transfer_function.hpp"

namespace vdvp::control {

// --- the block's steady state (transmission-controller calibration, control-notes Sec. 3) ---

// The static regulation condition of the block, G_f{p_A} = K_A p_C at rest, with
// p_C = K3A(p_B) p_B - K3B(p_B) CMD and p_B = K2(p_A) p_A (all bar abs).
class BaselineSteadyMap {
 public:
  BaselineSteadyMap(const BaselineParams& p, const BaselineSchedules& s);
  // The CMD [V] that makes p_A [bar abs] the block's regulated pressure: explicit,
  // CMD = (K3A(p_B) p_B - p_A / K_A) / K3B(p_B).
  double cmd_for(double p_a_bar) const;
  double cmd_for_dpa(double p_a_bar) const;  // its derivative [V/bar]
  // The forward map: the p_A [bar abs] the block regulates to at a given CMD, found by
  // safeguarded Newton on cmd_for (monotone decreasing over lo..hi). SolverError when CMD is
  // outside cmd_for's range on [lo, hi].
  double p_a_for(double cmd_v, double lo_bar = 1.0, double hi_bar = 30.0) const;
  // The static pilot pressure p_C [bar abs] at p_A and CMD.
  double p_c(double p_a_bar, double cmd_v) const;

 private:
  double k_a_;
  BaselineSchedules s_;
};

// --- components (static parts; the dynamics are engine::LinearBlock) ---

// The boundary: inputs p_a_gauge, p_d_gauge [Pa]; outputs p_a, p_d [bar abs] and the V2 input
// K2(p_A) p_A [bar] (7.2).
class BaselineInputs final : public engine::Component {
 public:
  BaselineInputs(std::string name, const BaselineSchedules& s, double p_tank_bar);
  enum In { kPaGauge, kPdGauge };
  enum Out { kPa, kPd, kV2In };
  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;
  bool jacobian(const engine::Context& c, engine::Scratch* s,
                engine::JacobianBlocks& J) const override;

 private:
  ScheduleTable k2_;
  double p_tank_bar_;
};

// V3's scheduled gains at its TF inputs: inputs p_b [bar] (G2's output) and cmd_delayed [V];
// outputs g3a_in = K3A(p_B) p_B [bar] (7.3) and g3b_in = K3B(p_B) CMD(t - 0.03) [bar] (7.4).
class BaselineV3Gains final : public engine::Component {
 public:
  BaselineV3Gains(std::string name, const BaselineSchedules& s);
  enum In { kPb, kCmdDelayed };
  enum Out { kG3aIn, kG3bIn };
  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;
  bool jacobian(const engine::Context& c, engine::Scratch* s,
                engine::JacobianBlocks& J) const override;

 private:
  ScheduleTable k3a_, k3b_;
};

// y = a - k b (inputs a, b; one unit): V3's G3A - G3B (k = 1) and V1's pilot balance
// G_f{p_A} - K_A p_C (k = K_A).
class WeightedDifference final : public engine::Component {
 public:
  WeightedDifference(std::string name, double k, const std::string& unit);
  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;
  bool jacobian(const engine::Context& c, engine::Scratch* s,
                engine::JacobianBlocks& J) const override;

 private:
  double k_;
};

// V1's metering, 7.9 with the sign corrected (control-notes Sec. 0.2):
// sigma = (1 + tanh(10 y)) / 2, Q_D = K1 [sigma (G_f{p_A} - p_D - K_O(p_A)) + (1 - sigma)(p_tank -
// p_D)]. Inputs y = G1{G_f{p_A} - K_A p_C}, gf_pa = G_f{p_A}, p_a (K_O's argument), p_d [bar abs];
// outputs q_d [m^3/s] (into D positive: V1 open, sigma -> 1, fills D from line A; closed it drains
// D to tank), sigma [-] and q_d_lpm [L/min].
class BaselineV1 final : public engine::Component {
 public:
  BaselineV1(std::string name, const BaselineParams& p, const BaselineSchedules& s);
  enum In { kY, kGfPa, kPa, kPd };
  enum Out { kQd, kSigma, kQdLpm };
  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;
  bool jacobian(const engine::Context& c, engine::Scratch* s,
                engine::JacobianBlocks& J) const override;

 private:
  double k1_, p_tank_, gain_;
  ScheduleTable k_o_;
};

// The solenoid command and its 30 ms delay (7.4). CMD is exogenous (a function of time only), so
// the delay is exact without a history buffer: the source is its own history, evaluated at
// t - delay. Outputs cmd = CMD(t) and cmd_delayed = CMD(t - delay) [V]; with a p_ref source also
// p_ref [bar abs]. The source must be defined for t - delay < t0 (a cycle holds its first value).
// A step of the source at t_k is a step of cmd_delayed at exactly t_k + delay: an integrator that
// knows t_k should stop there (the solver otherwise finds it by step rejection).
class BaselineCommand final : public engine::Component {
 public:
  // The cycle's cmd column (or any prescribed CMD [V]).
  static std::unique_ptr<BaselineCommand> from_cmd(std::string name,
                                                   std::function<double(double)> cmd_v,
                                                   double delay_s);
  // The transmission controller: CMD(t) = map.cmd_for(p_ref(t)), p_ref [Pa gauge] converted to
  // bar abs with p_tank_bar.
  static std::unique_ptr<BaselineCommand> transmission_controller(
      std::string name, const BaselineSteadyMap& map, std::function<double(double)> p_ref_gauge_pa,
      double p_tank_bar, double delay_s);
  enum Out { kCmd, kCmdDelayed, kPRef };
  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;
  bool jacobian(const engine::Context& c, engine::Scratch* s,
                engine::JacobianBlocks& J) const override;
  double cmd_at(double t) const;  // CMD(t) [V]
  double delay() const { return delay_; }

 private:
  BaselineCommand(std::string name, double delay_s, bool from_p_ref);
  std::function<double(double)> cmd_, p_ref_;
  std::unique_ptr<BaselineSteadyMap> map_;
  double p_tank_bar_ = 1.0, delay_ = 0.03;
  bool from_p_ref_ = false;
};

// --- the transfer functions of 7.2-7.8 with unity static gain ---
struct BaselineTransferFunctions {
  solvers::TransferFunction g2, g3a, g3b, g3f, gf, g1;  // G3B without its delay
};
BaselineTransferFunctions baseline_transfer_functions(const BaselineParams& p);

// --- composition ---

// The exogenous sources of the block: p_ref(t) [Pa gauge] for the transmission controller
// (cmd_source "p_ref") or CMD(t) [V] (cmd_source "cycle_cmd"); only the one selected is needed.
struct BaselineSources {
  std::function<double(double)> p_ref_gauge_pa;
  std::function<double(double)> cmd_v;
};

// Where the block's transfer functions start (each in steady state, x' = 0, for its input at the
// start): at p_A = p_a_gauge_pa when given, else at the pressure the block itself regulates to at
// the start command CMD(t0 - delay) (BaselineSteadyMap::p_a_for), so a run starts without a
// filter transient. At that p_A, y = 0 and sigma = 1/2.
struct BaselineStart {
  double t0 = 0.0;
  std::optional<double> p_a_gauge_pa;
};

// Signal names of what add_baseline_block added.
struct BaselineSignals {
  std::string q_d;                      // [m^3/s] into D (connected to plant.q_d_input)
  std::string q_d_lpm;                  // [L/min]
  std::string sigma;                    // V1 switch [-]
  std::string p_a, p_d;                 // [bar abs] as the block sees them
  std::string p_b, p_c;                 // V2 and V3 outputs [bar abs]
  std::string y;                        // G1's output [bar]
  std::string cmd, cmd_delayed;         // [V]
  double p_a0_bar = 0;                  // the p_A [bar abs] the transfer functions start from
  std::vector<std::string> components;  // names of every component added
};

// Adds the block's components (names "<prefix>_in", "_g2", "_v3_gains", "_g3a", "_g3b",
// "_v3_sum", "_g3f", "_gf", "_v1_pilot", "_g1", "_v1", "_cmd") to b, wires them, reads
// plant.p_a_gauge and plant.p_d_gauge and connects its q_d to plant.q_d_input.
// InputError when the selected source is missing or the parameters are invalid.
BaselineSignals add_baseline_block(engine::SystemBuilder& b, const BaselineParams& p,
                                   const BaselineSchedules& s, const PlantSignals& plant,
                                   const BaselineSources& src, const BaselineStart& start = {},
                                   const std::string& prefix = "baseline");

}  // namespace vdvp::control

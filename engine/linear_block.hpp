#pragma once
// A linear time-invariant block (a filter, a valve's or amplifier's dynamics, a PI law) as a
// component: the realisation of a solvers::TransferFunction, input "u", output "y", states
// x0..x(n-1). Scheduled gains belong in front of it as static maps, so a time-varying gain never
// scales a state (control-notes Sec. 1A).
#include <string>

#include "engine/component.hpp"
#include "solvers/transfer_function.hpp"

namespace vdvp::engine {

class LinearBlock final : public Component {
 public:
  // atol: the integrator's absolute tolerance on the states, in the output's unit per unit DC
  // gain (the realisation's states are scaled to the output's size). initial_u: the input at
  // which the block starts in steady state (x' = 0); a block with a pole at the origin starts
  // at zero.
  LinearBlock(std::string name, const solvers::TransferFunction& tf, std::string in_unit,
              std::string out_unit, double atol = 1e-6, double initial_u = 0.0);
  const solvers::StateSpace& state_space() const { return ss_; }
  void initial_state(double* x) const override;
  bool evaluate_outputs(const Context& c, Scratch* s, double* y) const override;
  bool derivatives(const Context& c, Scratch* s, double* xdot) const override;
  bool jacobian(const Context& c, Scratch* s, JacobianBlocks& J) const override;
  // The steady state at a constant input (zero where A is singular).
  Eigen::VectorXd steady_state(double u) const;
  // Sets the input the block starts from in steady state.
  void set_initial_input(double u) { u0_ = u; }

 private:
  solvers::StateSpace ss_;
  double u0_;
};

}  // namespace vdvp::engine

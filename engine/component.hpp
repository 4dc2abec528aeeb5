#pragma once
// A component of a composed simulation: it declares its named states, inputs, outputs,
// parameters and events once, and evaluates them with const functions whose scratch memory the
// composer owns (engine/system.hpp). A new valve, load or controller is a new component, not an
// edit to the pump model.
//
// Signals: every output of a component and every one of its states is a signal
// "component.name" other components' inputs connect to. Outputs may depend on the component's
// inputs directly (feedthrough, declared per input) or only on its states and time; the composer
// orders components by feedthrough so that each output is computed after what it reads.
#include <Eigen/Dense>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "solvers/ode.hpp"

namespace vdvp::engine {

struct StateDecl {
  std::string name, unit;
  double atol = 1.0;  // absolute tolerance of the integrator, in the state's SI unit
  double lo = -std::numeric_limits<double>::infinity();  // physical range, for messages
  double hi = std::numeric_limits<double>::infinity();
  double typical = 1.0;  // magnitude for finite-difference steps
};

struct InputDecl {
  std::string name, unit;
  bool feedthrough = true;  // some output reads it directly (else only the derivatives do)
  double typical = 1.0;     // magnitude for finite-difference steps
};

struct OutputDecl {
  std::string name, unit;
};

// One parameter, declared once with its key (unit in the key), unit, meaning, default and range:
// readers, validation messages and the JSON writer all take it from here.
struct ParameterDecl {
  std::string key, unit, description;
  double value = 0.0;  // default, in the key's unit
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool required = false;
};

// What a component sees at one evaluation: time, its own slice of the state, its inputs.
struct Context {
  double t = 0;
  const double* x = nullptr;
  const double* u = nullptr;
};

// Per-evaluation memory of a component (caches, intermediate results). Owned by the composer,
// one per concurrent evaluation, so the component itself stays const and shareable.
class Scratch {
 public:
  virtual ~Scratch() = default;
};

// Analytic Jacobian blocks of one component at a context: fx = df/dx, fu = df/du, gx = dg/dx,
// gu = dg/du (g the outputs). A component that provides them fills fx and gx completely and the
// fu, gu columns of the inputs it marks in u_known; the composer differentiates the rest.
// A component may also have linearised an input with respect to its own states itself (a
// hydraulic port told the conductance of what is attached, as Hopsan's nodes are): it marks the
// input in u_own, and the composer then adds the input's sensitivity only through other states.
struct JacobianBlocks {
  Eigen::MatrixXd fx, fu, gx, gu;
  std::vector<char> u_known, u_own;
};

class Component {
 public:
  explicit Component(std::string name) : name_(std::move(name)) {}
  virtual ~Component() = default;
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;

  const std::string& name() const { return name_; }
  const std::vector<StateDecl>& states() const { return states_; }
  const std::vector<InputDecl>& inputs() const { return inputs_; }
  const std::vector<OutputDecl>& outputs() const { return outputs_; }
  const std::vector<solvers::EventSpec>& events() const { return events_; }
  int num_states() const { return static_cast<int>(states_.size()); }
  int num_inputs() const { return static_cast<int>(inputs_.size()); }
  int num_outputs() const { return static_cast<int>(outputs_.size()); }
  int num_events() const { return static_cast<int>(events_.size()); }
  // Index of a declared name, -1 when absent.
  int input_index(const std::string& n) const;
  int output_index(const std::string& n) const;
  int state_index(const std::string& n) const;

  virtual std::unique_ptr<Scratch> make_scratch() const { return nullptr; }
  // Outputs that depend on nothing (no states, inputs or time): evaluated once, at build.
  virtual bool constant() const { return false; }
  virtual void initial_state(double* /*x*/) const {}
  // y = g(t, x, u). Reads only feedthrough inputs. False on a non-finite or unusable value (the
  // integrator then retries with a smaller step).
  virtual bool evaluate_outputs(const Context& c, Scratch* s, double* y) const = 0;
  // dx/dt = f(t, x, u), called after evaluate_outputs() at the same (t, x, u) with every input.
  virtual bool derivatives(const Context& /*c*/, Scratch* /*s*/, double* /*xdot*/) const {
    return true;
  }
  // Analytic blocks (see JacobianBlocks), sized by the composer and zeroed. False: none given.
  virtual bool jacobian(const Context& /*c*/, Scratch* /*s*/, JacobianBlocks& /*J*/) const {
    return false;
  }
  // Error weights of the states (solvers::OdeSystem::error_reference): the local error of state i
  // is held to s_i (rtol |v_i| + atol_i). Called after evaluate_outputs() at the same (t, x) on
  // the same scratch, with v = x and s = 1 on entry. A state that is a function y(p) of a
  // pressure (a mass) sets v_i = p and s_i = dy/dp: it is held to the error of its pressure.
  virtual bool has_error_reference() const { return false; }
  virtual void error_reference(const Scratch* /*s*/, const double* /*x*/, double* /*v*/,
                               double* /*scale*/) const {}
  // Event functions g_k(t, x, u), one per declared event.
  // False when they read only t and the component's states: when no event function reads an
  // input, the composer evaluates no outputs for them (CVODE calls them at every step).
  virtual bool events_read_inputs() const { return true; }
  virtual bool event_functions(const Context& /*c*/, Scratch* /*s*/, double* /*g*/) const {
    return true;
  }
  // At a located event k of this component: may change its states x in place (returns true).
  virtual bool on_event(double /*t*/, int /*k*/, int /*direction*/, double* /*x*/) const {
    return false;
  }

 protected:
  int add_state(StateDecl d);
  int add_input(InputDecl d);
  int add_output(OutputDecl d);
  int add_event(solvers::EventSpec e);

 private:
  std::string name_;
  std::vector<StateDecl> states_;
  std::vector<InputDecl> inputs_;
  std::vector<OutputDecl> outputs_;
  std::vector<solvers::EventSpec> events_;
};

}  // namespace vdvp::engine

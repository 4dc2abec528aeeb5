#pragma once
// The composer: components wired by name into one solvers::OdeSystem (Drake's diagram builder,
// without the weight). The state vector is the components' states in the order they were added;
// signals are every component's states and outputs; each input is connected to one signal.
//
// Evaluation: outputs in feedthrough order, then every component's derivatives. The Jacobian is
// assembled by the chain rule from per-component blocks: analytic where a component gives them,
// forward differences of that component alone for the rest (only for inputs that depend on a
// state at all).
#include <memory>
#include <string>
#include <vector>

#include "engine/component.hpp"
#include "solvers/ode.hpp"

namespace vdvp::engine {

class System;

class SystemBuilder {
 public:
  explicit SystemBuilder(std::string where = "system") : where_(std::move(where)) {}
  // Adds a component (its name must be unique) and returns it.
  template <class C>
  C& add(std::unique_ptr<C> c) {
    C& ref = *c;
    add_component(std::move(c));
    return ref;
  }
  // Connects the signal `from` ("component.output" or "component.state") to the input `to`
  // ("component.input").
  void connect(const std::string& from, const std::string& to);
  // InputError (exit 2) naming both ends for an unknown name, an input connected twice or not at
  // all, or a cycle of direct feedthrough.
  std::unique_ptr<System> build();

 private:
  void add_component(std::unique_ptr<Component> c);
  std::string where_;
  std::vector<std::unique_ptr<Component>> components_;
  std::vector<std::pair<std::string, std::string>> links_;
};

class System final : public solvers::OdeSystem {
 public:
  ~System() override;

  // --- solvers::OdeSystem ---
  int size() const override { return n_; }
  bool rhs(double t, const double* y, double* ydot) override;
  bool has_jacobian() const override { return true; }
  bool jacobian(double t, const double* y, const double* fy,
                Eigen::Ref<Eigen::MatrixXd> J) override;
  int quadrature_size() const override { return static_cast<int>(quad_signals_.size()); }
  bool quadrature_rhs(double t, const double* y, double* q) override;
  std::vector<double> quadrature_atol() const override { return quad_atol_; }
  std::vector<solvers::EventSpec> event_specs() const override { return event_specs_; }
  bool event_functions(double t, const double* y, double* g) override;
  bool on_event(double t, double* y, const std::vector<solvers::EventRecord>& fired) override;
  // The components' error weights (Component::error_reference), from their outputs at (t, y):
  // the integrator's last evaluation when it was there (CVODE weighs a step with the state it
  // has just accepted, whose quadratures it evaluated), else a fresh one.
  bool has_error_reference() const override { return has_error_reference_; }
  void error_reference(double t, const double* y, double* v, double* s) const override;

  // --- composition ---
  void initial_state(double* y) const;
  std::vector<double> abs_tolerances() const;
  std::vector<std::string> state_units() const;  // StateDecl::unit of every state, in order
  // Signal index by "component.name"; InputError naming the system when absent.
  int signal(const std::string& name) const;
  bool has_signal(const std::string& name) const;
  // First state index of a component (its states follow contiguously); -1 if it has none.
  int state_offset(const std::string& component) const;
  const Component& component(const std::string& name) const;
  // Integrates these signals as quadratures (exact means); atol per signal (empty: no error
  // control on them).
  void set_quadratures(const std::vector<std::string>& signals, std::vector<double> atol);

  // Evaluates every output at (t, y) on the observer workspace (not the integrator's) and
  // returns false on a non-finite value; value() and scratch() then read that evaluation.
  bool observe(double t, const double* y) const;
  double value(int signal) const;
  // The first signal of the last observation that is not finite ("" if none), for messages.
  std::string non_finite_signal() const;
  // The observer workspace's scratch of a component (stable for the system's life).
  const Scratch* scratch(const std::string& component) const;

 private:
  friend class SystemBuilder;
  struct Workspace;
  struct Node;
  System();
  // Outputs of every component (derivatives = false) or of those the derivatives need, then
  // the derivatives.
  bool evaluate(double t, const double* y, Workspace& w, bool derivatives, double* ydot) const;
  void finite_difference(const Node& nd, double t, const double* y, Workspace& base,
                         JacobianBlocks& b, bool states, const std::vector<char>& want_u) const;

  std::string where_;
  std::vector<std::unique_ptr<Component>> components_;
  std::vector<std::unique_ptr<Node>> nodes_;
  std::vector<int> order_;      // components in feedthrough order, constant ones left out
  std::vector<int> rhs_order_;  // the same without observers (nothing with states reads them)
  int n_ = 0, n_signals_ = 0;
  std::vector<std::string> signal_names_;
  std::vector<char> signal_active_;  // depends on some state (else its sensitivity is zero)
  std::vector<char> node_needed_;    // its outputs reach a derivative (else the Jacobian skips it)
  std::vector<int> quad_signals_;
  std::vector<double> quad_atol_;
  std::vector<solvers::EventSpec> event_specs_;
  std::vector<std::pair<int, int>> event_owner_;  // (component, local event)
  bool events_read_inputs_ = false;
  bool has_error_reference_ = false;  // some component weighs its states itself  // some event
                                      // function reads an input (else no evaluation)
  mutable std::unique_ptr<Workspace> ws_, obs_, fd_;
};

}  // namespace vdvp::engine

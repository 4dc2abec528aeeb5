#include "engine/component.hpp"

namespace vdvp::engine {

namespace {
template <class D>
int find(const std::vector<D>& v, const std::string& n) {
  for (size_t i = 0; i < v.size(); ++i)
    if (v[i].name == n) return static_cast<int>(i);
  return -1;
}
}  // namespace

int Component::input_index(const std::string& n) const { return find(inputs_, n); }
int Component::output_index(const std::string& n) const { return find(outputs_, n); }
int Component::state_index(const std::string& n) const { return find(states_, n); }

int Component::add_state(StateDecl d) {
  states_.push_back(std::move(d));
  return num_states() - 1;
}
int Component::add_input(InputDecl d) {
  inputs_.push_back(std::move(d));
  return num_inputs() - 1;
}
int Component::add_output(OutputDecl d) {
  outputs_.push_back(std::move(d));
  return num_outputs() - 1;
}
int Component::add_event(solvers::EventSpec e) {
  events_.push_back(std::move(e));
  return num_events() - 1;
}

}  // namespace vdvp::engine

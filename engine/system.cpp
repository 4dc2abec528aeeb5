#include "engine/system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "common/error.hpp"

namespace vdvp::engine {

struct System::Node {
  int index = 0;  // of the component
  int x_offset = 0, nx = 0, nu = 0, ny = 0, out_offset = 0;
  std::vector<int> source;  // signal per input
  std::vector<char> feedthrough;
  int event_offset = 0;
};

struct System::Workspace {
  std::vector<double> values;          // every signal
  std::vector<std::vector<double>> u;  // inputs per component
  std::vector<std::unique_ptr<Scratch>> scratch;
  std::vector<double> ydot;
  std::vector<JacobianBlocks> blocks;
  Eigen::MatrixXd S;                   // d signal / d y
  std::vector<double> xp, up, yp, fp;  // finite-difference buffers
  // The (t, y) of the last complete evaluation (values[0, n) hold its y); NaN: none.
  double t_eval = std::numeric_limits<double>::quiet_NaN();
};

System::System() = default;
System::~System() = default;

// --- builder ----------------------------------------------------------------------------

void SystemBuilder::add_component(std::unique_ptr<Component> c) {
  for (const auto& o : components_)
    if (o->name() == c->name())
      throw InputError(where_, "two components are named '" + c->name() + "'");
  components_.push_back(std::move(c));
}

void SystemBuilder::connect(const std::string& from, const std::string& to) {
  links_.emplace_back(from, to);
}

namespace {

std::pair<std::string, std::string> split_name(const std::string& full, const std::string& where) {
  const size_t dot = full.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == full.size())
    throw InputError(where, "'" + full + "' is not of the form component.name");
  return {full.substr(0, dot), full.substr(dot + 1)};
}

}  // namespace

std::unique_ptr<System> SystemBuilder::build() {
  std::unique_ptr<System> s(new System());
  s->where_ = where_;
  const int nc = static_cast<int>(components_.size());
  std::map<std::string, int> comp_index;
  for (int c = 0; c < nc; ++c) comp_index[components_[c]->name()] = c;

  // Signals: all states first (in component order), then all outputs.
  std::map<std::string, int> signal_of;
  int n = 0;
  for (int c = 0; c < nc; ++c) {
    auto nd = std::make_unique<System::Node>();
    nd->index = c;
    const Component& k = *components_[c];
    nd->x_offset = n;
    nd->nx = k.num_states();
    nd->nu = k.num_inputs();
    nd->ny = k.num_outputs();
    nd->source.assign(nd->nu, -1);
    for (const auto& in : k.inputs()) nd->feedthrough.push_back(in.feedthrough ? 1 : 0);
    for (int i = 0; i < nd->nx; ++i) {
      signal_of[k.name() + "." + k.states()[i].name] = n + i;
      s->signal_names_.push_back(k.name() + "." + k.states()[i].name);
    }
    n += nd->nx;
    s->nodes_.push_back(std::move(nd));
  }
  s->n_ = n;
  int m = n;
  for (int c = 0; c < nc; ++c) {
    const Component& k = *components_[c];
    s->nodes_[c]->out_offset = m;
    for (const auto& o : k.outputs()) {
      const std::string full = k.name() + "." + o.name;
      if (signal_of.count(full))
        throw InputError(where_, "'" + full + "' is both a state and an output");
      signal_of[full] = m++;
      s->signal_names_.push_back(full);
    }
  }
  s->n_signals_ = m;
  std::vector<int> owner(m, -1);
  for (int c = 0; c < nc; ++c) {
    const auto& nd = *s->nodes_[c];
    for (int i = 0; i < nd.nx; ++i) owner[nd.x_offset + i] = c;
    for (int i = 0; i < nd.ny; ++i) owner[nd.out_offset + i] = c;
  }

  for (const auto& [from, to] : links_) {
    if (!signal_of.count(from)) {
      const auto [cn, sn] = split_name(from, where_);
      throw InputError(
          where_,
          "cannot connect '" + from + "' to '" + to + "': " +
              (comp_index.count(cn) ? "component '" + cn + "' has no output or state '" + sn + "'"
                                    : "no component '" + cn + "'"));
    }
    const auto [cn, in] = split_name(to, where_);
    if (!comp_index.count(cn))
      throw InputError(where_,
                       "cannot connect '" + from + "' to '" + to + "': no component '" + cn + "'");
    const int c = comp_index[cn];
    const int k = components_[c]->input_index(in);
    if (k < 0)
      throw InputError(where_, "cannot connect '" + from + "' to '" + to + "': component '" + cn +
                                   "' has no input '" + in + "'");
    int& src = s->nodes_[c]->source[k];
    if (src >= 0)
      throw InputError(where_, "input '" + to + "' is connected twice: to '" +
                                   s->signal_names_[src] + "' and to '" + from + "'");
    src = signal_of[from];
  }
  for (int c = 0; c < nc; ++c)
    for (int k = 0; k < s->nodes_[c]->nu; ++k)
      if (s->nodes_[c]->source[k] < 0)
        throw InputError(where_, "input '" + components_[c]->name() + "." +
                                     components_[c]->inputs()[k].name +
                                     "' is not connected to any signal");

  // Feedthrough order (Kahn): c after d when a feedthrough input of c reads an output of d.
  std::vector<std::vector<int>> after(nc);
  std::vector<int> indeg(nc, 0);
  for (int c = 0; c < nc; ++c) {
    std::set<int> preds;
    const auto& nd = *s->nodes_[c];
    for (int k = 0; k < nd.nu; ++k)
      if (nd.feedthrough[k] && nd.source[k] >= n) preds.insert(owner[nd.source[k]]);
    for (int d : preds) {
      after[d].push_back(c);
      ++indeg[c];
    }
  }
  std::vector<int> ready;
  for (int c = 0; c < nc; ++c)
    if (indeg[c] == 0) ready.push_back(c);
  while (!ready.empty()) {
    const int c = ready.front();
    ready.erase(ready.begin());
    s->order_.push_back(c);
    for (int d : after[c])
      if (--indeg[d] == 0) ready.push_back(d);
  }
  if (static_cast<int>(s->order_.size()) != nc) {
    // Walk back along feedthrough links from a component left in the cycle to name it.
    int c = 0;
    while (indeg[c] == 0) ++c;
    std::vector<int> path;
    std::vector<std::string> hops;
    std::vector<int> seen(nc, -1);
    while (seen[c] < 0) {
      seen[c] = static_cast<int>(path.size());
      path.push_back(c);
      const auto& nd = *s->nodes_[c];
      for (int k = 0; k < nd.nu; ++k) {
        const int src = nd.source[k];
        if (nd.feedthrough[k] && src >= n && indeg[owner[src]] > 0) {
          hops.push_back(s->signal_names_[src] + " -> " + components_[c]->name() + "." +
                         components_[c]->inputs()[k].name);
          c = owner[src];
          break;
        }
      }
    }
    std::string loop;
    for (size_t i = seen[c]; i < hops.size(); ++i) loop += (loop.empty() ? "" : ", ") + hops[i];
    throw InputError(where_, "algebraic loop (a cycle of direct feedthrough): " + loop +
                                 "; break it with a state (a volume, a lag) or a delay");
  }

  // Signals that depend on some state; the rest have zero sensitivity.
  s->signal_active_.assign(m, 0);
  for (int i = 0; i < n; ++i) s->signal_active_[i] = 1;
  for (int c : s->order_) {
    const auto& nd = *s->nodes_[c];
    bool active = nd.nx > 0;
    for (int k = 0; k < nd.nu && !active; ++k)
      active = nd.feedthrough[k] && s->signal_active_[nd.source[k]];
    for (int i = 0; i < nd.ny; ++i) s->signal_active_[nd.out_offset + i] = active;
  }

  // Components whose outputs reach some derivative, directly or through feedthrough: the
  // Jacobian needs their sensitivities; the others (observers) it skips.
  s->node_needed_.assign(nc, 0);
  for (auto it = s->order_.rbegin(); it != s->order_.rend(); ++it) {
    const int c = *it;
    const auto& nd = *s->nodes_[c];
    for (int d = 0; d < nc && !s->node_needed_[c]; ++d) {
      const auto& nd2 = *s->nodes_[d];
      if (nd2.nx == 0 && !s->node_needed_[d]) continue;
      for (int k = 0; k < nd2.nu; ++k) {
        const int src = nd2.source[k];
        // A state-free consumer passes sensitivities on through its feedthrough inputs only.
        if (src >= nd.out_offset && src < nd.out_offset + nd.ny &&
            (nd2.nx > 0 || nd2.feedthrough[k]))
          s->node_needed_[c] = 1;
      }
    }
  }

  for (int c = 0; c < nc; ++c)
    if (components_[c]->num_states() > 0 && components_[c]->has_error_reference())
      s->has_error_reference_ = true;
  // Events, named component.event.
  for (int c = 0; c < nc; ++c) {
    s->nodes_[c]->event_offset = static_cast<int>(s->event_specs_.size());
    if (components_[c]->num_events() > 0 && components_[c]->events_read_inputs())
      s->events_read_inputs_ = true;
    for (int k = 0; k < components_[c]->num_events(); ++k) {
      solvers::EventSpec e = components_[c]->events()[k];
      e.name = components_[c]->name() + "." + e.name;
      s->event_specs_.push_back(e);
      s->event_owner_.emplace_back(c, k);
    }
  }

  s->components_ = std::move(components_);
  std::vector<int> all = s->order_, consts;
  s->order_.clear();
  for (int c : all) {
    if (s->components_[c]->constant() && s->nodes_[c]->nu == 0 && s->nodes_[c]->nx == 0) {
      consts.push_back(c);
      continue;
    }
    s->order_.push_back(c);
    if (s->nodes_[c]->nx > 0 || s->node_needed_[c]) s->rhs_order_.push_back(c);
  }
  auto make_ws = [&] {
    auto w = std::make_unique<System::Workspace>();
    w->values.assign(m, 0.0);
    w->ydot.assign(n, 0.0);
    for (int c = 0; c < nc; ++c) {
      const auto& nd = *s->nodes_[c];
      w->u.emplace_back(nd.nu, 0.0);
      w->scratch.push_back(s->components_[c]->make_scratch());
      JacobianBlocks b;
      b.fx.resize(nd.nx, nd.nx);
      b.fu.resize(nd.nx, nd.nu);
      b.gx.resize(nd.ny, nd.nx);
      b.gu.resize(nd.ny, nd.nu);
      w->blocks.push_back(std::move(b));
    }
    w->S.resize(m, n);
    for (int c : consts) {
      const Context ctx{0.0, nullptr, nullptr};
      if (!s->components_[c]->evaluate_outputs(ctx, w->scratch[c].get(),
                                               &w->values[s->nodes_[c]->out_offset]))
        throw InputError(s->where_, "component '" + s->components_[c]->name() +
                                        "' has no finite constant outputs");
    }
    return w;
  };
  s->ws_ = make_ws();
  s->obs_ = make_ws();
  s->fd_ = make_ws();
  return s;
}

// --- evaluation -------------------------------------------------------------------------

bool System::evaluate(double t, const double* y, Workspace& w, bool derivatives,
                      double* ydot) const {
  w.t_eval = std::numeric_limits<double>::quiet_NaN();
  std::copy(y, y + n_, w.values.begin());
  for (int c : derivatives ? rhs_order_ : order_) {
    const Node& nd = *nodes_[c];
    double* u = w.u[c].data();
    for (int k = 0; k < nd.nu; ++k)
      if (nd.feedthrough[k]) u[k] = w.values[nd.source[k]];
    const Context ctx{t, y + nd.x_offset, u};
    if (!components_[c]->evaluate_outputs(ctx, w.scratch[c].get(), &w.values[nd.out_offset]))
      return false;
  }
  if (!derivatives) {
    w.t_eval = t;
    return true;
  }
  for (size_t c = 0; c < nodes_.size(); ++c) {
    const Node& nd = *nodes_[c];
    if (nd.nx == 0) continue;
    double* u = w.u[c].data();
    for (int k = 0; k < nd.nu; ++k)
      if (!nd.feedthrough[k]) u[k] = w.values[nd.source[k]];
    const Context ctx{t, y + nd.x_offset, u};
    if (!components_[c]->derivatives(ctx, w.scratch[c].get(), ydot + nd.x_offset)) return false;
  }
  for (int i = 0; i < n_; ++i)
    if (!std::isfinite(ydot[i])) return false;
  w.t_eval = t;
  return true;
}

void System::error_reference(double t, const double* y, double* v, double* s) const {
  Workspace& w = *ws_;
  if (!(w.t_eval == t && std::equal(y, y + n_, w.values.begin())) &&
      !evaluate(t, y, w, false, nullptr)) {
    std::fill(s, s + n_, std::numeric_limits<double>::quiet_NaN());  // CVODE then fails loudly
    return;
  }
  for (size_t c = 0; c < nodes_.size(); ++c) {
    const Node& nd = *nodes_[c];
    if (nd.nx > 0 && components_[c]->has_error_reference())
      components_[c]->error_reference(w.scratch[c].get(), y + nd.x_offset, v + nd.x_offset,
                                      s + nd.x_offset);
  }
}

bool System::rhs(double t, const double* y, double* ydot) {
  return evaluate(t, y, *ws_, true, ydot);
}

bool System::quadrature_rhs(double t, const double* y, double* q) {
  if (!evaluate(t, y, *ws_, false, nullptr)) return false;
  for (size_t i = 0; i < quad_signals_.size(); ++i) {
    q[i] = ws_->values[quad_signals_[i]];
    if (!std::isfinite(q[i])) return false;
  }
  return true;
}

bool System::observe(double t, const double* y) const {
  if (!evaluate(t, y, *obs_, false, nullptr)) return false;
  for (double v : obs_->values)
    if (!std::isfinite(v)) return false;
  return true;
}

std::string System::non_finite_signal() const {
  for (int i = 0; i < n_signals_; ++i)
    if (!std::isfinite(obs_->values[i])) return signal_names_[i];
  return "";
}

double System::value(int signal) const { return obs_->values[signal]; }

const Scratch* System::scratch(const std::string& component) const {
  for (size_t c = 0; c < components_.size(); ++c)
    if (components_[c]->name() == component) return obs_->scratch[c].get();
  throw InputError(where_, "no component '" + component + "'");
}

void System::finite_difference(const Node& nd, double t, const double* y, Workspace& base,
                               JacobianBlocks& b, bool states,
                               const std::vector<char>& want_u) const {
  const int ci = nd.index;
  const Component& k = *components_[ci];
  Workspace& w = *fd_;
  w.xp.assign(y + nd.x_offset, y + nd.x_offset + nd.nx);
  w.up = base.u[ci];
  w.yp.resize(nd.ny);
  w.fp.resize(nd.nx);
  const double* y0 = &base.values[nd.out_offset];
  const double* f0 = base.ydot.data() + nd.x_offset;
  auto column = [&](double h, Eigen::Ref<Eigen::MatrixXd> gcol, Eigen::Ref<Eigen::MatrixXd> fcol) {
    const Context ctx{t, w.xp.data(), w.up.data()};
    Scratch* s = w.scratch[ci].get();
    if (!k.evaluate_outputs(ctx, s, w.yp.data())) return false;
    if (nd.nx > 0 && !k.derivatives(ctx, s, w.fp.data())) return false;
    for (int i = 0; i < nd.ny; ++i) gcol(i, 0) = (w.yp[i] - y0[i]) / h;
    for (int i = 0; i < nd.nx; ++i) fcol(i, 0) = (w.fp[i] - f0[i]) / h;
    return true;
  };
  if (states)
    for (int j = 0; j < nd.nx; ++j) {
      const double x0 = w.xp[j];
      const double h = 1e-7 * std::max(std::abs(x0), k.states()[j].typical);
      w.xp[j] = x0 + h;
      column(h, b.gx.col(j), b.fx.col(j));
      w.xp[j] = x0;
    }
  for (int j = 0; j < nd.nu; ++j) {
    if (!want_u[j]) continue;
    const double u0 = w.up[j];
    const double h = 1e-7 * std::max(std::abs(u0), k.inputs()[j].typical);
    w.up[j] = u0 + h;
    column(h, b.gu.col(j), b.fu.col(j));
    w.up[j] = u0;
  }
}

bool System::jacobian(double t, const double* y, const double* /*fy*/,
                      Eigen::Ref<Eigen::MatrixXd> J) {
  Workspace& w = *ws_;
  if (!evaluate(t, y, w, true, w.ydot.data())) return false;
  // Every input, so the blocks see the same context the derivatives did.
  for (size_t c = 0; c < nodes_.size(); ++c)
    for (int k = 0; k < nodes_[c]->nu; ++k) w.u[c][k] = w.values[nodes_[c]->source[k]];
  w.S.setZero();
  for (int i = 0; i < n_; ++i) w.S(i, i) = 1.0;
  std::vector<char> want;
  for (int c : order_) {
    const Node& nd = *nodes_[c];
    if (nd.nx == 0 && !node_needed_[c]) continue;  // an observer: nothing depends on it
    JacobianBlocks& b = w.blocks[c];
    b.fx.setZero();
    b.fu.setZero();
    b.gx.setZero();
    b.gu.setZero();
    b.u_known.assign(nd.nu, 0);
    b.u_own.assign(nd.nu, 0);
    const Context ctx{t, y + nd.x_offset, w.u[c].data()};
    const bool analytic = components_[c]->jacobian(ctx, w.scratch[c].get(), b);
    if (!analytic) {
      b.u_known.assign(nd.nu, 0);
      b.u_own.assign(nd.nu, 0);
    }
    want.assign(nd.nu, 0);
    bool any = !analytic && nd.nx > 0;
    for (int k = 0; k < nd.nu; ++k) {
      want[k] = signal_active_[nd.source[k]] && !b.u_known[k];
      any = any || want[k];
    }
    if (any) finite_difference(nd, t, y, w, b, !analytic, want);
    // Outputs: d y_c / d y = gx E_c + gu S_in (only feedthrough inputs reach the outputs).
    for (int i = 0; i < nd.ny; ++i) {
      auto row = w.S.row(nd.out_offset + i);
      for (int j = 0; j < nd.nx; ++j) row(nd.x_offset + j) += b.gx(i, j);
      for (int k = 0; k < nd.nu; ++k)
        if (nd.feedthrough[k] && b.gu(i, k) != 0.0 && signal_active_[nd.source[k]])
          row += b.gu(i, k) * w.S.row(nd.source[k]);
    }
  }
  J.setZero();
  for (size_t c = 0; c < nodes_.size(); ++c) {
    const Node& nd = *nodes_[c];
    if (nd.nx == 0) continue;
    const JacobianBlocks& b = w.blocks[c];
    J.block(nd.x_offset, nd.x_offset, nd.nx, nd.nx) += b.fx;
    for (int k = 0; k < nd.nu; ++k) {
      if (!signal_active_[nd.source[k]]) continue;
      for (int i = 0; i < nd.nx; ++i) {
        if (b.fu(i, k) == 0.0) continue;
        if (!b.u_own[k]) {
          J.row(nd.x_offset + i) += b.fu(i, k) * w.S.row(nd.source[k]);
          continue;
        }
        for (int j = 0; j < n_; ++j)  // own columns already linearised by the component
          if (j < nd.x_offset || j >= nd.x_offset + nd.nx)
            J(nd.x_offset + i, j) += b.fu(i, k) * w.S(nd.source[k], j);
      }
    }
  }
  return true;
}

// --- events -----------------------------------------------------------------------------

bool System::event_functions(double t, const double* y, double* g) {
  if (event_specs_.empty()) return true;
  Workspace& w = *ws_;
  // Event functions of t and states only (valve edges, cycle steps) need no outputs.
  if (events_read_inputs_ && !evaluate(t, y, w, false, nullptr)) return false;
  for (size_t c = 0; c < nodes_.size(); ++c) {
    const Node& nd = *nodes_[c];
    if (components_[c]->num_events() == 0) continue;
    if (events_read_inputs_)
      for (int k = 0; k < nd.nu; ++k) w.u[c][k] = w.values[nd.source[k]];
    const Context ctx{t, y + nd.x_offset, w.u[c].data()};
    if (!components_[c]->event_functions(ctx, w.scratch[c].get(), g + nd.event_offset))
      return false;
  }
  return true;
}

bool System::on_event(double t, double* y, const std::vector<solvers::EventRecord>& fired) {
  bool changed = false;
  for (const auto& e : fired) {
    const auto [c, k] = event_owner_[e.index];
    changed = components_[c]->on_event(t, k, e.direction, y + nodes_[c]->x_offset) || changed;
  }
  return changed;
}

// --- composition queries ------------------------------------------------------------------

void System::initial_state(double* y) const {
  for (size_t c = 0; c < nodes_.size(); ++c)
    if (nodes_[c]->nx > 0) components_[c]->initial_state(y + nodes_[c]->x_offset);
}

std::vector<double> System::abs_tolerances() const {
  std::vector<double> a;
  for (const auto& c : components_)
    for (const auto& s : c->states()) a.push_back(s.atol);
  return a;
}

std::vector<std::string> System::state_units() const {
  std::vector<std::string> u;
  for (const auto& c : components_)
    for (const auto& s : c->states()) u.push_back(s.unit);
  return u;
}

bool System::has_signal(const std::string& name) const {
  return std::find(signal_names_.begin(), signal_names_.end(), name) != signal_names_.end();
}

int System::signal(const std::string& name) const {
  const auto it = std::find(signal_names_.begin(), signal_names_.end(), name);
  if (it == signal_names_.end()) throw InputError(where_, "no signal '" + name + "'");
  return static_cast<int>(it - signal_names_.begin());
}

int System::state_offset(const std::string& component) const {
  for (size_t c = 0; c < components_.size(); ++c)
    if (components_[c]->name() == component) return nodes_[c]->nx > 0 ? nodes_[c]->x_offset : -1;
  return -1;
}

const Component& System::component(const std::string& name) const {
  for (const auto& c : components_)
    if (c->name() == name) return *c;
  throw InputError(where_, "no component '" + name + "'");
}

void System::set_quadratures(const std::vector<std::string>& signals, std::vector<double> atol) {
  quad_signals_.clear();
  for (const auto& s : signals) quad_signals_.push_back(signal(s));
  quad_atol_ = std::move(atol);
}

}  // namespace vdvp::engine

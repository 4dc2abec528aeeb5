#include "control/duty_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "common/error.hpp"
#include "common/units.hpp"
#include "engine/surrogate.hpp"

namespace vdvp::control {

namespace {

struct ColumnInfo {
  const char* key;
  const char* unit;
  double si;
};

// bar/(L/min)^2 -> Pa/(m^3/s)^2 and bar/(L/min) -> Pa/(m^3/s).
constexpr double kLpm = units::kM3sPerLpm;
const ColumnInfo kColumns[kColumnCount] = {
    {"speed_rpm", "rpm", 2 * units::kPi / 60.0},
    {"p_ref_bar", "bar", units::kPaPerBar},
    {"load_a_bar_per_lpm2", "bar/(L/min)^2", units::kPaPerBar / (kLpm * kLpm)},
    {"load_b_bar_per_lpm", "bar/(L/min)", units::kPaPerBar / kLpm},
    {"q_demand_lpm", "L/min", kLpm},
    {"cmd_V", "V", 1.0},
    {"p_a_measured_bar", "bar", units::kPaPerBar},
    {"beta_measured_deg", "deg", units::kRadPerDeg},
};

const ColumnInfo& info(Column c) { return kColumns[static_cast<int>(c)]; }

// Index of the sample at or before t (0 before the first).
size_t sample_at(const std::vector<double>& t, double ts) {
  const auto it = std::upper_bound(t.begin(), t.end(), ts);
  return it == t.begin() ? 0 : static_cast<size_t>(it - t.begin()) - 1;
}

double interpolate_at(const std::vector<double>& t, const std::vector<double>& v, Interpolation in,
                      size_t i, double ts) {
  if (v.empty()) return 0.0;
  if (in == Interpolation::kHold || ts <= t[i] || i + 1 >= t.size()) return v[i];
  const double w = (ts - t[i]) / (t[i + 1] - t[i]);
  return v[i] + w * (v[i + 1] - v[i]);
}

double interpolate(const std::vector<double>& t, const std::vector<double>& v, Interpolation in,
                   double ts) {
  return v.empty() ? 0.0 : interpolate_at(t, v, in, sample_at(t, ts), ts);
}

}  // namespace

const char* column_key(Column c) { return info(c).key; }
const char* column_unit(Column c) { return info(c).unit; }
double column_si_per_unit(Column c) { return info(c).si; }

std::optional<Column> column_from_key(const std::string& key) {
  for (int i = 0; i < kColumnCount; ++i)
    if (key == kColumns[i].key) return static_cast<Column>(i);
  return std::nullopt;
}

const char* interpolation_name(Interpolation i) {
  return i == Interpolation::kHold ? "hold" : "linear";
}
std::optional<Interpolation> interpolation_from_name(const std::string& s) {
  if (s == "hold") return Interpolation::kHold;
  if (s == "linear") return Interpolation::kLinear;
  return std::nullopt;
}

const char* provenance_name(Provenance p) {
  switch (p) {
    case Provenance::kSynthetic:
      return "synthetic";
    case Provenance::kReconstructed:
      return "reconstructed";
    case Provenance::kMeasured:
      return "measured";
  }
  return "?";
}
std::optional<Provenance> provenance_from_name(const std::string& s) {
  for (auto p : {Provenance::kSynthetic, Provenance::kReconstructed, Provenance::kMeasured})
    if (s == provenance_name(p)) return p;
  return std::nullopt;
}

const char* event_kind_name(EventKind k) {
  switch (k) {
    case EventKind::kPRefStep:
      return "p_ref_step";
    case EventKind::kFlowStep:
      return "flow_step";
    case EventKind::kSpeedTransient:
      return "speed_transient";
  }
  return "?";
}
std::optional<EventKind> event_kind_from_name(const std::string& s) {
  for (auto k : {EventKind::kPRefStep, EventKind::kFlowStep, EventKind::kSpeedTransient})
    if (s == event_kind_name(k)) return k;
  return std::nullopt;
}

const char* direction_name(Direction d) {
  return d == Direction::kUp ? "up" : d == Direction::kDown ? "down" : "any";
}
std::optional<Direction> direction_from_name(const std::string& s) {
  for (auto d : {Direction::kUp, Direction::kDown, Direction::kAny})
    if (s == direction_name(d)) return d;
  return std::nullopt;
}

double CycleLimits::band_at(double omega) const {
  if (tracking_bands.empty()) return std::numeric_limits<double>::infinity();
  for (const auto& b : tracking_bands)
    if (omega <= b.speed_max_rad_s) return b.band_Pa;
  return tracking_bands.back().band_Pa;
}

double DutyCycle::value(Column c, double ts) const {
  const int i = static_cast<int>(c);
  return interpolate(t, values[i], interpolation[i], ts);
}

size_t DutyCycle::sample_index(double ts) const { return t.empty() ? 0 : sample_at(t, ts); }

double DutyCycle::value_at(Column c, size_t i, double ts) const {
  const int k = static_cast<int>(c);
  return interpolate_at(t, values[k], interpolation[k], i, ts);
}

std::vector<double> DutyCycle::step_times(Column c) const {
  const int i = static_cast<int>(c);
  std::vector<double> s;
  if (values[i].empty() || interpolation[i] != Interpolation::kHold) return s;
  for (size_t k = 1; k < t.size(); ++k)
    if (values[i][k] != values[i][k - 1]) s.push_back(t[k]);
  return s;
}

std::vector<double> DutyCycle::step_times() const {
  std::vector<double> s;
  for (int i = 0; i < kColumnCount; ++i) {
    const auto c = step_times(static_cast<Column>(i));
    s.insert(s.end(), c.begin(), c.end());
  }
  std::sort(s.begin(), s.end());
  s.erase(std::unique(s.begin(), s.end()), s.end());
  return s;
}

std::function<double(double)> DutyCycle::signal(Column c) const {
  const int i = static_cast<int>(c);
  auto tt = std::make_shared<const std::vector<double>>(t);
  auto vv = std::make_shared<const std::vector<double>>(values[i]);
  const Interpolation in = interpolation[i];
  return [tt, vv, in](double ts) { return interpolate(*tt, *vv, in, ts); };
}

double load_flow(double a, double b, double p) {
  const double s = p >= 0 ? 1.0 : -1.0, P = std::abs(p);
  if (a <= 0) return p / b;
  return s * (std::sqrt(b * b + 4 * a * P) - b) / (2 * a);
}

CycleSource::CycleSource(DutyCycle cycle, std::string name)
    : engine::Component(std::move(name)), cycle_(std::move(cycle)), steps_(cycle_.step_times()) {
  add_output({"omega", "rad/s"});
  add_output({"p_ref", "Pa"});
  add_output({"load_a", "Pa/(m^3/s)^2"});
  add_output({"load_b", "Pa/(m^3/s)"});
  add_output({"q_demand", "m^3/s"});
  add_output({"cmd", "V"});
  for (double ts : steps_) {
    char n[48];
    std::snprintf(n, sizeof n, "step_at_%.6g_s", ts);
    add_event({n, +1, false});
  }
}

bool CycleSource::evaluate_outputs(const engine::Context& c, engine::Scratch*, double* y) const {
  const size_t i = cycle_.sample_index(c.t);
  y[kOmega] = cycle_.value_at(Column::kSpeed, i, c.t);
  y[kPRef] = cycle_.value_at(Column::kPRef, i, c.t);
  const bool demand = cycle_.flow_demand();
  y[kLoadA] = demand ? 0.0 : cycle_.value_at(Column::kLoadA, i, c.t);
  y[kLoadB] = demand ? 0.0 : cycle_.value_at(Column::kLoadB, i, c.t);
  y[kQDemand] = demand ? cycle_.value_at(Column::kQDemand, i, c.t) : 0.0;
  y[kCmd] = cycle_.value_at(Column::kCmd, i, c.t);
  return true;
}

// No states and no inputs: every block is empty, so there is nothing to fill.
bool CycleSource::jacobian(const engine::Context&, engine::Scratch*,
                           engine::JacobianBlocks&) const {
  return true;
}

bool CycleSource::event_functions(const engine::Context& c, engine::Scratch*, double* g) const {
  for (size_t k = 0; k < steps_.size(); ++k) g[k] = c.t - steps_[k];
  return true;
}

// The outputs jump here: report a change so the integrator restarts (CVodeReInit) at the step.
bool CycleSource::on_event(double, int, int, double*) const { return true; }

SteadyDisplacement steady_displacement(const DutyCycle& d, const engine::PlantSurrogates& s,
                                       const std::string& where) {
  const double* lo = s.box_min_si();
  const double* hi = s.box_max_si();
  auto at = [&](size_t i) {
    char b[160];
    std::snprintf(b, sizeof b, "at t = %g s (%.6g rpm, p_ref %.6g bar)", d.t[i],
                  units::rad_per_s_to_rpm(d.value(Column::kSpeed, d.t[i])),
                  units::pa_to_bar(d.value(Column::kPRef, d.t[i])));
    return std::string(b);
  };
  if (!std::isfinite(lo[2]) || !std::isfinite(hi[2]))
    throw InputError("surrogates", "the q_a model states no displacement range");
  SteadyDisplacement r;
  r.min_rad = std::numeric_limits<double>::infinity();
  r.max_rad = -r.min_rad;
  for (size_t i = 0; i < d.t.size(); ++i) {
    const double t = d.t[i];
    const double w = d.value(Column::kSpeed, t), p = d.value(Column::kPRef, t);
    if (w < lo[0] || w > hi[0] || p < lo[1] || p > hi[1])
      throw InputError(where, at(i) + " lies outside the surrogates' box (" +
                                  std::to_string(units::rad_per_s_to_rpm(lo[0])) + "-" +
                                  std::to_string(units::rad_per_s_to_rpm(hi[0])) + " rpm, " +
                                  std::to_string(units::pa_to_bar(lo[1])) + "-" +
                                  std::to_string(units::pa_to_bar(hi[1])) + " bar)");
    const double q = d.flow_demand()
                         ? d.value(Column::kQDemand, t)
                         : load_flow(d.value(Column::kLoadA, t), d.value(Column::kLoadB, t), p);
    double a = lo[2], b = hi[2];
    const double qa = s.q_a(w, p, a), qb = s.q_a(w, p, b);
    auto lpm = [](double x) { return std::to_string(units::m3_per_s_to_lpm(x)); };
    if (qa > q)
      throw InputError(where, at(i) + " the load takes " + lpm(q) +
                                  " L/min, less than the pump delivers at the box's smallest "
                                  "displacement (" +
                                  lpm(qa) +
                                  " L/min): the cycle leaves the "
                                  "surrogates' box");
    if (qb < q)
      throw InputError(where, at(i) + " the load takes " + lpm(q) +
                                  " L/min, more than the pump delivers at the box's largest "
                                  "displacement (" +
                                  lpm(qb) + " L/min)");
    for (int k = 0; k < 60 && b - a > 1e-12; ++k) {  // Q_A* rises with beta
      const double m = 0.5 * (a + b);
      (s.q_a(w, p, m) < q ? a : b) = m;
    }
    const double beta = 0.5 * (a + b);
    r.beta_rad.push_back(beta);
    if (beta < r.min_rad) {
      r.min_rad = beta;
      r.t_min_s = t;
    }
    if (beta > r.max_rad) {
      r.max_rad = beta;
      r.t_max_s = t;
    }
  }
  return r;
}

}  // namespace vdvp::control

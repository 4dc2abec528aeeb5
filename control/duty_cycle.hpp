#pragma once
// A duty cycle (issue 9 item 8; control-notes.md Sec. 4 "What a duty-cycle input must contain"):
// sampled columns over time with an interpolation rule each, the header that says what they are
// (provenance, pump, oil state, warm-up window), tracking limits and a table of events with
// per-event targets. Values are SI inside (rad/s, Pa gauge, Pa/(m^3/s)^2, Pa/(m^3/s), m^3/s, V);
// the file's engineering units live only in control/io/duty_cycle_io.
//
// CycleSource is the cycle as a Component named "cycle" (control-contract.md, signals): outputs
// omega, p_ref, load_a, load_b, q_demand and cmd, with one time event at every step of a hold
// column so the integrator restarts at the discontinuity instead of stepping across it.
#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/component.hpp"
#include "solvers/ode.hpp"

namespace vdvp::engine {
class PlantSurrogates;
}

namespace vdvp::control {

enum class Interpolation { kHold, kLinear };
enum class Provenance { kSynthetic, kReconstructed, kMeasured };

// Every column a cycle may carry besides t_s. The load is either (load_a, load_b), the segment's
// p = a Q^2 + b Q (8.23 form; a = 0 is the linear line of 8.15), or q_demand, a flow the load
// draws whatever the pressure (rule "flow_sink").
enum class Column {
  kSpeed,         // speed_rpm -> omega [rad/s]
  kPRef,          // p_ref_bar, gauge -> [Pa]
  kLoadA,         // load_a_bar_per_lpm2 -> [Pa/(m^3/s)^2]
  kLoadB,         // load_b_bar_per_lpm -> [Pa/(m^3/s)]
  kQDemand,       // q_demand_lpm -> [m^3/s]
  kCmd,           // cmd_V (baseline CMD) -> [V]
  kPAMeasured,    // p_a_measured_bar, gauge -> [Pa]
  kBetaMeasured,  // beta_measured_deg -> [rad]
};
inline constexpr int kColumnCount = 8;

// The file key ("speed_rpm"), the unit the header must state for it ("rpm") and SI per unit.
const char* column_key(Column c);
const char* column_unit(Column c);
double column_si_per_unit(Column c);
// The column of a file key; nullopt for an unknown key.
std::optional<Column> column_from_key(const std::string& key);

const char* interpolation_name(Interpolation i);  // "hold", "linear"
std::optional<Interpolation> interpolation_from_name(const std::string& s);
const char* provenance_name(Provenance p);  // "synthetic", "reconstructed", "measured"
std::optional<Provenance> provenance_from_name(const std::string& s);

enum class EventKind { kPRefStep, kFlowStep, kSpeedTransient };
enum class Direction { kUp, kDown, kAny };
const char* event_kind_name(EventKind k);  // "p_ref_step", "flow_step", "speed_transient"
std::optional<EventKind> event_kind_from_name(const std::string& s);
const char* direction_name(Direction d);  // "up", "down", "any"
std::optional<Direction> direction_from_name(const std::string& s);

// Per-event targets (the T_k, D_k, OS and error band of control-notes Sec. 4); unset = none.
struct EventTargets {
  std::optional<double> rise_time_s, delay_s;
  std::optional<double> overshoot_Pa;   // above the final value, in the step's direction
  std::optional<double> error_band_Pa;  // |p_A - p_ref| allowed in the window after the rise
};

struct CycleEvent {
  double t_start_s = 0, t_end_s = 0;  // window the metrics look at
  EventKind kind = EventKind::kPRefStep;
  Direction direction = Direction::kAny;
  std::string label;
  EventTargets targets;
};

// Tracking band: |p_A - p_ref| <= band_Pa while the speed is at most speed_max_rad_s (the bands
// are ordered by speed; above the last one the last applies). Sec. 8.3.2: 1 bar at low speed,
// 1.5 bar at high speed.
struct TrackingBand {
  double speed_max_rad_s = 0, band_Pa = 0;
};

struct CycleLimits {
  double p_floor_Pa = 0;               // gauge; p_A must stay above it
  double below_ref_margin_Pa = 0.5e5;  // "time below the reference by more than a margin"
  std::vector<TrackingBand> tracking_bands;
  // The band at a speed; +infinity when there are no bands.
  double band_at(double omega_rad_s) const;
};

struct CycleMeta {
  std::string name, description, source;  // source: how the cycle was made or measured
  Provenance provenance = Provenance::kSynthetic;
  std::string pump_id;
  double temperature_C = 50, air_fraction = 0.03;
  double p_tank_abs_Pa = 101325;
  double warmup_s = 0;   // metrics ignore [t_begin, t_begin + warmup_s)
  double max_gap_s = 0;  // the largest sample spacing the file promises (checked by the reader)
};

// A named stretch of the cycle (idle, launch, cruise, ...), for people and plots.
struct CycleSegment {
  std::string name, what;
  double t_start_s = 0, t_end_s = 0;
};

struct DutyCycle {
  CycleMeta meta;
  CycleLimits limits;
  std::vector<CycleEvent> events;
  std::vector<CycleSegment> segments;

  std::vector<double> t;  // [s], strictly increasing
  // values[c] in SI, one per sample, or empty when the cycle has no such column.
  std::array<std::vector<double>, kColumnCount> values;
  std::array<Interpolation, kColumnCount> interpolation{};

  bool has(Column c) const { return !values[static_cast<int>(c)].empty(); }
  // True when the load is a flow demand (q_demand) rather than (load_a, load_b).
  bool flow_demand() const { return has(Column::kQDemand); }
  double t_begin() const { return t.front(); }
  double t_end() const { return t.back(); }
  // The column at time t in SI by its interpolation: hold takes the sample at or before t
  // (v_i on [t_i, t_i+1)), linear interpolates; both hold the end values outside the samples.
  // 0 for an absent column.
  double value(Column c, double t_s) const;
  // The sample at or before t_s (0 before the first), and value() at t_s given it: one search
  // for every column of one time.
  std::size_t sample_index(double t_s) const;
  double value_at(Column c, std::size_t i, double t_s) const;
  // Sample times at which some hold column changes value (sorted, unique, after t_begin).
  std::vector<double> step_times() const;
  // Steps of one column only (empty if it is linear or absent).
  std::vector<double> step_times(Column c) const;
  // A self-contained copy of one column as a function of time (SI), e.g. p_ref [Pa gauge] for
  // the baseline's transmission controller.
  std::function<double(double)> signal(Column c) const;
  std::function<double(double)> p_ref_function() const { return signal(Column::kPRef); }
};

// Flow [m^3/s] a load p = a Q^2 + b Q takes at gauge pressure p [Pa] (8.23 solved for Q; odd in
// p). a, b >= 0, not both zero.
double load_flow(double a, double b, double p_gauge_Pa);

// The duty cycle as a Component (named "cycle" by default): no states, no inputs; outputs
// omega [rad/s], p_ref [Pa gauge], load_a [Pa/(m^3/s)^2], load_b [Pa/(m^3/s)], q_demand [m^3/s]
// (0 when the cycle gives a, b), cmd [V] (0 unless given). One event per step time of the hold
// columns, g = t - t_k rising through zero: on_event asks the integrator to restart there.
class CycleSource final : public engine::Component {
 public:
  enum Out { kOmega, kPRef, kLoadA, kLoadB, kQDemand, kCmd };
  explicit CycleSource(DutyCycle cycle, std::string name = "cycle");
  const DutyCycle& cycle() const { return cycle_; }
  const std::vector<double>& event_times() const { return steps_; }

  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;
  bool jacobian(const engine::Context& c, engine::Scratch* s,
                engine::JacobianBlocks& J) const override;
  bool events_read_inputs() const override { return false; }  // t only
  bool event_functions(const engine::Context& c, engine::Scratch* s, double* g) const override;
  bool on_event(double t, int k, int direction, double* x) const override;

 private:
  DutyCycle cycle_;
  std::vector<double> steps_;
};

// The steady displacement a cycle asks of the pump (control-notes Sec. 3: pre-check that beta_ss
// stays inside the surrogates' box): at every sample, beta_ss solving Q_A*(omega, p_ref, beta) =
// Q_load(p_ref) (8.19 against the segment's a, b, or q_demand) by bisection over the box's beta.
struct SteadyDisplacement {
  std::vector<double> beta_rad;  // per sample
  double min_rad = 0, max_rad = 0, t_min_s = 0, t_max_s = 0;
};
// InputError naming `where` (the cycle's file), the time, speed and reference when a sample lies
// outside the box in speed or pressure, or needs a displacement outside the box's beta range.
SteadyDisplacement steady_displacement(const DutyCycle& d, const engine::PlantSurrogates& s,
                                       const std::string& where);

}  // namespace vdvp::control

#pragma once
// One control system as the duty runner builds it (issue 9): a pump, the plant it runs on, and
// one of the three compensators the dissertation compares: the baseline valve block (Ch. 7), the
// electrohydraulic valve with PI (Ch. 8) or with the cascaded feedback-linearising control
// (Ch. 9). Read from a system file by control/io/system_io.hpp.
#include <memory>
#include <optional>
#include <string>

#include "control/baseline_params.hpp"
#include "control/baseline_schedules.hpp"
#include "control/eh_valve.hpp"
#include "control/fblz.hpp"
#include "control/pi_controller.hpp"
#include "control/simplified_plant.hpp"
#include "engine/pump.hpp"
#include "engine/surrogate.hpp"

namespace vdvp::control {

enum class ControllerKind { kBaseline, kPi, kFblz };
enum class PlantKind { kSimplified, kFull };
const char* controller_name(ControllerKind k);  // "baseline", "pi", "fblz"
const char* plant_name(PlantKind k);            // "simplified", "full"

// The default limit on the sustained-oscillation metric (the largest 0.5 s RMS of p_A band-passed
// 10-100 Hz, control/metrics.hpp) above which a run fails as an unstable controller; the system
// file's "limits": {"oscillation_rms_bar"} overrides it. Chosen from the shipped systems' figures
// (studies/control/README.md, "Sustained oscillation").
inline constexpr double kDefaultOscillationLimitPa = 0.5e5;

struct DutySystem {
  std::string where;  // the system file, for messages
  std::string name, description;
  std::shared_ptr<const engine::Pump> pump;
  // The simplified plant's surrogates (8.17-8.19) and where they came from.
  std::optional<engine::PlantSurrogates> surrogates;
  std::string surrogate_source;
  PlantOptions plant;
  ControllerKind controller = ControllerKind::kPi;
  // Baseline block (Ch. 7).
  BaselineParams baseline;
  BaselineSchedules schedules;
  // Electrohydraulic valve (Ch. 8) and its controller.
  EhValveParams valve;
  std::string valve_name;
  PiParams pi;
  FblzParams fblz;
  // Limits the runner checks (control/duty_run.hpp).
  double oscillation_limit_Pa = kDefaultOscillationLimitPa;
};

}  // namespace vdvp::control

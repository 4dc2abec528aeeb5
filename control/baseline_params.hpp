#pragma once
// Parameters of the baseline valve block (Ch. 7), defaults from the text. The block works in the
// text's units: pressures in bar absolute (tank 1 bar, L133), flows in L/min, CMD in V; the
// components convert at their boundary to the engine's SI gauge signals.
#include <string>

namespace vdvp::control {

// Where the solenoid command CMD comes from.
enum class CmdSource {
  kPRef,      // the transmission controller: CMD = steady-state inverse of the block at p_ref
  kCycleCmd,  // the duty cycle's cmd column (measured or prescribed volts)
};

struct BaselineParams {
  double k_a = 2.819;                 // pilot area ratio of V1 (7.9, L1539)
  double k1_lpm_per_bar = 0.114;      // flow gain of V1, read as (L/min)/bar (control-notes Sec. 3)
  double p_tank_bar = 1.0;            // tank pressure [bar abs] of 7.9's drain branch
  double switch_gain_per_bar = 10.0;  // the "10" inside tanh of 7.9 [1/bar]
  double delay_s = 0.030;             // pure delay of G3B on CMD (7.4)
  // Second-order sections as (f_n, zeta) with unity static gain (7.1); the scheduled gains are
  // applied at each TF's input (control-notes Sec. 1A).
  double g2_hz = 76.0, g2_zeta = 0.6;    // V2 (7.2)
  double g3a_hz = 75.0, g3a_zeta = 0.7;  // V3 hydromechanical (7.3)
  double g3b_hz = 2.5, g3b_zeta = 0.9;   // V3 electromechanical (7.4)
  double g3f_hz = 15.0;                  // pilot line C filter (7.5): 94.2478 rad/s
  double gf_hz = 50.0;                   // p_A feedback filter (7.7): 314.159 rad/s
  double g1_hz = 70.0, g1_zeta = 0.05;   // V1 spool (7.8) ...
  double g1_pole_hz = 150.0;             // ... with its fast pole (7.8)
  CmdSource cmd_source = CmdSource::kPRef;
  std::string schedules_path;  // CSV of the schedules (absolute once parsed)
  bool pump_off = false;       // use the "pump off" V3 gains (L1494)

  // "" when the values are usable, else what is wrong (key named).
  std::string IsValid() const;
};

}  // namespace vdvp::control

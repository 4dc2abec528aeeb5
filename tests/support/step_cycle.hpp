#pragma once
// The short constructed cycle the valve-sizing tests run (tests/studies/test_sizing.cpp,
// tests/cli/test_cli_size_valve.cpp): a Fig. 73-like 6 -> 10 bar p_ref step at 2000 rpm over
// 1.2 s, with its one p_ref_step event and the targets it is judged by.
#include <string>

#include "tests/support.hpp"

namespace vdvp::test_support {

// Writes step.csv and its sidecar step.json into `dir` (`source`: the test, for the sidecar).
inline void write_step_cycle(const TempDir& dir, const std::string& source) {
  std::string csv = "t_s,speed_rpm,p_ref_bar,load_a_bar_per_lpm2,load_b_bar_per_lpm\n";
  for (int i = 0; i <= 12; ++i)
    csv += std::to_string(i / 10.0) + ",2000," + (i < 2 ? "6" : "10") + ",0.00444444,0.0733333\n";
  write_text(dir.file("step.csv"), csv);
  write_text(dir.file("step.json"), R"J({
      "name": "step", "provenance": "synthetic", "source": ")J" +
                                        source +
                                        R"J(", "pump": "reference",
      "temperature_C": 50, "air_fraction": 0.03, "p_tank_bar_abs": 1.01325,
      "warmup_s": 0, "max_gap_s": 0.2,
      "columns": {"t_s": {"unit": "s"}, "speed_rpm": {"unit": "rpm", "interpolation": "linear"},
                  "p_ref_bar": {"unit": "bar", "interpolation": "hold"},
                  "load_a_bar_per_lpm2": {"unit": "bar/(L/min)^2", "interpolation": "hold"},
                  "load_b_bar_per_lpm": {"unit": "bar/(L/min)", "interpolation": "hold"}},
      "limits": {"p_floor_bar": 3.0, "below_ref_margin_bar": 0.5,
                 "tracking_bands": [{"speed_max_rpm": 5500, "band_bar": 1.0}]},
      "events": [{"t_start_s": 0.2, "t_end_s": 1.2, "kind": "p_ref_step", "direction": "up",
                  "label": "step 6 -> 10 bar",
                  "targets": {"rise_time_s": 0.1, "delay_s": 0.05, "overshoot_bar": 1.0,
                              "error_band_bar": 1.0}}]
    })J");
}

}  // namespace vdvp::test_support

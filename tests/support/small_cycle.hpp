#pragma once
// The small duty cycle the duty-cycle reader and the duty CLI tests start from: the CSV header
// line of the five columns and a sidecar ("name": "small", synthetic, the reference pump, 50 C,
// 3 % air, every column with its unit and interpolation). Each test sets its own source,
// warm-up, largest gap and what follows the columns (limits, events).
#include <string>

namespace vdvp::test_support {

inline constexpr const char* kSmallCycleComment = "# a small cycle\n";
inline constexpr const char* kSmallCycleHeader =
    "t_s,speed_rpm,p_ref_bar,load_a_bar_per_lpm2,load_b_bar_per_lpm\n";

// The sidecar text; `tail` goes after the "columns" object (",\n  \"limits\": ..." or "").
inline std::string small_cycle_sidecar(const std::string& source, const std::string& warmup_s,
                                       const std::string& max_gap_s, const std::string& tail = "") {
  return R"J({
  "name": "small", "provenance": "synthetic", "source": ")J" +
         source + R"J(", "pump": "reference",
  "temperature_C": 50, "air_fraction": 0.03, "p_tank_bar_abs": 1.01325,
  "warmup_s": )J" +
         warmup_s + R"J(, "max_gap_s": )J" + max_gap_s + R"J(,
  "columns": {
    "t_s": {"unit": "s"},
    "speed_rpm": {"unit": "rpm", "interpolation": "linear"},
    "p_ref_bar": {"unit": "bar", "interpolation": "hold"},
    "load_a_bar_per_lpm2": {"unit": "bar/(L/min)^2", "interpolation": "hold"},
    "load_b_bar_per_lpm": {"unit": "bar/(L/min)", "interpolation": "hold"}
  })J" + tail +
         "\n}";
}

}  // namespace vdvp::test_support

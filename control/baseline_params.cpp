#include "control/baseline_params.hpp"

#include <cmath>
#include <utility>

namespace vdvp::control {

std::string BaselineParams::IsValid() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (!pos(k_a)) return "k_a must be > 0";
  if (!pos(k1_lpm_per_bar)) return "k1_lpm_per_bar must be > 0";
  if (!std::isfinite(p_tank_bar) || p_tank_bar < 0) return "p_tank_abs_bar must be >= 0";
  if (!pos(switch_gain_per_bar)) return "switch_gain_per_bar must be > 0";
  if (!std::isfinite(delay_s) || delay_s < 0) return "delay_s must be >= 0";
  for (auto [v, k] : {std::pair{g2_hz, "g2_hz"},
                      {g3a_hz, "g3a_hz"},
                      {g3b_hz, "g3b_hz"},
                      {g3f_hz, "g3f_hz"},
                      {gf_hz, "gf_hz"},
                      {g1_hz, "g1_hz"},
                      {g1_pole_hz, "g1_pole_hz"}})
    if (!pos(v)) return std::string(k) + " must be > 0";
  for (auto [v, k] : {std::pair{g2_zeta, "g2_zeta"},
                      {g3a_zeta, "g3a_zeta"},
                      {g3b_zeta, "g3b_zeta"},
                      {g1_zeta, "g1_zeta"}})
    if (!pos(v)) return std::string(k) + " must be > 0";
  return "";
}

}  // namespace vdvp::control

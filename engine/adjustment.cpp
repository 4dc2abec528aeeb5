#include "engine/adjustment.hpp"

#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "common/units.hpp"

namespace vdvp::engine {

namespace {}  // namespace

double LeakageModel::c1_of(double mu_cP) const {
  const double x = std::log10(mu_cP);
  return ((c1[0] * x + c1[1]) * x + c1[2]) * x + c1[3];  // (6.15)
}

double LeakageModel::c2_of(double mu_cP) const {
  return (c2[0] * mu_cP + c2[1]) * mu_cP + c2[2];  // (6.16)
}

double LeakageModel::pivot_flow(double dp_Pa, double mu_Pa_s) const {
  if (!pivot_enabled) return 0.0;
  const double mu_cP = mu_Pa_s * 1e3, k1 = c1_of(mu_cP), k2 = c2_of(mu_cP);
  const double q =
      std::sqrt(k1 * std::abs(dp_Pa) / units::kPaPerBar + k2 * k2) - k2;  // (6.14), L/min
  return std::copysign(q * units::kM3sPerLpm, dp_Pa);
}

double LeakageModel::pivot_flow_ddp(double dp_Pa, double mu_Pa_s) const {
  if (!pivot_enabled) return 0.0;
  const double mu_cP = mu_Pa_s * 1e3, k1 = c1_of(mu_cP), k2 = c2_of(mu_cP);
  return 0.5 * k1 / std::sqrt(k1 * std::abs(dp_Pa) / units::kPaPerBar + k2 * k2) *
         units::kM3sPerLpm / units::kPaPerBar;
}

double LeakageModel::case_drain_flow(double dp_Pa) const {
  const double q = std::sqrt(c3 * std::abs(dp_Pa) / units::kPaPerBar + c4 * c4) - c4;  // (6.17)
  return std::copysign(q * units::kM3sPerLpm, dp_Pa);
}

double LeakageModel::case_drain_flow_ddp(double dp_Pa) const {
  return 0.5 * c3 / std::sqrt(c3 * std::abs(dp_Pa) / units::kPaPerBar + c4 * c4) *
         units::kM3sPerLpm / units::kPaPerBar;
}

std::string AdjustmentSystem::IsValid() const {
  if (!(I_S > 0)) return "stator_inertia_kg_m2 must be > 0";
  if (!(C_S >= 0)) return "damping_kg_m2_per_s must be >= 0";
  if (!(b_L > 0)) return "spring_arm_mm must be > 0";
  if (!(l_f > l_0)) return "spring_free_length_mm must exceed spring_length_at_zero_mm";
  if (!(k_stop > 0)) return "k_stop_Nm_per_rad must be > 0";
  if (!(V_D0 > 0)) return "control_chamber.V0_cc must be > 0";
  if (!(V_SC0 > 0)) return "spring_chamber.V0_cc must be > 0";
  return spring.IsValid();
}

}  // namespace vdvp::engine

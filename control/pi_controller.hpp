#pragma once
// The PI pressure controller of Sec. 8.2.3: u_v = (K_p + K_i / s) e_p (8.20, K_p = 5, K_i = 10 /s),
// with e_p = p_ref - p_A,g in bar and u_v normalised (1 = full stroke). Normalised because
// G_v(0) = 1 and x_v saturates at +-1 (8.9): a +-10 V reading would cut the gains tenfold
// (control-notes 1B). The text has no anti-windup; back-calculation is an option:
//   I' = K_i e_p + (sat(u) - u) / T_t,   output sat(u) = clamp(u, -u_limit, u_limit).
#include <string>

#include "engine/component.hpp"
#include "engine/system.hpp"

namespace vdvp::control {

enum class AntiWindup { kNone, kBackCalculation };

struct PiParams {
  double kp = 5.0;   // [1/bar]
  double ki = 10.0;  // [1/(bar s)]
  AntiWindup anti_windup = AntiWindup::kNone;
  double u_limit = 1.0;           // back-calculation: the output clamp [normalised command]
  double tracking_time = 0.0;     // back-calculation T_t [s]; 0: T_i = K_p / K_i
  double integral_initial = 0.0;  // integrator state at t0 [normalised command]
  double tracking_time_s() const { return tracking_time > 0.0 ? tracking_time : kp / ki; }
  std::string IsValid() const;  // "" when valid, else the field and why
};

// State "integral" [-]; inputs p_ref, p_a_gauge [Pa gauge] (direct feedthrough); outputs u_v [-]
// and e_p [Pa]. Events where the back-calculation's clamp engages (kinks, no restart).
class PiController final : public engine::Component {
 public:
  PiController(std::string name, const PiParams& p);
  enum In { kPref, kPa };
  enum Out { kU, kE };
  void initial_state(double* x) const override;
  bool evaluate_outputs(const engine::Context& c, engine::Scratch* s, double* y) const override;
  bool derivatives(const engine::Context& c, engine::Scratch* s, double* xdot) const override;
  bool jacobian(const engine::Context& c, engine::Scratch* s,
                engine::JacobianBlocks& J) const override;
  bool event_functions(const engine::Context& c, engine::Scratch* s, double* g) const override;
  const PiParams& params() const { return p_; }

 private:
  PiParams p_;
};

struct PiSignals {
  std::string u_v, e_p, integral;
};
// Adds PiController "<name>" reading the given signals (p_ref, p_a_gauge [Pa gauge]).
PiSignals add_pi_controller(engine::SystemBuilder& b, const std::string& name, const PiParams& p,
                            const std::string& p_ref, const std::string& p_a_gauge);

}  // namespace vdvp::control

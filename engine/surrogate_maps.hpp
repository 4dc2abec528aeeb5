#pragma once
// The surrogates of the simplified plant (8.17-8.19) as a component: the fitted coefficient file
// (engine/surrogate.hpp, read by engine/io/surrogate_io.hpp) evaluated in SI inside a composed
// system, with analytic derivatives for the composer's Jacobian.
#include "engine/component.hpp"
#include "engine/surrogate.hpp"

namespace vdvp::engine {

// Inputs omega [rad/s], p_out_gauge [Pa], beta [rad] and the shaft angle phi [rad] (integrated,
// so the ripple keeps its phase when the speed varies); outputs m1_mean, m1_amplitude [N m],
// q_a [m^3/s] and m1_star = M_1M + M_1A sin(n_dc phi) (8.16). M_1 is positive when it increases
// beta, as everywhere in the engine (8.14 prints it with the opposite sign).
// With ripple = false (a plant driven by the mean moment: the harmonic or mean-only ripple) the
// component has no phi input and no m1_amplitude output, m1_star = M_1M, and the 8.18 polynomial
// is not evaluated at all.
class SurrogateMaps final : public Component {
 public:
  SurrogateMaps(std::string name, PlantSurrogates maps, int n_dc, bool ripple = true);
  enum In { kOmega, kP, kBeta, kPhi };
  enum Out { kM1Mean, kM1Amplitude, kQa, kM1Star };
  bool evaluate_outputs(const Context& c, Scratch* s, double* y) const override;
  bool jacobian(const Context& c, Scratch* s, JacobianBlocks& J) const override;

 private:
  PlantSurrogates maps_;
  int n_dc_;
  bool ripple_;
  int out_qa_, out_star_;  // output indices (m1_amplitude is absent without the ripple)
};

}  // namespace vdvp::engine

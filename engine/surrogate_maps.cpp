#include "engine/surrogate_maps.hpp"

#include <cmath>

namespace vdvp::engine {

SurrogateMaps::SurrogateMaps(std::string name, PlantSurrogates maps, int n_dc)
    : Component(std::move(name)), maps_(std::move(maps)), n_dc_(n_dc) {
  add_input({"omega", "rad/s", true, 100.0});
  add_input({"p_out_gauge", "Pa", true, 1e5});
  add_input({"beta", "rad", true, 1e-2});
  add_input({"phi", "rad", true, 1.0});
  add_output({"m1_mean", "N m"});
  add_output({"m1_amplitude", "N m"});
  add_output({"q_a", "m^3/s"});
  add_output({"m1_star", "N m"});
}

bool SurrogateMaps::evaluate_outputs(const Context& c, Scratch*, double* y) const {
  const double w = c.u[kOmega], p = c.u[kP], b = c.u[kBeta];
  y[kM1Mean] = maps_.m1_mean(w, p, b);                                      // (8.17)
  y[kM1Amplitude] = maps_.m1_amplitude(w, p, b);                            // (8.18)
  y[kQa] = maps_.q_a(w, p, b);                                              // (8.19)
  y[kM1Star] = y[kM1Mean] + y[kM1Amplitude] * std::sin(n_dc_ * c.u[kPhi]);  // (8.16)
  return std::isfinite(y[kM1Star]) && std::isfinite(y[kQa]);
}

bool SurrogateMaps::jacobian(const Context& c, Scratch*, JacobianBlocks& J) const {
  const double w = c.u[kOmega], p = c.u[kP], b = c.u[kBeta], phi = c.u[kPhi];
  const PlantSurrogates::Eval g[3] = {maps_.m1_mean_grad(w, p, b), maps_.m1_amplitude_grad(w, p, b),
                                      maps_.q_a_grad(w, p, b)};
  for (int i = 0; i < 3; ++i) {
    J.gu(i, kOmega) = g[i].d_omega;
    J.gu(i, kP) = g[i].d_p;
    J.gu(i, kBeta) = g[i].d_beta;
  }
  const double s = std::sin(n_dc_ * phi);
  for (int k = 0; k < 3; ++k) J.gu(kM1Star, k) = J.gu(kM1Mean, k) + s * J.gu(kM1Amplitude, k);
  J.gu(kM1Star, kPhi) = g[1].value * n_dc_ * std::cos(n_dc_ * phi);
  for (int k = 0; k < 4; ++k) J.u_known[k] = 1;
  return true;
}

}  // namespace vdvp::engine

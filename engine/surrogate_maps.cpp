#include "engine/surrogate_maps.hpp"

#include <cmath>

namespace vdvp::engine {

SurrogateMaps::SurrogateMaps(std::string name, PlantSurrogates maps, int n_dc, bool ripple)
    : Component(std::move(name)), maps_(std::move(maps)), n_dc_(n_dc), ripple_(ripple) {
  add_input({"omega", "rad/s", true, 100.0});
  add_input({"p_out_gauge", "Pa", true, 1e5});
  add_input({"beta", "rad", true, 1e-2});
  if (ripple_) add_input({"phi", "rad", true, 1.0});
  add_output({"m1_mean", "N m"});
  if (ripple_) add_output({"m1_amplitude", "N m"});
  out_qa_ = add_output({"q_a", "m^3/s"});
  out_star_ = add_output({"m1_star", "N m"});
}

bool SurrogateMaps::evaluate_outputs(const Context& c, Scratch*, double* y) const {
  const double w = c.u[kOmega], p = c.u[kP], b = c.u[kBeta];
  y[kM1Mean] = maps_.m1_mean(w, p, b);  // (8.17)
  y[out_qa_] = maps_.q_a(w, p, b);      // (8.19)
  if (ripple_) {
    y[kM1Amplitude] = maps_.m1_amplitude(w, p, b);                              // (8.18)
    y[out_star_] = y[kM1Mean] + y[kM1Amplitude] * std::sin(n_dc_ * c.u[kPhi]);  // (8.16)
  } else {
    y[out_star_] = y[kM1Mean];
  }
  return std::isfinite(y[out_star_]) && std::isfinite(y[out_qa_]);
}

bool SurrogateMaps::jacobian(const Context& c, Scratch*, JacobianBlocks& J) const {
  const double w = c.u[kOmega], p = c.u[kP], b = c.u[kBeta];
  const PlantSurrogates::Eval gm = maps_.m1_mean_grad(w, p, b), gq = maps_.q_a_grad(w, p, b);
  const double dm[3] = {gm.d_omega, gm.d_p, gm.d_beta}, dq[3] = {gq.d_omega, gq.d_p, gq.d_beta};
  for (int k = 0; k < 3; ++k) {
    J.gu(kM1Mean, k) = dm[k];
    J.gu(out_qa_, k) = dq[k];
    J.gu(out_star_, k) = dm[k];
  }
  if (ripple_) {
    const PlantSurrogates::Eval ga = maps_.m1_amplitude_grad(w, p, b);
    const double da[3] = {ga.d_omega, ga.d_p, ga.d_beta};
    const double phi = c.u[kPhi], s = std::sin(n_dc_ * phi);
    for (int k = 0; k < 3; ++k) {
      J.gu(kM1Amplitude, k) = da[k];
      J.gu(out_star_, k) = dm[k] + s * da[k];
    }
    J.gu(out_star_, kPhi) = ga.value * n_dc_ * std::cos(n_dc_ * phi);
  }
  for (int k = 0; k < num_inputs(); ++k) J.u_known[k] = 1;
  return true;
}

}  // namespace vdvp::engine

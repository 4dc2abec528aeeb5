#pragma once
// Shared inputs of the engine tests: the reference geometry (DESIGN.md starting values) and the
// shipped Table 2 case with its pump path made absolute, and kinetic energies of the vanes and
// oil computed from the printed lambda (3.6) alone (the inertial-moment cross-checks).
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "engine/geometry.hpp"

namespace vdvp::engine::testing {

inline PumpGeometry reference_geometry() {
  constexpr double kDeg = std::numbers::pi / 180.0;
  PumpGeometry g;
  for (double span : {53.3, 49.3, 52.3, 50.1, 53.0, 49.8, 52.2})
    g.alpha.push_back(0.5 * span * kDeg);
  g.offset = centroid_offsets(g.alpha);
  g.beta_max = 5.6 * kDeg;
  g.vane_mass = 7850 * g.w * g.H * g.l_v;
  return g;
}

inline nlohmann::json table2_json() {
  std::ifstream in(std::string(VDVP_SOURCE_DIR) + "/studies/cases/table2.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["pump"] = std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json";
  return j;
}

// Independent of geometry.cpp: lambda from (3.2), (3.3) and (3.6) as printed, its phi-derivative
// by central differences, and the kinetic energies by plain quadrature.
struct PrintedRay {
  const PumpGeometry& g;
  double e, theta;
  PrintedRay(const PumpGeometry& geo, double beta) : g(geo) {
    e = std::sqrt(g.l * g.l + g.L * g.L - 2 * g.l * g.L * std::cos(beta));  // (3.2)
    theta = std::acos((g.l - g.L * std::cos(beta)) / e);                    // (3.3)
  }
  double lam(double psi) const {  // (3.6)
    const double s = std::sin(theta - psi);
    return e * std::cos(theta - psi) + std::sqrt(g.R * g.R - e * e * s * s);
  }
  double lam_psi(double psi) const { return (lam(psi + 1e-6) - lam(psi - 1e-6)) / 2e-6; }
};

// Revolution mean of the vanes' kinetic energy 1/2 m (r_v'^2 + r_v^2 w^2), r_v = lambda - l_v/2
// (3.30), at shaft speed w.
inline double vane_kinetic_energy(const PumpGeometry& g, double beta, double w, int n) {
  const PrintedRay ray(g, beta);
  double T = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < g.n_dc(); ++i) {
      const double psi = 2 * std::numbers::pi * j / n + g.offset[i] + g.alpha[i];
      const double rv = ray.lam(psi) - 0.5 * g.l_v, rv_psi = ray.lam_psi(psi);
      T += 0.5 * g.vane_mass * (rv_psi * rv_psi + rv * rv) * w * w;
    }
  return T / n;
}

// Kinetic energy of the oil of one DC turning with the rotor: w^2/2 rho int rho'^2 dV over the
// sector between rotor and stator less the two half vanes (midpoint rule over the arc).
inline double oil_kinetic_energy(const PumpGeometry& g, int i, double phi, double beta, double rho,
                                 double w) {
  const PrintedRay ray(g, beta);
  const double a = g.alpha[i], c = phi + g.offset[i], r4 = std::pow(g.r, 4), r3 = std::pow(g.r, 3);
  const int m = 400;
  double I = 0;
  for (int k = 0; k < m; ++k) I += (std::pow(ray.lam(c - a + 2 * a * (k + 0.5) / m), 4) - r4) / 4;
  I *= 2 * a / m;
  for (double psi : {c - a, c + a}) I -= 0.5 * g.w * (std::pow(ray.lam(psi), 3) - r3) / 3;
  return 0.5 * rho * w * w * g.H * I;
}

}  // namespace vdvp::engine::testing

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "engine/geometry.hpp"
#include "tests/engine/fixtures.hpp"

namespace vdvp::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

using testing::reference_geometry;

PumpGeometry offset_pivot_geometry() {  // l != L exercises the general e(beta), theta(beta)
  PumpGeometry g = reference_geometry();
  g.l = 0.043;
  g.L = 0.040;
  g.r = 0.0245;
  return g;
}

TEST(Geometry, ReferenceIsValid) { EXPECT_EQ(reference_geometry().IsValid(), ""); }

TEST(Geometry, RotorHittingStatorIsRejected) {
  PumpGeometry g = reference_geometry();
  g.r = 0.0252;  // gap R - r - e(beta_max) < 0
  EXPECT_NE(g.IsValid().find("rotor would hit the stator"), std::string::npos) << g.IsValid();
}

TEST(Geometry, ThetaIsNinetyMinusHalfBetaWhenLEqualsl) {
  const PumpGeometry g = reference_geometry();
  for (double b : {0.0, 1e-9, 0.01, 0.05, 0.0977}) {
    EXPECT_NEAR(eccentricity(g, b).theta, 0.5 * std::numbers::pi - 0.5 * b, 1e-12);
    EXPECT_NEAR(eccentricity(g, b).e, 2 * g.L * std::sin(0.5 * b), 1e-15);
  }
}

// Sec. 3.10: |gamma_3P| = R for every point produced by lambda (3.6).
TEST(Geometry, StatorPointsLieOnStatorCircle) {
  for (const PumpGeometry& g : {reference_geometry(), offset_pivot_geometry()}) {
    for (double b : {0.0, 0.02, 0.0977})
      for (double psi = 0; psi < 2 * std::numbers::pi; psi += 0.1) {
        const Ray ray = stator_ray(g, b, psi);
        const double px = g.l - ray.lam * std::cos(psi), py = ray.lam * std::sin(psi);
        const double gx = px - g.L * std::cos(b), gy = py - g.L * std::sin(b);  // (3.43-3.44)
        EXPECT_NEAR(std::hypot(gx, gy), g.R, 1e-14);
      }
  }
}

TEST(Geometry, EccentricityDerivativesMatchFiniteDifferences) {
  const PumpGeometry g = offset_pivot_geometry();
  const double h = 1e-6;
  for (double b : {0.01, 0.05, 0.09}) {
    const Eccentricity e0 = eccentricity(g, b), ep = eccentricity(g, b + h),
                       em = eccentricity(g, b - h);
    EXPECT_NEAR(e0.de, (ep.e - em.e) / (2 * h), 1e-8);
    EXPECT_NEAR(e0.dtheta, (ep.theta - em.theta) / (2 * h), 1e-7);
    EXPECT_NEAR(e0.d2e, (ep.de - em.de) / (2 * h), 1e-6);
    EXPECT_NEAR(e0.d2theta, (ep.dtheta - em.dtheta) / (2 * h), 1e-5);
  }
}

TEST(Geometry, RayDerivativesMatchFiniteDifferences) {
  for (const PumpGeometry& g : {reference_geometry(), offset_pivot_geometry()}) {
    const double h = 1e-5;
    for (double b : {0.0, 0.03, 0.0977})
      for (double psi = 0.05; psi < 6.2; psi += 0.37) {
        const Ray r = stator_ray(g, b, psi);
        const Ray pp = stator_ray(g, b, psi + h), pm = stator_ray(g, b, psi - h);
        const Ray bp = stator_ray(g, b + h, psi), bm = stator_ray(g, b - h, psi);
        const double tol = 1e-9;  // lambda ~ 3e-2 m; FD truncation ~ h^2 * lambda'''
        EXPECT_NEAR(r.d_phi, (pp.lam - pm.lam) / (2 * h), tol);
        EXPECT_NEAR(r.d_beta, (bp.lam - bm.lam) / (2 * h), tol);
        EXPECT_NEAR(r.d_phiphi, (pp.d_phi - pm.d_phi) / (2 * h), 1e-8);
        EXPECT_NEAR(r.d_betabeta, (bp.d_beta - bm.d_beta) / (2 * h), 1e-8);
        EXPECT_NEAR(r.d_phibeta, (bp.d_phi - bm.d_phi) / (2 * h), 1e-8);
        EXPECT_NEAR(r.d_phibeta, (pp.d_beta - pm.d_beta) / (2 * h), 1e-8);
      }
  }
}

// The closed-form volume must agree with Gauss-Legendre quadrature of (3.9) as printed.
TEST(Geometry, ClosedFormVolumeMatchesQuadratureOf39) {
  for (const PumpGeometry& g : {reference_geometry(), offset_pivot_geometry()})
    for (double b : {0.0, 0.04, 0.0977})
      for (double phi = 0; phi < 6.28; phi += 0.29) {
        const double closed = dc_geometry(g, g.alpha[1], phi, b).V;
        EXPECT_NEAR(closed, dc_volume_quadrature(g, g.alpha[1], phi, b, 24), 1e-15);
      }
}

TEST(Geometry, QuadratureOf39ConvergesToClosedForm) {
  const PumpGeometry g = reference_geometry();
  const double exact = dc_geometry(g, g.alpha[0], 1.0, 0.0977).V;
  double prev = 1;
  for (int n : {1, 2, 3, 4}) {
    const double err = std::abs(dc_volume_quadrature(g, g.alpha[0], 1.0, 0.0977, n) - exact);
    EXPECT_LT(err, prev);
    prev = err;
  }
  EXPECT_LT(prev / exact, 1e-6);
}

TEST(Geometry, ClosedFormTauMatchesQuadratureOf353) {
  for (const PumpGeometry& g : {reference_geometry(), offset_pivot_geometry()})
    for (double b : {0.0, 0.04, 0.0977})
      for (double phi = 0; phi < 6.28; phi += 0.29) {
        const double closed = dc_geometry(g, g.alpha[2], phi, b).tau;
        EXPECT_NEAR(closed, dc_tau_quadrature(g, g.alpha[2], phi, b, 24), 1e-13);
      }
}

TEST(Geometry, VolumeDerivativesMatchFiniteDifferences) {
  for (const PumpGeometry& g : {reference_geometry(), offset_pivot_geometry()}) {
    const double h = 1e-6, a = g.alpha[3];
    for (double b : {0.0, 0.05, 0.0977})
      for (double phi = 0.1; phi < 6.28; phi += 0.41) {
        const DcGeometry d = dc_geometry(g, a, phi, b);
        const double fd_phi =
            (dc_geometry(g, a, phi + h, b).V - dc_geometry(g, a, phi - h, b).V) / (2 * h);
        const double fd_beta =
            (dc_geometry(g, a, phi, b + h).V - dc_geometry(g, a, phi, b - h).V) / (2 * h);
        EXPECT_NEAR(d.V_phi, fd_phi, 1e-12);
        EXPECT_NEAR(d.V_beta, fd_beta, 1e-12);
      }
  }
}

TEST(Geometry, CentroidRadiusDerivativesMatchFiniteDifferences) {
  const PumpGeometry g = offset_pivot_geometry();
  const double h = 1e-5, a = g.alpha[4];
  for (double b : {0.01, 0.07})
    for (double phi = 0.2; phi < 6.28; phi += 0.53) {
      const DcGeometry d = dc_geometry(g, a, phi, b);
      const DcGeometry pp = dc_geometry(g, a, phi + h, b), pm = dc_geometry(g, a, phi - h, b);
      const DcGeometry bp = dc_geometry(g, a, phi, b + h), bm = dc_geometry(g, a, phi, b - h);
      EXPECT_NEAR(d.ro_phi, (pp.ro - pm.ro) / (2 * h), 1e-9);
      EXPECT_NEAR(d.ro_beta, (bp.ro - bm.ro) / (2 * h), 1e-9);
      EXPECT_NEAR(d.ro_phiphi, (pp.ro_phi - pm.ro_phi) / (2 * h), 1e-8);
      EXPECT_NEAR(d.ro_phibeta, (bp.ro_phi - bm.ro_phi) / (2 * h), 1e-8);
      EXPECT_NEAR(d.ro_betabeta, (bp.ro_beta - bm.ro_beta) / (2 * h), 1e-8);
      EXPECT_NEAR(d.rv_phi, (pp.rv - pm.rv) / (2 * h), 1e-9);
      EXPECT_NEAR(d.rv_beta, (bp.rv - bm.rv) / (2 * h), 1e-9);
      EXPECT_NEAR(d.rv_phiphi, (pp.rv_phi - pm.rv_phi) / (2 * h), 1e-8);
      EXPECT_NEAR(d.rv_betabeta, (bp.rv_beta - bm.rv_beta) / (2 * h), 1e-8);
    }
}

// Virtual work: with zero vane width the stator moment arm of a DC equals dV/dbeta exactly.
TEST(Geometry, TauEqualsDVdBetaForThinVanes) {
  PumpGeometry g = offset_pivot_geometry();
  g.w = 0;
  for (double b : {0.0, 0.05, 0.0977})
    for (double phi = 0; phi < 6.28; phi += 0.37) {
      const DcGeometry d = dc_geometry(g, g.alpha[0], phi, b);
      EXPECT_NEAR(d.tau, d.V_beta, 1e-14);
      // and the rotor torque factor (3.28) is -dV/dphi: torque times angle = p dV
      EXPECT_NEAR(d.psi_t, -d.V_phi, 1e-14);
    }
}

// Sec. 3.4: the ODC lies at phi = theta (3.17), the IDC at theta + pi (3.18).
TEST(Geometry, OdcAtTheta) {
  for (const PumpGeometry& g : {reference_geometry(), offset_pivot_geometry()})
    for (double b : {0.02, 0.0977}) {
      const double th = eccentricity(g, b).theta;
      for (double a : g.alpha) {
        EXPECT_NEAR(dc_geometry(g, a, th, b).V_phi, 0.0, 1e-15);
        EXPECT_NEAR(dc_geometry(g, a, th + std::numbers::pi, b).V_phi, 0.0, 1e-15);
        EXPECT_GT(dc_geometry(g, a, th, b).V, dc_geometry(g, a, th + 0.1, b).V);
        EXPECT_LT(dc_geometry(g, a, th + std::numbers::pi, b).V,
                  dc_geometry(g, a, th + std::numbers::pi + 0.1, b).V);
      }
    }
}

TEST(Geometry, VolumePeriodicInPhi) {
  const PumpGeometry g = reference_geometry();
  for (double phi = 0; phi < 6.28; phi += 0.5)
    EXPECT_NEAR(dc_geometry(g, g.alpha[0], phi, 0.05).V,
                dc_geometry(g, g.alpha[0], phi + 2 * std::numbers::pi, 0.05).V, 1e-15);
}

// Sec. 3.3, 5.4: 25.0 cc/rev at beta_max for the reference geometry, linear in beta when l = L.
TEST(Geometry, ReferenceDisplacementAndLinearity) {
  const PumpGeometry g = reference_geometry();
  const double vmax = displacement(g, g.beta_max);
  EXPECT_NEAR(vmax * 1e6, 25.0, 0.05);
  EXPECT_NEAR(displacement(g, 0.0), 0.0, 1e-15);
  // e = 2 L sin(beta/2) is linear in beta to O(beta^3): check the deviation is that small.
  for (double f : {0.2, 0.5, 0.8}) {
    const double b = f * g.beta_max;
    const double e_ratio = std::sin(0.5 * b) / std::sin(0.5 * g.beta_max);
    EXPECT_NEAR(displacement(g, b) / vmax, e_ratio, 5e-4);  // O(e^2) terms of (3.6)
    EXPECT_NEAR(displacement(g, b) / vmax, f, 1e-3);
  }
}

TEST(Geometry, TauSumsToZeroOverAFullRing) {
  // A uniform pressure all round the stator produces no moment: the chords close.
  const PumpGeometry g = offset_pivot_geometry();
  for (double b : {0.0, 0.05}) {
    double sum = 0;
    for (int i = 0; i < g.n_dc(); ++i) sum += dc_geometry(g, g.alpha[i], 0.3 + g.offset[i], b).tau;
    EXPECT_NEAR(sum, 0.0, 1e-15);
  }
}

// A large stator offset (e > 0.7 R: small rotor, long vanes) takes the row builder's two-asin
// branch of the volume.
PumpGeometry large_offset_geometry() {
  PumpGeometry g = reference_geometry();
  g.r = 0.006;
  g.l_v = 0.05;
  g.beta_max = 29 * kDeg;  // e = 2 L sin(14.5 deg) = 20.5 mm = 0.71 R
  return g;
}

// The row builder against dc_geometry at every 0.5 deg grid angle of each DC: each quantity to
// 1e-12 of its largest magnitude over the row.
void expect_row_matches_dc_geometry(const PumpGeometry& g, double beta) {
  const int n = 720;
  std::vector<double> c(n), s(n);
  for (int i = 0; i < n; ++i) {
    c[i] = std::cos(i * 2 * std::numbers::pi / n);
    s[i] = std::sin(i * 2 * std::numbers::pi / n);
  }
  auto cols = [](const DcGeometry& d) {
    return std::vector<double>{d.V,           d.V_phi,       d.V_beta,  d.tau,       d.psi_t,
                               d.ro,          d.ro_phi,      d.ro_beta, d.ro_phiphi, d.ro_phibeta,
                               d.ro_betabeta, d.rv,          d.rv_phi,  d.rv_beta,   d.rv_phiphi,
                               d.rv_phibeta,  d.rv_betabeta, d.gamma_o, d.gamma_v};
  };
  for (int dc = 0; dc < g.n_dc(); ++dc) {
    std::vector<DcGeometry> row(n);
    DcRowBuilder(g, g.alpha[dc]).build(beta, n, c.data(), s.data(), row.data());
    std::vector<std::vector<double>> fast, ref;
    std::vector<double> scale(19, 0.0), scale_max(19, 0.0);
    for (int i = 0; i < n; ++i) {
      const double phi = i * 2 * std::numbers::pi / n;
      fast.push_back(cols(row[i]));
      ref.push_back(cols(dc_geometry(g, g.alpha[dc], phi, beta)));
      const std::vector<double> at_max = cols(dc_geometry(g, g.alpha[dc], phi, g.beta_max));
      for (int q = 0; q < 19; ++q) {
        scale[q] = std::max(scale[q], std::abs(ref[i][q]));
        scale_max[q] = std::max(scale_max[q], std::abs(at_max[q]));
      }
    }
    // A quantity that vanishes over the whole row (the phi derivatives at e = 0) is held to its
    // size at beta_max instead.
    for (int q = 0; q < 19; ++q)
      if (scale[q] == 0) scale[q] = scale_max[q];
    double worst = 0;
    for (int i = 0; i < n; ++i)
      for (int q = 0; q < 19; ++q) {
        ASSERT_GT(scale[q], 0) << "q " << q;
        const double rel = std::abs(fast[i][q] - ref[i][q]) / scale[q];
        worst = std::max(worst, rel);
        EXPECT_LE(rel, 1e-12) << "beta " << beta << " dc " << dc << " phi index " << i << " q "
                              << q;
      }
    EXPECT_GT(worst, 0.0);  // round-off differs somewhere: the test compares two computations
  }
}

TEST(Geometry, RowBuilderMatchesDcGeometry) {
  const PumpGeometry ref = reference_geometry();  // unequal spans, l = L (e = 0 at beta = 0)
  for (double b : {ref.beta_min, 0.37 * ref.beta_max, 0.81 * ref.beta_max, ref.beta_max})
    expect_row_matches_dc_geometry(ref, b);
  PumpGeometry off = offset_pivot_geometry();  // l != L: e > 0 everywhere
  off.beta_max = 0.07;                         // 0.33 mm tip gap
  ASSERT_EQ(off.IsValid(), "");
  for (double b : {off.beta_min, 0.04, off.beta_max}) expect_row_matches_dc_geometry(off, b);
  const PumpGeometry big = large_offset_geometry();
  ASSERT_EQ(big.IsValid(), "");
  ASSERT_GT(eccentricity(big, big.beta_max).e, 0.7 * big.R);
  expect_row_matches_dc_geometry(big, big.beta_max);
}

}  // namespace
}  // namespace vdvp::engine

// --- inertial moments on the stator against the kinetic energy (issue 11, item 3) -----------
// The independent kinetic energies are in tests/engine/fixtures.hpp.

namespace vdvp::engine {
namespace {

using testing::oil_kinetic_energy;
using testing::PrintedRay;
using testing::vane_kinetic_energy;

TEST(Geometry, MeanVaneMomentIsTheBetaDerivativeOfTheVaneKineticEnergy) {
  const PumpGeometry g = reference_geometry();
  const double w = 1500 * 2 * std::numbers::pi / 60, h = 1e-5;
  const int n = 720;
  for (double beta : {1.0 * kDeg, 2.8 * kDeg, 5.6 * kDeg}) {
    double m_model = 0, m_text = 0;  // revolution means of -m a_r gamma_v and of (3.80)'s arm
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < g.n_dc(); ++i) {
        const double phi = 2 * std::numbers::pi * j / n + g.offset[i];
        const DcGeometry d = dc_geometry(g, g.alpha[i], phi, beta);
        const double f = -g.vane_mass * (d.rv_phiphi - d.rv) * w * w;
        m_model += f * d.gamma_v;
        m_text += f * g.l * std::sin(phi + g.alpha[i]);  // (3.80) as printed
      }
    m_model /= n;
    m_text /= n;
    const double dT =
        (vane_kinetic_energy(g, beta + h, w, n) - vane_kinetic_energy(g, beta - h, w, n)) / (2 * h);
    EXPECT_NEAR(m_model / dT, 1.0, 1e-6) << "beta " << beta / kDeg;
    EXPECT_GT(m_text / dT, 1.6) << "beta " << beta / kDeg;  // (3.80): ~67 % too large
    EXPECT_LT(m_text / dT, 1.75) << "beta " << beta / kDeg;
  }
}

TEST(Geometry, OilMomentIsTheBetaDerivativeOfTheOilKineticEnergy) {
  const PumpGeometry g = reference_geometry();
  const double w = 3000 * 2 * std::numbers::pi / 60, rho = 850, h = 1e-6;
  // Per DC and instant: rho V_s r_o w^2 gamma_o = dT/dbeta at fixed phi.
  for (double beta : {1.5 * kDeg, 5.6 * kDeg})
    for (double phi : {0.2, 1.3, 2.9, 4.4, 5.8}) {
      const DcGeometry d = dc_geometry(g, g.alpha[2], phi + g.offset[2], beta);
      const double m = rho * (d.V - g.dead_volume) * d.ro * w * w * d.gamma_o;
      const double dT = (oil_kinetic_energy(g, 2, phi, beta + h, rho, w) -
                         oil_kinetic_energy(g, 2, phi, beta - h, rho, w)) /
                        (2 * h);
      EXPECT_NEAR(m, dT, 1e-5 * std::abs(dT) + 1e-9) << "beta " << beta / kDeg << " phi " << phi;
    }
  // Revolution mean of all DCs, and the lumped term of (3.57) with (3.79) against it.
  const int n = 360;
  const double beta = 5.6 * kDeg;
  double m_model = 0, m_text = 0, T_p = 0, T_m = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < g.n_dc(); ++i) {
      const double phi = 2 * std::numbers::pi * j / n;
      const DcGeometry d = dc_geometry(g, g.alpha[i], phi + g.offset[i], beta);
      const double V = d.V - g.dead_volume;
      m_model += rho * V * d.ro * w * w * d.gamma_o;
      const double psi = phi + g.offset[i];
      const double lam0 = 2 * d.ro - g.r;
      const double Px = g.l - lam0 * std::cos(psi), Py = lam0 * std::sin(psi);
      const double gamma_text = g.L * (std::cos(beta) * Py - std::sin(beta) * Px) / g.R;  // (3.79)
      m_text -= rho * V * (d.ro_phiphi - d.ro) * w * w * gamma_text;
      T_p += oil_kinetic_energy(g, i, phi, beta + 1e-5, rho, w);
      T_m += oil_kinetic_energy(g, i, phi, beta - 1e-5, rho, w);
    }
  const double dT = (T_p - T_m) / (2e-5 * n);
  EXPECT_NEAR(m_model / n / dT, 1.0, 1e-5);
  EXPECT_GT(m_text / n / dT, 0.85);  // the lumped oil term is ~12 % short of it
  EXPECT_LT(m_text / n / dT, 0.90);
}

TEST(Geometry, AddedInertiaOfTheRotatingGroup) {
  const PumpGeometry g = reference_geometry();
  const double beta = 5.6 * kDeg;
  // Vanes alone: sum_i < m_v (dlambda/dbeta)^2 >, with lambda of (3.6) differenced in beta.
  double I_v = 0;
  const int n = 360;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < g.n_dc(); ++i) {
      const double psi = 2 * std::numbers::pi * j / n + g.offset[i] + g.alpha[i];
      const double lb =
          (PrintedRay(g, beta + 1e-6).lam(psi) - PrintedRay(g, beta - 1e-6).lam(psi)) / 2e-6;
      I_v += g.vane_mass * lb * lb / n;
    }
  EXPECT_NEAR(rotor_added_inertia(g, 0.0, beta), I_v, 1e-6 * I_v);
  // The oil adds to it; both stay far below the stator's 1.03e-3 kg m^2.
  const double I = rotor_added_inertia(g, 850.0, beta);
  EXPECT_GT(I, I_v);
  EXPECT_LT(I, 0.1 * 1.03e-3);
}

// The default 36 shaft angles are enough: the periodic rectangle rule converges spectrally.
TEST(Geometry, AddedInertiaConvergesWithFewAngles) {
  const PumpGeometry g = reference_geometry();
  for (double beta : {g.beta_min, 5.6 * kDeg, g.beta_max}) {
    const double fine = rotor_added_inertia(g, 850.0, beta, 3600);
    EXPECT_NEAR(rotor_added_inertia(g, 850.0, beta), fine, 1e-12 * fine);
    EXPECT_NEAR(rotor_added_inertia(g, 850.0, beta, 12), fine, 1e-9 * fine);
  }
}

}  // namespace
}  // namespace vdvp::engine

#pragma once
// Kinematics of the pivoting-cam vane pump (Sec. 3.2-3.4, 3.9-3.10).
//
// Frame (Fig. 10): pivot O1 at the origin, rotor centre O2 = (l, 0), stator centre
// O3 = (L cos b, L sin b) with b = beta counter-clockwise. Angles psi about O2 are measured
// clockwise from the direction O2->O1, so a ray at psi has unit vector u(psi) = (-cos psi, sin
// psi). A DC with centroid angle phi and half-angle alpha spans psi in [phi - alpha, phi + alpha];
// its leading vane (kappa = +1) is at phi + alpha and the shaft turns towards increasing phi.
//
// Everything here is evaluated in closed form. In particular the volume integral (3.9) has an exact
// antiderivative, so no quadrature error enters the tables; tests check it against Gauss-Legendre
// quadrature of (3.9) itself and every derivative against central finite differences.
#include <array>
#include <string>
#include <vector>

namespace vdvp::engine {

struct PumpGeometry {
  double l = 0.041;            // pivot to rotor centre [m]
  double L = 0.041;            // pivot to stator centre [m]
  double R = 0.029;            // stator inner radius [m]
  double r = 0.0248;           // rotor radius [m]
  double H = 0.01895;          // vane height = rotor axial length [m]
  double w = 0.0018;           // vane width (thickness) [m]
  double l_v = 0.011;          // vane length [m]
  double vane_mass = 0.0;      // m_v [kg]
  double dead_volume = 0.0;    // volume per DC not swept by the vanes (chamfers, slot ends) [m^3]
  std::vector<double> alpha;   // DC half-angles alpha_i [rad] (Table 1 spans / 2)
  std::vector<double> offset;  // DC centroid angle minus shaft angle [rad]
  double beta_min = 0.0;       // [rad]
  double beta_max = 0.0;       // [rad]

  int n_dc() const { return static_cast<int>(alpha.size()); }
  // "" when valid, else the field and why (e.g. the rotor would hit the stator).
  std::string IsValid() const;
};

// Centroid offsets for DCs numbered against the direction of rotation: DC i+1 trails DC i.
std::vector<double> centroid_offsets(const std::vector<double>& alpha);

// e(beta) (3.2) and theta(beta) (3.3) with first and second derivatives. theta is computed with
// atan2 of the O2->O3 vector (erratum to (3.3): the arccos form is 0/0 at l = L, beta = 0).
struct Eccentricity {
  double e, theta;
  double de, dtheta;    // d/dbeta
  double d2e, d2theta;  // d2/dbeta2
};
Eccentricity eccentricity(const PumpGeometry& g, double beta);

// lambda (3.6): distance from O2 to the stator along the ray at psi, with derivatives with
// respect to phi (the ray turns with the shaft) and beta.
struct Ray {
  double lam;
  double d_phi, d_beta;
  double d_phiphi, d_phibeta, d_betabeta;
};
Ray stator_ray(const PumpGeometry& g, double beta, double psi);

// Per-DC geometric quantities at (phi, beta) that the DC module and force model need.
struct DcGeometry {
  double V;       // DC volume (3.9) plus dead volume [m^3]
  double V_phi;   // dV/dphi (3.11, sign of the e^2 sin cos term corrected, see erratum (3.12))
  double V_beta;  // dV/dbeta (3.13)
  double tau;     // stator pressure moment arm tau_DC (3.53) [m^3], positive increases beta
  double psi_t;   // rotor torque factor psi_i (3.28) [m^3]
  // Oil centroid radius r_o (3.29) and leading-vane centroid radius r_v (3.30) with derivatives,
  // from which the inertial accelerations (3.33-3.34, 3.57-3.58) are formed directly.
  double ro, ro_phi, ro_beta, ro_phiphi, ro_phibeta, ro_betabeta;
  double rv, rv_phi, rv_beta, rv_phiphi, rv_phibeta, rv_betabeta;
  // Moment arms on the stator (positive increases beta). gamma_o: of the oil's centrifugal force
  // rho V_s r_o w^2, from the distributed centrifugal pressure (replaces 3.79, whose lumped form
  // is ~13 % too small); gamma_v: of the leading vane's radial load, d lambda{1}/d beta (replaces
  // 3.80, which applies the tip reaction along the vane and is ~67 % too large).
  double gamma_o;
  double gamma_v;
};
DcGeometry dc_geometry(const PumpGeometry& g, double alpha, double phi, double beta);

// dc_geometry(g, alpha, phi_i, beta) at n angles phi_i of one beta, given cos phi_i and sin phi_i:
// the table row builder (engine/geometry_tables.hpp). The same closed forms, equal to round-off
// (tested to 1e-12 of each quantity's size), without a sin/cos per ray: every ray is at phi_i
// plus a constant (+-alpha, the Gauss-Legendre nodes of gamma_o), so its cos/sin follow by angle
// addition from those of phi_i and of the constants (computed once per DC here), and the offset
// vector is formed once per call. Entry i depends on (beta, cos phi_i, sin phi_i) only.
class DcRowBuilder {
 public:
  DcRowBuilder(const PumpGeometry& g, double alpha);
  // What every DC and angle of a row shares: the O2->O3 vector (X, Y) with its first and second
  // beta derivatives, cos beta and sin beta.
  struct AtBeta {
    double X, Y, dX, dY, d2X, d2Y, cb, sb;
  };
  static AtBeta at_beta(const PumpGeometry& g, double beta);
  void build(const AtBeta& b, int n, const double* cos_phi, const double* sin_phi,
             DcGeometry* out) const;
  void build(double beta, int n, const double* cos_phi, const double* sin_phi,
             DcGeometry* out) const;

 private:
  static constexpr int kGl = 8;  // the Gauss-Legendre nodes of gamma_o in dc_geometry
  PumpGeometry g_;
  double alpha_, ca_, sa_, s2a_;          // alpha, cos alpha, sin alpha, sin 2 alpha
  std::array<double, kGl> ck_, sk_, wk_;  // cos and sin of x_k alpha, weights w_k alpha
};

// The same volume by n-point Gauss-Legendre quadrature of (3.9) as printed: the reference the
// closed form is tested against.
double dc_volume_quadrature(const PumpGeometry& g, double alpha, double phi, double beta, int n);
// tau_DC by n-point Gauss-Legendre quadrature of (3.53) as printed.
double dc_tau_quadrature(const PumpGeometry& g, double alpha, double phi, double beta, int n);

// Revolution mean of the moment of inertia the vanes and the oil (density rho) add to the stator
// at beta: sum_i < m_v (dlambda{1}/dbeta)^2 + rho V_s dr_o/dbeta gamma_o > over n_phi shaft
// angles (the beta'' coefficient of M_vo, engine/pump_components.cpp) [kg m^2]. The integrand
// is smooth and periodic, so the rectangle rule converges spectrally: 36 angles agree with 3600
// to 1e-15 on the reference pump (tests/engine/test_geometry.cpp).
double rotor_added_inertia(const PumpGeometry& g, double rho, double beta, int n_phi = 36);

// Geometric displacement: sum over DCs of V(ODC) - V(IDC) (Sec. 3.4, 3.17-3.18) [m^3/rev].
double displacement(const PumpGeometry& g, double beta);
// Displaced volume of each DC at beta [m^3].
std::vector<double> displaced_volumes(const PumpGeometry& g, double beta);

}  // namespace vdvp::engine

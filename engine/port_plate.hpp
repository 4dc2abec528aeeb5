#pragma once
// Parametric port plate: generates the equivalent area files A_rHPi, A_rLPi (Sec. 3.6, Fig. 15-17)
// from kidney ports fixed in the housing and relief grooves machined in the stator.
//
// Angles psi are about the rotor centre O2, clockwise from the direction O2->O1 (Sec. 3.2,
// Fig. 10): a ray at psi has the unit vector u(psi) = (-cos psi, sin psi), with the pivot O1 at
// the origin, O2 = (l, 0) and the stator centre O3 = (L cos beta, L sin beta).
//
// Model for a DC with centroid phi and half-angle alpha: its open interval is
// [phi - alpha + dv, phi + alpha - dv] (dv = vane half-angle). Face area with a kidney =
// min(max_area, overlap * mean_radius * radial_width), overlaps taken modulo 2*pi. A groove
// spans from its tip (a stator-fixed point, so it moves with beta) to the edge of its kidney
// nearest the tip; a DC overlapping it by o_g passes area * min(1, o_g/ramp). The area file
// value for a port is the larger of the face area and its grooves' passages: the minimum
// cross-section along whichever path conducts best.
#include <string>
#include <vector>

#include "engine/area_table.hpp"

namespace vdvp::engine {

struct Kidney {            // a port opening in the port plate, fixed in the housing
  double start_rad = 0.0;  // angular extent, end > start; may exceed 2*pi to wrap
  double end_rad = 0.0;
  double radial_width_m = 0.0;  // face area = overlap angle * mean_radius_m * radial_width_m
  double mean_radius_m = 0.0;
  double max_area_m2 = 0.0;  // throat: the area never exceeds this however much the DC overlaps
};

struct ReliefGroove {            // machined in the STATOR: its timing moves with beta
  bool delivery = true;          // which port it feeds
  double tip_angle_ref_rad = 0;  // psi of the far tip seen from O2 when beta = beta_ref
  double length_rad = 0;         // stator-fixed angular length from the tip toward the port
  double area_m2 = 0;            // cross-section (Sec. 3.6 quotes 6.073 mm^2)
  double ramp_rad = 0;           // angle over which a passing vane uncovers the full area
};
// The groove joins the kidney edge nearest to its tip at beta_ref. While the stator moves, the
// groove stays connected as long as its length still reaches that edge (tip-to-edge distance
// <= length); a tip that moved inside the kidney leaves no groove. The effective groove is the
// arc from the tip to the edge (the part inside the kidney is the kidney's own face).

struct PortPlate {
  Kidney suction, delivery;
  std::vector<ReliefGroove> grooves;
  double vane_half_angle_rad = 0.0;  // angular half-thickness of a vane, shut off from the DC
  // "" if fine, else names the bad field with its JSON key (e.g. "delivery.max_area_mm2 must be
  // > 0").
  std::string IsValid() const;
};

struct StatorFrame {
  double l_m = 0, L_m = 0, R_m = 0;  // |O1O2|, |O1O3|, stator radius (Sec. 3.2)
  double beta_ref_rad = 0;           // the beta at which groove tip angles are given
};

// psi at beta of the stator-fixed point that sits at psi_ref on the stator circle when
// beta = beta_ref. The stator is a rigid body rotating about O1, so the point is rotated about
// O1 by beta - beta_ref (and stays on the stator circle |P - O3(beta)| = R). Returned within pi
// of psi_ref, so it is continuous in beta.
double stator_point_angle(const StatorFrame& f, double psi_ref, double beta);

// Length of the intersection of the arcs [a0, a1] and [b0, b1] on the circle (rad), each arc at
// most 2*pi long.
double circular_overlap(double a0, double a1, double b0, double b1);

// The model at one point: areas (m^2) of the DC with centroid phi and half-angle alpha at beta.
void port_areas(const PortPlate& plate, const StatorFrame& frame, double phi_rad, double alpha_rad,
                double beta_rad, double& a_hp, double& a_lp);

// The area files: n_phi uniform points over [0, 2*pi) of the DC centroid angle, for each DC
// half-angle alpha_rad[i], at each beta level (default use: 20/50/100 % of beta_max, Sec. 3.6).
AreaTable generate_areas(const PortPlate& plate, const StatorFrame& frame,
                         const std::vector<double>& alpha_rad, int n_phi,
                         const std::vector<double>& beta_levels_rad);

}  // namespace vdvp::engine

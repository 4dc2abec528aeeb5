#include "engine/port_plate.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <vector>

#include "common/error.hpp"

namespace vdvp::engine {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr double kMmPerM = 1e3;
constexpr double kMm2PerM2 = 1e6;

double wrap_0_2pi(double x) { return x - kTwoPi * std::floor(x / kTwoPi); }

struct Arc {
  double start = 0, end = 0;  // empty when end <= start
};

double face_area(const Kidney& k, double open0, double open1) {
  const double o = circular_overlap(open0, open1, k.start_rad, k.end_rad);
  return std::min(k.max_area_m2, o * k.mean_radius_m * k.radial_width_m);
}

// The groove's effective arc at beta: from its (moved) tip to the kidney edge nearest the tip
// at beta_ref; empty if the tip moved into the kidney or the groove no longer reaches the edge.
Arc groove_arc(const ReliefGroove& g, const Kidney& k, const StatorFrame& f, double beta) {
  const double t0 = g.tip_angle_ref_rad;
  const double d_fwd = wrap_0_2pi(k.start_rad - t0);  // tip before the kidney start
  const double d_bwd = wrap_0_2pi(t0 - k.end_rad);    // tip after the kidney end
  const bool forward = d_fwd <= d_bwd;
  const double shift = stator_point_angle(f, t0, beta) - t0;  // continuous, within pi
  const double d = forward ? d_fwd - shift : d_bwd + shift;   // tip-to-edge distance at beta
  if (d <= 0.0 || d > g.length_rad) return {};
  return forward ? Arc{k.start_rad - d, k.start_rad} : Arc{k.end_rad, k.end_rad + d};
}

// The arcs of every groove at beta (p.grooves order): they depend on beta only, so a table
// computes them once per level, not per chamber and angle.
std::vector<Arc> groove_arcs(const PortPlate& p, const StatorFrame& f, double beta) {
  std::vector<Arc> arcs;
  for (const ReliefGroove& g : p.grooves)
    arcs.push_back(groove_arc(g, g.delivery ? p.delivery : p.suction, f, beta));
  return arcs;
}

double port_area(const PortPlate& p, const std::vector<Arc>& arcs, bool delivery, double open0,
                 double open1) {
  const Kidney& k = delivery ? p.delivery : p.suction;
  double a = face_area(k, open0, open1);
  for (size_t i = 0; i < p.grooves.size(); ++i) {
    const ReliefGroove& g = p.grooves[i];
    if (g.delivery != delivery) continue;
    const Arc arc = arcs[i];
    if (arc.end <= arc.start) continue;
    const double o = circular_overlap(open0, open1, arc.start, arc.end);
    a = std::max(a, g.area_m2 * std::min(1.0, o / g.ramp_rad));
  }
  return a;
}

void port_areas(const PortPlate& plate, const std::vector<Arc>& arcs, double phi_rad,
                double alpha_rad, double& a_hp, double& a_lp) {
  const double open0 = phi_rad - alpha_rad + plate.vane_half_angle_rad;
  const double open1 = phi_rad + alpha_rad - plate.vane_half_angle_rad;
  if (open1 <= open0) {  // vanes thicker than the chamber: nothing open
    a_hp = a_lp = 0.0;
    return;
  }
  a_hp = port_area(plate, arcs, true, open0, open1);
  a_lp = port_area(plate, arcs, false, open0, open1);
}

std::string kidney_error(const Kidney& k, const std::string& name) {
  const std::string p = name + ".";
  if (!std::isfinite(k.start_rad)) return p + "start_deg must be finite";
  if (!(k.end_rad > k.start_rad)) return p + "end_deg must be > " + p + "start_deg";
  if (!(k.end_rad - k.start_rad < kTwoPi)) return p + "end_deg - start_deg must be < 360";
  if (!(k.radial_width_m > 0 && std::isfinite(k.radial_width_m)))
    return p + "radial_width_mm must be > 0";
  if (!(k.mean_radius_m > 0 && std::isfinite(k.mean_radius_m)))
    return p + "mean_radius_mm must be > 0";
  if (!(k.max_area_m2 > 0 && std::isfinite(k.max_area_m2))) return p + "max_area_mm2 must be > 0";
  return "";
}

}  // namespace

double stator_point_angle(const StatorFrame& f, double psi_ref, double beta) {
  // Locate the point on the stator circle at beta_ref: P = O2 + lambda*u(psi_ref) with
  // |P - O3| = R, the positive root of lambda^2 + 2 lambda (c.u) + |c|^2 - R^2 = 0, c = O2 - O3
  // (the vector form of Eq. 3.6).
  const double cx = f.l_m - f.L_m * std::cos(f.beta_ref_rad);
  const double cy = -f.L_m * std::sin(f.beta_ref_rad);
  assert(cx * cx + cy * cy < f.R_m * f.R_m);  // rotor centre inside the stator circle
  const double ux = -std::cos(psi_ref), uy = std::sin(psi_ref);
  const double cu = cx * ux + cy * uy;
  const double lambda = -cu + std::sqrt(cu * cu - (cx * cx + cy * cy) + f.R_m * f.R_m);
  const double px = f.l_m + lambda * ux, py = lambda * uy;
  // Rigid rotation about O1 (the origin) by beta - beta_ref, counter-clockwise like beta.
  const double d = beta - f.beta_ref_rad;
  const double qx = std::cos(d) * px - std::sin(d) * py;
  const double qy = std::sin(d) * px + std::cos(d) * py;
  // Back to psi: u(psi) = (-cos psi, sin psi) is parallel to Q - O2.
  const double psi = std::atan2(qy, -(qx - f.l_m));
  return psi_ref + std::remainder(psi - psi_ref, kTwoPi);
}

double circular_overlap(double a0, double a1, double b0, double b1) {
  assert(a1 - a0 <= kTwoPi + 1e-12 && b1 - b0 <= kTwoPi + 1e-12);
  if (a1 <= a0 || b1 <= b0) return 0.0;
  const double sa = wrap_0_2pi(a0) - a0, sb = wrap_0_2pi(b0) - b0;
  a0 += sa, a1 += sa, b0 += sb, b1 += sb;  // both starts in [0, 2*pi)
  double o = 0.0;
  for (int k = -1; k <= 1; ++k)
    o += std::max(0.0, std::min(a1, b1 + k * kTwoPi) - std::max(a0, b0 + k * kTwoPi));
  return o;
}

void port_areas(const PortPlate& plate, const StatorFrame& frame, double phi_rad, double alpha_rad,
                double beta_rad, double& a_hp, double& a_lp) {
  port_areas(plate, groove_arcs(plate, frame, beta_rad), phi_rad, alpha_rad, a_hp, a_lp);
}

AreaTable generate_areas(const PortPlate& plate, const StatorFrame& frame,
                         const std::vector<double>& alpha_rad, int n_phi,
                         const std::vector<double>& beta_levels_rad) {
  assert(plate.IsValid().empty());
  AreaTable t(static_cast<int>(alpha_rad.size()), n_phi, beta_levels_rad);
  for (int lv = 0; lv < t.n_levels(); ++lv) {
    const std::vector<Arc> arcs = groove_arcs(plate, frame, beta_levels_rad[lv]);
    for (int dc = 0; dc < t.n_dc(); ++dc)
      for (int i = 0; i < n_phi; ++i)
        port_areas(plate, arcs, i * t.phi_step(), alpha_rad[dc], t.hp(dc, lv, i), t.lp(dc, lv, i));
  }
  return t;
}

std::string PortPlate::IsValid() const {
  for (const auto& [k, name] : {std::pair{&suction, "suction"}, std::pair{&delivery, "delivery"}})
    if (std::string e = kidney_error(*k, name); !e.empty()) return e;
  if (circular_overlap(suction.start_rad, suction.end_rad, delivery.start_rad, delivery.end_rad) >
      0.0)
    return "suction and delivery kidneys overlap (start_deg/end_deg)";
  if (!(vane_half_angle_rad >= 0.0 && vane_half_angle_rad < std::numbers::pi / 2))
    return "vane_half_angle_deg must be >= 0 and < 90";
  for (size_t i = 0; i < grooves.size(); ++i) {
    const ReliefGroove& g = grooves[i];
    const std::string p = "relief_grooves[" + std::to_string(i) + "].";
    const Kidney& k = g.delivery ? delivery : suction;
    if (!std::isfinite(g.tip_angle_ref_rad)) return p + "tip_angle_deg must be finite";
    if (wrap_0_2pi(g.tip_angle_ref_rad - k.start_rad) < k.end_rad - k.start_rad)
      return p + "tip_angle_deg lies inside the " + (g.delivery ? "delivery" : "suction") +
             " kidney it feeds";
    if (!(g.length_rad > 0 && g.length_rad < kTwoPi)) return p + "length_deg must be in (0, 360)";
    if (!(g.area_m2 > 0 && std::isfinite(g.area_m2))) return p + "area_mm2 must be > 0";
    if (!(g.ramp_rad > 0 && std::isfinite(g.ramp_rad))) return p + "ramp_deg must be > 0";
  }
  return "";
}

}  // namespace vdvp::engine

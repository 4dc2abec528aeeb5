#include "engine/geometry.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <numbers>
#include <sstream>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace vdvp::engine {

namespace {

constexpr double kPi = std::numbers::pi;

// O2->O3 expressed in the psi frame: e cos(theta - psi) = X cos psi + Y sin psi and
// e sin(theta - psi) = Y cos psi - X sin psi, with X = l - L cos b, Y = L sin b. Working with the
// vector instead of (e, theta) keeps everything smooth through e = 0 (l = L, beta = 0).
struct Offset {
  double X, Y, dX, dY, d2X, d2Y;
};

Offset offset_vector(const PumpGeometry& g, double beta) {
  const double sb = std::sin(beta), cb = std::cos(beta), sh = std::sin(0.5 * beta);
  // l - L cos b written without cancellation for l close to L.
  return {(g.l - g.L) + 2.0 * g.L * sh * sh, g.L * sb, g.L * sb, g.L * cb, g.L * cb, -g.L * sb};
}

struct RayTerms {
  double c, s, S;  // e cos(theta - psi), e sin(theta - psi), sqrt(R^2 - s^2)
  double c_b, s_b, c_bb, s_bb;
};

// The terms of the ray with cos psi = cp, sin psi = sp.
RayTerms ray_terms(const PumpGeometry& g, const Offset& o, double cp, double sp) {
  RayTerms t;
  t.c = o.X * cp + o.Y * sp;
  t.s = o.Y * cp - o.X * sp;
  t.S = std::sqrt(g.R * g.R - t.s * t.s);
  t.c_b = o.dX * cp + o.dY * sp;
  t.s_b = o.dY * cp - o.dX * sp;
  t.c_bb = o.d2X * cp + o.d2Y * sp;
  t.s_bb = o.d2Y * cp - o.d2X * sp;
  return t;
}

RayTerms ray_terms(const PumpGeometry& g, const Offset& o, double psi) {
  return ray_terms(g, o, std::cos(psi), std::sin(psi));
}

// lambda = c + S (3.6) and derivatives; d/dpsi of c is s and of s is -c.
Ray ray_from_terms(const RayTerms& t) {
  const double c = t.c, s = t.s, S = t.S, S3 = S * S * S;
  Ray r;
  r.lam = c + S;
  // Erratum (3.12): the e^2 sin cos / sqrt term enters with a plus sign.
  r.d_phi = s + s * c / S;
  r.d_phiphi = -c + (s * s - c * c) / S - s * s * c * c / S3;
  r.d_beta = t.c_b - s * t.s_b / S;
  r.d_betabeta = t.c_bb - (t.s_b * t.s_b + s * t.s_bb) / S - s * s * t.s_b * t.s_b / S3;
  r.d_phibeta = t.s_b + (t.s_b * c + s * t.c_b) / S + s * s * c * t.s_b / S3;
  return r;
}

// Antiderivative in psi of lambda^2 (the integrand of 3.9), and its beta derivative at fixed psi.
// int (c^2 - s^2) dpsi = (X^2 - Y^2) sin(2 psi)/2 - X Y cos(2 psi);
// int 2 c S dpsi = -(s S + R^2 asin(s / R)) because ds/dpsi = -c.
double G(const PumpGeometry& g, const Offset& o, const RayTerms& t, double psi) {
  const double R2 = g.R * g.R;
  return R2 * psi + 0.5 * (o.X * o.X - o.Y * o.Y) * std::sin(2 * psi) -
         o.X * o.Y * std::cos(2 * psi) - t.s * t.S - R2 * std::asin(t.s / g.R);
}

double G_beta(const Offset& o, const RayTerms& t, double psi) {
  return (o.X * o.dX - o.Y * o.dY) * std::sin(2 * psi) -
         (o.dX * o.Y + o.X * o.dY) * std::cos(2 * psi) - 2.0 * t.S * t.s_b;
}

// Stator point on the ray psi, in the O1 frame.
std::array<double, 2> stator_point(const PumpGeometry& g, double lam, double psi) {
  return {g.l - lam * std::cos(psi), lam * std::sin(psi)};
}

// (3.29) and (3.30): the oil's radius from the mid ray r0, the vane's from the leading ray r2,
// with the derivatives of lambda.
void set_radii(const PumpGeometry& g, const Ray& r0, const Ray& r2, DcGeometry& d) {
  d.ro = 0.5 * (r0.lam + g.r);
  d.ro_phi = 0.5 * r0.d_phi;
  d.ro_beta = 0.5 * r0.d_beta;
  d.ro_phiphi = 0.5 * r0.d_phiphi;
  d.ro_phibeta = 0.5 * r0.d_phibeta;
  d.ro_betabeta = 0.5 * r0.d_betabeta;
  d.rv = r2.lam - 0.5 * g.l_v;
  d.rv_phi = r2.d_phi;
  d.rv_beta = r2.d_beta;
  d.rv_phiphi = r2.d_phiphi;
  d.rv_phibeta = r2.d_phibeta;
  d.rv_betabeta = r2.d_betabeta;
}

// Gauss-Legendre nodes and weights on [-1, 1] by Newton iteration on P_n.
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& wts) {
  x.assign(n, 0.0);
  wts.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      if (n == 1) p0 = 1;
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x[i] = z;
    wts[i] = 2.0 / ((1 - z * z) * dp * dp);
  }
}

// The 8 Gauss-Legendre nodes and weights of the oil moment gamma_o.
const std::pair<std::vector<double>, std::vector<double>>& gl8() {
  static const auto gl = [] {
    std::pair<std::vector<double>, std::vector<double>> n;
    gauss_legendre(8, n.first, n.second);
    return n;
  }();
  return gl;
}

}  // namespace

std::string PumpGeometry::IsValid() const {
  std::ostringstream m;
  auto positive = [&](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) m << name << " must be > 0; ";
  };
  positive(l, "l_mm");
  positive(L, "L_mm");
  positive(R, "R_mm");
  positive(r, "r_mm");
  positive(H, "vane_height_mm");
  positive(w, "vane_width_mm");
  positive(l_v, "vane_length_mm");
  if (!(vane_mass >= 0)) m << "vane mass must be >= 0; ";
  if (!(dead_volume >= 0)) m << "dead_volume_mm3 must be >= 0; ";
  if (alpha.size() < 2) m << "dc_spans_deg needs at least 2 chambers; ";
  if (offset.size() != alpha.size()) m << "DC offsets and spans differ in count; ";
  double span = 0;
  for (double a : alpha) {
    if (!(a > 0)) m << "every DC span must be > 0; ";
    span += 2 * a;
  }
  if (!alpha.empty() && std::abs(span - 2 * kPi) > 1e-6)
    m << "dc_spans_deg must add up to 360 deg (they add up to " << span * 180 / kPi << "); ";
  if (!(beta_max > beta_min)) m << "beta_max_deg must exceed beta_min_deg; ";
  if (m.str().empty()) {
    // The rotor must clear the stator at every stop position (minimum gap R - r - e).
    for (double b : {beta_min, beta_max}) {
      const double e = eccentricity(*this, b).e;
      if (R - r - e <= 0)
        m << "the rotor would hit the stator at beta = " << b * 180 / kPi
          << " deg (R - r - e = " << (R - r - e) * 1e3 << " mm); ";
      if (R - r + e >= l_v)
        m << "the vanes would leave their slots at beta = " << b * 180 / kPi
          << " deg (max extension " << (R - r + e) * 1e3 << " mm >= vane length); ";
    }
    double a_min = alpha[0];
    for (double a : alpha) a_min = std::min(a_min, a);
    // A vane may take at most half of the smallest chamber's arc at the rotor.
    if (w >= r * a_min)
      m << "vane_width_mm " << w * 1e3 << " is too wide for the smallest chamber (must be < "
        << r * a_min * 1e3 << " mm); ";
  }
  std::string s = m.str();
  if (s.size() >= 2) s.resize(s.size() - 2);
  return s;
}

std::vector<double> centroid_offsets(const std::vector<double>& alpha) {
  std::vector<double> off(alpha.size(), 0.0);
  for (size_t i = 1; i < alpha.size(); ++i) off[i] = off[i - 1] - (alpha[i - 1] + alpha[i]);
  return off;
}

Eccentricity eccentricity(const PumpGeometry& g, double beta) {
  const Offset o = offset_vector(g, beta);
  Eccentricity ec;
  ec.e = std::hypot(o.X, o.Y);
  // Erratum (3.3): atan2 of the O2->O3 vector, continuous through e = 0 in the limit beta -> 0+.
  if (ec.e < 1e-14 * g.L) {
    ec.theta = 0.5 * kPi - 0.5 * beta;
    ec.de = g.L;
    ec.dtheta = -0.5;
    ec.d2e = 0;
    ec.d2theta = 0;
    return ec;
  }
  ec.theta = std::atan2(o.Y, o.X);
  const double lL = g.l * g.L;
  ec.de = lL * std::sin(beta) / ec.e;  // from (3.2)
  ec.d2e = (lL * std::cos(beta) - ec.de * ec.de) / ec.e;
  ec.dtheta = (lL * std::cos(beta) - g.L * g.L) / (ec.e * ec.e);  // as in (3.14)
  ec.d2theta = -lL * std::sin(beta) * (1 + 2 * ec.dtheta) / (ec.e * ec.e);
  return ec;
}

Ray stator_ray(const PumpGeometry& g, double beta, double psi) {
  return ray_from_terms(ray_terms(g, offset_vector(g, beta), psi));
}

DcGeometry dc_geometry(const PumpGeometry& g, double alpha, double phi, double beta) {
  const Offset o = offset_vector(g, beta);
  const double p1 = phi - alpha, p2 = phi + alpha;  // trailing (kappa = -1) and leading vane rays
  const RayTerms t1 = ray_terms(g, o, p1), t2 = ray_terms(g, o, p2), t0 = ray_terms(g, o, phi);
  const Ray r1 = ray_from_terms(t1), r2 = ray_from_terms(t2), r0 = ray_from_terms(t0);
  const double H = g.H, w = g.w;

  DcGeometry d;
  // (3.9) in closed form.
  d.V = 0.5 * H * (G(g, o, t2, p2) - G(g, o, t1, p1) - g.r * g.r * (p2 - p1)) -
        0.5 * w * H * (r1.lam + r2.lam - 2 * g.r) + g.dead_volume;
  // (3.11): d/dphi of the sector integral is the difference of the integrand at the ends.
  d.V_phi = 0.5 * H * (r2.lam * r2.lam - r1.lam * r1.lam) - 0.5 * w * H * (r1.d_phi + r2.d_phi);
  // (3.13)
  d.V_beta =
      0.5 * H * (G_beta(o, t2, p2) - G_beta(o, t1, p1)) - 0.5 * w * H * (r1.d_beta + r2.d_beta);
  // (3.53) in closed form: every pressure force on the arc passes through O3, so the moment about
  // O1 is O3 x (net force), and the net force of a uniform pressure on a circular arc is
  // p H times the chord turned by -90 deg.
  const auto P1 = stator_point(g, r1.lam, p1), P2 = stator_point(g, r2.lam, p2);
  const double Dx = P1[0] - P2[0], Dy = P1[1] - P2[1];
  d.tau = -H * g.L * (std::cos(beta) * Dx + std::sin(beta) * Dy);
  // (3.28)
  d.psi_t = 0.5 * H * (r1.lam * r1.lam - r2.lam * r2.lam);
  set_radii(g, r0, r2, d);
  // Oil (corrects 3.79): the oil turning with the rotor carries the centrifugal pressure
  // p = rho w^2 rho'^2 / 2 (rho' from O2); its work on the stator and on the vane tips in a
  // virtual beta-rotation is d/dbeta of the oil's kinetic energy T = w^2/2 rho int rho'^2 dV
  // (sector minus the half vanes), by Gauss-Legendre over the arc. Stored as the arm of the
  // lumped centrifugal force rho V_s r_o w^2 (V_s: the swept volume, without dead volume).
  {
    const auto& gl = gl8();
    double dT = 0;  // int lambda^3 lambda_beta dpsi over the sector
    for (size_t k = 0; k < gl.first.size(); ++k) {
      const Ray ray = ray_from_terms(ray_terms(g, o, phi + gl.first[k] * alpha));
      dT += gl.second[k] * alpha * ray.lam * ray.lam * ray.lam * ray.d_beta;
    }
    dT -= 0.5 * w * (r1.lam * r1.lam * r1.d_beta + r2.lam * r2.lam * r2.d_beta);
    const double Vs = d.V - g.dead_volume;
    d.gamma_o = Vs > 0 ? 0.5 * H * dT / (Vs * d.ro) : 0.0;
  }
  // Vane (corrects 3.80): the stator pushes the vane tip along the bore normal n, not along the
  // vane. Radial balance makes that force m a_r / (n.u), and its moment about O1 is
  // O3 x n m a_r / (n.u) = m a_r d lambda / d beta (differentiate |O2 + lambda u - O3| = R).
  d.gamma_v = r2.d_beta;
  return d;
}

DcRowBuilder::DcRowBuilder(const PumpGeometry& g, double alpha)
    : g_(g), alpha_(alpha), ca_(std::cos(alpha)), sa_(std::sin(alpha)), s2a_(std::sin(2 * alpha)) {
  const auto& gl = gl8();
  for (int k = 0; k < kGl; ++k) {
    ck_[k] = std::cos(gl.first[k] * alpha);
    sk_[k] = std::sin(gl.first[k] * alpha);
    wk_[k] = gl.second[k] * alpha;
  }
}

DcRowBuilder::AtBeta DcRowBuilder::at_beta(const PumpGeometry& g, double beta) {
  const Offset o = offset_vector(g, beta);
  return {o.X, o.Y, o.dX, o.dY, o.d2X, o.d2Y, std::cos(beta), std::sin(beta)};
}

void DcRowBuilder::build(double beta, int n, const double* cos_phi, const double* sin_phi,
                         DcGeometry* out) const {
  build(at_beta(g_, beta), n, cos_phi, sin_phi, out);
}

void DcRowBuilder::build(const AtBeta& b, int n, const double* cos_phi, const double* sin_phi,
                         DcGeometry* out) const {
  const PumpGeometry& g = g_;
  const double alpha = alpha_, ca = ca_, sa = sa_, s2a = s2a_;
  const double* ck = ck_.data();
  const double* sk = sk_.data();
  const double* wk = wk_.data();
  const Offset o{b.X, b.Y, b.dX, b.dY, b.d2X, b.d2Y};
  const double H = g.H, w = g.w, R2 = g.R * g.R;
  const double cb = b.cb, sb = b.sb;
  // asin(s2/R) - asin(s1/R) as one asin of sin(A - B) = (s2 S1 - s1 S2) / R^2: exact while both
  // angles are within +-pi/4, i.e. |s| <= e < R / sqrt(2); else the two asin of G.
  const bool one_asin = o.X * o.X + o.Y * o.Y < 0.49 * R2;
  const double XY2 = 0.5 * (o.X * o.X - o.Y * o.Y), XY = o.X * o.Y;
  const double XY2_b = o.X * o.dX - o.Y * o.dY, XY_b = o.dX * o.Y + o.X * o.dY;
  // lambda (3.6) and derivatives as ray_from_terms, with one division per ray.
  auto ray = [](const RayTerms& t) {
    const double c = t.c, s = t.s, iS = 1.0 / t.S, iS3 = iS * iS * iS;
    Ray r;
    r.lam = c + t.S;
    r.d_phi = s + s * c * iS;
    r.d_phiphi = -c + (s * s - c * c) * iS - s * s * c * c * iS3;
    r.d_beta = t.c_b - s * t.s_b * iS;
    r.d_betabeta = t.c_bb - (t.s_b * t.s_b + s * t.s_bb) * iS - s * s * t.s_b * t.s_b * iS3;
    r.d_phibeta = t.s_b + (t.s_b * c + s * t.c_b) * iS + s * s * c * t.s_b * iS3;
    return r;
  };
  for (int i = 0; i < n; ++i) {
    const double cp = cos_phi[i], sp = sin_phi[i];
    // Rays at phi - alpha (trailing vane), phi + alpha (leading vane) and phi by angle addition.
    const double cp1 = cp * ca + sp * sa, sp1 = sp * ca - cp * sa;
    const double cp2 = cp * ca - sp * sa, sp2 = sp * ca + cp * sa;
    const RayTerms t1 = ray_terms(g, o, cp1, sp1), t2 = ray_terms(g, o, cp2, sp2),
                   t0 = ray_terms(g, o, cp, sp);
    const Ray r1 = ray(t1), r2 = ray(t2), r0 = ray(t0);
    // sin 2p2 - sin 2p1 = 2 cos 2phi sin 2alpha, cos 2p2 - cos 2p1 = -2 sin 2phi sin 2alpha.
    const double dsin2 = 2 * (cp - sp) * (cp + sp) * s2a, dcos2 = -4 * sp * cp * s2a;
    const double dasin = one_asin ? std::asin((t2.s * t1.S - t1.s * t2.S) / R2)
                                  : std::asin(t2.s / g.R) - std::asin(t1.s / g.R);
    // G(p2) - G(p1) (3.9 in closed form, as G in dc_geometry) and its beta derivative.
    const double dG =
        R2 * 2 * alpha + XY2 * dsin2 - XY * dcos2 - (t2.s * t2.S - t1.s * t1.S) - R2 * dasin;
    const double dG_b = XY2_b * dsin2 - XY_b * dcos2 - 2.0 * (t2.S * t2.s_b - t1.S * t1.s_b);
    DcGeometry& d = out[i];
    d.V = 0.5 * H * (dG - g.r * g.r * 2 * alpha) - 0.5 * w * H * (r1.lam + r2.lam - 2 * g.r) +
          g.dead_volume;
    d.V_phi = 0.5 * H * (r2.lam * r2.lam - r1.lam * r1.lam) - 0.5 * w * H * (r1.d_phi + r2.d_phi);
    d.V_beta = 0.5 * H * dG_b - 0.5 * w * H * (r1.d_beta + r2.d_beta);
    // (3.53): the chord between the stator points (l - lam cos psi, lam sin psi) of the two rays.
    const double Dx = r2.lam * cp2 - r1.lam * cp1, Dy = r1.lam * sp1 - r2.lam * sp2;
    d.tau = -H * g.L * (cb * Dx + sb * Dy);
    d.psi_t = 0.5 * H * (r1.lam * r1.lam - r2.lam * r2.lam);
    set_radii(g, r0, r2, d);
    // gamma_o as in dc_geometry: only lambda and d lambda / d beta of the 8 node rays, two at a
    // time (even and odd nodes summed apart, then added: both branches give the same bits).
    double dT;
#if defined(__SSE2__)
    {
      const __m128d vcp = _mm_set1_pd(cp), vsp = _mm_set1_pd(sp), X = _mm_set1_pd(o.X),
                    Y = _mm_set1_pd(o.Y), dX = _mm_set1_pd(o.dX), dY = _mm_set1_pd(o.dY),
                    vR2 = _mm_set1_pd(R2);
      __m128d acc = _mm_setzero_pd();
      for (int k = 0; k < kGl; k += 2) {
        const __m128d vck = _mm_loadu_pd(ck + k), vsk = _mm_loadu_pd(sk + k);
        const __m128d c = _mm_sub_pd(_mm_mul_pd(vcp, vck), _mm_mul_pd(vsp, vsk));
        const __m128d s = _mm_add_pd(_mm_mul_pd(vsp, vck), _mm_mul_pd(vcp, vsk));
        const __m128d tc = _mm_add_pd(_mm_mul_pd(X, c), _mm_mul_pd(Y, s));
        const __m128d ts = _mm_sub_pd(_mm_mul_pd(Y, c), _mm_mul_pd(X, s));
        const __m128d S = _mm_sqrt_pd(_mm_sub_pd(vR2, _mm_mul_pd(ts, ts)));
        const __m128d lam = _mm_add_pd(tc, S);
        const __m128d lam_b = _mm_sub_pd(
            _mm_add_pd(_mm_mul_pd(dX, c), _mm_mul_pd(dY, s)),
            _mm_div_pd(_mm_mul_pd(ts, _mm_sub_pd(_mm_mul_pd(dY, c), _mm_mul_pd(dX, s))), S));
        const __m128d t = _mm_mul_pd(
            _mm_mul_pd(_mm_mul_pd(_mm_mul_pd(_mm_loadu_pd(wk + k), lam), lam), lam), lam_b);
        acc = _mm_add_pd(acc, t);
      }
      dT = _mm_cvtsd_f64(acc) + _mm_cvtsd_f64(_mm_unpackhi_pd(acc, acc));
    }
#else
    {
      double acc[2] = {0, 0};
      for (int k = 0; k < kGl; ++k) {
        const double c = cp * ck[k] - sp * sk[k], s = sp * ck[k] + cp * sk[k];
        const double tc = o.X * c + o.Y * s, ts = o.Y * c - o.X * s;
        const double S = std::sqrt(R2 - ts * ts);
        const double lam = tc + S, lam_b = (o.dX * c + o.dY * s) - ts * (o.dY * c - o.dX * s) / S;
        acc[k % 2] += wk[k] * lam * lam * lam * lam_b;
      }
      dT = acc[0] + acc[1];
    }
#endif
    dT -= 0.5 * w * (r1.lam * r1.lam * r1.d_beta + r2.lam * r2.lam * r2.d_beta);
    const double Vs = d.V - g.dead_volume;
    d.gamma_o = Vs > 0 ? 0.5 * H * dT / (Vs * d.ro) : 0.0;
    d.gamma_v = r2.d_beta;
  }
}

double dc_volume_quadrature(const PumpGeometry& g, double alpha, double phi, double beta, int n) {
  std::vector<double> x, wt;
  gauss_legendre(n, x, wt);
  const Offset o = offset_vector(g, beta);
  auto lam = [&](double kappa) { return ray_from_terms(ray_terms(g, o, phi + kappa * alpha)).lam; };
  double integral = 0;
  for (int i = 0; i < n; ++i) {
    const double l = lam(x[i]);
    integral += wt[i] * 0.5 * alpha * g.H * (l * l - g.r * g.r);
  }
  return integral - 0.5 * g.w * g.H * (lam(-1) - g.r) - 0.5 * g.w * g.H * (lam(1) - g.r) +
         g.dead_volume;
}

double dc_tau_quadrature(const PumpGeometry& g, double alpha, double phi, double beta, int n) {
  std::vector<double> x, wt;
  gauss_legendre(n, x, wt);
  const Offset o = offset_vector(g, beta);
  const double O3x = g.L * std::cos(beta), O3y = g.L * std::sin(beta);
  double tau = 0;
  for (int i = 0; i < n; ++i) {
    const double psi = phi + x[i] * alpha;
    const Ray ray = ray_from_terms(ray_terms(g, o, psi));
    const double lp =
        alpha * ray.d_phi;  // erratum (3.51): d lambda / d kappa = alpha d lambda / d phi
    const double g1x = g.l - ray.lam * std::cos(psi), g1y = ray.lam * std::sin(psi);  // (3.46-3.47)
    const double g3x = g1x - O3x, g3y = g1y - O3y;                                    // (3.43-3.44)
    const double d1x = -lp * std::cos(psi) + alpha * ray.lam * std::sin(psi);         // (3.49)
    const double d1y = lp * std::sin(psi) + alpha * ray.lam * std::cos(psi);          // (3.50)
    tau += wt[i] * g.H * std::hypot(d1x, d1y) * (g1x * g3y - g1y * g3x) / g.R;        // (3.53)
  }
  return tau;
}

double rotor_added_inertia(const PumpGeometry& g, double rho, double beta, int n_phi) {
  double sum = 0;
  for (int j = 0; j < n_phi; ++j) {
    const double phi = 2 * kPi * j / n_phi;
    for (int i = 0; i < g.n_dc(); ++i) {
      const DcGeometry d = dc_geometry(g, g.alpha[i], phi + g.offset[i], beta);
      sum +=
          g.vane_mass * d.rv_beta * d.gamma_v + rho * (d.V - g.dead_volume) * d.ro_beta * d.gamma_o;
    }
  }
  return sum / n_phi;
}

std::vector<double> displaced_volumes(const PumpGeometry& g, double beta) {
  const double theta = eccentricity(g, beta).theta;
  std::vector<double> dv;
  for (double a : g.alpha)
    dv.push_back(dc_geometry(g, a, theta, beta).V - dc_geometry(g, a, theta + kPi, beta).V);
  return dv;
}

double displacement(const PumpGeometry& g, double beta) {
  double sum = 0;
  for (double v : displaced_volumes(g, beta)) sum += v;
  return sum;
}

}  // namespace vdvp::engine

#include "engine/pump_components.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "engine/fluid_table.hpp"

namespace vdvp::engine {

// --- fluid --------------------------------------------------------------------------------

CaseFluid case_fluid(const Case& c) {
  const Pump& p = *c.pump;
  CaseFluid f;
  f.T_C = c.op.temperature_C;
  f.air = c.op.air_fraction;
  f.oil = p.oil;
  // Orifice density and oil viscosity are taken at tank pressure and the case temperature: the
  // Tait density changes by ~0.1 % over the pressure range, well below the discharge-coefficient
  // uncertainty, and keeping them constant keeps the right-hand side cheap.
  f.rho = mixture_density(p.oil->density(p.lines.p_tank, f.T_C), f.air);
  f.mu = p.oil->viscosity(p.lines.p_tank, f.T_C);
  f.orifice_c = p.flow.discharge_coefficient * std::sqrt(2.0 / f.rho);
  f.inv_ps = 1.0 / p.flow.tanh_scale;
  f.upstream_density = c.solver.orifice_density == OrificeDensity::kUpstream;
  f.tait = p.oil->tait_isotherm(f.T_C);
  f.rho_hat_tank = f.point(p.lines.p_tank).rho_hat;
  return f;
}

OilModel::State CaseFluid::oil_at(double p_abs) const {
  if (!tait) return oil->state(p_abs, T_C);
  const TaitIsotherm::Point t = tait->at(p_abs);
  return {t.K, t.K_dp, t.rho};
}

double CaseFluid::k_mix(double p_abs) const {
  const double p = std::max(p_abs, 1e3);  // Newton iterates may stray below the floor
  return mixture_bulk_modulus(oil_at(p).K, p, air);
}

double CaseFluid::k_mix_dp(double p_abs) const {
  if (p_abs < 1e3) return 0.0;
  const OilModel::State o = oil_at(p_abs);
  return mixture_bulk_modulus_dp(o.K, o.K_dp, p_abs, air);
}

CaseFluid::Point CaseFluid::point(double p_abs) const {
  const double p = std::max(p_abs, 1e3);
  const OilModel::State o = oil_at(p);
  Point r{mixture_bulk_modulus(o.K, p, air), 0.0, o.rho_hat};
  if (p_abs >= 1e3) r.K_dp = mixture_bulk_modulus_dp(o.K, o.K_dp, p, air);
  if (air > 0) r.rho_hat *= std::exp(air * std::log(p));  // p^r_air: the air's int dp / p
  if (p_abs < p) r.rho_hat *= std::exp((p_abs - p) / r.K);
  return r;
}

void CaseFluid::orifice(double area, double dp, double& q, double& dq) const {
  if (area <= 0) {
    q = dq = 0;
    return;
  }
  // tanh(x) is exactly +-1 in double precision for |x| > 22; skip the call there.
  const double x = dp * inv_ps;
  const double th = x > 22 ? 1.0 : (x < -22 ? -1.0 : std::tanh(x));
  const double ad = std::abs(dp), sq = std::sqrt(ad);
  q = orifice_c * area * th * sq;
  dq = orifice_c * area * ((1 - th * th) * inv_ps * sq + (sq > 0 ? 0.5 * std::abs(th) / sq : 0));
}

// --- displacement chambers ------------------------------------------------------------------

struct DisplacementChambers::Work final : Scratch {
  explicit Work(int n)
      : geo(n),
        a_hp(n),
        a_lp(n),
        q_hp(n),
        q_lp(n),
        g_hp(n),
        g_lp(n),
        net(n),
        q_fl(n),
        dqfl_dp(n),
        dqfl_dhp(n),
        dqfl_dlp(n),
        K(n),
        V(n),
        p(n),
        vdot(n),
        R(n),
        dn_dp(n),
        dn_dhp(n),
        dn_dlp(n),
        dqd_dp(n),
        dqd_dhp(n),
        dqs_dp(n),
        dqs_dlp(n),
        inflow(n),
        hint(n + 2, 0) {}
  std::vector<GeoRow> geo;
  std::vector<double> a_hp, a_lp, q_hp, q_lp, g_hp, g_lp, net, q_fl, dqfl_dp, dqfl_dhp, dqfl_dlp, K,
      V, p, vdot;
  // Per DC: R = rho_hat (mass over volume); the DC's net inflow and the
  // ports' flows with their derivatives (d net / d p_i, p_hp, p_lp; delivery flow out of /
  // suction flow into the DC by p_i and the port pressure). With the text's orifice form they
  // are the volume flows and +-g.
  std::vector<double> R, dn_dp, dn_dhp, dn_dlp, dqd_dp, dqd_dhp, dqs_dp, dqs_dlp;
  std::vector<double> inflow;  // the port flows into each DC at its density (net + vdot)
  std::vector<int> hint;       // per volume: the fluid-table cell of its last pressure
  double phi = 0, omega = 0, beta = 0, beta_dot = 0;
  CaseFluid::Point f_hp{}, f_lp{};  // the ports' fluid at p_hp, p_lp
  double p_hp = 0, p_lp = 0, q_in = 0, dqin = 0, q_delivery = 0, q_suction = 0;
  double q_in_lp = 0, dqin_lp = 0;  // the filter flow as the suction port receives it, d/dp_lp
  double m_floor = 0;               // the floor's make-up, sum rho_hat q_floor
  // The lookups and the purely kinematic terms depend on (phi, omega, beta, dbeta/dt) only.
  // CVODE evaluates the right-hand side, the Jacobian and the quadratures of one step at the
  // same t, so most calls reuse them.
  double kin_phi = std::numeric_limits<double>::quiet_NaN(), kin_omega = 0, kin_beta = 0,
         kin_beta_dot = 0;
  double mvo0 = 0, c_add = 0, m_inert = 0, m_inert_text = 0;
  // At ShaftSpeed::kInput: a second workspace and buffers for the phi column of the Jacobian.
  std::unique_ptr<Work> fd;
  std::vector<double> x_fd, f0, f1;
};

DisplacementChambers::DisplacementChambers(const Case& c, const CaseFluid& f,
                                           std::shared_ptr<const GeometryTables> geo,
                                           std::shared_ptr<const AreaTable> areas, ShaftSpeed speed)
    : Component("dc"),
      c_(c),
      f_(f),
      fluid_(std::make_shared<const FluidTable>(f)),
      geo_(std::move(geo)),
      areas_(std::move(areas)) {
  n_dc_ = c_.pump->geometry.n_dc();
  const double atol = c_.solver.atol_pressure;
  // The masses' atol are their pressures' [Pa] (error_reference scales them by dm/dp).
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n_dc_; ++i)
    add_state({"m_dc" + std::to_string(i + 1), "m^3", atol, 0.0, kInf, 1e-6});
  // Q_A and Q_in follow from port-to-line differences of only tens of Pa at low flow, so the
  // port pressures need a much tighter absolute tolerance than the DC pressures.
  add_state({"m_hp", "m^3", 0.01 * atol, 0.0, kInf, 1e-6});
  add_state({"m_lp", "m^3", 0.01 * atol, 0.0, kInf, 1e-6});
  // phi' = omega depends on no state, so the integrator's phi is that of integrating the input
  // (exact for a piecewise-linear speed); the tolerance matters only near phi = 0.
  if (speed == ShaftSpeed::kInput)
    i_phi_ = add_state({"phi", "rad", 1e-6, -std::numeric_limits<double>::infinity(),
                        std::numeric_limits<double>::infinity(), 1.0});
  // The integrated mass flows: outside the error test (error_reference), atol unused.
  i_mass_ = add_state({"m_in", "m^3", 1.0, -kInf, kInf, 1e-6});
  add_state({"m_out", "m^3", 1.0, -kInf, kInf, 1e-6});
  add_state({"m_floor", "m^3", 1.0, -kInf, kInf, 1e-6});
  add_input({"beta", "rad", true, 1e-2});
  add_input({"beta_dot", "rad/s", true, 1.0});
  add_input({"q_a", "m^3/s", false, 1e-4});
  add_input({"g_a", "m^3/(s Pa)", false, 1e-9});
  if (i_phi_ >= 0) add_input({"omega", "rad/s", true, 100.0});
  for (const char* n : {"m_dc", "mvo0", "c_add", "q_delivery", "q_suction", "q_in", "q_floor",
                        "q_kin", "m_p", "m_p_text", "mass_stored", "p_hp", "p_lp"})
    add_output({n, ""});
}

std::unique_ptr<Scratch> DisplacementChambers::make_scratch() const {
  auto w = std::make_unique<Work>(n_dc_);
  if (i_phi_ >= 0) {
    w->fd = std::make_unique<Work>(n_dc_);
    w->x_fd.resize(num_states());
    w->f0.resize(num_states());
    w->f1.resize(num_states());
  }
  return w;
}

const std::vector<double>& DisplacementChambers::p(const Scratch* s) {
  return static_cast<const Work*>(s)->p;
}
const std::vector<double>& DisplacementChambers::q_hp(const Scratch* s) {
  return static_cast<const Work*>(s)->q_hp;
}
const std::vector<double>& DisplacementChambers::q_lp(const Scratch* s) {
  return static_cast<const Work*>(s)->q_lp;
}
const std::vector<double>& DisplacementChambers::q_floor(const Scratch* s) {
  return static_cast<const Work*>(s)->q_fl;
}

void DisplacementChambers::initial_state(double* y) const {
  const Pump& pump = *c_.pump;
  const double p_a = c_.op.p_out + kAtmosphere, p_t = pump.lines.p_tank;
  std::vector<double> p(n_dc_ + 2);
  p[n_dc_] = std::max(p_a, p_t);
  p[n_dc_ + 1] = p_t;
  for (int i = 0; i < n_dc_; ++i) {
    double a_hp = 0, a_lp = 0;
    areas_->evaluate(i, pump.geometry.offset[i], c_.op.beta, a_hp, a_lp);
    p[i] = a_hp > a_lp ? p[n_dc_] : p_t;
  }
  to_state(0.0, c_.op.beta, p.data(), y);
  if (i_phi_ >= 0) y[i_phi_] = 0.0;  // phi = 0 at t = 0, as omega t at constant speed
  for (int k = 0; k < 3; ++k) y[i_mass_ + k] = 0.0;
}

double DisplacementChambers::volume(int i, double phi, double beta) const {
  return geo_->volume(i, phi + c_.pump->geometry.offset[i], beta);
}

void DisplacementChambers::to_state(double phi, double beta, const double* p, double* x) const {
  const PortsAndLines& l = c_.pump->lines;
  const double iRt = 1 / f_.rho_hat_tank;
  for (int i = 0; i < n_dc_; ++i) x[i] = fluid_->at(p[i]).rho_hat * iRt * volume(i, phi, beta);
  x[n_dc_] = fluid_->at(p[n_dc_]).rho_hat * iRt * l.V_HP;
  x[n_dc_ + 1] = fluid_->at(p[n_dc_ + 1]).rho_hat * iRt * l.V_LP;
}

void DisplacementChambers::to_pressures(double phi, double beta, const double* x, double* p,
                                        int* hints) const {
  const PortsAndLines& l = c_.pump->lines;
  const double Rt = f_.rho_hat_tank;
  for (int i = 0; i < n_dc_; ++i)
    p[i] = fluid_->from_density(Rt * x[i] / volume(i, phi, beta), hints[i]).p;
  p[n_dc_] = fluid_->from_density(Rt * x[n_dc_] / l.V_HP, hints[n_dc_]).p;
  p[n_dc_ + 1] = fluid_->from_density(Rt * x[n_dc_ + 1] / l.V_LP, hints[n_dc_ + 1]).p;
}

bool DisplacementChambers::pressures_below(double phi, double beta, const double* x,
                                           double p_limit) const {
  const PortsAndLines& l = c_.pump->lines;
  const double m_limit = fluid_->at(p_limit).rho_hat / f_.rho_hat_tank;  // mass per volume
  bool ok = x[n_dc_] > 0 && x[n_dc_] < m_limit * l.V_HP && x[n_dc_ + 1] > 0 &&
            x[n_dc_ + 1] < m_limit * l.V_LP;
  for (int i = 0; i < n_dc_ && ok; ++i) ok = x[i] > 0 && x[i] < m_limit * volume(i, phi, beta);
  return ok;
}

void DisplacementChambers::error_reference(const Scratch* s, const double* x, double* v,
                                           double* scale) const {
  const Work& w = *static_cast<const Work*>(s);
  for (int i = 0; i < n_dc_; ++i) {
    v[i] = w.p[i];
    scale[i] = x[i] / w.K[i];
  }
  v[n_dc_] = w.p_hp;
  scale[n_dc_] = x[n_dc_] / w.f_hp.K;
  v[n_dc_ + 1] = w.p_lp;
  scale[n_dc_ + 1] = x[n_dc_ + 1] / w.f_lp.K;
  for (int k = 0; k < 3; ++k) scale[i_mass_ + k] = std::numeric_limits<double>::infinity();
}

void DisplacementChambers::kinematics(Work& w) const {
  const PumpGeometry& g = c_.pump->geometry;
  // The shaft speed phi' (the case's or the input). Under a varying speed the terms in phi''
  // are left out: the radial r_phi phi'' is ~1e-3 of r phi'^2 for the cycles' ramps (e ~ 2 mm
  // against r ~ 40 mm, phi'' ~ 300 rad/s^2 against phi'^2 ~ 1e4 rad^2/s^2 at 1000 rpm), and the
  // circumferential r phi'' only accelerates the rotating oil and vanes on the shaft (M_p).
  const double omega = w.omega;
  double mvo0 = 0, c_add = 0, m_inert = 0, m_inert_text = 0;
  for (int i = 0; i < n_dc_; ++i) {
    const double phi_i = w.phi + g.offset[i];
    GeoRow& q = w.geo[i];
    geo_->lookup(i, phi_i, w.beta, q.data());
    areas_->evaluate(i, phi_i, w.beta, w.a_hp[i], w.a_lp[i]);
    w.vdot[i] = q[kVphi] * omega + q[kVbeta] * w.beta_dot;  // (3.10)
    // Inertial loads. Radial accelerations r'' - r phi'^2 with r(phi, beta) from (3.29-3.30)
    // (re-derived; see errata of 3.57-3.76); the beta'' term is carried separately (c_add).
    const double mo = f_.rho * q[kV], mv = g.vane_mass, bd = w.beta_dot, o2 = omega * omega;
    const double arv =
        (q[kRvPhiPhi] - q[kRv]) * o2 + 2 * q[kRvPhiBeta] * omega * bd + q[kRvBetaBeta] * bd * bd;
    // Oil: it turns with the rotor, so its centrifugal part is rho V_s r_o w^2 on the arm
    // gamma_o of the distributed pressure (geometry.hpp); the stator-motion terms stay lumped.
    const double mos = f_.rho * (q[kV] - g.dead_volume);
    const double aro = -q[kRo] * o2 + 2 * q[kRoPhiBeta] * omega * bd + q[kRoBetaBeta] * bd * bd;
    // The stator carries the reaction of the centripetal loads: -m a_r on the arms gamma.
    mvo0 -= mos * aro * q[kGammaO] + mv * arv * q[kGammaV];
    c_add -= mos * q[kRoBeta] * q[kGammaO] + mv * q[kRvBeta] * q[kGammaV];
    // Circumferential acceleration 2 r' phi' (constant speed); the shaft supplies m r a_c.
    const double aco = 2 * (q[kRoPhi] * omega + q[kRoBeta] * bd) * omega;
    const double acv = 2 * (q[kRvPhi] * omega + q[kRvBeta] * bd) * omega;
    m_inert_text += mo * q[kRo] * aco + mv * q[kRv] * acv;  // second sum of (3.41)
    // The vane's radial load reaches the stator along the bore normal; its component across the
    // vane loads the slot, a torque m a_r d lambda / d phi that (3.41) leaves out (its mean is
    // zero: with it the vane's shaft power is dT/dt).
    m_inert += mv * arv * q[kRvPhi];
  }
  w.mvo0 = mvo0;
  w.c_add = c_add;
  w.m_inert = m_inert + m_inert_text;
  w.m_inert_text = m_inert_text;
  w.kin_phi = w.phi;
  w.kin_omega = w.omega;
  w.kin_beta = w.beta;
  w.kin_beta_dot = w.beta_dot;
}

bool DisplacementChambers::evaluate_outputs(const Context& ctx, Scratch* s, double* out) const {
  Work& w = *static_cast<Work*>(s);
  const Pump& pump = *c_.pump;
  const double* y = ctx.x;
  if (i_phi_ >= 0) {
    w.phi = y[i_phi_];
    w.omega = ctx.u[kOmega];
  } else {
    w.phi = c_.op.omega * ctx.t;
    w.omega = c_.op.omega;
  }
  w.beta = ctx.u[kBeta];
  w.beta_dot = ctx.u[kBetaDot];
  const double pf = pump.flow.p_floor, band = pump.flow.floor_band;
  if (!(w.phi == w.kin_phi && w.omega == w.kin_omega && w.beta == w.kin_beta &&
        w.beta_dot == w.kin_beta_dot))
    kinematics(w);
  double m_dc = 0, m_psi = 0, m_tip = 0, q_kin = 0, q_del = 0, q_suc = 0, q_fl = 0;
  const bool up = f_.upstream_density;
  // Every volume's K, dK/dp and density once per evaluation (tabulated: engine/fluid_table.hpp):
  // derivatives() and jacobian() at the same context reuse them.
  const FluidTable& fluid = *fluid_;
  const double R_t = f_.rho_hat_tank;
  const double R_hp = R_t * y[n_dc_] / pump.lines.V_HP, R_lp = R_t * y[n_dc_ + 1] / pump.lines.V_LP;
  {
    const FluidTable::Inverse hp = fluid.from_density(R_hp, w.hint[n_dc_]);
    const FluidTable::Inverse lp = fluid.from_density(R_lp, w.hint[n_dc_ + 1]);
    if (!(std::isfinite(hp.p) && std::isfinite(lp.p))) return false;
    w.p_hp = hp.p;
    w.p_lp = lp.p;
    w.f_hp = {hp.K, 0.0, R_hp};
    w.f_lp = {lp.K, 0.0, R_lp};
  }
  const double iK_hp = 1 / w.f_hp.K, iK_lp = 1 / w.f_lp.K;
  double m_floor = 0;
  for (int i = 0; i < n_dc_; ++i) {
    const GeoRow& q = w.geo[i];
    w.V[i] = q[kV];
    if (!(w.V[i] > 0)) return false;
    const double Ri = R_t * y[i] / w.V[i];
    const FluidTable::Inverse fi = fluid.from_density(Ri, w.hint[i]);
    if (!std::isfinite(fi.p)) return false;
    const double p = fi.p;
    w.p[i] = p;
    w.K[i] = fi.K;
    w.R[i] = Ri;
    const double vdot = w.vdot[i];
    f_.orifice(w.a_hp[i], w.p_hp - p, w.q_hp[i], w.g_hp[i]);
    f_.orifice(w.a_lp[i], w.p_lp - p, w.q_lp[i], w.g_lp[i]);
    // The DC's inflow and the ports' flows. Upstream density: a flow into the DC arrives as
    // q rho_up / rho_DC, a flow out of it reaches the port as q rho_DC / rho_port.
    double in_hp = w.q_hp[i], in_lp = w.q_lp[i], dh_p = -w.g_hp[i], dh_h = w.g_hp[i],
           dl_p = -w.g_lp[i], dl_l = w.g_lp[i];
    double out_hp = -w.q_hp[i], do_p = w.g_hp[i], do_h = -w.g_hp[i];
    double su_lp = w.q_lp[i], ds_p = -w.g_lp[i], ds_l = w.g_lp[i];
    if (up) {
      const double iKi = 1 / fi.K;
      auto scale = [](double qv, double g, double e, double iK_up, double iK_dn, double& v,
                      double& d_up, double& d_dn) {
        // v = qv e with e = rho_up / rho_dn: dv/dp_up = e (g + qv / K_up), dv/dp_dn likewise.
        v = qv * e;
        d_up = e * (g + qv * iK_up);
        d_dn = e * (-g - qv * iK_dn);
      };
      if (w.q_hp[i] > 0) {  // port -> DC
        scale(w.q_hp[i], w.g_hp[i], R_hp / Ri, iK_hp, iKi, in_hp, dh_h, dh_p);
      } else if (w.q_hp[i] < 0) {  // DC -> port: the port receives -q rho_i / rho_hp
        double v, du, dd;
        scale(-w.q_hp[i], w.g_hp[i], Ri / R_hp, iKi, iK_hp, v, du, dd);
        out_hp = v;
        do_p = du;
        do_h = dd;
      }
      if (w.q_lp[i] > 0) {  // suction port -> DC
        scale(w.q_lp[i], w.g_lp[i], R_lp / Ri, iK_lp, iKi, in_lp, dl_l, dl_p);
      } else if (w.q_lp[i] < 0) {  // DC -> suction port (a backflow)
        double v, du, dd;
        scale(-w.q_lp[i], w.g_lp[i], Ri / R_lp, iKi, iK_lp, v, du, dd);
        su_lp = -v;
        ds_p = -du;
        ds_l = -dd;
      }
    }
    w.dn_dp[i] = dh_p + dl_p;
    w.dn_dhp[i] = dh_h;
    w.dn_dlp[i] = dl_l;
    w.dqd_dp[i] = do_p;
    w.dqd_dhp[i] = do_h;
    w.dqs_dp[i] = ds_p;
    w.dqs_dlp[i] = ds_l;
    w.inflow[i] = in_hp + in_lp;
    const double net = in_hp + in_lp - vdot;
    w.net[i] = net;
    // Sec. 5.3 floor: below p_floor the DC is fed by a make-up source that exactly cancels any
    // further pressure drop, faded out smoothly over `band`. It is integrated and reported, so
    // the volume balance is closed (it should be ~0 at every design point).
    double sf = 1, ds = 0;
    if (p >= pf + band) {
      sf = 0;
    } else if (p > pf) {
      const double x = (p - pf) / band;
      sf = 1 - x * x * (3 - 2 * x);
      ds = -6 * x * (1 - x) / band;
    }
    if (sf > 0 && net < 0) {
      w.q_fl[i] = -net * sf;
      w.dqfl_dp[i] = -w.dn_dp[i] * sf - net * ds;
      w.dqfl_dhp[i] = -w.dn_dhp[i] * sf;
      w.dqfl_dlp[i] = -w.dn_dlp[i] * sf;
    } else {
      w.q_fl[i] = w.dqfl_dp[i] = w.dqfl_dhp[i] = w.dqfl_dlp[i] = 0;
    }
    q_del += out_hp;
    q_suc += su_lp;
    q_fl += w.q_fl[i];
    m_floor += w.q_fl[i] * w.R[i];
    if (vdot < 0) q_kin -= vdot;
    const double pg = p - kAtmosphere;
    // Vane tip loads: the DC's pressure on its half of each vane tip (w H / 2, radial) reaches
    // the stator along the bore normal. It lowers the stator moment of the arc (3.53) by
    // p w H/2 (dlambda1/dbeta + dlambda2/dbeta) and adds the shaft torque p w H/2 (dlambda1/dphi
    // + dlambda2/dphi) that (3.41) leaves out; with both, the moment and the torque are the
    // virtual work of the DC pressure, p dV/dbeta and -p dV/dphi (3.9-3.13).
    m_dc += q[kVbeta] * pg;              // (3.54) with the tip loads
    m_psi += q[kPsi] * pg;               // first sum of (3.41)
    m_tip -= (q[kVphi] + q[kPsi]) * pg;  // the tip loads' torque
  }
  w.q_delivery = q_del;
  w.q_suction = q_suc;
  f_.orifice(pump.lines.A_filter, pump.lines.p_tank - w.p_lp, w.q_in, w.dqin);  // (3.27)
  w.q_in_lp = w.q_in;
  w.dqin_lp = -w.dqin;
  if (up) {
    const double e = w.q_in > 0 ? R_t / R_lp : 1.0;
    w.q_in_lp = w.q_in * e;
    w.dqin_lp = e * (-w.dqin - (w.q_in > 0 ? w.q_in * iK_lp : 0.0));
  }
  w.m_floor = m_floor;
  // The mass in the DCs and ports over the tank density [m^3]: what the flows above leave
  // behind, so the balance closes over any window, steady or not. The states themselves.
  double stored = 0;
  for (int i = 0; i < n_dc_ + 2; ++i) stored += y[i];
  out[kMassStored] = stored;
  out[kPhp] = w.p_hp;
  out[kPlp] = w.p_lp;
  out[kMdc] = m_dc;
  out[kMvo0] = w.mvo0;
  out[kCadd] = w.c_add;
  out[kQdelivery] = q_del;
  out[kQsuction] = q_suc;
  out[kQin] = w.q_in;
  out[kQfloor] = q_fl;
  out[kQkin] = q_kin;
  out[kMp] = m_psi + m_tip + w.m_inert;   // energy-consistent torque
  out[kMpText] = m_psi + w.m_inert_text;  // (3.41) as printed
  return std::isfinite(m_dc);
}

bool DisplacementChambers::derivatives(const Context& ctx, Scratch* s, double* f) const {
  Work& w = *static_cast<Work*>(s);
  // (3.1) as a mass balance: d(rho V)/dt = rho (Q_in + Q_floor), with rho dV/dt + V rho/K dp/dt
  // on the left it is (3.1) itself. Over the tank density.
  const double iRt = 1 / f_.rho_hat_tank;
  for (int i = 0; i < n_dc_; ++i) f[i] = w.R[i] * iRt * (w.inflow[i] + w.q_fl[i]);
  // (3.23) with the flow signs of (3.19): the port gains what the DCs push into it (erratum).
  f[n_dc_] = w.f_hp.rho_hat * iRt * (w.q_delivery - ctx.u[kQa]);
  f[n_dc_ + 1] = w.f_lp.rho_hat * iRt * (w.q_in_lp - w.q_suction);  // (3.26)
  // The mass balance's flows: the suction port's intake, the delivery port's q_a (at its own
  // density either way: the outlet orifice takes the text's form, a backflow arrives at the
  // port's density, ~1e-3 off rho(p_A)), the floor's make-up.
  f[i_mass_] = w.f_lp.rho_hat * iRt * w.q_in_lp;
  f[i_mass_ + 1] = w.f_hp.rho_hat * iRt * ctx.u[kQa];
  f[i_mass_ + 2] = w.m_floor * iRt;
  if (i_phi_ >= 0) f[i_phi_] = w.omega;  // d phi / dt, as in (3.10)
  return true;
}

bool DisplacementChambers::jacobian(const Context& ctx, Scratch* s, JacobianBlocks& J) const {
  Work& w = *static_cast<Work*>(s);
  const int hp = n_dc_, lp = n_dc_ + 1;
  const double iRt = 1 / f_.rho_hat_tank;
  const double r_hp = w.f_hp.rho_hat * iRt, r_lp = w.f_lp.rho_hat * iRt;
  const int mi = i_mass_, mo = i_mass_ + 1, mf = i_mass_ + 2;
  auto& A = J.fx;
  auto& C = J.gx;
  // First by the pressures: each mass rate is r (inflow + floor) with d r / d p = r / K.
  for (int i = 0; i < n_dc_; ++i) {
    const double r = w.R[i] * iRt;
    A(i, i) = r * ((w.inflow[i] + w.q_fl[i]) / w.K[i] + w.dn_dp[i] + w.dqfl_dp[i]);
    A(i, hp) = r * (w.dn_dhp[i] + w.dqfl_dhp[i]);
    A(i, lp) = r * (w.dn_dlp[i] + w.dqfl_dlp[i]);
    A(hp, i) = r_hp * w.dqd_dp[i];
    A(hp, hp) += r_hp * w.dqd_dhp[i];
    A(lp, i) = -r_lp * w.dqs_dp[i];
    A(lp, lp) -= r_lp * w.dqs_dlp[i];
    A(mf, i) = r * (w.q_fl[i] / w.K[i] + w.dqfl_dp[i]);
    A(mf, hp) += r * w.dqfl_dhp[i];
    A(mf, lp) += r * w.dqfl_dlp[i];
    const GeoRow& q = w.geo[i];
    C(kMdc, i) = q[kVbeta];
    C(kQdelivery, i) = w.dqd_dp[i];
    C(kQdelivery, hp) += w.dqd_dhp[i];
    C(kQsuction, i) = w.dqs_dp[i];
    C(kQsuction, lp) += w.dqs_dlp[i];
    C(kQfloor, i) = w.dqfl_dp[i];
    C(kQfloor, hp) += w.dqfl_dhp[i];
    C(kQfloor, lp) += w.dqfl_dlp[i];
    C(kMp, i) = -q[kVphi];
    C(kMpText, i) = q[kPsi];
  }
  C(kQin, lp) = -w.dqin;
  C(kPhp, hp) = 1;
  C(kPlp, lp) = 1;
  A(hp, hp) += r_hp * ((w.q_delivery - ctx.u[kQa]) / w.f_hp.K - ctx.u[kGa]);
  A(lp, lp) += r_lp * ((w.q_in_lp - w.q_suction) / w.f_lp.K + w.dqin_lp);
  A(mi, lp) = r_lp * (w.q_in_lp / w.f_lp.K + w.dqin_lp);
  A(mo, hp) = r_hp * (ctx.u[kQa] / w.f_hp.K + ctx.u[kGa]);
  // Then by the masses: at a fixed volume d p / d m = K / m (rho_hat ~ m, d rho_hat / dp =
  // rho_hat / K).
  for (int j = 0; j < n_dc_ + 2; ++j) {
    const double K = j < n_dc_ ? w.K[j] : (j == hp ? w.f_hp.K : w.f_lp.K);
    const double dp_dm = K / ctx.x[j];
    A.col(j) *= dp_dm;
    C.col(j) *= dp_dm;
  }
  // q_a enters through its input: the port linearised it in p_hp itself (its conductance g_a
  // above); the composer adds its sensitivity through any other state (a line behind it).
  J.fu(hp, kQa) = -r_hp;
  J.fu(mo, kQa) = r_hp;
  J.u_known[kQa] = 1;
  J.u_own[kQa] = 1;
  J.u_known[kGa] = 1;
  // omega (when an input) is left to the composer: it differentiates this component alone, and
  // only when the speed depends on some state (a cycle's speed does not).
  if (i_phi_ >= 0 && !phi_column(ctx, w, J)) return false;
  return true;
}

// The phi column: the tables are piecewise linear in phi (the areas have no derivative table),
// so a forward difference across one step gives the slope of the cell the state is in.
bool DisplacementChambers::phi_column(const Context& ctx, Work& w, JacobianBlocks& J) const {
  Work& d = *w.fd;
  double y0[kOutCount], y1[kOutCount];
  std::copy(ctx.x, ctx.x + num_states(), w.x_fd.begin());
  const Context c0{ctx.t, w.x_fd.data(), ctx.u};
  if (!evaluate_outputs(c0, &d, y0) || !derivatives(c0, &d, w.f0.data())) return false;
  const double phi0 = w.x_fd[i_phi_];
  w.x_fd[i_phi_] = phi0 + 1e-6;  // well inside a 0.5 deg cell; exact h below
  const double h = w.x_fd[i_phi_] - phi0;
  if (!evaluate_outputs(c0, &d, y1) || !derivatives(c0, &d, w.f1.data())) return false;
  for (int i = 0; i < num_states(); ++i) J.fx(i, i_phi_) = (w.f1[i] - w.f0[i]) / h;
  for (int k = 0; k < kOutCount; ++k) J.gx(k, i_phi_) = (y1[k] - y0[k]) / h;
  return true;
}

// --- outlet -------------------------------------------------------------------------------

Outlet::Outlet(std::string name, const Case& c, const CaseFluid& f, const OutletModel& m,
               LoadCoefficients coefficients)
    : Component(std::move(name)), inputs_(coefficients == LoadCoefficients::kInputs), m_(m), f_(f) {
  p_out_ = c.op.p_out + kAtmosphere;
  a_load_ = c.pump->lines.A_load;
  k_ = f.orifice_c * a_load_;
  add_input({"p_hp", "Pa", true, 1e5});
  if (inputs_) {
    m_.kind = OutletModel::Kind::kImpedance;
    add_input({"load_a", "Pa/(m^3/s)^2", true, 1e12});
    add_input({"load_b", "Pa/(m^3/s)", true, 1e9});
  }
  add_output({"q_a", "m^3/s"});
  add_output({"p_a", "Pa"});
  add_output({"g_a", "m^3/(s Pa)"});
  add_output({"p_a_gauge", "Pa"});
}

void Outlet::flow(double p_up, double& q, double& dq, double& p_a, double& dpa) const {
  if (m_.kind == OutletModel::Kind::kFixedPressure) {
    p_a = p_out_;
    dpa = 0;
    f_.orifice(a_load_, p_up - p_a, q, dq);  // (3.24)
    return;
  }
  impedance_flow(p_up, m_.a, m_.b, q, dq, p_a, dpa);
}

void Outlet::impedance_flow(double p_up, double a, double b, double& q, double& dq, double& p_a,
                            double& dpa) const {
  // p_A = a Q|Q| + b Q in series with the load orifice Q = k sgn(dp) sqrt|dp|: solve for Q in
  // closed form on each side of zero (odd in the upstream gauge pressure).
  const double k = k_;
  const double pg = p_up - kAtmosphere, s = pg >= 0 ? 1.0 : -1.0, P = std::abs(pg);
  const double k2 = k * k, A = 1 + k2 * a, B = k2 * b;
  const double disc = std::sqrt(B * B + 4 * A * k2 * P);
  const double Q = (disc - B) / (2 * A);
  q = s * Q;
  dq = disc > 0 ? k2 / disc : 1.0 / std::max(b, 1e-30);
  p_a = kAtmosphere + s * (a * Q * Q + b * Q);
  dpa = (2 * a * Q + b) * dq;
}

bool Outlet::evaluate_outputs(const Context& c, Scratch*, double* y) const {
  double dpa = 0;
  if (inputs_)
    impedance_flow(c.u[0], c.u[1], c.u[2], y[0], y[2], y[1], dpa);
  else
    flow(c.u[0], y[0], y[2], y[1], dpa);
  y[3] = y[1] - kAtmosphere;
  return std::isfinite(y[0]);
}

bool Outlet::jacobian(const Context& c, Scratch*, JacobianBlocks& J) const {
  double q = 0, dq = 0, pa = 0, dpa = 0;
  if (inputs_)
    impedance_flow(c.u[0], c.u[1], c.u[2], q, dq, pa, dpa);
  else
    flow(c.u[0], q, dq, pa, dpa);
  J.gu(0, 0) = dq;
  J.gu(1, 0) = dpa;
  J.gu(3, 0) = dpa;
  J.u_known[0] = 1;  // a and b (inputs) are left to the composer: a cycle's depend on no state
  return true;
}

// --- stator -------------------------------------------------------------------------------

FixedStator::FixedStator(std::string name, double beta) : Component(std::move(name)), beta_(beta) {
  add_output({"beta", "rad"});
  add_output({"beta_dot", "rad/s"});
}

bool FixedStator::evaluate_outputs(const Context&, Scratch*, double* y) const {
  y[0] = beta_;
  y[1] = 0.0;
  return true;
}

HoldingPressure::HoldingPressure(std::string name, const AdjustmentSystem& a, double beta)
    : Component(std::move(name)), a_(a), m_spring_(spring_moment(a, beta)) {
  add_input({"m_dc", "N m", true, 1.0});
  add_input({"mvo0", "N m", true, 1.0});
  add_output({"m_vo", "N m"});
  add_output({"m_1", "N m"});
  add_output({"p_d_gauge", "Pa"});
}

bool HoldingPressure::evaluate_outputs(const Context& c, Scratch*, double* y) const {
  y[0] = c.u[1];                                 // beta'' = 0: M_vo is its kinematic part
  y[1] = c.u[0] + y[0];                          // (3.82)
  y[2] = holding_pressure(a_, m_spring_, y[1]);  // (8.2) with p_SC = 0
  return std::isfinite(y[2]);
}

Stator::Stator(std::string name, const AdjustmentSystem& a, const StatorRange& r, double beta0,
               const StatorTolerances& tol)
    : Component(std::move(name)), a_(a), r_(r), beta0_(beta0) {
  add_state({"beta", "rad", tol.beta, r.beta_min - 0.5, r.beta_max + 0.5, 1e-2});
  add_state({"beta_dot", "rad/s", tol.beta_dot, -1e6, 1e6, 1.0});
  for (const char* n : {"m_dc", "mvo0", "c_add", "p_d_gauge", "p_sc_gauge"})
    add_input({n, "", true, std::string(n).rfind("p_", 0) == 0 ? 1e5 : 1.0});
  add_output({"beta_ddot", "rad/s^2"});
  add_output({"m_vo", "N m"});
  add_output({"m_1", "N m"});
}

void Stator::initial_state(double* x) const {
  x[0] = beta0_;
  x[1] = 0.0;
}

namespace {
enum StatorIn { kSmdc, kSmvo0, kScadd, kSpd, kSpsc };
// beta'' of the last evaluate_outputs(), which derivatives() at the same context reuses.
struct StatorWork final : Scratch {
  double beta_ddot = 0;
};
}  // namespace

std::unique_ptr<Scratch> Stator::make_scratch() const { return std::make_unique<StatorWork>(); }

bool Stator::evaluate_outputs(const Context& c, Scratch* s, double* y) const {
  const double* u = c.u;
  const StatorMoment m =
      stator_moment(a_, r_, c.x[0], c.x[1], {u[kSmdc] + u[kSmvo0], u[kSpd], u[kSpsc]});
  // The oil and vanes move with the stator: their inertia adds to I_S (c_add < 0).
  const double i_eff = a_.I_S - u[kScadd];
  y[0] = m.M / i_eff;                   // (6.1)
  y[1] = u[kSmvo0] + u[kScadd] * y[0];  // M_vo with its beta'' part
  y[2] = u[kSmdc] + y[1];               // (3.82)
  static_cast<StatorWork*>(s)->beta_ddot = y[0];
  return std::isfinite(y[0]);
}

bool Stator::derivatives(const Context& c, Scratch* s, double* xdot) const {
  xdot[0] = c.x[1];
  xdot[1] = static_cast<const StatorWork*>(s)->beta_ddot;  // from evaluate_outputs, same context
  return std::isfinite(xdot[1]);
}

bool Stator::jacobian(const Context& c, Scratch*, JacobianBlocks& J) const {
  const double* u = c.u;
  const StatorMoment m =
      stator_moment(a_, r_, c.x[0], c.x[1], {u[kSmdc] + u[kSmvo0], u[kSpd], u[kSpsc]});
  const double i_eff = a_.I_S - u[kScadd], bdd = m.M / i_eff;
  // d beta'' / d (beta, beta_dot) and / d inputs.
  const double dx[2] = {m.dM_dbeta / i_eff, m.dM_dbeta_dot / i_eff};
  const double du[5] = {m.dM_dm1 / i_eff, m.dM_dm1 / i_eff, bdd / i_eff, m.dM_dp_d / i_eff,
                        m.dM_dp_sc / i_eff};
  J.fx(0, 1) = 1.0;
  for (int j = 0; j < 2; ++j) {
    J.fx(1, j) = dx[j];
    J.gx(0, j) = dx[j];
    J.gx(1, j) = u[kScadd] * dx[j];
    J.gx(2, j) = u[kScadd] * dx[j];
  }
  for (int k = 0; k < 5; ++k) {
    J.fu(1, k) = du[k];
    J.gu(0, k) = du[k];
    J.gu(1, k) = u[kScadd] * du[k] + (k == kSmvo0 ? 1.0 : 0.0) + (k == kScadd ? bdd : 0.0);
    J.gu(2, k) = J.gu(1, k) + (k == kSmdc ? 1.0 : 0.0);
    J.u_known[k] = 1;
  }
  return true;
}

// --- control and spring chambers ------------------------------------------------------------

AdjustmentChambers::AdjustmentChambers(std::string name, const Case& c, const CaseFluid& f,
                                       bool flow_driven)
    : Component(std::move(name)), a_(c.pump->adjustment), f_(f), flow_(flow_driven) {
  p_tank_ = c.pump->lines.p_tank;
  p_floor_ = c.pump->flow.p_floor;
  p_d0_ = c.stator.p_D0 + kAtmosphere;
  const double atol = c.solver.atol_pressure;
  add_state({"p_sc", "Pa", atol, 0.0, 2000e5, 1e5});
  if (flow_) add_state({"p_d", "Pa", atol, 0.0, 2000e5, 1e5});
  add_input({"beta", "rad", true, 1e-2});  // v_d reads it
  add_input({"beta_dot", "rad/s", false, 1.0});
  if (flow_)
    add_input({"q_d", "m^3/s", false, 1e-4});
  else
    add_input({"p_d_drive", "Pa", true, 1e5});
  add_output({"p_d_gauge", "Pa"});
  add_output({"p_sc_gauge", "Pa"});
  add_output({"q_se", "m^3/s"});
  add_output({"q_case", "m^3/s"});
  add_output({"k_mix_d", "Pa"});
  add_output({"v_d", "m^3"});
}

// Chamber volumes stay positive beyond the stops too (the stator can press into them).
double AdjustmentChambers::v_d(double beta) const {
  return std::max(a_.V_D0 + a_.dVD_dbeta * beta, 0.05 * a_.V_D0);  // (6.9)
}

void AdjustmentChambers::initial_state(double* x) const {
  x[0] = p_tank_;
  if (flow_) x[1] = p_d0_;
}

bool AdjustmentChambers::evaluate_outputs(const Context& c, Scratch*, double* y) const {
  const double p_sc = c.x[0];
  const double p_d = flow_ ? c.x[1] : c.u[2] + kAtmosphere;
  y[kPd] = p_d - kAtmosphere;
  y[kPsc] = p_sc - kAtmosphere;
  y[kQse] = a_.leakage.pivot_flow(p_d - p_sc, f_.mu);      // (6.14)
  y[kQcase] = a_.leakage.case_drain_flow(p_sc - p_tank_);  // (6.17)
  y[kKmixD] = f_.k_mix(p_d);                               // (3.21)
  y[kVd] = v_d(c.u[0]);
  return std::isfinite(y[kQse]) && std::isfinite(y[kQcase]);
}

bool AdjustmentChambers::derivatives(const Context& c, Scratch*, double* xdot) const {
  const double beta = c.u[0], beta_dot = c.u[1];
  const double p_sc = c.x[0];
  const double p_d = flow_ ? c.x[1] : c.u[2] + kAtmosphere;
  const double q_se = a_.leakage.pivot_flow(p_d - p_sc, f_.mu);
  const double q_case = a_.leakage.case_drain_flow(p_sc - p_tank_);
  // Chamber volumes stay positive beyond the stops too (the stator can press into them).
  const double v_sc = std::max(a_.V_SC0 + a_.dVSC_dbeta * beta, 0.05 * a_.V_SC0);
  // (6.10), with the same make-up floor as the DCs should the chamber be drained.
  double net_sc = q_se - q_case - a_.dVSC_dbeta * beta_dot;
  if (p_sc < p_floor_ && net_sc < 0) net_sc = 0;
  xdot[0] = f_.k_mix(p_sc) / v_sc * net_sc;
  if (flow_) {
    double net_d = c.u[2] - q_se - a_.dVD_dbeta * beta_dot;  // (6.8)
    if (p_d < p_floor_ && net_d < 0) net_d = 0;
    xdot[1] = f_.k_mix(p_d) / v_d(beta) * net_d;
  }
  return true;
}

// --- sources ------------------------------------------------------------------------------

TableSource::TableSource(std::string name, std::string output, std::string unit, TimeTable table)
    : Component(std::move(name)), table_(std::move(table)) {
  add_output({std::move(output), std::move(unit)});
}

bool TableSource::evaluate_outputs(const Context& c, Scratch*, double* y) const {
  y[0] = table_.at(c.t);
  return true;
}

}  // namespace vdvp::engine

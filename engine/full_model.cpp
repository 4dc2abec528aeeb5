#include "engine/full_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "engine/stator.hpp"

namespace vdvp::engine {

struct FullPumpModel::Work {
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
        vdot(n) {}
  std::vector<GeoRow> geo;
  std::vector<double> a_hp, a_lp, q_hp, q_lp, g_hp, g_lp, net, q_fl, dqfl_dp, dqfl_dhp, dqfl_dlp, K,
      V, p, vdot;
  double phi = 0, beta = 0, beta_dot = 0, beta_ddot = 0;
  double p_hp = 0, p_lp = 0, p_a = 0, q_a = 0, dqa = 0, q_in = 0, dqin = 0;
  double q_delivery = 0, q_suction = 0, q_floor_sum = 0;  // -sum Q_rHPi, sum Q_rLPi, sum floor
  double m_dc = 0, m_vo = 0, m_p = 0, m_p_energy = 0, q_kin = 0, i_eff = 0;
  double p_d = 0, p_sc = 0, q_d = 0, q_se = 0, q_case = 0;
  double dp_d = 0, dp_sc = 0, hold_p_d = 0;
  // The lookups and the purely kinematic terms depend on (phi, beta, dbeta/dt) only. CVODE
  // evaluates the right-hand side, the Jacobian and the quadratures of one step at the same t,
  // so most calls reuse them.
  double kin_phi = std::numeric_limits<double>::quiet_NaN(), kin_beta = 0, kin_beta_dot = 0;
  double mvo0 = 0, c_add = 0, m_inert = 0;
};

namespace {
constexpr double kPi = std::numbers::pi;
}

FullPumpModel::FullPumpModel(const Case& c, std::shared_ptr<const GeometryTables> geo,
                             std::shared_ptr<const AreaTable> areas)
    : c_(c), geo_(std::move(geo)), areas_(std::move(areas)) {
  n_dc_ = c_.pump->geometry.n_dc();
  n_state_ = n_dc_ + 2;
  if (c_.stator.kind != StatorMode::Kind::kLocked) {
    i_beta_ = n_state_;
    i_psc_ = n_state_ + 2;
    n_state_ += 3;
    if (c_.stator.kind == StatorMode::Kind::kFreeFlow) i_pd_ = n_state_++;
  }
  const Pump& p = *c_.pump;
  const double T = c_.op.temperature_C;
  // Orifice density and oil viscosity are taken at tank pressure and the case temperature: the
  // Tait density changes by ~0.1 % over the pressure range, well below the discharge-coefficient
  // uncertainty, and keeping them constant keeps the right-hand side cheap.
  rho_ = mixture_density(p.oil->density(p.lines.p_tank, T), c_.op.air_fraction);
  mu_ = p.oil->viscosity(p.lines.p_tank, T);
  orifice_c_ = p.flow.discharge_coefficient * std::sqrt(2.0 / rho_);
  inv_ps_ = 1.0 / p.flow.tanh_scale;
  locked_spring_moment_ = spring_moment(p.adjustment, c_.op.beta);
  work_ = std::make_unique<Work>(n_dc_);
  work2_ = std::make_unique<Work>(n_dc_);
  ytmp_.resize(n_state_);
  ftmp_.resize(n_state_);
}

FullPumpModel::~FullPumpModel() = default;

double FullPumpModel::k_mix(double p_abs) const {
  const double p = std::max(p_abs, 1e3);  // Newton iterates may stray below the floor
  return mixture_bulk_modulus(c_.pump->oil->bulk_modulus(p, c_.op.temperature_C), p,
                              c_.op.air_fraction);
}

double FullPumpModel::k_mix_dp(double p_abs) const {
  if (p_abs < 1e3) return 0.0;
  const double T = c_.op.temperature_C;
  return mixture_bulk_modulus_dp(c_.pump->oil->bulk_modulus(p_abs, T),
                                 c_.pump->oil->bulk_modulus_dp(p_abs, T), p_abs,
                                 c_.op.air_fraction);
}

// Turbulent orifice (3.19-3.20): q = Cd A tanh(dp/ps) sqrt(2|dp|/rho), and dq/d(dp).
void FullPumpModel::orifice(double area, double dp, double& q, double& dq) const {
  if (area <= 0) {
    q = dq = 0;
    return;
  }
  // tanh(x) is exactly +-1 in double precision for |x| > 22; skip the call there.
  const double x = dp * inv_ps_;
  const double th = x > 22 ? 1.0 : (x < -22 ? -1.0 : std::tanh(x));
  const double ad = std::abs(dp), sq = std::sqrt(ad);
  q = orifice_c_ * area * th * sq;
  dq = orifice_c_ * area * ((1 - th * th) * inv_ps_ * sq + (sq > 0 ? 0.5 * std::abs(th) / sq : 0));
}

// Delivered flow for the outlet variants of Sec. 3.8 / Eq. 8.23 (gauge pressures for the line).
void FullPumpModel::outlet_flow(double p_hp, double& q, double& dq, double& p_a) const {
  const Pump& p = *c_.pump;
  if (c_.outlet.kind == OutletModel::Kind::kFixedPressure) {
    p_a = c_.op.p_out + kAtmosphere;
    orifice(p.lines.A_load, p_hp - p_a, q, dq);
    return;
  }
  // p_A = a Q|Q| + b Q in series with the load orifice Q = k sgn(dp) sqrt|dp|: solve for Q in
  // closed form on each side of zero (odd in the upstream gauge pressure).
  const double k = orifice_c_ * p.lines.A_load, a = c_.outlet.a, b = c_.outlet.b;
  const double pg = p_hp - kAtmosphere, s = pg >= 0 ? 1.0 : -1.0, P = std::abs(pg);
  const double k2 = k * k, A = 1 + k2 * a, B = k2 * b;
  const double disc = std::sqrt(B * B + 4 * A * k2 * P);
  const double Q = (disc - B) / (2 * A);
  q = s * Q;
  dq = disc > 0 ? k2 / disc : 1.0 / std::max(b, 1e-30);
  p_a = kAtmosphere + s * (a * Q * Q + b * Q);
}

void FullPumpModel::kinematics(Work& w) const {
  const PumpGeometry& g = c_.pump->geometry;
  const double omega = c_.op.omega;
  double mvo0 = 0, c_add = 0, m_inert = 0;
  for (int i = 0; i < n_dc_; ++i) {
    const double phi_i = w.phi + g.offset[i];
    GeoRow& q = w.geo[i];
    geo_->lookup(i, phi_i, w.beta, q.data());
    areas_->evaluate(i, phi_i, w.beta, w.a_hp[i], w.a_lp[i]);
    w.vdot[i] = q[kVphi] * omega + q[kVbeta] * w.beta_dot;  // (3.10)
    // Inertial loads. Radial accelerations r'' - r phi'^2 with r(phi, beta) from (3.29-3.30)
    // (re-derived; see errata of 3.57-3.76); the beta'' term is carried separately (c_add).
    const double mo = rho_ * q[kV], mv = g.vane_mass, bd = w.beta_dot, o2 = omega * omega;
    const double aro =
        (q[kRoPhiPhi] - q[kRo]) * o2 + 2 * q[kRoPhiBeta] * omega * bd + q[kRoBetaBeta] * bd * bd;
    const double arv =
        (q[kRvPhiPhi] - q[kRv]) * o2 + 2 * q[kRvPhiBeta] * omega * bd + q[kRvBetaBeta] * bd * bd;
    // The stator carries the reaction of the centripetal force: -m a_r along the radial line.
    mvo0 -= mo * aro * q[kGammaO] + mv * arv * q[kGammaV];
    c_add -= mo * q[kRoBeta] * q[kGammaO] + mv * q[kRvBeta] * q[kGammaV];
    // Circumferential acceleration 2 r' phi' (constant speed); the shaft supplies m r a_c.
    const double aco = 2 * (q[kRoPhi] * omega + q[kRoBeta] * bd) * omega;
    const double acv = 2 * (q[kRvPhi] * omega + q[kRvBeta] * bd) * omega;
    m_inert += mo * q[kRo] * aco + mv * q[kRv] * acv;
  }
  w.mvo0 = mvo0;
  w.c_add = c_add;
  w.m_inert = m_inert;
  w.kin_phi = w.phi;
  w.kin_beta = w.beta;
  w.kin_beta_dot = w.beta_dot;
}

bool FullPumpModel::evaluate(double t, const double* y, Work& w, bool bulk) const {
  const Pump& pump = *c_.pump;
  const PumpGeometry& g = pump.geometry;
  const AdjustmentSystem& adj = pump.adjustment;
  const double omega = c_.op.omega;
  w.phi = omega * t;
  w.beta = free_stator() ? y[i_beta_] : c_.op.beta;
  w.beta_dot = free_stator() ? y[i_beta_ + 1] : 0.0;
  w.p_hp = y[n_dc_];
  w.p_lp = y[n_dc_ + 1];
  const double pf = pump.flow.p_floor, band = pump.flow.floor_band;
  if (!(w.phi == w.kin_phi && w.beta == w.kin_beta && w.beta_dot == w.kin_beta_dot)) kinematics(w);
  double m_dc = 0, m_psi = 0, m_en = 0, q_kin = 0, q_del = 0, q_suc = 0, q_fl = 0;
  for (int i = 0; i < n_dc_; ++i) {
    const GeoRow& q = w.geo[i];
    const double p = y[i];
    w.p[i] = p;
    const double vdot = w.vdot[i];
    orifice(w.a_hp[i], w.p_hp - p, w.q_hp[i], w.g_hp[i]);
    orifice(w.a_lp[i], w.p_lp - p, w.q_lp[i], w.g_lp[i]);
    const double net = w.q_hp[i] + w.q_lp[i] - vdot;
    w.net[i] = net;
    // Sec. 5.3 floor: below p_floor the DC is fed by a make-up source that exactly cancels any
    // further pressure drop, faded out smoothly over `band`. It is integrated and reported, so
    // the volume balance is closed (it should be ~0 at every design point).
    double s = 1, ds = 0;
    if (p >= pf + band) {
      s = 0;
    } else if (p > pf) {
      const double x = (p - pf) / band;
      s = 1 - x * x * (3 - 2 * x);
      ds = -6 * x * (1 - x) / band;
    }
    if (s > 0 && net < 0) {
      w.q_fl[i] = -net * s;
      w.dqfl_dp[i] = (w.g_hp[i] + w.g_lp[i]) * s - net * ds;
      w.dqfl_dhp[i] = -w.g_hp[i] * s;
      w.dqfl_dlp[i] = -w.g_lp[i] * s;
    } else {
      w.q_fl[i] = w.dqfl_dp[i] = w.dqfl_dhp[i] = w.dqfl_dlp[i] = 0;
    }
    q_del -= w.q_hp[i];
    q_suc += w.q_lp[i];
    q_fl += w.q_fl[i];
    if (bulk) w.K[i] = k_mix(p);
    w.V[i] = q[kV];
    if (!(w.V[i] > 0)) return false;
    if (vdot < 0) q_kin -= vdot;
    const double pg = p - kAtmosphere;
    m_dc += q[kTau] * pg;   // (3.54)
    m_psi += q[kPsi] * pg;  // first sum of (3.41)
    m_en -= q[kVphi] * pg;  // energy-consistent pressure torque
  }
  const double mvo0 = w.mvo0, c_add = w.c_add, m_inert = w.m_inert;
  w.q_kin = q_kin;
  w.q_delivery = q_del;
  w.q_suction = q_suc;
  w.q_floor_sum = q_fl;
  w.m_dc = m_dc;
  w.m_p = m_psi + m_inert;
  w.m_p_energy = m_en + m_inert;
  outlet_flow(w.p_hp, w.q_a, w.dqa, w.p_a);
  orifice(pump.lines.A_filter, pump.lines.p_tank - w.p_lp, w.q_in, w.dqin);

  // Adjustment system (6.1), (6.8)-(6.11).
  const double m_spring = free_stator() ? spring_moment(adj, w.beta) : locked_spring_moment_;
  w.i_eff = adj.I_S - c_add;
  if (free_stator()) {
    w.p_sc = y[i_psc_];
    w.p_d = (c_.stator.kind == StatorMode::Kind::kFreePressure)
                ? c_.stator.drive.at(t) + kAtmosphere
                : y[i_pd_];
    const double pdg = w.p_d - kAtmosphere, pscg = w.p_sc - kAtmosphere;
    const double m_rest = m_spring - adj.C_S * w.beta_dot + m_dc + mvo0 + adj.tau_rc * pdg +
                          adj.tau_sc * pscg +
                          stop_moment(adj, StatorRange{g.beta_min, g.beta_max}, stop_zone(StatorRange{g.beta_min, g.beta_max}, w.beta), w.beta, w.beta_dot);
    w.beta_ddot = m_rest / w.i_eff;
    w.m_vo = mvo0 + c_add * w.beta_ddot;
    w.q_se = adj.leakage.pivot_flow(w.p_d - w.p_sc, mu_);
    w.q_case = adj.leakage.case_drain_flow(w.p_sc - pump.lines.p_tank);
    // Chamber volumes stay positive beyond the stops too (the stator can press into them).
    const double v_sc = std::max(adj.V_SC0 + adj.dVSC_dbeta * w.beta, 0.05 * adj.V_SC0);
    // (6.10), with the same make-up floor as the DCs should the chamber be drained.
    double net_sc = w.q_se - w.q_case - adj.dVSC_dbeta * w.beta_dot;
    if (w.p_sc < pf && net_sc < 0) net_sc = 0;
    w.dp_sc = bulk ? k_mix(w.p_sc) / v_sc * net_sc : 0.0;
    if (i_pd_ >= 0) {
      w.q_d = c_.stator.drive.at(t);
      const double v_d = std::max(adj.V_D0 + adj.dVD_dbeta * w.beta, 0.05 * adj.V_D0);
      double net_d = w.q_d - w.q_se - adj.dVD_dbeta * w.beta_dot;  // (6.8)
      if (w.p_d < pf && net_d < 0) net_d = 0;
      w.dp_d = bulk ? k_mix(w.p_d) / v_d * net_d : 0.0;
    }
    w.hold_p_d = pdg;
  } else {
    w.beta_ddot = 0;
    w.m_vo = mvo0;
    // (8.2) with dbeta/dt = 0 and p_SC = 0 gauge: the control pressure that holds this beta.
    w.hold_p_d = -(w.m_dc + w.m_vo + m_spring) / adj.tau_rc;
  }
  return std::isfinite(w.m_dc) && std::isfinite(w.q_a) && std::isfinite(w.beta_ddot);
}

bool FullPumpModel::rhs(double t, const double* y, double* f) {
  Work& w = *work_;
  if (!evaluate(t, y, w, true)) return false;
  for (int i = 0; i < n_dc_; ++i) f[i] = w.K[i] / w.V[i] * (w.net[i] + w.q_fl[i]);  // (3.1)
  const PortsAndLines& l = c_.pump->lines;
  // (3.23) with the flow signs of (3.19): the port gains what the DCs push into it (erratum).
  f[n_dc_] = k_mix(w.p_hp) / l.V_HP * (w.q_delivery - w.q_a);
  f[n_dc_ + 1] = k_mix(w.p_lp) / l.V_LP * (w.q_in - w.q_suction);  // (3.26)
  if (free_stator()) {
    f[i_beta_] = w.beta_dot;
    f[i_beta_ + 1] = w.beta_ddot;
    f[i_psc_] = w.dp_sc;
    if (i_pd_ >= 0) f[i_pd_] = w.dp_d;
  }
  for (int i = 0; i < n_state_; ++i)
    if (!std::isfinite(f[i])) return false;
  return true;
}

bool FullPumpModel::quadrature_rhs(double t, const double* y, double* q) {
  Work& w = *work_;  // CVODE calls this at the t of the step's last right-hand side
  if (!evaluate(t, y, w, false)) return false;
  q[kQuadQa] = w.q_a;
  q[kQuadQin] = w.q_in;
  q[kQuadQdelivery] = w.q_delivery;
  q[kQuadQsuction] = w.q_suction;
  q[kQuadQfloor] = w.q_floor_sum;
  q[kQuadQkin] = w.q_kin;
  q[kQuadM1] = w.m_dc + w.m_vo;  // (3.82)
  q[kQuadMdc] = w.m_dc;
  q[kQuadMvo] = w.m_vo;
  q[kQuadMp] = w.m_p;
  q[kQuadMpEnergy] = w.m_p_energy;
  q[kQuadPhp] = w.p_hp;
  q[kQuadPlp] = w.p_lp;
  q[kQuadPa] = w.p_a;
  q[kQuadPd] = w.hold_p_d;
  q[kQuadBeta] = w.beta;
  for (int i = 0; i < kQuadCount; ++i)
    if (!std::isfinite(q[i])) return false;
  return true;
}

std::vector<double> FullPumpModel::quadrature_atol() const {
  // Scaled to one revolution's integral: flows ~1e-4 m^3/s, moments ~1 N m, pressures ~1e5 Pa.
  const double T = 2 * std::numbers::pi / c_.op.omega;
  std::vector<double> a(kQuadCount, 1e-6 * T);
  for (int i : {kQuadQa, kQuadQin, kQuadQdelivery, kQuadQsuction, kQuadQfloor, kQuadQkin})
    a[i] = 1e-10 * T;
  for (int i : {kQuadPhp, kQuadPlp, kQuadPa, kQuadPd}) a[i] = 1.0 * T;
  a[kQuadBeta] = 1e-9 * T;
  return a;
}

bool FullPumpModel::jacobian(double t, const double* y, const double* fy,
                             Eigen::Ref<Eigen::MatrixXd> J) {
  Work& w = *work_;
  if (!evaluate(t, y, w, true)) return false;
  J.setZero();
  const int hp = n_dc_, lp = n_dc_ + 1;
  const PortsAndLines& l = c_.pump->lines;
  const double Khp = k_mix(w.p_hp), Klp = k_mix(w.p_lp);
  for (int i = 0; i < n_dc_; ++i) {
    const double kv = w.K[i] / w.V[i];
    J(i, i) = k_mix_dp(w.p[i]) / w.V[i] * (w.net[i] + w.q_fl[i]) +
              kv * (-w.g_hp[i] - w.g_lp[i] + w.dqfl_dp[i]);
    J(i, hp) = kv * (w.g_hp[i] + w.dqfl_dhp[i]);
    J(i, lp) = kv * (w.g_lp[i] + w.dqfl_dlp[i]);
    J(hp, i) = Khp / l.V_HP * w.g_hp[i];
    J(hp, hp) -= Khp / l.V_HP * w.g_hp[i];
    J(lp, i) = Klp / l.V_LP * w.g_lp[i];
    J(lp, lp) -= Klp / l.V_LP * w.g_lp[i];
  }
  J(hp, hp) += k_mix_dp(w.p_hp) / l.V_HP * (w.q_delivery - w.q_a) - Khp / l.V_HP * w.dqa;
  J(lp, lp) += k_mix_dp(w.p_lp) / l.V_LP * (w.q_in - w.q_suction) - Klp / l.V_LP * w.dqin;
  if (free_stator()) {
    // Stator acceleration depends on the DC pressures through M_DC (3.54).
    for (int i = 0; i < n_dc_; ++i) J(i_beta_ + 1, i) = w.geo[i][kTau] / w.i_eff;
    // Columns of the stator states by forward differences of the right-hand side.
    std::copy(y, y + n_state_, ytmp_.begin());
    for (int j = i_beta_; j < n_state_; ++j) {
      const double h =
          1e-7 * std::max(std::abs(y[j]), j == i_beta_ ? 1e-2 : (j == i_beta_ + 1 ? 1.0 : 1e5));
      ytmp_[j] = y[j] + h;
      if (!rhs(t, ytmp_.data(), ftmp_.data())) return false;
      for (int i = 0; i < n_state_; ++i) J(i, j) = (ftmp_[i] - fy[i]) / h;
      ytmp_[j] = y[j];
    }
  }
  return true;
}

void FullPumpModel::initial_state(double* y) const {
  const Pump& pump = *c_.pump;
  const double p_a = c_.op.p_out + kAtmosphere, p_t = pump.lines.p_tank;
  y[n_dc_] = std::max(p_a, p_t);
  y[n_dc_ + 1] = p_t;
  const double beta = c_.op.beta;
  for (int i = 0; i < n_dc_; ++i) {
    double a_hp = 0, a_lp = 0;
    areas_->evaluate(i, pump.geometry.offset[i], beta, a_hp, a_lp);
    y[i] = a_hp > a_lp ? y[n_dc_] : p_t;
  }
  if (free_stator()) {
    y[i_beta_] = beta;
    y[i_beta_ + 1] = 0;
    y[i_psc_] = p_t;
    if (i_pd_ >= 0) y[i_pd_] = c_.stator.p_D0 + kAtmosphere;
  }
}

std::vector<double> FullPumpModel::abs_tolerances() const {
  std::vector<double> a(n_state_, c_.solver.atol_pressure);
  // Q_A and Q_in follow from port-to-line differences of only tens of Pa at low flow, so the
  // port pressures need a much tighter absolute tolerance than the DC pressures.
  a[n_dc_] = a[n_dc_ + 1] = 0.01 * c_.solver.atol_pressure;
  if (free_stator()) {
    a[i_beta_] = 1e-7;
    a[i_beta_ + 1] = 1e-4;
  }
  return a;
}

void FullPumpModel::observe(double t, const double* y, Observables& o) const {
  Work& w = *work2_;
  evaluate(t, y, w, false);
  o.t = t;
  o.phi = w.phi;
  o.p_dc.assign(w.p.begin(), w.p.end());
  o.q_hp.assign(w.q_hp.begin(), w.q_hp.end());
  o.q_lp.assign(w.q_lp.begin(), w.q_lp.end());
  o.q_floor.assign(w.q_fl.begin(), w.q_fl.end());
  o.p_hp = w.p_hp;
  o.p_lp = w.p_lp;
  o.p_a = w.p_a;
  o.q_a = w.q_a;
  o.q_in = w.q_in;
  o.q_delivery = w.q_delivery;
  o.q_suction = w.q_suction;
  o.q_floor_sum = w.q_floor_sum;
  o.q_kin = w.q_kin;
  o.m_dc = w.m_dc;
  o.m_vo = w.m_vo;
  o.m_1 = w.m_dc + w.m_vo;  // (3.82)
  o.m_p = w.m_p;
  o.m_p_energy = w.m_p_energy;
  o.beta = w.beta;
  o.beta_dot = w.beta_dot;
  o.p_d_gauge = w.hold_p_d;
  o.p_sc_gauge = free_stator() ? w.p_sc - kAtmosphere : 0.0;
  o.q_d = w.q_d;
  o.q_se_d = w.q_se;
  o.q_case = w.q_case;
}

}  // namespace vdvp::engine

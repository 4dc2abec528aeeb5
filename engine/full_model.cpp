#include "engine/full_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/line_load.hpp"

namespace vdvp::engine {

struct FullPumpModel::Probes {
  const Scratch* dc = nullptr;  // the chambers' observer scratch: per-DC values
  int p_hp, p_lp, p_a, q_a, q_in, q_delivery, q_suction, q_floor, q_kin, m_dc, m_vo, m_1, m_p,
      m_p_text, beta, beta_dot, p_d, mass_stored, p_sc = -1, q_se = -1, q_case = -1, q_d = -1;
};

void add_pump(SystemBuilder& b, const Case& c, const CaseFluid& f,
              std::shared_ptr<const GeometryTables> geo, std::shared_ptr<const AreaTable> areas,
              const PumpWiring& w) {
  b.add(std::make_unique<DisplacementChambers>(c, f, std::move(geo), std::move(areas), w.speed));
  const AdjustmentSystem& adj = c.pump->adjustment;
  if (w.stator == StatorMode::Kind::kLocked) {
    b.add(std::make_unique<FixedStator>("stator", c.op.beta));
    b.add(std::make_unique<HoldingPressure>("balance", adj, c.op.beta));
    b.connect("dc.m_dc", "balance.m_dc");
    b.connect("dc.mvo0", "balance.mvo0");
  } else {
    const PumpGeometry& g = c.pump->geometry;
    const bool flow = w.stator == StatorMode::Kind::kFreeFlow;
    b.add(std::make_unique<Stator>("stator", adj, StatorRange{g.beta_min, g.beta_max}, c.op.beta));
    b.add(std::make_unique<AdjustmentChambers>("chambers", c, f, flow));
    for (const char* m : {"m_dc", "mvo0", "c_add"})
      b.connect(std::string("dc.") + m, std::string("stator.") + m);
    b.connect("chambers.p_d_gauge", "stator.p_d_gauge");
    b.connect("chambers.p_sc_gauge", "stator.p_sc_gauge");
    b.connect("stator.beta", "chambers.beta");
    b.connect("stator.beta_dot", "chambers.beta_dot");
  }
  b.connect("stator.beta", "dc.beta");
  b.connect("stator.beta_dot", "dc.beta_dot");
  // The outlet: the loads of 3.24, 3.25, 8.23 (or the caller's a, b) directly behind the load
  // orifice, or behind a line with a relief valve (engine/line_load.hpp).
  if (c.outlet.kind == OutletModel::Kind::kLine)
    b.add(std::make_unique<LineLoad>("outlet", c, f, w.load));
  else
    b.add(std::make_unique<Outlet>("outlet", c, f, c.outlet, w.load));
  b.connect("dc.p_hp", "outlet.p_hp");
  b.connect("outlet.q_a", "dc.q_a");
  b.connect("outlet.g_a", "dc.g_a");
}

FullPumpModel::FullPumpModel(const Case& c, std::shared_ptr<const GeometryTables> geo,
                             std::shared_ptr<const AreaTable> areas)
    : c_(c), probes_(std::make_unique<Probes>()) {
  const CaseFluid fluid = case_fluid(c_);
  SystemBuilder b(c_.where.empty() ? "full model" : c_.where);
  const bool locked = c_.stator.kind == StatorMode::Kind::kLocked;
  add_pump(b, c_, fluid, std::move(geo), std::move(areas), {c_.stator.kind});
  if (!locked) {
    const bool flow = c_.stator.kind == StatorMode::Kind::kFreeFlow;
    b.add(std::make_unique<TableSource>("drive", flow ? "q_d" : "p_d_gauge", flow ? "m^3/s" : "Pa",
                                        c_.stator.drive));
    b.connect(flow ? "drive.q_d" : "drive.p_d_gauge", flow ? "chambers.q_d" : "chambers.p_d_drive");
  }
  sys_ = b.build();

  n_dc_ = c_.pump->geometry.n_dc();
  dc_ = &static_cast<const DisplacementChambers&>(sys_->component("dc"));
  i_beta_ = sys_->state_offset("stator");
  if (!locked && c_.stator.kind == StatorMode::Kind::kFreeFlow)
    i_pd_ = sys_->signal("chambers.p_d");
  const std::string bal = locked ? "balance" : "stator";
  const std::string pd = locked ? "balance.p_d_gauge" : "chambers.p_d_gauge";
  // Outputs integrated exactly as quadratures, in the order of enum Quadrature.
  sys_->set_quadratures(
      {"outlet.q_a", "dc.q_in", "dc.q_delivery", "dc.q_suction", "dc.q_floor", "dc.q_kin",
       bal + ".m_1", "dc.m_dc", bal + ".m_vo", "dc.m_p", "dc.m_p_text", "dc.p_hp", "dc.p_lp",
       "outlet.p_a", pd, "stator.beta"},
      [&] {
        // Scaled to one revolution's integral: flows ~1e-4 m^3/s, moments ~1 N m, pressures
        // ~1e5 Pa.
        const double T = 2 * std::numbers::pi / c_.op.omega;
        std::vector<double> a(kQuadMassIn, 1e-6 * T);
        for (int i : {kQuadQa, kQuadQin, kQuadQdelivery, kQuadQsuction, kQuadQfloor, kQuadQkin})
          a[i] = 1e-10 * T;
        for (int i : {kQuadPhp, kQuadPlp, kQuadPa, kQuadPd}) a[i] = 1.0 * T;
        a[kQuadBeta] = 1e-9 * T;
        return a;
      }());
  p_tank_ = c_.pump->lines.p_tank;
  if (c_.outlet.kind == OutletModel::Kind::kLine) {
    if (c_.outlet.load_kind != OutletModel::Kind::kFixedPressure)
      i_line_ = sys_->state_offset("outlet");
  }
  if (i_line_ < 0) {
    OutletModel direct = c_.outlet;
    if (direct.kind == OutletModel::Kind::kLine) direct.kind = OutletModel::Kind::kFixedPressure;
    load_ = std::make_unique<Outlet>("load", c_, fluid, direct);
  }
  Probes& p = *probes_;
  const System& s = *sys_;
  p.dc = s.scratch("dc");
  p.p_hp = s.signal("dc.p_hp");
  p.p_lp = s.signal("dc.p_lp");
  p.p_a = s.signal("outlet.p_a");
  p.q_a = s.signal("outlet.q_a");
  p.q_in = s.signal("dc.q_in");
  p.q_delivery = s.signal("dc.q_delivery");
  p.q_suction = s.signal("dc.q_suction");
  p.q_floor = s.signal("dc.q_floor");
  p.q_kin = s.signal("dc.q_kin");
  p.m_dc = s.signal("dc.m_dc");
  p.m_vo = s.signal(bal + ".m_vo");
  p.m_1 = s.signal(bal + ".m_1");
  p.m_p = s.signal("dc.m_p");
  p.m_p_text = s.signal("dc.m_p_text");
  p.beta = s.signal("stator.beta");
  p.beta_dot = s.signal("stator.beta_dot");
  p.p_d = s.signal(pd);
  p.mass_stored = s.signal("dc.mass_stored");
  if (!locked) {
    p.p_sc = s.signal("chambers.p_sc_gauge");
    p.q_se = s.signal("chambers.q_se");
    p.q_case = s.signal("chambers.q_case");
    if (i_pd_ >= 0) p.q_d = s.signal("drive.q_d");
  }
}

FullPumpModel::~FullPumpModel() = default;

// The port flows that matter are set by small drops across orifices: Q_A by p_HP - p_A across
// the load orifice (tens of Pa where the flow is small, (3.24)), Q_in by p_tank - p_LP across the
// filter (3.27). CVODE's weight rtol |p| + atol held p_HP at 18 bar only to ~19 Pa, the size of
// the drop itself, so the Q_A ripple came out up to 2x too large (issue 11). So p_HP is held to
// rtol min(|p_HP|, kDropWeight |p_HP - p_A|) + atol: the error test of integrating the drop as
// the state, scaled so that Q_A ~ sqrt(drop) is held to ~kDropWeight rtol / 2 relative (5e-4 at
// the defaults; rtol itself would hold it to 5e-6 and cost 40 % more steps), never looser than
// before. p_LP is held relative to its filter drop. The DC pressures keep the weight rtol |p| +
// atol: their port drops are large except in the open windows, where the port pressures above
// follow them (weighing the DCs against their nearer port cost 13 % more steps). The states are
// masses; System::error_reference scales each pressure's tolerance to its mass (dm/dp).
void FullPumpModel::error_reference(double t, const double* y, double* v, double* s) const {
  constexpr double kDropWeight = 100;
  sys_->error_reference(t, y, v, s);
  const double p_hp = v[i_hp()];
  double p_a = 0;
  if (i_line_ >= 0) {
    p_a = y[i_line_];
  } else {
    double q = 0, dq = 0, dpa = 0;
    load_->flow(p_hp, q, dq, p_a, dpa);
  }
  v[i_hp()] = std::min(std::abs(p_hp), kDropWeight * std::abs(p_hp - p_a));
  v[i_lp()] -= p_tank_;
}

void FullPumpModel::pressures(double t, const double* y, double* p) const {
  hints_.resize(n_dc_ + 2);
  dc_->to_pressures(c_.op.omega * t, free_stator() ? y[i_beta_] : c_.op.beta, y, p, hints_.data());
}

void FullPumpModel::integrals(const double* y, double* q) const {
  q[kQuadMassIn] = y[dc_->i_mass_in()];  // the chambers are the first component: offset 0
  q[kQuadMassOut] = y[dc_->i_mass_out()];
  q[kQuadMassFloor] = y[dc_->i_mass_floor()];
}

bool FullPumpModel::pressures_below(double t, const double* y, double p_limit) const {
  return dc_->pressures_below(c_.op.omega * t, free_stator() ? y[i_beta_] : c_.op.beta, y, p_limit);
}

void FullPumpModel::set_pressures(double t, const double* p, double* y) const {
  dc_->to_state(c_.op.omega * t, free_stator() ? y[i_beta_] : c_.op.beta, p, y);
}

void FullPumpModel::observe(double t, const double* y, Observables& o) const {
  const System& s = *sys_;
  s.observe(t, y);
  const Probes& p = *probes_;
  const Scratch* dc = p.dc;
  o.t = t;
  o.phi = c_.op.omega * t;
  o.p_dc = DisplacementChambers::p(dc);
  o.q_hp = DisplacementChambers::q_hp(dc);
  o.q_lp = DisplacementChambers::q_lp(dc);
  o.q_floor = DisplacementChambers::q_floor(dc);
  o.p_hp = s.value(p.p_hp);
  o.p_lp = s.value(p.p_lp);
  o.p_a = s.value(p.p_a);
  o.q_a = s.value(p.q_a);
  o.q_in = s.value(p.q_in);
  o.q_delivery = s.value(p.q_delivery);
  o.q_suction = s.value(p.q_suction);
  o.q_floor_sum = s.value(p.q_floor);
  o.q_kin = s.value(p.q_kin);
  o.m_dc = s.value(p.m_dc);
  o.m_vo = s.value(p.m_vo);
  o.m_1 = s.value(p.m_1);  // (3.82)
  o.m_p = s.value(p.m_p);
  o.m_p_text = s.value(p.m_p_text);
  o.beta = s.value(p.beta);
  o.beta_dot = s.value(p.beta_dot);
  o.p_d_gauge = s.value(p.p_d);
  o.p_sc_gauge = p.p_sc >= 0 ? s.value(p.p_sc) : 0.0;
  o.q_d = p.q_d >= 0 ? s.value(p.q_d) : 0.0;
  o.q_se_d = p.q_se >= 0 ? s.value(p.q_se) : 0.0;
  o.q_case = p.q_case >= 0 ? s.value(p.q_case) : 0.0;
  o.mass_stored = s.value(p.mass_stored);
}

}  // namespace vdvp::engine

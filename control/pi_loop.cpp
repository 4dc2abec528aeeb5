#include "control/pi_loop.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include "common/error.hpp"
#include "common/units.hpp"
#include "control/duty_cycle.hpp"
#include "control/eh_valve.hpp"
#include "control/pi_controller.hpp"
#include "control/simplified_plant.hpp"
#include "engine/case.hpp"
#include "engine/pump_components.hpp"
#include "engine/stator.hpp"
#include "engine/system.hpp"
#include "solvers/lti.hpp"

namespace vdvp::control {

using engine::kAtmosphere;
using solvers::StateSpace;
using solvers::TransferFunction;

namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

// The load's (a, b) at the point: the plant's own law or the options' (8.23 when not given).
void load_law(const DutySystem& sys, const PiLoopOptions& o, double& a, double& b) {
  switch (sys.plant.load) {
    case PlantLoad::kResistance:
      a = 0;
      b = sys.plant.r_line;
      return;
    case PlantLoad::kImpedance823:
      a = impedance_823_a();
      b = impedance_823_b();
      return;
    case PlantLoad::kCycle:
      a = std::isnan(o.load_a) ? impedance_823_a() : o.load_a;
      b = std::isnan(o.load_b) ? impedance_823_b() : o.load_b;
      return;
  }
}

engine::CaseFluid plant_fluid(const DutySystem& sys, const PiLoopOptions& o) {
  engine::Case c;
  c.pump = sys.pump;
  c.op.temperature_C = o.temperature_C;
  c.op.air_fraction = o.air_fraction;
  return engine::case_fluid(c);
}

// Diagonal similarity that balances row and column norms (Parlett-Reinsch, powers of 2 so it
// is exact): states in Pa next to states in rad otherwise cost the eigenvalues their digits.
Eigen::MatrixXd balanced(Eigen::MatrixXd A) {
  const int n = static_cast<int>(A.rows());
  for (int sweep = 0; sweep < 100; ++sweep) {
    bool done = true;
    for (int i = 0; i < n; ++i) {
      double r = 0, c = 0;
      for (int j = 0; j < n; ++j)
        if (j != i) r += std::abs(A(i, j)), c += std::abs(A(j, i));
      if (r == 0 || c == 0) continue;
      double f = 1;
      const double s = r + c;
      while (c < r / 2) c *= 2, r /= 2, f *= 2;
      while (c > r * 2) c /= 2, r *= 2, f /= 2;
      if (r + c < 0.95 * s) {
        done = false;
        A.row(i) /= f;
        A.col(i) *= f;
      }
    }
    if (done) break;
  }
  return A;
}

// Characteristic polynomial (descending) from the eigenvalues of a real matrix.
solvers::Polynomial char_poly(const Eigen::MatrixXd& A0) {
  const int n = static_cast<int>(A0.rows());
  std::vector<std::complex<double>> c{1.0};
  if (n == 0) return {1.0};
  const Eigen::MatrixXd A = balanced(A0);
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  if (es.info() != Eigen::Success) throw SolverError("pi loop: eigenvalues did not converge");
  for (int k = 0; k < n; ++k) {
    const std::complex<double> r = es.eigenvalues()[k];
    std::vector<std::complex<double>> next(c.size() + 1, 0.0);
    for (std::size_t i = 0; i < c.size(); ++i) {
      next[i] += c[i];
      next[i + 1] -= r * c[i];
    }
    c = std::move(next);
  }
  solvers::Polynomial p(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) p[i] = c[i].real();
  return p;
}

// The slope of 8.9 used in the loop (see the header).
double deadband_slope(const EhValveParams& v) {
  return v.deadband_form == DeadbandForm::kShiftedOverlap ? 1.0 / (1.0 - v.deadband) : 1.0;
}

// Spool position giving opening x_v (8.9 inverted outside the band).
double spool_for_opening(const EhValveParams& v, double x_v) {
  if (x_v == 0.0) return 0.0;
  const double s = x_v < 0 ? -1.0 : 1.0, a = std::abs(x_v);
  if (v.deadband_form == DeadbandForm::kShiftedOverlap)
    return s * (a * (1.0 - v.deadband) + v.deadband);
  return x_v;  // jump form: x_v = x outside the band
}

// A source holding the loop's input u_in (for the finite-difference linearisation).
class LoopCommand final : public engine::Component {
 public:
  LoopCommand(std::string name, std::shared_ptr<double> u)
      : Component(std::move(name)), u_(std::move(u)) {
    add_output({"u", "-"});
  }
  bool evaluate_outputs(const engine::Context&, engine::Scratch*, double* y) const override {
    y[0] = *u_;
    return true;
  }

 private:
  std::shared_ptr<double> u_;
};

// A constant cycle at the point (the plant reads omega, p_ref, load_a, load_b, q_demand).
DutyCycle constant_cycle(const PiLoopPoint& pt, double p_ref, const PiLoopOptions& o) {
  DutyCycle c;
  c.meta.name = "pi-loop point";
  c.meta.temperature_C = o.temperature_C;
  c.meta.air_fraction = o.air_fraction;
  c.meta.p_tank_abs_Pa = o.p_tank_abs_Pa;
  c.t = {0.0, 1.0};
  auto set = [&](Column k, double v) {
    c.values[static_cast<int>(k)] = {v, v};
    c.interpolation[static_cast<int>(k)] = Interpolation::kHold;
  };
  set(Column::kSpeed, pt.omega);
  set(Column::kPRef, p_ref);
  set(Column::kLoadA, pt.load_a);
  set(Column::kLoadB, pt.load_b);
  return c;
}

}  // namespace

const char* metering_edge_name(MeteringEdge e) {
  switch (e) {
    case MeteringEdge::kOpen:
      return "open";
    case MeteringEdge::kFill:
      return "fill";
    case MeteringEdge::kDrain:
      return "drain";
  }
  return "?";
}

TransferFunction state_space_tf(const StateSpace& ss) {
  // Each matrix is balanced on its own inside char_poly (eigenvalues are similarity-invariant).
  const solvers::Polynomial den = char_poly(ss.A);
  solvers::Polynomial num = char_poly(ss.A - ss.B * ss.C);
  // Coefficients that cancel to round-off are zeros (else they become spurious far zeros).
  for (std::size_t i = 0; i < num.size(); ++i) {
    const double d = num[i] - den[i];
    num[i] = (std::abs(d) <= 1e-10 * std::max(std::abs(num[i]), std::abs(den[i])) ? 0.0 : d) +
             ss.D * den[i];
  }
  return TransferFunction(num, den, "pi loop: state space");
}

std::complex<double> loop_response(const StateSpace& ss, double omega) {
  const int n = ss.order();
  Eigen::MatrixXcd M = -ss.A.cast<std::complex<double>>();
  for (int i = 0; i < n; ++i) M(i, i) += std::complex<double>(0.0, omega);
  const Eigen::VectorXcd x = M.partialPivLu().solve(ss.B.cast<std::complex<double>>());
  const std::complex<double> h = (ss.C.cast<std::complex<double>>() * x)(0) + ss.D;
  return -h;
}

// --- the operating point --------------------------------------------------------------------

PiLoopOptions pi_loop_options(const DutyCycle& c, double t_s) {
  if (c.flow_demand() && c.value(Column::kQDemand, t_s) > 0)
    throw InputError(c.meta.name, "at t = " + fmt(t_s) +
                                      " s the cycle draws a flow demand: no load law for the "
                                      "PI loop's operating point");
  PiLoopOptions o;
  o.load_a = c.value(Column::kLoadA, t_s);
  o.load_b = c.value(Column::kLoadB, t_s);
  o.temperature_C = c.meta.temperature_C;
  o.air_fraction = c.meta.air_fraction;
  o.p_tank_abs_Pa = c.meta.p_tank_abs_Pa;
  return o;
}

PiLoopPoint pi_loop_point(const DutySystem& sys, double speed_rpm, double p_ref_bar,
                          const PiLoopOptions& o) {
  if (!sys.pump) throw InputError(sys.where, "no pump");
  if (!sys.surrogates)
    throw InputError(sys.where, "the PI loop's plant needs \"surrogates\" (8.17-8.19)");
  if (sys.controller != ControllerKind::kPi)
    throw InputError(sys.where, std::string("the loop margins are for the PI controller, not ") +
                                    controller_name(sys.controller));
  const engine::PlantSurrogates& s = *sys.surrogates;
  const engine::Pump& pump = *sys.pump;
  const engine::AdjustmentSystem& adj = pump.adjustment;
  PiLoopPoint pt;
  pt.omega = units::rpm_to_rad_per_s(speed_rpm);
  pt.p_a = units::bar_to_pa(p_ref_bar);
  load_law(sys, o, pt.load_a, pt.load_b);
  const double q_load = load_flow(pt.load_a, pt.load_b, pt.p_a);
  // 8.19 against the load: beta with Q_A*(n, p_ref, beta) = Q_load, bisection over the box.
  const double lo = s.box_min_si()[2], hi = s.box_max_si()[2];
  auto f = [&](double beta) { return s.q_a(pt.omega, pt.p_a, beta) - q_load; };
  double a = lo, b = hi, fa = f(a), fb = f(b);
  const std::string at = " at " + fmt(speed_rpm) + " rpm, " + fmt(p_ref_bar) + " bar";
  if (!(fa <= 0 && fb >= 0))
    throw InputError(sys.where,
                     "the load's " + fmt(units::m3_per_s_to_lpm(q_load)) + " L/min" + at +
                         " needs a displacement outside the "
                         "surrogates' beta range " +
                         fmt(units::rad_to_deg(lo)) + " to " + fmt(units::rad_to_deg(hi)) + " deg");
  for (int it = 0; it < 200 && b - a > 1e-14; ++it) {
    const double m = 0.5 * (a + b);
    (f(m) < 0 ? a : b) = m;
  }
  pt.beta = 0.5 * (a + b);
  pt.q_a = s.q_a(pt.omega, pt.p_a, pt.beta);
  const double m1 = s.m1_mean(pt.omega, pt.p_a, pt.beta);
  pt.p_d = engine::holding_pressure(adj, engine::spring_moment(adj, pt.beta), m1);  // (8.2)
  if (!(pt.p_d > sys.valve.p_tank_gauge))
    throw NoSteadyPoint(sys.where, "the stator is held" + at +
                                       " by p_D = " + fmt(units::pa_to_bar(pt.p_d)) +
                                       " bar gauge, not above the tank: no steady point the valve "
                                       "can hold (8.2)");
  pump.oil->check_range(pt.p_d + kAtmosphere, o.temperature_C, sys.where + ": p_D at the point");
  const engine::CaseFluid fl = plant_fluid(sys, o);
  pt.k_mix_d = fl.k_mix(pt.p_d + kAtmosphere);
  pt.v_d = adj.V_D0 + adj.dVD_dbeta * pt.beta;
  pt.q_se = sys.plant.pivot == PivotLeakage::kGrooved ? adj.leakage.pivot_flow(pt.p_d, fl.mu) : 0;
  pt.rho = pump.oil->density(o.p_tank_abs_Pa, o.temperature_C);  // as the duty runner's valve
  if (pt.q_se != 0.0) {
    // The opening that supplies the leakage (8.10-8.12): filling (x_v < 0) for q_se > 0.
    const double sg = pt.q_se > 0 ? -1.0 : 1.0;
    auto g = [&](double xv) {
      return metering_flow_into_d(sys.valve, pt.rho, xv, pt.p_a, pt.p_d).q - pt.q_se;
    };
    double u = 0.0, w = sg;  // g(0) = -q_se; g(w) must have the other sign
    if (!(g(w) * g(u) < 0))
      throw NoSteadyPoint(sys.where, "the valve cannot supply the pivot leakage of " +
                                         fmt(units::m3_per_s_to_lpm(pt.q_se)) + " L/min" + at);
    for (int it = 0; it < 200 && std::abs(w - u) > 1e-15; ++it) {
      const double m = 0.5 * (u + w);
      (g(m) * g(u) > 0 ? u : w) = m;
    }
    pt.x_v0 = 0.5 * (u + w);
    // The jump form opens at +-delta: a smaller opening has no steady spool position (the valve
    // dithers across the band); the loop is then taken at the null.
    if (sys.valve.deadband_form == DeadbandForm::kJump && std::abs(pt.x_v0) <= sys.valve.deadband)
      pt.x_v0 = 0.0;
  }
  pt.x_spool0 = spool_for_opening(sys.valve, pt.x_v0);
  return pt;
}

// --- the analytic model ---------------------------------------------------------------------

PiLoopModel pi_loop_model(const DutySystem& sys, double speed_rpm, double p_ref_bar,
                          MeteringEdge edge, const PiLoopOptions& o) {
  PiLoopModel m;
  m.point = pi_loop_point(sys, speed_rpm, p_ref_bar, o);
  const PiLoopPoint& pt = m.point;
  const engine::Pump& pump = *sys.pump;
  const engine::AdjustmentSystem& adj = pump.adjustment;
  const engine::PlantSurrogates& s = *sys.surrogates;
  const EhValveParams& v = sys.valve;
  if ((pt.x_v0 != 0.0) != (edge == MeteringEdge::kOpen))
    throw InputError(sys.where, std::string("pi loop: edge '") + metering_edge_name(edge) +
                                    "' does not apply at an opening of " + fmt(pt.x_v0));
  m.edge = edge;

  // Metering (8.10-8.12) at x_v0, or one edge of 8.22 at the null.
  if (edge == MeteringEdge::kOpen) {
    const MeteringFlow mf = metering_flow_into_d(v, pt.rho, pt.x_v0, pt.p_a, pt.p_d);
    m.k_x = mf.dq_dxv;
    m.k_pa = mf.dq_dpa;
    m.k_pd = mf.dq_dpd;
    double slope = 0;
    deadband_saturation(v, pt.x_spool0, &slope);
    m.k_deadband = slope;
  } else {
    const double dp = edge == MeteringEdge::kFill ? pt.p_a - pt.p_d : pt.p_d - v.p_tank_gauge;
    m.k_x = -v.area * std::sqrt(2.0 * std::max(dp, 0.0) / pt.rho);  // 8.22
    m.k_deadband = deadband_slope(v);
  }

  // Plant x_v -> p_A (8.13-8.15 with 6.1), linearised.
  const engine::StatorRange range{pump.geometry.beta_min, pump.geometry.beta_max};
  const double m1 = s.m1_mean(pt.omega, pt.p_a, pt.beta);
  const engine::StatorMoment sm =
      engine::stator_moment(adj, range, pt.beta, 0.0, {m1, pt.p_d, 0.0});
  const auto g1 = s.m1_mean_grad(pt.omega, pt.p_a, pt.beta);
  const auto gq = s.q_a_grad(pt.omega, pt.p_a, pt.beta);
  const engine::CaseFluid fl = plant_fluid(sys, o);
  const double dqse =
      sys.plant.pivot == PivotLeakage::kGrooved ? adj.leakage.pivot_flow_ddp(pt.p_d, fl.mu) : 0;
  const double KV = pt.k_mix_d / pt.v_d;
  const bool volume = sys.plant.line_volume > 0;
  const int n = volume ? 4 : 3;
  StateSpace P;
  P.A = Eigen::MatrixXd::Zero(n, n);
  P.B = Eigen::VectorXd::Zero(n);
  P.C = Eigen::RowVectorXd::Zero(n);
  // Row/column 0 beta, 1 beta', 2 p_D, 3 p_A. Without a volume p_A = p_A(beta) (8.15, implicit
  // function derivative of solve_delivery_pressure).
  Eigen::RowVectorXd dpa = Eigen::RowVectorXd::Zero(n);  // p_A as a function of the states
  if (volume) {
    dpa(3) = 1.0;
  } else {
    const DeliverySolution d =
        solve_delivery_pressure(s, pt.omega, pt.beta, pt.load_a, pt.load_b, pt.p_a);
    if (!d.ok) throw SolverError(sys.where + ": pi loop: no p_A solves 8.15 at the point");
    dpa(0) = d.dp_dbeta;
  }
  P.A(0, 1) = 1.0;
  // (6.1): I_S beta'' = M(beta, beta', p_D) + M_1M(n, p_A, beta).
  P.A.row(1) += dpa * (g1.d_p / adj.I_S);
  P.A(1, 0) += (sm.dM_dbeta + g1.d_beta) / adj.I_S;
  P.A(1, 1) += sm.dM_dbeta_dot / adj.I_S;
  P.A(1, 2) += sm.dM_dp_d / adj.I_S;
  // (8.13) at zero net flow: p_D' = K/V (Q_D(x_v, p_A, p_D) - Q_SE,D(p_D) - dV_D/dbeta beta').
  P.A.row(2) += dpa * (KV * m.k_pa);
  P.A(2, 2) += KV * (m.k_pd - dqse);
  P.A(2, 1) += -KV * adj.dVD_dbeta;
  P.B(2) = KV * m.k_x;
  if (volume) {
    // V_line / K_mix(p_A) p_A' = Q_A*(n, p_A, beta) - Q_load(p_A).
    const double KA = fl.k_mix(pt.p_a + kAtmosphere) / sys.plant.line_volume;
    const double S = std::sqrt(pt.load_b * pt.load_b + 4 * pt.load_a * std::abs(pt.p_a));
    P.A(3, 0) = KA * gq.d_beta;
    P.A(3, 3) = KA * (gq.d_p - 1.0 / S);
  }
  P.C = dpa;
  m.plant = P;
  m.plant_tf = state_space_tf(P);
  m.valve_tf = small_signal_tf(v);                                                  // 8.5-8.7
  m.pi_tf = TransferFunction::pi(sys.pi.kp, sys.pi.ki) * (1.0 / units::kPaPerBar);  // 8.20, Pa
  m.loop = m.pi_tf * m.valve_tf * m.plant_tf * m.k_deadband;
  m.closed_loop = m.loop.feedback();
  return m;
}

// --- the finite-difference linearisation ----------------------------------------------------

FdLinearisation pi_loop_finite_difference(const DutySystem& sys, double speed_rpm, double p_ref_bar,
                                          const PiLoopOptions& o) {
  const PiLoopPoint pt = pi_loop_point(sys, speed_rpm, p_ref_bar, o);
  if (pt.x_v0 == 0.0)
    throw InputError(sys.where,
                     "pi loop: the finite-difference check needs an open metering "
                     "edge (x_v0 != 0); at the null Q_D has a kink");
  engine::SystemBuilder b(sys.where + " (pi loop)");
  b.add(std::make_unique<CycleSource>(constant_cycle(pt, pt.p_a, o), "cycle"));
  SimplifiedPlantParams sp;
  sp.pump = sys.pump;
  sp.surrogates = *sys.surrogates;
  sp.surrogate_source = sys.surrogate_source;
  sp.temperature_C = o.temperature_C;
  sp.air_fraction = o.air_fraction;
  sp.options = sys.plant;
  sp.beta0 = pt.beta;
  sp.p_d0_gauge = pt.p_d;
  sp.p_a0_gauge = pt.p_a;
  const PlantSignals plant = add_simplified_plant(b, sp, PlantInputs{});
  auto u = std::make_shared<double>(pt.x_spool0);
  b.add(std::make_unique<LoopCommand>("loop", u));
  add_eh_valve(b, "valve", sys.valve, pt.rho, "loop.u", plant, pt.x_spool0);
  PiParams pp = sys.pi;
  pp.integral_initial = pt.x_spool0;
  const PiSignals pi = add_pi_controller(b, "pi", pp, "cycle.p_ref", plant.p_a_gauge);
  std::unique_ptr<engine::System> system = b.build();
  engine::System& S = *system;
  const int n = S.size();
  std::vector<double> y(n), f(n), fp(n), fm(n);
  S.initial_state(y.data());
  const std::vector<double> atol = S.abs_tolerances();
  const int out = S.signal(pi.u_v);
  auto eval = [&](std::vector<double>& yy, std::vector<double>& ff, double& uo) {
    if (!S.rhs(0.0, yy.data(), ff.data()) || !S.observe(0.0, yy.data()))
      throw SolverError(sys.where + ": pi loop: the composed system failed at the point");
    uo = S.value(out);
  };
  double u0 = 0, up = 0, um = 0;
  eval(y, f, u0);
  FdLinearisation r;
  r.residual = f;
  r.ss.A = Eigen::MatrixXd::Zero(n, n);
  r.ss.B = Eigen::VectorXd::Zero(n);
  r.ss.C = Eigen::RowVectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    const double h = std::max(1e-6 * std::abs(y[j]), 10 * atol[j]);
    std::vector<double> yp = y, ym = y;
    yp[j] += h;
    ym[j] -= h;
    eval(yp, fp, up);
    eval(ym, fm, um);
    for (int i = 0; i < n; ++i) r.ss.A(i, j) = (fp[i] - fm[i]) / (2 * h);
    r.ss.C(j) = (up - um) / (2 * h);
  }
  const double hu = 1e-6;
  *u = pt.x_spool0 + hu;
  eval(y, fp, up);
  *u = pt.x_spool0 - hu;
  eval(y, fm, um);
  *u = pt.x_spool0;
  for (int i = 0; i < n; ++i) r.ss.B(i) = (fp[i] - fm[i]) / (2 * hu);
  r.ss.D = (up - um) / (2 * hu);
  return r;
}

// --- margins --------------------------------------------------------------------------------

PiLoopMargins pi_loop_margins(const DutySystem& sys, double speed_rpm, double p_ref_bar,
                              const PiLoopOptions& o) {
  const PiLoopPoint pt = pi_loop_point(sys, speed_rpm, p_ref_bar, o);
  PiLoopMargins r;
  r.speed_rpm = speed_rpm;
  r.p_ref_bar = p_ref_bar;
  r.q_lpm = units::m3_per_s_to_lpm(pt.q_a);
  r.beta_deg = units::rad_to_deg(pt.beta);
  r.p_d_bar = units::pa_to_bar(pt.p_d);
  r.x_v0 = pt.x_v0;
  const std::vector<MeteringEdge> edges =
      pt.x_v0 != 0.0 ? std::vector<MeteringEdge>{MeteringEdge::kOpen}
                     : std::vector<MeteringEdge>{MeteringEdge::kFill, MeteringEdge::kDrain};
  r.closed_loop_stable = true;
  bool first = true;
  for (MeteringEdge e : edges) {
    const PiLoopModel m = pi_loop_model(sys, speed_rpm, p_ref_bar, e, o);
    PiLoopEdge pe;
    pe.edge = e;
    if (m.k_x != 0.0) {
      const solvers::FrequencyResponse h(m.loop);
      const solvers::Margins mg = solvers::margins(h);
      if (const auto pm = mg.min_phase_margin()) {
        pe.phase_margin_deg = pm->phase_margin_deg;
        pe.crossover_hz = pm->omega / (2 * units::kPi);
      }
      if (const auto gm = mg.min_gain_margin()) {
        pe.gain_margin_db = 20 * std::log10(gm->gain_margin);
        pe.phase_crossover_hz = gm->omega / (2 * units::kPi);
      }
      pe.closed_loop_stable = true;
      for (const auto& p : solvers::poles(m.closed_loop))
        if (!(p.real() < 0)) pe.closed_loop_stable = false;
    } else {
      pe.closed_loop_stable = false;  // no flow gain on this edge: the loop is open
    }
    r.closed_loop_stable = r.closed_loop_stable && pe.closed_loop_stable;
    if (first || pe.phase_margin_deg < r.phase_margin_deg) {
      r.phase_margin_deg = pe.phase_margin_deg;
      r.crossover_hz = pe.crossover_hz;
      r.governing = e;
    }
    if (first || pe.gain_margin_db < r.gain_margin_db) {
      r.gain_margin_db = pe.gain_margin_db;
      r.phase_crossover_hz = pe.phase_crossover_hz;
    }
    first = false;
    r.edges.push_back(pe);
  }
  return r;
}

}  // namespace vdvp::control

// The simplified plant (8.13-8.16) on the shipped reference surrogates: 8.15 solved exactly,
// analytic Jacobians against differences, the ripple's phase under a speed ramp, the same stator
// motion as the full model after a control-pressure step, and the refusals.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <functional>

#include "common/json.hpp"
#include "common/units.hpp"
#include "control/io/plant_io.hpp"
#include "control/simplified_plant.hpp"
#include "engine/full_model.hpp"
#include "engine/io/case_io.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/pump_components.hpp"
#include "engine/simulate.hpp"
#include "engine/stator.hpp"
#include "engine/transient.hpp"
#include "tests/support.hpp"

namespace vdvp::control {
namespace {

using engine::Component;
using engine::Context;
using engine::kAtmosphere;
using engine::Scratch;
using units::bar_to_pa;
using units::deg_to_rad;
using units::rpm_to_rad_per_s;

const std::string kPumpFile = std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json";
const std::string kSurrogateFile =
    std::string(VDVP_SOURCE_DIR) + "/studies/control/reference-surrogates.json";

std::shared_ptr<const engine::Pump> pump() {
  static const auto p = std::make_shared<const engine::Pump>(engine::load_pump(kPumpFile));
  return p;
}

const engine::PlantSurrogates& surrogates() {
  static const engine::PlantSurrogates s = load_plant_surrogates(kSurrogateFile, *pump());
  return s;
}

// The duty cycle's signals (the "cycle" component of the contract), as functions of time.
class CycleStub final : public Component {
 public:
  CycleStub(std::function<double(double)> rpm, double a, double b, double q_demand)
      : Component("cycle"), rpm_(std::move(rpm)), a_(a), b_(b), q_(q_demand) {
    for (const char* n : {"omega", "load_a", "load_b", "q_demand"}) add_output({n, ""});
  }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    y[0] = rpm_to_rad_per_s(rpm_(c.t));
    y[1] = a_;
    y[2] = b_;
    y[3] = q_;
    return true;
  }

 private:
  std::function<double(double)> rpm_;
  double a_, b_, q_;
};

// A valve stand-in: Q_D = dV_D/dbeta beta' + q0, i.e. with q0 = 0 the flow that keeps p_D
// where it is (8.13), so the control pressure stays at its initial value exactly.
class HoldValve final : public Component {
 public:
  HoldValve(double dv_dbeta, double q0) : Component("valve"), dv_(dv_dbeta), q0_(q0) {
    add_input({"beta_dot", "rad/s", true, 1.0});
    add_output({"q_d", "m^3/s"});
  }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    y[0] = dv_ * c.u[0] + q0_;
    return true;
  }
  bool jacobian(const Context&, Scratch*, engine::JacobianBlocks& J) const override {
    J.gu(0, 0) = dv_;
    J.u_known[0] = 1;
    return true;
  }

 private:
  double dv_, q0_;
};

struct Rig {
  std::unique_ptr<engine::System> sys;
  PlantSignals s;
  SimplifiedPlantParams p;
  PlantInputs in;
};

struct RigSpec {
  PlantOptions options;
  std::function<double(double)> rpm = [](double) { return 1500.0; };
  double beta = deg_to_rad(0.8 * 5.6);
  double load_a = 0, load_b = 0, q_demand = 0;
  double dp_d = 0;   // added to the holding pressure at t = 0 (a control-pressure step)
  double q_d0 = 0;   // net flow into D besides the hold flow
  bool hold = true;  // false: Q_D = q_d0 only, the chamber closed (its stiffness holds beta)
};

SimplifiedPlantParams params(const PlantOptions& o) {
  SimplifiedPlantParams p;
  p.pump = pump();
  p.surrogates = surrogates();
  p.surrogate_source = kSurrogateFile;
  p.options = o;
  return p;
}

Rig rig(const RigSpec& r) {
  Rig g;
  g.p = params(r.options);
  const double w0 = rpm_to_rad_per_s(r.rpm(0.0));
  const PlantSteadyState ss = plant_steady_state(g.p, w0, r.beta, r.load_a, r.load_b);
  g.p.beta0 = r.beta;
  g.p.p_d0_gauge = ss.p_d_gauge + r.dp_d;
  g.p.p_a0_gauge = ss.p_a_gauge;
  engine::SystemBuilder b("plant test");
  b.add(std::make_unique<CycleStub>(r.rpm, r.load_a, r.load_b, r.q_demand));
  g.s = add_simplified_plant(b, g.p, g.in);
  b.add(std::make_unique<HoldValve>(r.hold ? g.p.pump->adjustment.dVD_dbeta : 0.0, r.q_d0));
  b.connect(g.s.beta_dot, "valve.beta_dot");
  b.connect("valve.q_d", g.s.q_d_input);
  g.sys = b.build();
  return g;
}

engine::TransientResult run(Rig& g, double t_end, double dt_out,
                            const std::vector<std::string>& out, double rtol = 1e-8,
                            double max_step = 0) {
  engine::TransientOptions o;
  o.t_end = t_end;
  o.dt_out = dt_out;
  o.outputs = out;
  o.ode.rtol = rtol;
  o.ode.max_step = max_step;
  return engine::run_transient(*g.sys, o);
}

PlantOptions resistance(double bar_per_lpm) {
  PlantOptions o;
  o.load = PlantLoad::kResistance;
  o.r_line = bar_per_lpm * units::kPaPerBar / units::kM3sPerLpm;
  return o;
}

// --- 8.15 ----------------------------------------------------------------------------------

TEST(SimplifiedPlant, DeliveryPressureSolvesEq815ToRoundOff) {
  const auto& s = surrogates();
  const double R = 0.25 * units::kPaPerBar / units::kM3sPerLpm;
  for (double rpm : {600.0, 1500.0, 3000.0, 5500.0})
    for (double frac : {0.2, 0.6, 1.0})
      for (const auto& ab : {std::pair{0.0, R}, std::pair{impedance_823_a(), impedance_823_b()},
                             std::pair{2e12, 1e8}}) {
        const double w = rpm_to_rad_per_s(rpm), beta = deg_to_rad(frac * 5.6);
        for (double guess : {0.0, 5e5, -3e7, 1e8}) {
          const DeliverySolution d =
              solve_delivery_pressure(s, w, beta, ab.first, ab.second, guess);
          ASSERT_TRUE(d.ok) << rpm << " rpm, " << frac << ", guess " << guess;
          const double q = s.q_a(w, d.p, beta);
          EXPECT_NEAR(d.q, q, 1e-13 * std::abs(q));
          const double load = ab.first * q * std::abs(q) + ab.second * q;
          EXPECT_LE(std::abs(d.p - load), 1e-9 * std::abs(d.p)) << rpm << " rpm " << frac;
          EXPECT_LE(d.iterations, 40);
        }
        // The implicit derivatives against differences of the solve itself.
        const DeliverySolution d = solve_delivery_pressure(s, w, beta, ab.first, ab.second, 0);
        auto p_at = [&](double dw, double db, double da, double dbb) {
          return solve_delivery_pressure(s, w + dw, beta + db, ab.first + da, ab.second + dbb, d.p)
              .p;
        };
        const double hw = 1e-4 * w, hb = 1e-6, ha = 1e-4 * (ab.first + 1e10),
                     hbb = 1e-4 * ab.second;
        EXPECT_NEAR(d.dp_domega, (p_at(hw, 0, 0, 0) - p_at(-hw, 0, 0, 0)) / (2 * hw),
                    1e-6 * std::abs(d.dp_domega) + 1e-3);
        EXPECT_NEAR(d.dp_dbeta, (p_at(0, hb, 0, 0) - p_at(0, -hb, 0, 0)) / (2 * hb),
                    1e-5 * std::abs(d.dp_dbeta) + 1e-1);
        EXPECT_NEAR(d.dp_da, (p_at(0, 0, ha, 0) - p_at(0, 0, -ha, 0)) / (2 * ha),
                    1e-6 * std::abs(d.dp_da) + 1e-15);
        EXPECT_NEAR(d.dp_db, (p_at(0, 0, 0, hbb) - p_at(0, 0, 0, -hbb)) / (2 * hbb),
                    1e-6 * std::abs(d.dp_db) + 1e-12);
      }
}

TEST(SimplifiedPlant, AtConstantControlPressureTheRunKeepsEq815AndPd) {
  RigSpec r;
  r.options = resistance(0.25);
  Rig g = rig(r);
  const auto res = run(g, 0.05, 1e-3, {g.s.p_a_gauge, g.s.q_a, g.s.p_d_gauge, g.s.beta});
  const double R = g.p.options.r_line;
  for (size_t i = 0; i < res.t.size(); ++i) {
    const double p = res.values[0][i], q = res.values[1][i];
    EXPECT_LE(std::abs(p - R * q), 1e-9 * std::abs(p)) << "t = " << res.t[i];
    EXPECT_NEAR(res.values[2][i], g.p.p_d0_gauge, 1e-6 * g.p.p_d0_gauge) << "t = " << res.t[i];
  }
  // The ripple moves the stator by a little only: it stays near the holding point.
  EXPECT_NEAR(res.values[3].back(), r.beta, 0.02 * r.beta);
  EXPECT_GT(res.values[0].back(), bar_to_pa(3.0));
}

// --- Jacobians --------------------------------------------------------------------------

// A component's analytic blocks against central differences of its own outputs and derivatives.
void expect_component_jacobian(const Component& c, std::vector<double> x, std::vector<double> u,
                               const std::vector<double>& x_scale,
                               const std::vector<double>& u_scale, int skip_u = -1) {
  const int ns = c.num_states(), ni = c.num_inputs(), no = c.num_outputs();
  auto scratch = c.make_scratch();
  engine::JacobianBlocks J;
  J.fx = Eigen::MatrixXd::Zero(ns, ns);
  J.fu = Eigen::MatrixXd::Zero(ns, ni);
  J.gx = Eigen::MatrixXd::Zero(no, ns);
  J.gu = Eigen::MatrixXd::Zero(no, ni);
  J.u_known.assign(ni, 0);
  J.u_own.assign(ni, 0);
  const Context c0{0.0, x.data(), u.data()};
  ASSERT_TRUE(c.jacobian(c0, scratch.get(), J)) << c.name() << " gives no analytic Jacobian";
  for (int k = 0; k < ni; ++k) EXPECT_TRUE(J.u_known[k]) << c.name() << " input " << k;
  auto eval = [&](std::vector<double>& xs, std::vector<double>& us, std::vector<double>& y,
                  std::vector<double>& f) {
    y.assign(no, 0);
    f.assign(ns, 0);
    const Context cc{0.0, xs.data(), us.data()};
    ASSERT_TRUE(c.evaluate_outputs(cc, scratch.get(), y.data()));
    ASSERT_TRUE(c.derivatives(cc, scratch.get(), f.data()));
  };
  auto check = [&](bool state, int j, double h, const Eigen::MatrixXd& F,
                   const Eigen::MatrixXd& G) {
    std::vector<double> xp = x, xm = x, up = u, um = u, yp, ym, fp, fm;
    (state ? xp : up)[j] += h;
    (state ? xm : um)[j] -= h;
    eval(xp, up, yp, fp);
    eval(xm, um, ym, fm);
    for (int i = 0; i < ns; ++i) {
      const double fd = (fp[i] - fm[i]) / (2 * h);
      EXPECT_NEAR(F(i, j), fd, 1e-6 * std::abs(fd) + 1e-9 * std::abs(fp[i]) / h)
          << c.name() << (state ? " df/dx(" : " df/du(") << i << ", " << j << ")";
    }
    for (int i = 0; i < no; ++i) {
      const double fd = (yp[i] - ym[i]) / (2 * h);
      EXPECT_NEAR(G(i, j), fd, 1e-6 * std::abs(fd) + 1e-9 * std::abs(yp[i]) / h)
          << c.name() << (state ? " dg/dx(" : " dg/du(") << i << ", " << j << ")";
    }
  };
  for (int j = 0; j < ns; ++j) check(true, j, 1e-6 * x_scale[j], J.fx, J.gx);
  for (int j = 0; j < ni; ++j)
    if (j != skip_u) check(false, j, 1e-6 * u_scale[j], J.fu, J.gu);
}

TEST(SimplifiedPlant, EveryOwnComponentHasAnAnalyticJacobianMatchingDifferences) {
  const double w = rpm_to_rad_per_s(2200), beta = deg_to_rad(4.0);
  for (PivotLeakage pivot : {PivotLeakage::kSolid, PivotLeakage::kGrooved}) {
    RigSpec r;
    r.options.load = PlantLoad::kCycle;
    r.options.line_volume = units::cc_to_m3(50);
    r.options.pivot = pivot;
    r.load_a = impedance_823_a();
    r.load_b = impedance_823_b();
    Rig g = rig(r);
    // Chamber: state p_D abs; inputs q_d, beta, beta_dot.
    expect_component_jacobian(g.sys->component("plant_chamber"), {bar_to_pa(7.3)},
                              {2e-5, beta, -0.7}, {1e5}, {1e-5, 1e-2, 1.0});
    // Line with a volume, the cycle's load: state p_A gauge; inputs q_a, load_a, load_b, q_demand
    // (no demand: q_demand = 0 is the switch to the flow sink, not differentiable there).
    expect_component_jacobian(g.sys->component("plant_line"), {bar_to_pa(6.1)},
                              {6e-4, impedance_823_a(), impedance_823_b(), 0.0}, {1e5},
                              {1e-4, 1e10, 1e7, 1e-4}, 3);
    expect_component_jacobian(g.sys->component("plant_line"), {bar_to_pa(6.1)},
                              {6e-4, impedance_823_a(), impedance_823_b(), 4e-4}, {1e5},
                              {1e-4, 1e10, 1e7, 1e-4});
    expect_component_jacobian(g.sys->component("plant_shaft"), {3.0}, {w}, {1.0}, {100.0});
  }
  {  // Line without a volume: 8.15 solved inside, the implicit derivatives as its blocks.
    RigSpec r;
    r.options.load = PlantLoad::kCycle;
    r.load_a = impedance_823_a();
    r.load_b = impedance_823_b();
    Rig g = rig(r);
    expect_component_jacobian(g.sys->component("plant_line"), {},
                              {w, beta, impedance_823_a(), impedance_823_b()}, {},
                              {100.0, 1e-2, 1e10, 1e7});
  }
  {
    RigSpec r;
    r.options = resistance(0.2);
    Rig g = rig(r);
    expect_component_jacobian(g.sys->component("plant_line"), {}, {w, beta}, {}, {100.0, 1e-2});
  }
}

// The composed system's Jacobian (chain rule through the surrogates, the stator and the line)
// against central differences of the right-hand side, for each plant variant.
TEST(SimplifiedPlant, SystemJacobianMatchesDifferencesForEveryVariant) {
  std::vector<std::pair<std::string, RigSpec>> variants;
  {
    RigSpec r;
    r.options = resistance(0.25);
    variants.push_back({"resistance, algebraic", r});
    r.options.m1 = M1Mode::kMeanOnly;
    variants.push_back({"resistance, mean only", r});
    r.options.pivot = PivotLeakage::kGrooved;
    variants.push_back({"resistance, grooved pivot", r});
  }
  {
    RigSpec r;
    r.options.load = PlantLoad::kImpedance823;
    r.options.line_volume = units::cc_to_m3(20);
    variants.push_back({"8.23 with a line volume", r});
    r.options.load = PlantLoad::kCycle;
    r.load_a = 1e12;
    r.load_b = 3e8;
    variants.push_back({"cycle load with a line volume", r});
    r.q_demand = units::lpm_to_m3_per_s(25);
    variants.push_back({"flow demand with a line volume", r});
    r.options.line_volume = 0;
    r.q_demand = 0;
    variants.push_back({"cycle load, algebraic", r});
  }
  for (auto& [what, spec] : variants) {
    spec.rpm = [](double t) { return 1800.0 + 2000.0 * t; };
    Rig g = rig(spec);
    const int n = g.sys->size();
    std::vector<double> y(n), f(n), fp(n), fm(n);
    g.sys->initial_state(y.data());
    // Off the holding point: the stator moving, p_D and p_A displaced.
    y[g.sys->state_offset("plant_stator") + 1] = -0.4;
    y[g.sys->state_offset("plant_chamber")] += bar_to_pa(0.7);
    if (spec.options.line_volume > 0) y[g.sys->state_offset("plant_line")] += bar_to_pa(0.3);
    if (spec.options.m1 == M1Mode::kRipple) y[g.sys->state_offset("plant_shaft")] = 0.37;
    const double t = 0.01;
    ASSERT_TRUE(g.sys->rhs(t, y.data(), f.data())) << what;
    Eigen::MatrixXd J(n, n);
    ASSERT_TRUE(g.sys->jacobian(t, y.data(), f.data(), J)) << what;
    for (int j = 0; j < n; ++j) {
      const double h = 1e-6 * std::max(std::abs(y[j]), j == 0 ? 1e-2 : 1.0);
      std::vector<double> a = y, b = y;
      a[j] += h;
      b[j] -= h;
      ASSERT_TRUE(g.sys->rhs(t, a.data(), fp.data()));
      ASSERT_TRUE(g.sys->rhs(t, b.data(), fm.data()));
      for (int i = 0; i < n; ++i) {
        const double fd = (fp[i] - fm[i]) / (2 * h);
        EXPECT_NEAR(J(i, j), fd, 1e-5 * std::abs(fd) + 1e-8 * std::abs(f[i]) / h + 1e-9)
            << what << ": J(" << i << ", " << j << ")";
      }
    }
  }
}

// --- the shaft angle (erratum 5 to 8.16) ---------------------------------------------------

TEST(SimplifiedPlant, RippleFollowsTheIntegratedShaftAngleUnderASpeedRamp) {
  RigSpec r;
  r.options = resistance(0.27);          // p_A 6-18 bar over the ramp: inside the fitted box
  const double n0 = 1000, ramp = 10000;  // rpm, rpm/s: 1000 -> 3000 rpm in 0.2 s
  r.rpm = [=](double t) { return n0 + ramp * t; };
  Rig g = rig(r);
  const double T = 0.2, dt = 2e-5;
  const auto res = run(g, T, dt,
                       {"plant_shaft.phi", "plant_surrogates.m1_star", "plant_surrogates.m1_mean",
                        "plant_surrogates.m1_amplitude"},
                       1e-8, 5e-5);
  std::vector<double> t_zero;  // rising zero crossings of sin(7 phi)
  double prev = 0;
  for (size_t i = 0; i < res.t.size(); ++i) {
    const double t = res.t[i];
    const double phi_exact = 2 * units::kPi / 60 * (n0 * t + 0.5 * ramp * t * t);
    EXPECT_NEAR(res.values[0][i], phi_exact, 1e-6 * (1 + phi_exact)) << "t = " << t;
    const double ripple = (res.values[1][i] - res.values[2][i]) / res.values[3][i];
    EXPECT_NEAR(ripple, std::sin(7 * res.values[0][i]), 1e-9);
    if (i > 0 && prev < 0 && ripple >= 0)
      t_zero.push_back(res.t[i - 1] + dt * (-prev) / (ripple - prev));
    prev = ripple;
  }
  // The ripple frequency is 7 n(t) / 60 throughout the ramp; the printed sin(7 pi n t / 30)
  // would give 7 (n + t dn/dt) / 60, i.e. twice as fast a rise (3000 -> 5000 rpm equivalent).
  ASSERT_GT(t_zero.size(), 40u);  // 233 Hz on average over 0.2 s
  for (size_t k = 1; k < t_zero.size(); ++k) {
    const double tm = 0.5 * (t_zero[k] + t_zero[k - 1]);
    const double f = 1.0 / (t_zero[k] - t_zero[k - 1]), f_expected = 7 * (n0 + ramp * tm) / 60;
    EXPECT_NEAR(f, f_expected, 2e-3 * f_expected) << "t = " << tm;
  }
}

// --- the sign of M_1 across 6.1, 8.14 and the surrogates ------------------------------------

// beta(t) of the full model (free stator, p_D(t) given) at 1500 rpm, 5.2 bar, 80 % displacement.
std::vector<double> full_model_beta(double p_d_bar, double dp_bar, double t_step,
                                    const std::vector<double>& times) {
  nlohmann::json j =
      read_json_file(std::string(VDVP_SOURCE_DIR) + "/studies/cases/table2.json", "case");
  j["pump"] = kPumpFile;
  j["operating_point"]["displacement_fraction"] = 0.8;
  j["model"]["stator"] = {{"mode", "free"},
                          {"p_D_bar",
                           {{0.0, p_d_bar},
                            {t_step, p_d_bar},
                            {t_step + 1e-6, p_d_bar + dp_bar},
                            {1.0, p_d_bar + dp_bar}}}};
  const engine::Case c = engine::parse_case(j, "sign test", VDVP_SOURCE_DIR);
  engine::FullPumpModel m(c, engine::build_geometry_tables(c),
                          engine::build_area_table(*c.pump, c.run.tables));
  engine::TransientOptions o;
  o.t_end = times.back();
  o.dt_out = 1e-5;
  o.outputs = {"stator.beta"};
  o.ode.rtol = 1e-7;
  o.ode.max_step = 1e-5;
  const auto r = engine::run_transient(m.system(), o);
  std::vector<double> out;
  for (double t : times) {
    const size_t i = static_cast<size_t>(std::lround(t / o.dt_out));
    EXPECT_NEAR(r.t.at(i), t, 1e-9);
    out.push_back(r.values[0].at(i));
  }
  return out;
}

TEST(SimplifiedPlant, MovesTheStatorAsTheFullModelAfterAControlPressureStep) {
  const double beta = deg_to_rad(0.8 * 5.6), dp = 1.0;  // bar
  // Simplified plant: two runs from the holding point, one with p_D stepped by +dp at t = 0;
  // the hold valve keeps each p_D constant. 5.2 bar at the surrogate's Q_A*: the Table 2 load.
  const double q = surrogates().q_a(rpm_to_rad_per_s(1500), bar_to_pa(5.2), beta);
  RigSpec r;
  r.options.load = PlantLoad::kResistance;
  r.options.r_line = bar_to_pa(5.2) / q;
  r.beta = beta;
  const std::vector<double> times = {2e-4, 5e-4, 1e-3};
  std::vector<double> simple;
  {
    Rig base = rig(r);
    r.dp_d = bar_to_pa(dp);
    Rig step = rig(r);
    const auto a = run(base, 1e-3, 1e-4, {base.s.beta}, 1e-9, 1e-5);
    const auto b = run(step, 1e-3, 1e-4, {step.s.beta}, 1e-9, 1e-5);
    for (double t : times) {
      const size_t i = static_cast<size_t>(std::lround(t / 1e-4));
      simple.push_back(b.values[0][i] - a.values[0][i]);
    }
  }
  // Full model: the same step 5 ms after the start (past its start-up), against a run without.
  const PlantSteadyState ss =
      plant_steady_state(params(r.options), rpm_to_rad_per_s(1500), beta, 0, 0);
  const double p_hold = units::pa_to_bar(ss.p_d_gauge), t0 = 5e-3;
  std::vector<double> at;
  for (double t : times) at.push_back(t0 + t);
  const auto full0 = full_model_beta(p_hold, 0.0, t0, at);
  const auto full1 = full_model_beta(p_hold, dp, t0, at);
  // tau_RC < 0: more control pressure decreases beta, in both models, by a similar amount.
  ASSERT_LT(pump()->adjustment.tau_rc, 0.0);
  for (size_t k = 0; k < times.size(); ++k) {
    const double d_full = full1[k] - full0[k], d_simple = simple[k];
    std::printf("[ sign ] %.1f ms after +%.0f bar: dbeta simplified %.4g rad, full %.4g rad\n",
                1e3 * times[k], dp, d_simple, d_full);
    EXPECT_LT(d_simple, 0.0) << "t = " << times[k];
    EXPECT_LT(d_full, 0.0) << "t = " << times[k];
    EXPECT_NEAR(d_simple / d_full, 1.0, 0.15)
        << "t = " << times[k] << ": simplified " << d_simple << " rad, full " << d_full << " rad";
  }
  // And the size the overdamped stator (6.1) gives: tau_RC dp / C_S (t - I_S/C_S (1 - e^..)).
  const auto& a = pump()->adjustment;
  const double v = a.tau_rc * bar_to_pa(dp) / a.C_S, tc = a.I_S / a.C_S;
  const double expect_1ms = v * (1e-3 - tc * (1 - std::exp(-1e-3 / tc)));
  EXPECT_NEAR(simple.back() / expect_1ms, 1.0, 0.1);
}

// The M_1 sign itself: the control pressure that holds the stator by (8.2) with the surrogate's
// M_1M in the engine's sign (as the plant's steady state takes it, at the full model's 5.2 bar
// outlet) holds the full model's stator too. With M_1 taken the
// other way round (8.14's printed -M_1^* added as +), p_D would be off by 2 M_1M / tau_RC (about
// 0.7 bar here) and the full model's stator would creep about 1 deg within 30 ms.
TEST(SimplifiedPlant, TheHoldingPressureFromTheSurrogatesHoldsTheFullModelsStator) {
  const double beta = deg_to_rad(0.8 * 5.6);
  const double m1 = surrogates().m1_mean(rpm_to_rad_per_s(1500), bar_to_pa(5.2), beta);
  const auto& a = pump()->adjustment;
  const double p_hold = engine::holding_pressure(a, engine::spring_moment(a, beta), m1);
  const double p_flipped = engine::holding_pressure(a, engine::spring_moment(a, beta), -m1);
  ASSERT_GT(std::abs(p_hold - p_flipped), bar_to_pa(0.5));
  // The last 7/rev period (1500 rpm: 5.71 ms) of 30 ms at the holding pressure.
  std::vector<double> times;
  const double period = 60.0 / (1500 * 7);
  for (int k = 0; k <= 100; ++k) times.push_back(0.03 - period + period * k / 100.0);
  for (double& t : times) t = std::round(t / 1e-5) * 1e-5;
  const auto b = full_model_beta(units::pa_to_bar(p_hold), 0.0, 0.5, times);
  double mean = 0;
  for (double v : b) mean += v / static_cast<double>(b.size());
  EXPECT_NEAR(units::rad_to_deg(mean), units::rad_to_deg(beta), 0.15)
      << "holding p_D " << units::pa_to_bar(p_hold) << " bar";
}

// --- the box and the refusals --------------------------------------------------------------

TEST(SimplifiedPlant, ReportsWhenTheStateLeavesTheSurrogatesBox) {
  RigSpec r;
  r.options = resistance(0.25);
  Rig g = rig(r);
  const SurrogateBox box(g.p.surrogates, g.p.surrogate_source);
  EXPECT_EQ(box.violation(rpm_to_rad_per_s(1500), bar_to_pa(8), deg_to_rad(3)), "");
  EXPECT_NE(box.violation(rpm_to_rad_per_s(7000), bar_to_pa(8), deg_to_rad(3)).find("speed"),
            std::string::npos);
  EXPECT_NE(box.violation(rpm_to_rad_per_s(1500), bar_to_pa(25), deg_to_rad(3)).find("p_A"),
            std::string::npos);
  EXPECT_NE(box.violation(rpm_to_rad_per_s(1500), bar_to_pa(8), deg_to_rad(0.5)).find("beta"),
            std::string::npos);
  // beta on the stop, a hair past beta_max, is inside (the margin).
  EXPECT_EQ(box.violation(rpm_to_rad_per_s(1500), bar_to_pa(8), deg_to_rad(5.62)), "");
  // The check after an observation names the file, the time and the state.
  std::vector<double> y(g.sys->size());
  g.sys->initial_state(y.data());
  ASSERT_TRUE(g.sys->observe(0.0, y.data()));
  check_plant_state(*g.sys, g.s, g.in, g.p, box, 0.0);  // inside
  y[g.sys->state_offset("plant_stator")] = deg_to_rad(0.3);
  ASSERT_TRUE(g.sys->observe(12.5, y.data()));
  const std::string e =
      test_support::error_of([&] { check_plant_state(*g.sys, g.s, g.in, g.p, box, 12.5); });
  EXPECT_NE(e.find(kSurrogateFile), std::string::npos) << e;
  EXPECT_NE(e.find("t = 12.5 s"), std::string::npos) << e;
  EXPECT_NE(e.find("beta = 0.3 deg"), std::string::npos) << e;
  EXPECT_NE(e.find("p_A = "), std::string::npos) << e;  // p_A falls out with beta at this load
}

TEST(SimplifiedPlant, AFlowDemandWithoutALineVolumeIsReported) {
  RigSpec r;
  r.options.load = PlantLoad::kCycle;
  r.load_b = 3e8;
  r.q_demand = units::lpm_to_m3_per_s(20);
  Rig g = rig(r);
  std::vector<double> y(g.sys->size());
  g.sys->initial_state(y.data());
  ASSERT_TRUE(g.sys->observe(3.0, y.data()));
  const SurrogateBox box(g.p.surrogates, g.p.surrogate_source);
  const std::string e =
      test_support::error_of([&] { check_plant_state(*g.sys, g.s, g.in, g.p, box, 3.0); });
  EXPECT_NE(e.find("line_volume_cc"), std::string::npos) << e;
  EXPECT_NE(e.find("20 L/min"), std::string::npos) << e;
}

TEST(SimplifiedPlant, WithALineVolumeAFlowDemandSetsThePressure) {
  // A flow sink taking 90 % of what the pump delivers: the line fills, V / K_mix p_A' =
  // Q_A* - q_demand, whatever the pressure.
  RigSpec r;
  r.options.load = PlantLoad::kCycle;
  r.options.line_volume = units::cc_to_m3(100);
  r.load_b = bar_to_pa(5.0) / units::lpm_to_m3_per_s(30);
  Rig g0 = rig(r);  // the initial state at the a, b load: about 5 bar
  r.q_demand = 0.9 * g0.p.surrogates.q_a(rpm_to_rad_per_s(1500), g0.p.p_a0_gauge, r.beta);
  Rig g = rig(r);
  const double dt = 1e-5;
  const auto res = run(g, 1e-3, dt, {g.s.p_a_gauge, g.s.q_a, "plant_line.q_load"}, 1e-10);
  engine::Case fc;
  fc.pump = pump();
  fc.op.temperature_C = g.p.temperature_C;
  fc.op.air_fraction = g.p.air_fraction;
  const engine::CaseFluid fluid = engine::case_fluid(fc);
  for (size_t i = 1; i + 1 < res.t.size(); ++i) {
    EXPECT_DOUBLE_EQ(res.values[2][i], r.q_demand);
    const double p = res.values[0][i],
                 rate = (res.values[0][i + 1] - res.values[0][i - 1]) / (2 * dt);
    const double expect =
        fluid.k_mix(p + kAtmosphere) / r.options.line_volume * (res.values[1][i] - r.q_demand);
    EXPECT_NEAR(rate, expect, 1e-3 * std::abs(expect)) << "t = " << res.t[i];
  }
  // K_mix is about 19 MPa at 4.7 bar with 3 % air: 100 cc fill at about 9 bar/s.
  EXPECT_GT(res.values[0].back(), res.values[0].front() + bar_to_pa(0.05));
}

TEST(SimplifiedPlant, RefusesBadOptionsAndStates) {
  auto err = [](const std::function<void(RigSpec&)>& f) {
    RigSpec r;
    r.options = resistance(0.25);
    f(r);
    return test_support::error_of([&] { rig(r); });
  };
  EXPECT_NE(err([](RigSpec& r) { r.options.r_line = 0; }).find("R_Line"), std::string::npos);
  EXPECT_NE(err([](RigSpec& r) { r.options.line_volume = -1e-6; }).find("line_volume"),
            std::string::npos);
  EXPECT_NE(err([](RigSpec& r) { r.beta = deg_to_rad(7); }).find("initial beta"),
            std::string::npos);
  // A load from the cycle without its signals.
  SimplifiedPlantParams p = params(PlantOptions{});
  p.beta0 = deg_to_rad(3);
  engine::SystemBuilder b("plant test");
  PlantInputs in;
  in.load_a = "";
  EXPECT_NE(test_support::error_of([&] { add_simplified_plant(b, p, in); }).find("load_a"),
            std::string::npos);
}

// A polynomial file in the plant's variables but of orders other than 8.17-8.19.
engine::PlantSurrogates other_spec() {
  auto model = [](const std::string& name, const std::string& unit, double c0) {
    engine::PolynomialSpec s;
    s.name = name;
    s.response = name;
    s.response_unit = unit;
    s.variables = {{"speed_rpm", "rpm", 2}, {"p_out_bar", "bar", 1}, {"beta_deg", "deg", 2}};
    engine::PolynomialModel m(s, {{0, 0, 0}, {1, 0, 0}, {0, 1, 1}}, {3050.0, 11.5, 3.36},
                              {2450.0, 6.5, 2.24}, {c0, 3.0, -1.0}, name);
    m.box_min = {600, 5, 1.12};
    m.box_max = {5500, 18, 5.6};
    return m;
  };
  engine::SurrogateModel s;
  s.set_source("other.json");
  s.add(model("m1_mean", "N m", -3.0));
  s.add(model("m1_amplitude", "N m", 4.0));
  s.add(model("q_a", "L/min", 30.0));
  return engine::PlantSurrogates(s);
}

TEST(SimplifiedPlant, RefusesSurrogatesOfAnotherSpecOrPump) {
  const std::string e1 = test_support::error_of(
      [&] { check_surrogates_for_pump(other_spec(), *pump(), "other.json"); });
  EXPECT_NE(e1.find("other.json"), std::string::npos) << e1;
  EXPECT_NE(e1.find("another polynomial spec"), std::string::npos) << e1;
  // The reference surrogates on a pump with a shorter travel or a larger displacement.
  engine::Pump shorter = *pump();
  shorter.geometry.beta_max = deg_to_rad(4.5);
  const std::string e2 =
      test_support::error_of([&] { check_surrogates_for_pump(surrogates(), shorter, "ref.json"); });
  EXPECT_NE(e2.find("ref.json"), std::string::npos) << e2;
  EXPECT_NE(e2.find("another pump"), std::string::npos) << e2;
  engine::Pump bigger = *pump();
  bigger.geometry.H *= 1.6;
  const std::string e3 =
      test_support::error_of([&] { check_surrogates_for_pump(surrogates(), bigger, "ref.json"); });
  EXPECT_NE(e3.find("geometric flow"), std::string::npos) << e3;
  // Through add_simplified_plant too.
  SimplifiedPlantParams p = params(resistance(0.25));
  p.pump = std::make_shared<const engine::Pump>(bigger);
  p.beta0 = deg_to_rad(3);
  engine::SystemBuilder b("plant test");
  EXPECT_NE(test_support::error_of([&] {
              add_simplified_plant(b, p, PlantInputs{});
            }).find(kSurrogateFile),
            std::string::npos);
}

// --- the ripple: tolerances and the harmonic mode ----------------------------------------

// Least squares of x(t) on 1, t, sin(7 phi), cos(7 phi) over samples [i0, end): mean at the
// window's centre and the 7/rev amplitude.
struct RippleFit {
  double mean = 0, amplitude = 0;
};
RippleFit fit_ripple(const std::vector<double>& t, const std::vector<double>& phi,
                     const std::vector<double>& x, size_t i0) {
  const size_t n = t.size() - i0;
  Eigen::MatrixXd A(n, 4);
  Eigen::VectorXd y(n);
  const double tc = 0.5 * (t[i0] + t.back());
  for (size_t i = 0; i < n; ++i) {
    A(i, 0) = 1.0;
    A(i, 1) = t[i0 + i] - tc;
    A(i, 2) = std::sin(7 * phi[i0 + i]);
    A(i, 3) = std::cos(7 * phi[i0 + i]);
    y(i) = x[i0 + i];
  }
  const Eigen::Vector4d c = A.colPivHouseholderQr().solve(y);
  return {c(0), std::hypot(c(2), c(3))};
}

TEST(SimplifiedPlant, StepsTheRippleWithTolerancesScaledToItsAmplitude) {
  PlantOptions o;
  SimplifiedPlantParams p = params(o);
  const PlantTolerances t = plant_tolerances(p);
  // Stepped: kRippleShare of the smallest ripple over the box, never tighter than the engine's.
  EXPECT_GE(t.beta_dot, 1e-4);
  EXPECT_GE(t.beta, 1e-7);
  EXPECT_GE(t.p_d, 5.0);
  std::printf("[ tol ] stepped ripple: beta %.3g rad, beta' %.3g rad/s, p_D %.3g Pa\n", t.beta,
              t.beta_dot, t.p_d);
  p.options.m1 = M1Mode::kMeanOnly;
  const PlantTolerances m = plant_tolerances(p);
  EXPECT_EQ(m.beta, 1e-7);
  EXPECT_EQ(m.beta_dot, 1e-4);
  EXPECT_EQ(m.p_d, 5.0);
  p.options.m1 = M1Mode::kRipple;
  p.options.atol_scale = 0.01;
  const PlantTolerances s = plant_tolerances(p);
  EXPECT_DOUBLE_EQ(s.beta_dot, 0.01 * t.beta_dot);
  EXPECT_DOUBLE_EQ(s.p_d, 0.01 * t.p_d);

  // Accuracy: a 1000 -> 2000 rpm ramp with p_D held, at the duty runner's rtol (1e-6) against
  // a 100x tighter run (rtol 1e-8, every plant atol / 100). The mean (least squares over the
  // last 40 ms) and the 7/rev amplitude of beta and p_A agree within 1e-4 of the mean and 1 % of
  // the amplitude.
  RippleFit f[2][2];
  for (int pass = 0; pass < 2; ++pass) {
    RigSpec r;
    r.options = resistance(0.27);
    r.options.atol_scale = pass == 0 ? 1.0 : 0.01;
    r.rpm = [](double tt) { return 1000.0 + 5000.0 * tt; };
    Rig g = rig(r);
    const auto res =
        run(g, 0.2, 1e-5, {"plant_shaft.phi", g.s.beta, g.s.p_a_gauge}, pass == 0 ? 1e-6 : 1e-8);
    const size_t i0 = res.t.size() - 4000;
    for (int k = 0; k < 2; ++k)
      f[pass][k] = fit_ripple(res.t, res.values[0], res.values[1 + k], i0);
    std::printf("[ tol ] %s: %ld steps; beta %.6g +- %.4g rad, p_A %.6g +- %.4g Pa\n",
                pass == 0 ? "rtol 1e-6, scaled atol" : "100x tighter", res.solver.steps,
                f[pass][0].mean, f[pass][0].amplitude, f[pass][1].mean, f[pass][1].amplitude);
  }
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(f[0][k].mean, f[1][k].mean, 1e-4 * std::abs(f[1][k].mean)) << k;
    EXPECT_NEAR(f[0][k].amplitude, f[1][k].amplitude, 0.01 * f[1][k].amplitude) << k;
    EXPECT_GT(f[1][k].amplitude, 0.0);
  }
}

TEST(SimplifiedPlant, TheHarmonicRippleMatchesTheSteppedRipple) {
  // The chamber closed (Q_D = 0: its oil holds the stator), a resistance load, at operating
  // points of the shipped cycle (cruise; the set-point step; the launch). Stepped: the ripple
  // integrated (rtol 1e-8) for 0.3 s (the slow mode, C_S / k ~ 80 ms, decays from the start at
  // rest) and fitted over the last 20 periods. Harmonic: the mean motion integrated and the
  // analytic amplitudes. Measured: means within 1.3 % (beta, p_A) and 1.9 % (p_D gauge), largest
  // at 2000 rpm where p_D (1.6 bar gauge) swings by 0.9 bar: the ripple's rectification through
  // K_mix(p_D) is what the harmonic mode leaves out; amplitudes within 2.5 %. Asserted: 1.5 %,
  // 2.5 %, 3 %.
  struct Point {
    double rpm, beta_deg, r_bar_per_lpm;
  };
  for (const Point& pt : {Point{5000, 2.3, 0.1}, Point{2000, 3.0, 0.4}, Point{1500, 4.0, 0.25}}) {
    const double T = 0.3, dt = 1e-5;
    RigSpec r;
    r.options = resistance(pt.r_bar_per_lpm);
    r.rpm = [&](double) { return pt.rpm; };
    r.beta = deg_to_rad(pt.beta_deg);
    r.hold = false;
    Rig st = rig(r);
    const auto a =
        run(st, T, dt, {"plant_shaft.phi", st.s.beta, st.s.p_d_gauge, st.s.p_a_gauge}, 1e-8);
    const size_t i0 = a.t.size() - static_cast<size_t>(20 * (60.0 / pt.rpm / 7) / dt);
    RippleFit fs[3];
    for (int k = 0; k < 3; ++k) fs[k] = fit_ripple(a.t, a.values[0], a.values[1 + k], i0);

    r.options.ripple = RippleMode::kHarmonic;
    Rig hm = rig(r);
    const RippleSignals rs = ripple_signals(hm.p);
    ASSERT_FALSE(rs.beta_amplitude.empty());
    const auto b = run(hm, T, dt,
                       {hm.s.beta, hm.s.p_d_gauge, hm.s.p_a_gauge, rs.beta_amplitude,
                        rs.p_d_amplitude, rs.p_a_amplitude, rs.beta, "plant_shaft.phi"},
                       1e-8);
    const size_t last = b.t.size() - 1;
    const char* what[3] = {"beta", "p_D", "p_A"};
    const double mean_tol[3] = {1.5e-2, 2.5e-2, 1.5e-2};
    for (int k = 0; k < 3; ++k) {
      const double m = b.values[k][last], amp = b.values[3 + k][last];
      std::printf(
          "[ harmonic ] %.0f rpm: %s mean %.6g, stepped %.6g (%+.3f %%); amplitude %.4g, "
          "stepped %.4g (%+.2f %%)\n",
          pt.rpm, what[k], m, fs[k].mean, 100 * (m / fs[k].mean - 1), amp, fs[k].amplitude,
          100 * (amp / fs[k].amplitude - 1));
      EXPECT_NEAR(m, fs[k].mean, mean_tol[k] * std::abs(fs[k].mean)) << what[k] << pt.rpm;
      EXPECT_NEAR(amp, fs[k].amplitude, 0.03 * fs[k].amplitude) << what[k] << pt.rpm;
    }
    // The superposed beta is the mean plus the amplitude at 7 phi, and the run took far fewer
    // steps than the stepped ripple.
    const RippleFit fh = fit_ripple(b.t, b.values[7], b.values[6], i0);
    EXPECT_NEAR(fh.amplitude, b.values[3][last], 0.02 * b.values[3][last]);
    EXPECT_LT(b.solver.steps * 10, a.solver.steps);
    std::printf("[ harmonic ] %.0f rpm: steps stepped %ld, harmonic %ld\n", pt.rpm, a.solver.steps,
                b.solver.steps);
  }
}

// --- what a second of plant costs ----------------------------------------------------------

TEST(SimplifiedPlant, OneSecondOfPlantWithAndWithoutTheRipple) {
  // A 1000 -> 3000 rpm ramp with p_D held, p_A solved from 8.15 or behind 20 cc: the integrator
  // resolves the 7/rev ripple (117-350 Hz) or, mean only, just the slow motion. Wall times are
  // printed for the report (not asserted: the machine is shared); step counts are deterministic.
  for (double rtol : {1e-6, 1e-4})
    for (double volume_cc : {0.0, 20.0}) {
      long steps[2];
      for (int mode = 0; mode < 2; ++mode) {
        RigSpec r;
        r.options = resistance(0.27);  // 6-18 bar over the ramp: inside the fitted box
        r.options.line_volume = units::cc_to_m3(volume_cc);
        r.options.m1 = mode == 0 ? M1Mode::kRipple : M1Mode::kMeanOnly;
        r.rpm = [](double t) { return 1000.0 + 2000.0 * t; };
        Rig g = rig(r);
        const auto t0 = std::chrono::steady_clock::now();
        const std::clock_t c0 = std::clock();
        const auto res = run(g, 1.0, 1e-3, {g.s.beta, g.s.p_a_gauge}, rtol);
        const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        steps[mode] = res.solver.steps;
        std::printf(
            "[ plant ] 1 s, rtol %.0e, %s, %s: %.4f s cpu (%.0fx real time), %.4f s wall, %ld "
            "steps, %ld rhs, %ld jac\n",
            rtol, volume_cc > 0 ? "line 20 cc" : "8.15 solved", mode == 0 ? "ripple" : "mean only",
            cpu, 1.0 / cpu, wall, res.solver.steps, res.solver.rhs_evals, res.solver.jac_evals);
        EXPECT_FALSE(res.terminated);
      }
      EXPECT_LT(steps[1] * 5, steps[0]) << rtol;  // without the ripple far fewer steps
    }
}

}  // namespace
}  // namespace vdvp::control

// The ODE right-hand side of the full model: analytic Jacobian against finite differences, and
// the adjustment-system targets of DESIGN.md (stator natural frequency and step response).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "engine/full_model.hpp"
#include "engine/io/case_io.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/pump_components.hpp"
#include "engine/simulate.hpp"
#include "engine/stator.hpp"
#include "tests/engine/fixtures.hpp"

namespace vdvp::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

using testing::table2_json;

// Table 2 at 60 % displacement with a free stator driven by a constant control flow.
nlohmann::json free_stator_json() {
  nlohmann::json j = table2_json();
  j["operating_point"]["displacement_fraction"] = 0.6;
  j["model"]["stator"] = {
      {"mode", "free"}, {"Q_D_lpm", {{0.0, 0.5}, {1.0, 0.5}}}, {"p_D0_bar", 3.0}};
  return j;
}

// Integrates the full model of c from its initial state to each fraction of a revolution and
// calls check(model, t, y, f, J) with the reached state, f and the analytic Jacobian there.
template <class Check>
void at_reached_states(const Case& c, std::initializer_list<double> fractions, Check check) {
  FullPumpModel m(c, build_geometry_tables(c), build_area_table(*c.pump, c.run.tables));
  const int n = m.size();
  solvers::OdeOptions o;
  o.atol = m.abs_tolerances();
  solvers::CvodeIntegrator cv(m, o);
  std::vector<double> y(n), f(n);
  m.initial_state(y.data());
  cv.reset(0, y.data());
  const double T = 2 * std::numbers::pi / c.op.omega;
  for (double frac : fractions) {
    cv.step_to(frac * T);
    const double t = cv.time();
    std::copy(cv.state(), cv.state() + n, y.begin());
    ASSERT_TRUE(m.rhs(t, y.data(), f.data()));
    Eigen::MatrixXd J(n, n);
    ASSERT_TRUE(m.jacobian(t, y.data(), f.data(), J));
    check(m, t, y, f, J);
  }
}

// Runs a little, then compares J with central differences of f at the reached state.
void check_jacobian(const Case& c) {
  at_reached_states(c, {0.37, 0.61, 1.23},
                    [](FullPumpModel& m, double t, const std::vector<double>& y,
                       const std::vector<double>&, const Eigen::MatrixXd& J) {
                      const int n = m.size();
                      const std::vector<std::string> units = m.system().state_units();
                      std::vector<double> fp(n), fm(n);
                      for (int j = 0; j < n; ++j) {
                        std::vector<double> yp = y, ym = y;
                        // The DC and port masses by 1e-9 relative (1.5 Pa in oil), the rest
                        // relatively.
                        const double h = units[j] == "m^3" ? 1e-9 * std::max(std::abs(y[j]), 1e-9)
                                                           : 1e-6 * std::max(1.0, std::abs(y[j]));
                        yp[j] += h;
                        ym[j] -= h;
                        m.rhs(t, yp.data(), fp.data());
                        m.rhs(t, ym.data(), fm.data());
                        for (int i = 0; i < n; ++i) {
                          const double fd = (fp[i] - fm[i]) / (2 * h);
                          const double scale = std::abs(fd) + std::abs(J(i, j)) +
                                               1e-6 * (std::abs(J.col(j).maxCoeff()) + 1);
                          EXPECT_NEAR(J(i, j), fd, 2e-3 * scale)
                              << "d f" << i << " / d y" << j << " at t = " << t;
                        }
                      }
                    });
}

// Why the mass balance is exact: the volumes' masses plus the mass delivered, less the mass drawn
// and made up, have a zero rate (c^T f = 0), and every column of the Jacobian sums to zero under
// the same weights (c^T J = 0), so each Newton iterate of every step keeps the sum: c^T (I - gamma
// J) = c^T. Upstream-density orifices; with the text's form the rate is not zero.
TEST(FullModel, TheMassBalanceIsALinearInvariantOfTheRightHandSideAndTheJacobian) {
  for (const bool free : {false, true}) {
    const Case c = parse_case(free ? free_stator_json() : table2_json(), "test", VDVP_SOURCE_DIR);
    at_reached_states(
        c, {0.21, 0.37, 0.61, 0.9, 1.23},
        [](FullPumpModel& m, double t, const std::vector<double>&, const std::vector<double>& f,
           const Eigen::MatrixXd& J) {
          const auto& dc = static_cast<const DisplacementChambers&>(m.system().component("dc"));
          const int n = m.size();
          std::vector<double> w(n, 0.0);
          for (int i = 0; i < m.n_dc() + 2; ++i) w[i] = 1;
          w[dc.i_mass_out()] = 1;
          w[dc.i_mass_in()] = -1;
          w[dc.i_mass_floor()] = -1;
          double sum = 0, size = 0;
          for (int i = 0; i < n; ++i) sum += w[i] * f[i], size += std::abs(w[i] * f[i]);
          EXPECT_NEAR(sum, 0.0, 1e-13 * size) << "c^T f at t = " << t;
          for (int k = 0; k < n; ++k) {
            double s = 0, a = 0;
            for (int i = 0; i < n; ++i) s += w[i] * J(i, k), a += std::abs(w[i] * J(i, k));
            // The chambers' own columns are analytic; the stator's reach them through beta, which
            // the composer differentiates (to ~1e-8).
            const double tol = k < dc.num_states() ? 1e-12 : 1e-6;
            EXPECT_NEAR(s, 0.0, tol * a + 1e-300) << "c^T J column " << k << " at t = " << t;
          }
        });
  }
}

TEST(FullModel, JacobianMatchesFiniteDifferencesLocked) {
  check_jacobian(parse_case(table2_json(), "test", VDVP_SOURCE_DIR));
}

TEST(FullModel, JacobianMatchesFiniteDifferencesFreeStator) {
  check_jacobian(parse_case(free_stator_json(), "test", VDVP_SOURCE_DIR));
}

// The text's orifice form (one volume flow on both sides) keeps its own Jacobian; the default
// (upstream density) is checked above.
TEST(FullModel, JacobianMatchesFiniteDifferencesTextOrificeDensity) {
  nlohmann::json j = table2_json();
  j["operating_point"]["displacement_fraction"] = 0.3;  // backflows through both ports
  j["model"]["solver"] = {{"orifice_density", "text"}};
  check_jacobian(parse_case(j, "test", VDVP_SOURCE_DIR));
}

// Sec. 6.4 / Eq. 8.21: 78.8-87.2 Hz over the beta range.
TEST(FullModel, StatorNaturalFrequencyRange) {
  const Pump p = load_pump(std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json");
  double lo = 1e9, hi = 0;
  for (double b = 0; b <= p.geometry.beta_max + 1e-12; b += p.geometry.beta_max / 100) {
    lo = std::min(lo, natural_frequency_hz(p.adjustment, b));
    hi = std::max(hi, natural_frequency_hz(p.adjustment, b));
  }
  EXPECT_GE(lo, 78.8 - 0.05);
  EXPECT_NEAR(lo, 78.8, 0.1);
  EXPECT_LE(hi, 87.2);
  EXPECT_GT(hi, 86.5);
}

// Sec. 6.4: overdamped, 10-90 % rise time < 74 ms for a step in control pressure, with the full
// model supplying M_1 (Circuit 2 of Sec. 6.1: p_D imposed by an external valve).
TEST(FullModel, StatorStepResponseOverdampedAndFast) {
  nlohmann::json j = table2_json();
  const double t_step = 0.02;
  j["model"]["stator"] = {
      {"mode", "free"}, {"p_D_bar", {{0.0, 0.0}, {t_step, 0.0}, {t_step + 1e-4, 3.5}, {1.0, 3.5}}}};
  j["model"]["run"] = {{"duration_s", 0.3}};
  const Case c = parse_case(j, "test", VDVP_SOURCE_DIR);
  SimulateOptions opt;
  opt.keep_timeseries = true;
  const SimulationResult r = simulate(c, opt);
  ASSERT_FALSE(r.timeseries.empty());
  const double b0 = r.timeseries.front().beta;
  // The final value: average over the last 20 ms (M_1 ripple makes beta ripple slightly).
  double b_end = 0;
  int n_end = 0;
  for (const auto& o : r.timeseries)
    if (o.t > 0.28) b_end += o.beta, ++n_end;
  b_end /= n_end;
  EXPECT_NEAR(b0, c.pump->geometry.beta_max, 0.05 * kDeg);  // the spring holds it at the stop
  ASSERT_LT(b_end, b0 - 1.0 * kDeg);                        // it moved substantially
  double t10 = -1, t90 = -1, b_min = 1e9;
  for (const auto& o : r.timeseries) {
    const double frac = (b0 - o.beta) / (b0 - b_end);
    if (t10 < 0 && frac >= 0.1) t10 = o.t;
    if (t90 < 0 && frac >= 0.9) t90 = o.t;
    b_min = std::min(b_min, o.beta);
  }
  ASSERT_GT(t10, t_step);
  ASSERT_GT(t90, t10);
  EXPECT_LT(t90 - t10, 0.074);
  // Overdamped: no overshoot beyond the final value (allowing the M_1 ripple).
  EXPECT_GT(b_min, b_end - 0.02 * (b0 - b_end));
}

TEST(FullModel, DominantHarmonic) {
  std::vector<double> x(720);
  for (int i = 0; i < 720; ++i)
    x[i] = 3 + std::sin(2 * std::numbers::pi * 7 * i / 720.0) +
           0.3 * std::cos(2 * std::numbers::pi * 14 * i / 720.0);
  EXPECT_EQ(dominant_harmonic(x), 7);
}

}  // namespace
}  // namespace vdvp::engine

// The surrogates as a component of a composed system: its outputs are PlantSurrogates' in SI,
// and the composer's chain-rule Jacobian through it matches differences of the whole system.
#include <gtest/gtest.h>

#include <cmath>

#include "common/units.hpp"
#include "engine/surrogate_maps.hpp"
#include "engine/system.hpp"

namespace vdvp::engine {
namespace {

PolynomialModel model(const std::string& name, const std::string& unit, double c0) {
  PolynomialSpec s;
  s.name = name;
  s.response = name;
  s.response_unit = unit;
  s.variables = {{"speed_rpm", "rpm", 2}, {"p_out_bar", "bar", 1}, {"beta_deg", "deg", 2}};
  return PolynomialModel(s, {{0, 0, 0}, {1, 0, 0}, {0, 1, 1}, {2, 0, 2}}, {2000.0, 10.0, 3.0},
                         {1000.0, 8.0, 2.5}, {c0, 3.0, -1.0, 0.5}, name);
}

PlantSurrogates maps() {
  SurrogateModel s;
  s.set_source("coeffs.json");
  s.add(model("m1_mean", "N m", -3.0));
  s.add(model("m1_amplitude", "N m", 9.0));
  s.add(model("q_a", "L/min", 30.0));
  return PlantSurrogates(s);
}

// A first-order stator stand-in: beta' = (beta_ref - beta) / tau + k M_1*, shaft angle phi' = w.
class Plant final : public Component {
 public:
  Plant() : Component("plant") {
    add_state({"beta", "rad", 1e-9, 0, 0.1, 1e-2});
    add_state({"phi", "rad", 1e-9, -1e9, 1e9, 1.0});
    add_input({"m1_star", "N m", false, 1.0});
    add_output({"omega", "rad/s"});
    add_output({"p_out_gauge", "Pa"});
  }
  void initial_state(double* x) const override {
    x[0] = 0.05;
    x[1] = 0.0;
  }
  bool evaluate_outputs(const Context& c, Scratch*, double* y) const override {
    y[0] = 200.0 + 10.0 * c.x[0];  // a speed that depends on a state, to exercise the chain
    y[1] = 8e5;
    return true;
  }
  bool derivatives(const Context& c, Scratch*, double* f) const override {
    f[0] = (0.06 - c.x[0]) / 0.02 + 1e-3 * c.u[0];
    f[1] = 200.0 + 10.0 * c.x[0];
    return true;
  }
};

std::unique_ptr<System> closed_loop(bool ripple = true) {
  SystemBuilder b("surrogate loop");
  b.add(std::make_unique<Plant>());
  b.add(std::make_unique<SurrogateMaps>("maps", maps(), 7, ripple));
  b.connect("plant.omega", "maps.omega");
  b.connect("plant.p_out_gauge", "maps.p_out_gauge");
  b.connect("plant.beta", "maps.beta");
  if (ripple) b.connect("plant.phi", "maps.phi");
  b.connect("maps.m1_star", "plant.m1_star");
  return b.build();
}

TEST(SurrogateMaps, OutputsArePlantSurrogatesInSi) {
  auto sys = closed_loop();
  const PlantSurrogates m = maps();
  const double y[2] = {0.07, 1.3};
  ASSERT_TRUE(sys->observe(0.0, y));
  const double w = 200.0 + 10.0 * y[0];
  EXPECT_DOUBLE_EQ(sys->value(sys->signal("maps.m1_mean")), m.m1_mean(w, 8e5, y[0]));
  EXPECT_DOUBLE_EQ(sys->value(sys->signal("maps.m1_amplitude")), m.m1_amplitude(w, 8e5, y[0]));
  EXPECT_DOUBLE_EQ(sys->value(sys->signal("maps.q_a")), m.q_a(w, 8e5, y[0]));
  EXPECT_DOUBLE_EQ(sys->value(sys->signal("maps.m1_star")),
                   m.m1_mean(w, 8e5, y[0]) + m.m1_amplitude(w, 8e5, y[0]) * std::sin(7 * y[1]));
  // The file's units: 30 L/min at the centre of the box.
  const double c[2] = {units::deg_to_rad(3.0), 0.0};
  const double wc = units::rpm_to_rad_per_s(2000.0);
  EXPECT_NEAR(units::m3_per_s_to_lpm(m.q_a(wc, units::bar_to_pa(10.0), c[0])), 30.0, 1e-9);
}

// Without the ripple (a plant driven by the mean moment): no phi input, no m1_amplitude output,
// M_1^* = M_1M, the other outputs as with it.
TEST(SurrogateMaps, MeanOnlyHasNoRippleSignals) {
  auto sys = closed_loop(false);
  const PlantSurrogates m = maps();
  const double y[2] = {0.07, 1.3};
  ASSERT_TRUE(sys->observe(0.0, y));
  const double w = 200.0 + 10.0 * y[0];
  EXPECT_FALSE(sys->has_signal("maps.m1_amplitude"));
  EXPECT_EQ(sys->component("maps").input_index("phi"), -1);
  EXPECT_DOUBLE_EQ(sys->value(sys->signal("maps.m1_mean")), m.m1_mean(w, 8e5, y[0]));
  EXPECT_DOUBLE_EQ(sys->value(sys->signal("maps.q_a")), m.q_a(w, 8e5, y[0]));
  EXPECT_DOUBLE_EQ(sys->value(sys->signal("maps.m1_star")), m.m1_mean(w, 8e5, y[0]));
}

void expect_jacobian_matches_differences(std::unique_ptr<System> sys) {
  const int n = sys->size();
  std::vector<double> y = {0.071, 0.9}, f(n), fp(n), fm(n);
  ASSERT_TRUE(sys->rhs(0.0, y.data(), f.data()));
  Eigen::MatrixXd J(n, n);
  ASSERT_TRUE(sys->jacobian(0.0, y.data(), f.data(), J));
  for (int j = 0; j < n; ++j) {
    std::vector<double> a = y, b = y;
    const double h = 1e-7;
    a[j] += h;
    b[j] -= h;
    sys->rhs(0.0, a.data(), fp.data());
    sys->rhs(0.0, b.data(), fm.data());
    for (int i = 0; i < n; ++i)
      EXPECT_NEAR(J(i, j), (fp[i] - fm[i]) / (2 * h), 1e-6 * (1 + std::abs(J(i, j))))
          << "J(" << i << ", " << j << ")";
  }
}

TEST(SurrogateMaps, ChainRuleJacobianThroughTheSurrogates) {
  expect_jacobian_matches_differences(closed_loop());
  expect_jacobian_matches_differences(closed_loop(false));
}

}  // namespace
}  // namespace vdvp::engine

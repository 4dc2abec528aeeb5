// The data sets in fits/data: marked as synthetic, reproducible from their stated generator,
// and fitted back to the dissertation's coefficients.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "fits/leakage.hpp"
#include "fits/spring.hpp"
#include "fits/stator_step.hpp"
#include "fits/synthetic.hpp"

namespace vdvp::fits {
namespace {

const std::string kDir = std::string(VDVP_SOURCE_DIR) + "/fits/data/";

std::string header(const std::string& file) {
  std::ifstream in(kDir + file);
  std::string s, line;
  while (std::getline(in, line) && !line.empty() && line[0] == '#') s += line + "\n";
  return s;
}

void expect_same(const Dataset& file, const Dataset& gen, double rel) {
  ASSERT_EQ(file.rows(), gen.rows());
  for (const auto& name : gen.names)
    for (int r = 0; r < gen.rows(); ++r)
      ASSERT_NEAR(file.column(name)[r], gen.column(name)[r],
                  rel * std::max(1.0, std::abs(gen.column(name)[r])))
          << name << " row " << r;
}

TEST(ShippedData, LeakageIsMarkedReproducibleAndRecoversEq614to619) {
  const auto h = header("leakage_cfd_reconstructed.csv");
  EXPECT_NE(h.find("SYNTHETIC / RECONSTRUCTED"), std::string::npos);
  EXPECT_NE(h.find("--seed 54"), std::string::npos);
  const Dataset d = read_csv(kDir + "leakage_cfd_reconstructed.csv", {"path"});
  expect_same(d, synthetic_leakage(LeakageCoefficients{}, LeakageDesign{}, 54), 1e-9);
  const auto f = fit_leakage(d);
  const LeakageCoefficients t;
  for (double mu = 5.0; mu <= 180.0; mu *= 1.1) {
    EXPECT_NEAR(f.coefficients.c1_of(mu) / t.c1_of(mu), 1.0, 0.02) << mu;
    EXPECT_NEAR(f.coefficients.c2_of(mu) / t.c2_of(mu), 1.0, 0.02) << mu;
  }
  EXPECT_NEAR(f.coefficients.c3, 97.42, 1.0);
  EXPECT_NEAR(f.coefficients.c4, 0.19, 0.02);
  EXPECT_GE(f.pivot.r2_model_mean, 0.999);
}

TEST(ShippedData, SpringPointsAreMarkedAndRecoverEq67) {
  EXPECT_NE(header("spring_rate_points_reconstructed.csv").find("SYNTHETIC / RECONSTRUCTED"),
            std::string::npos);
  const Dataset d = read_csv(kDir + "spring_rate_points_reconstructed.csv");
  const StatorParams s;
  expect_same(d,
              synthetic_spring_points(SpringKind::progressive, eq67_theta(), 25, s.beta_min,
                                      s.beta_max, 0.1, 50),
              1e-9);
  const auto c = fit_spring_points(d);
  EXPECT_NEAR(c.progressive.params[0] * 1e-3, 34.5, 0.2);
  EXPECT_NEAR(c.progressive.params[2], 60.0, 6.0);
  EXPECT_EQ(c.preferred, "progressive");
}

TEST(ShippedData, StepRecordIsMarkedAndRecoversEq67) {
  EXPECT_NE(header("stator_steps_synthetic.csv").find("SYNTHETIC"), std::string::npos);
  const StepRecord r = step_record_from(read_csv(kDir + "stator_steps_synthetic.csv"), 0.0);
  const StatorParams s;
  const auto gen =
      synthetic_step_record(s, SpringKind::progressive, eq67_theta(), shipped_step_program(), 49);
  ASSERT_EQ(r.t.size(), gen.t.size());
  for (size_t i = 0; i < r.t.size(); i += 50) EXPECT_NEAR(r.beta[i], gen.beta[i], 1e-9);
  const auto c = fit_spring_steps({r}, s);
  const auto& p = c.progressive;
  for (int j = 0; j < 4; ++j)
    EXPECT_LT(std::abs(p.params[j] - eq67_theta()[j]), 4 * p.std_errors[j]) << p.names[j];
}

}  // namespace
}  // namespace vdvp::fits

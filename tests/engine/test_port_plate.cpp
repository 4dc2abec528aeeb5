#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "common/error.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/port_plate.hpp"
#include "sample_port_plate.hpp"

namespace vdvp::engine {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// The DESIGN starting geometry: l = L = 41 mm, R = 29 mm, groove tips given at beta_max 5.6 deg.
StatorFrame frame() { return {0.041, 0.041, 0.029, 5.6 * kDeg}; }

using test_support::sample_plate;

// Eq. 3.2-3.6 in vector form, written independently of the implementation: O3(beta), and the
// point of the stator circle seen from O2 at psi.
struct V {
  double x, y;
};
V o3(const StatorFrame& f, double beta) { return {f.L_m * std::cos(beta), f.L_m * std::sin(beta)}; }
V stator_point(const StatorFrame& f, double psi, double beta) {
  const V c = o3(f, beta);
  const double ex = c.x - f.l_m, ey = c.y;  // O2 -> O3
  const double e = std::hypot(ex, ey);
  const double theta = std::atan2(ey, -ex);  // psi convention, Eq. 3.3 via atan2 (errata)
  const double lambda =
      e * std::cos(theta - psi) +
      std::sqrt(f.R_m * f.R_m - e * e * std::sin(theta - psi) * std::sin(theta - psi));  // 3.6
  return {f.l_m - lambda * std::cos(psi), lambda * std::sin(psi)};
}

TEST(CircularOverlap, IntervalsAndWrap) {
  EXPECT_DOUBLE_EQ(circular_overlap(0.1, 0.5, 0.3, 0.9), 0.2);
  EXPECT_DOUBLE_EQ(circular_overlap(0.1, 0.5, 0.6, 0.9), 0.0);
  EXPECT_NEAR(circular_overlap(-0.2, 0.2, 2 * kPi - 0.1, 2 * kPi + 0.3), 0.3, 1e-12);
  EXPECT_NEAR(circular_overlap(6.0, 6.5, 0.0, 1.0), 6.5 - 2 * kPi, 1e-12);
  EXPECT_NEAR(circular_overlap(0.0, 1.0, 4 * kPi + 0.5, 4 * kPi + 2.0), 0.5, 1e-12);
  // Both ends of a nearly full arc.
  EXPECT_NEAR(circular_overlap(0.5, 2 * kPi + 0.4, 0.0, 1.0), 0.9, 1e-12);
  EXPECT_DOUBLE_EQ(circular_overlap(0.3, 0.3, 0.0, 1.0), 0.0);
}

TEST(StatorPointAngle, IdentityAtReference) {
  const StatorFrame f = frame();
  for (double psi : {0.0, 1.0, 3.0, 5.0, 7.0})
    EXPECT_NEAR(stator_point_angle(f, psi, f.beta_ref_rad), psi, 1e-12);
}

// The rotated point, computed directly (rotate P_ref about O1), is on the stator circle at beta
// and is seen from O2 at the returned angle.
TEST(StatorPointAngle, MatchesDirectRigidRotation) {
  const StatorFrame f = frame();
  for (double psi_ref_deg : {0.0, 45.0, 90.0, 180.0, 270.0, 355.0}) {
    const double psi_ref = psi_ref_deg * kDeg;
    const V p = stator_point(f, psi_ref, f.beta_ref_rad);
    for (double beta_deg : {0.0, 1.12, 2.8, 4.0, 5.6, -1.0}) {
      const double beta = beta_deg * kDeg, d = beta - f.beta_ref_rad;
      const V q{std::cos(d) * p.x - std::sin(d) * p.y, std::sin(d) * p.x + std::cos(d) * p.y};
      const V c = o3(f, beta);
      EXPECT_NEAR(std::hypot(q.x - c.x, q.y - c.y), f.R_m, 1e-12);  // still on the stator
      const double psi = stator_point_angle(f, psi_ref, beta);
      EXPECT_LT(std::abs(psi - psi_ref), kPi);
      const V s = stator_point(f, psi, beta);
      EXPECT_NEAR(s.x, q.x, 1e-12) << psi_ref_deg << " " << beta_deg;
      EXPECT_NEAR(s.y, q.y, 1e-12) << psi_ref_deg << " " << beta_deg;
    }
  }
}

// d psi / d beta from the rigid-body velocity v = omega x P (omega = +z, counter-clockwise):
// with d = P - O2 and psi = atan2(d.y, -d.x), dpsi = (d.y v.x - d.x v.y) / |d|^2.
TEST(StatorPointAngle, DirectionOfRigidBodyRotation) {
  const StatorFrame f = frame();
  for (double psi_deg : {0.0, 90.0, 180.0, 270.0, 30.0}) {
    const double psi = psi_deg * kDeg, b = f.beta_ref_rad;
    const V p = stator_point(f, psi, b);
    const V d{p.x - f.l_m, p.y}, v{-p.y, p.x};
    const double predicted = (d.y * v.x - d.x * v.y) / (d.x * d.x + d.y * d.y);
    const double h = 1e-6;
    const double fd =
        (stator_point_angle(f, psi, b + h) - stator_point_angle(f, psi, b - h)) / (2 * h);
    EXPECT_NEAR(fd, predicted, 1e-6 * (1 + std::abs(predicted))) << psi_deg;
  }
  // Seen from O2: at psi = 90 deg the point moves back by ~beta (dpsi/dbeta = -1); at psi = 0
  // (between O1 and O2) it moves forward; at 180 deg (far side) back, by (l + lambda)/lambda.
  const double b = f.beta_ref_rad, db = 1e-3;
  EXPECT_LT(stator_point_angle(f, 90 * kDeg, b + db) - 90 * kDeg, 0.0);
  EXPECT_GT(stator_point_angle(f, 0.0, b + db), 0.0);
  EXPECT_LT(stator_point_angle(f, kPi, b + db) - kPi, -2.0 * db);
}

TEST(PortAreas, ZeroFarFromPortsAndMaxWhenFullyOver) {
  const PortPlate p = sample_plate(false);
  const StatorFrame f = frame();
  const double alpha = 26.65 * kDeg;  // DC 1 of Table 1
  double hp, lp;
  // Between the ports: open interval 281..289 deg, suction ends at 250, delivery starts at 290.
  port_areas(p, f, 285 * kDeg, 5 * kDeg, 0.0, hp, lp);
  EXPECT_EQ(hp, 0.0);
  EXPECT_EQ(lp, 0.0);
  // Fully over the suction kidney: 51.3 deg * 108 mm^2/rad = 96.7 mm^2 > 80 mm^2 throat.
  port_areas(p, f, 180 * kDeg, alpha, 0.0, hp, lp);
  EXPECT_EQ(hp, 0.0);
  EXPECT_DOUBLE_EQ(lp, 80e-6);
  // Fully over the delivery kidney across 0 deg: 51.3 deg * 81 mm^2/rad = 72.5 > 50 mm^2.
  port_areas(p, f, 0.0, alpha, 0.0, hp, lp);
  EXPECT_DOUBLE_EQ(hp, 50e-6);
  EXPECT_EQ(lp, 0.0);
  // Partial overlap, closed form.
  port_areas(p, f, 270 * kDeg, alpha, 0.0, hp, lp);
  const double o = (250 - (270 - 26.65 + 1)) * kDeg;  // open start 244.35 vs suction end 250
  EXPECT_NEAR(o, 5.65 * kDeg, 1e-12);
  EXPECT_NEAR(lp, o * 27e-3 * 4e-3, 1e-15);
  EXPECT_NEAR(hp, o * 27e-3 * 3e-3, 1e-15);  // open end 295.65 vs delivery start 290
  // Vanes thicker than the chamber.
  port_areas(p, f, 180 * kDeg, 0.5 * kDeg, 0.0, hp, lp);
  EXPECT_EQ(lp, 0.0);
}

TEST(PortAreas, PeriodicInPhi) {
  const PortPlate p = sample_plate();
  const StatorFrame f = frame();
  for (double phi_deg = 0; phi_deg < 360; phi_deg += 7.3) {
    double a, b, la, lb;
    port_areas(p, f, phi_deg * kDeg, 25 * kDeg, 3 * kDeg, a, la);
    port_areas(p, f, phi_deg * kDeg + 2 * kPi, 25 * kDeg, 3 * kDeg, b, lb);
    EXPECT_NEAR(a, b, 1e-18);
    EXPECT_NEAR(la, lb, 1e-18);
    port_areas(p, f, phi_deg * kDeg - 4 * kPi, 25 * kDeg, 3 * kDeg, b, lb);
    EXPECT_NEAR(a, b, 1e-18);
    EXPECT_NEAR(la, lb, 1e-18);
  }
}

// A DC approaching the delivery kidney: at beta_ref it meets the groove tip (275 deg) before the
// kidney (290 deg); the groove ramps to its area over 2 deg, then the face area takes over.
TEST(PortAreas, GrooveRampAndMax) {
  const PortPlate p = sample_plate();
  const StatorFrame f = frame();
  const double alpha = 10 * kDeg, b = f.beta_ref_rad;  // open interval = phi -+ 9 deg
  double hp, lp;
  port_areas(p, f, (275 - 9 - 0.5) * kDeg, alpha, b, hp, lp);  // not yet at the tip
  EXPECT_EQ(hp, 0.0);
  port_areas(p, f, (275 - 9 + 1) * kDeg, alpha, b, hp, lp);  // 1 deg over the groove: half
  EXPECT_NEAR(hp, 0.5 * 6.073e-6, 1e-15);
  port_areas(p, f, (275 - 9 + 5) * kDeg, alpha, b, hp, lp);  // fully uncovered groove
  EXPECT_NEAR(hp, 6.073e-6, 1e-15);
  // Over the kidney by 4 deg: face 4 deg * 81 = 5.65 mm^2 < groove; by 10 deg: 14.1 > groove.
  port_areas(p, f, (290 - 9 + 4) * kDeg, alpha, b, hp, lp);
  EXPECT_NEAR(hp, 6.073e-6, 1e-15);
  port_areas(p, f, (290 - 9 + 10) * kDeg, alpha, b, hp, lp);
  EXPECT_NEAR(hp, 10 * kDeg * 81e-6, 1e-15);
}

// Onset angle of A_HP (first phi where it is > 0), found by bisection.
double onset(const PortPlate& p, const StatorFrame& f, double alpha, double beta, double lo,
             double hi) {
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    double hp, lp;
    port_areas(p, f, mid, alpha, beta, hp, lp);
    (hp > 0 ? hi : lo) = mid;
  }
  return hi;
}

// The groove opens where the DC's leading edge meets the moved tip, so the onset shifts exactly
// as stator_point_angle predicts; the groove also shortens the gap between the ports when the
// tip moves toward the suction side.
TEST(PortAreas, GrooveTimingMovesWithBeta) {
  const PortPlate p = sample_plate();
  const StatorFrame f = frame();
  const double alpha = 10 * kDeg, dv = p.vane_half_angle_rad;
  for (double beta_deg : {0.0, 1.12, 2.8, 5.6}) {
    const double beta = beta_deg * kDeg;
    const double tip = stator_point_angle(f, 275 * kDeg, beta);
    const double on = onset(p, f, alpha, beta, 250 * kDeg, 285 * kDeg);
    EXPECT_NEAR(on, tip - alpha + dv, 1e-9) << beta_deg;
  }
  // Tip near 275 deg (~IDC side for this frame): decreasing beta rotates the stator clockwise,
  // which moves this tip to larger psi (toward the kidney), so the groove opens later.
  const double on_low = onset(p, f, alpha, 1.12 * kDeg, 250 * kDeg, 285 * kDeg);
  const double on_ref = onset(p, f, alpha, 5.6 * kDeg, 250 * kDeg, 285 * kDeg);
  const double tip_shift = stator_point_angle(f, 275 * kDeg, 1.12 * kDeg) - 275 * kDeg;
  EXPECT_GT(tip_shift, 0.0);
  EXPECT_NEAR(on_low - on_ref, tip_shift, 1e-9);
}

// A groove whose tip moved into its kidney vanishes; one whose length no longer reaches the
// kidney edge is cut off.
TEST(PortAreas, GrooveVanishesAndDisconnects) {
  PortPlate p = sample_plate(false);
  const StatorFrame f = frame();
  p.grooves.push_back({true, 288.5 * kDeg, 6 * kDeg, 6.073e-6, 1 * kDeg});
  const double b_ref = f.beta_ref_rad;
  // At beta = 0 the tip moves by about +3 deg, past the kidney start at 290 deg.
  ASSERT_GT(stator_point_angle(f, 288.5 * kDeg, 0.0), 290 * kDeg);
  // A DC whose open interval is 288.6..290.2 deg: on the groove [288.5, 290] at beta_ref, only
  // the 0.2 deg face at beta = 0.
  const double phi = 289.4 * kDeg, alpha = 1.8 * kDeg;
  double hp, lp;
  port_areas(p, f, phi, alpha, b_ref, hp, lp);
  EXPECT_NEAR(hp, 6.073e-6, 1e-15);
  port_areas(p, f, phi, alpha, 0.0, hp, lp);
  EXPECT_NEAR(hp, 0.2 * kDeg * 81e-6, 1e-15);
  // Tip 20 deg ahead of the kidney but only 6 deg long: disconnected; 25 deg long: connected.
  ReliefGroove& g = p.grooves.back();
  g.tip_angle_ref_rad = 270 * kDeg;
  port_areas(p, f, 274 * kDeg, 4 * kDeg, b_ref, hp, lp);  // open 271..277
  EXPECT_EQ(hp, 0.0);
  g.length_rad = 25 * kDeg;
  port_areas(p, f, 274 * kDeg, 4 * kDeg, b_ref, hp, lp);
  EXPECT_NEAR(hp, 6.073e-6, 1e-15);
  // Disconnected by motion: 6.5 deg long with the tip 6 deg ahead at beta_ref; beyond beta_ref
  // the tip moves away (dpsi/dbeta ~ -1 here) and the groove no longer reaches the kidney.
  g.tip_angle_ref_rad = 284 * kDeg;
  g.length_rad = 6.5 * kDeg;
  port_areas(p, f, 287 * kDeg, 3 * kDeg, b_ref, hp, lp);  // open 285..289
  EXPECT_NEAR(hp, 6.073e-6, 1e-15);
  port_areas(p, f, 287 * kDeg, 3 * kDeg, b_ref + 1.5 * kDeg, hp, lp);
  EXPECT_EQ(hp, 0.0);
}

TEST(GenerateAreas, TableMatchesPointModel) {
  const PortPlate p = sample_plate();
  const StatorFrame f = frame();
  const std::vector<double> alpha{26.65 * kDeg, 24.65 * kDeg, 26.15 * kDeg};
  const std::vector<double> betas{0.2 * 5.6 * kDeg, 0.5 * 5.6 * kDeg, 5.6 * kDeg};
  const AreaTable t = generate_areas(p, f, alpha, 720, betas);
  ASSERT_EQ(t.n_dc(), 3);
  ASSERT_EQ(t.n_phi(), 720);
  ASSERT_EQ(t.n_levels(), 3);
  EXPECT_NO_THROW(t.validate("generated"));
  for (int dc = 0; dc < 3; ++dc)
    for (int lv = 0; lv < 3; ++lv)
      for (int i = 0; i < 720; i += 37) {
        double hp, lp;
        port_areas(p, f, i * 0.5 * kDeg, alpha[dc], betas[lv], hp, lp);
        EXPECT_EQ(t.hp(dc, lv, i), hp);
        EXPECT_EQ(t.lp(dc, lv, i), lp);
      }
  // Evaluating between levels interpolates the generated levels.
  double hp, lp, hp0, lp0, hp1, lp1;
  t.evaluate(1, 100 * kDeg, 0.35 * 5.6 * kDeg, hp, lp);
  t.evaluate(1, 100 * kDeg, betas[0], hp0, lp0);
  t.evaluate(1, 100 * kDeg, betas[1], hp1, lp1);
  EXPECT_NEAR(lp, 0.5 * (lp0 + lp1), 1e-15);
}

TEST(PortPlateJson, RoundTripAndValues) {
  const auto j = nlohmann::json::parse(R"({
    "suction": {"start_deg": 110, "end_deg": 250, "radial_width_mm": 4, "mean_radius_mm": 27,
                "max_area_mm2": 80},
    "delivery": {"start_deg": 290, "end_deg": 430, "radial_width_mm": 3, "mean_radius_mm": 27,
                 "max_area_mm2": 50},
    "relief_grooves": [{"port": "delivery", "tip_angle_deg": 275, "length_deg": 25,
                        "area_mm2": 6.073, "ramp_deg": 2}],
    "vane_half_angle_deg": 1.0})");
  const PortPlate p = parse_port_plate(j, "pump.json");
  EXPECT_NEAR(p.suction.start_rad, 110 * kDeg, 1e-15);
  EXPECT_NEAR(p.delivery.radial_width_m, 3e-3, 1e-18);
  EXPECT_NEAR(p.delivery.max_area_m2, 50e-6, 1e-18);
  ASSERT_EQ(p.grooves.size(), 1u);
  EXPECT_TRUE(p.grooves[0].delivery);
  EXPECT_NEAR(p.grooves[0].area_m2, 6.073e-6, 1e-18);
  EXPECT_NEAR(p.vane_half_angle_rad, kDeg, 1e-15);
  const PortPlate q = parse_port_plate(to_json(p), "round-trip");
  const nlohmann::json jq = to_json(q);
  EXPECT_NEAR(jq["delivery"]["end_deg"].get<double>(), 430.0, 1e-12);
  EXPECT_NEAR(jq["relief_grooves"][0]["area_mm2"].get<double>(), 6.073, 1e-12);
  EXPECT_EQ(jq["relief_grooves"][0]["port"], "delivery");
  // relief_grooves may be omitted.
  nlohmann::json no_grooves = j;
  no_grooves.erase("relief_grooves");
  EXPECT_TRUE(parse_port_plate(no_grooves, "x").grooves.empty());
}

TEST(PortPlateJson, ErrorsNameTheKey) {
  const auto good = to_json(sample_plate());
  auto expect_error = [&](nlohmann::json j, const std::string& key) {
    try {
      parse_port_plate(j, "pump.json");
      ADD_FAILURE() << "no error for " << key;
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("pump.json"), std::string::npos) << m;
      EXPECT_NE(m.find(key), std::string::npos) << m;
    }
  };
  {
    auto j = good;
    j["delivery"].erase("max_area_mm2");
    expect_error(j, "delivery.max_area_mm2");
  }
  {
    auto j = good;
    j["suction"]["radial_width_m"] = 4;  // misspelled unit
    expect_error(j, "suction.radial_width_m");
  }
  {
    auto j = good;
    j["suction"]["start_deg"] = "110";
    expect_error(j, "suction.start_deg");
  }
  {
    auto j = good;
    j.erase("vane_half_angle_deg");
    expect_error(j, "vane_half_angle_deg");
  }
  {
    auto j = good;
    j["relief_grooves"][1]["port"] = "outlet";
    expect_error(j, "relief_grooves[1].port");
  }
  {
    auto j = good;
    j["relief_grooves"][0]["ramp_deg"] = 0;
    expect_error(j, "relief_grooves[0].ramp_deg");
  }
  {
    auto j = good;
    j["relief_grooves"][0]["tip_angle_deg"] = 300;  // inside the delivery kidney
    expect_error(j, "relief_grooves[0].tip_angle_deg");
  }
  {
    auto j = good;
    j["delivery"]["max_area_mm2"] = -1;
    expect_error(j, "delivery.max_area_mm2 must be > 0");
  }
  {
    auto j = good;
    j["suction"]["end_deg"] = 100;
    expect_error(j, "suction.end_deg");
  }
  {
    auto j = good;
    j["suction"]["end_deg"] = 300;  // runs into the delivery kidney
    expect_error(j, "overlap");
  }
  {
    auto j = good;
    j["relief_groove"] = nlohmann::json::array();
    expect_error(j, "relief_groove");
  }
  expect_error(nlohmann::json::array(), "object");
  EXPECT_EQ(sample_plate().IsValid(), "");
}

}  // namespace
}  // namespace vdvp::engine

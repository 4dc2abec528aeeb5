// The sizing search core on constructed problems with known answers: the lexicographic
// bisection, the non-monotone flow axis, the infeasible case, the robust search from the nominal
// answer, the least-bandwidth curve and the monotonicity check.
#include <gtest/gtest.h>

#include <cmath>

#include "studies/sizing_search.hpp"

namespace vdvp::studies {
namespace {

// Feasible iff q >= q_min, q <= q_max and f >= f0 + c / q (more flow needs less bandwidth); the
// binding constraint is named after the violated inequality.
struct Constructed {
  double q_min = 7.3, q_max = 1e9, f0 = 20, c = 100;
  int calls = 0;
  std::vector<CandidateEvaluation> operator()(const std::vector<ValveCandidate>& cands,
                                              const std::string&) {
    std::vector<CandidateEvaluation> out;
    for (const ValveCandidate& v : cands) {
      ++calls;
      CandidateEvaluation e;
      e.valve = v;
      const double q = v.rated_flow_lpm_at_5bar, f = v.bandwidth_hz;
      ConstraintValue rise;
      rise.name = "rise_time";
      rise.event = 3;
      rise.event_label = "step";
      rise.normalised = (q_min - q) / q_min;
      ConstraintValue osc;
      osc.name = "oscillation";
      osc.normalised = (q - q_max) / q_max;
      ConstraintValue bw;
      bw.name = "overshoot";
      bw.event = 4;
      bw.normalised = (f0 + c / q - f) / f0;
      e.constraints = {rise, osc, bw};
      e.binding = e.constraints[0];
      for (const ConstraintValue& k : e.constraints)
        if (k.normalised > e.binding.normalised) e.binding = k;
      e.feasible = e.binding.normalised <= 0;
      out.push_back(e);
    }
    return out;
  }
};

SearchBox box() {
  SearchBox b;
  b.q = {1, 40};
  b.f = {5, 120};
  b.q_tol = 0.01;
  b.f_tol = 0.05;
  return b;
}

TEST(SizingSearch, FindsTheLexicographicOptimumOfAConstructedProblem) {
  Constructed p;
  const LexicographicResult r =
      lexicographic_bisection(box(), [&](auto& c, auto& s) { return p(c, s); }, 1.0, 0.0, {});
  ASSERT_TRUE(r.feasible);
  EXPECT_GE(r.q, 7.3);
  EXPECT_LE(r.q, 7.3 + 0.01);
  const double f_star = 20 + 100 / r.q;  // the least bandwidth at that flow
  EXPECT_GE(r.best.valve.bandwidth_hz, f_star - 1e-9);
  EXPECT_LE(r.best.valve.bandwidth_hz, f_star + 0.05);
  EXPECT_TRUE(r.best.feasible);
  EXPECT_EQ(r.candidates, p.calls);
}

TEST(SizingSearch, FlowAxisNeedNotBeMonotone) {
  // A bigger valve fails (oscillation) above 12 L/min: the scan at the top bandwidth finds the
  // feasible interval and the bisection stays below its first feasible point.
  Constructed p;
  p.q_min = 5;
  p.q_max = 12;
  const LexicographicResult r =
      lexicographic_bisection(box(), [&](auto& c, auto& s) { return p(c, s); }, 1.0, 0.0, {});
  ASSERT_TRUE(r.feasible);
  EXPECT_NEAR(r.q, 5.0, 0.011);
  EXPECT_NEAR(r.best.valve.bandwidth_hz, 20 + 100 / r.q, 0.06);
}

TEST(SizingSearch, InfeasibleNamesItsBindingConstraint) {
  Constructed p;
  p.q_min = 60;  // beyond the box
  const LexicographicResult r =
      lexicographic_bisection(box(), [&](auto& c, auto& s) { return p(c, s); }, 1.0, 0.0, {});
  EXPECT_FALSE(r.feasible);
  EXPECT_FALSE(r.best.feasible);
  EXPECT_EQ(r.best.binding.name, "rise_time");
  EXPECT_EQ(r.best.binding.event, 3);
  // The least-violating candidate: the largest valve, missing by (60 - 40) / 60.
  EXPECT_DOUBLE_EQ(r.best.valve.rated_flow_lpm_at_5bar, 40.0);
  EXPECT_NEAR(r.best.binding.normalised, 20.0 / 60.0, 1e-12);
}

TEST(SizingSearch, RobustAnswerIsNeverSmallerThanTheNominal) {
  Constructed nominal;
  const auto nom =
      lexicographic_bisection(box(), [&](auto& c, auto& s) { return nominal(c, s); }, 1.0, 0.0, {});
  ASSERT_TRUE(nom.feasible);
  // Worst case over scenarios: each scenario tightens the flow and bandwidth needs.
  Constructed cold, hot;
  cold.q_min = 9.1;
  hot.c = 160;
  auto worst = [&](const std::vector<ValveCandidate>& c, const std::string& s) {
    auto a = nominal(c, s), b = cold(c, s), d = hot(c, s);
    for (std::size_t i = 0; i < a.size(); ++i)
      for (const auto* e : {&b[i], &d[i]})
        if (e->binding.normalised > a[i].binding.normalised) a[i] = *e;
    return a;
  };
  const auto rob = lexicographic_bisection(box(), worst, nom.q, nom.s, {});
  ASSERT_TRUE(rob.feasible);
  EXPECT_GE(rob.q, nom.q);
  EXPECT_NEAR(rob.q, 9.1, 0.011);
  EXPECT_NEAR(rob.best.valve.bandwidth_hz, 20 + 160 / rob.q, 0.06);
  // A scenario that binds nothing beyond the nominal leaves the answer where it is (s from the
  // nominal up, never below).
  const auto same = lexicographic_bisection(box(), [&](auto& c, auto& s) { return nominal(c, s); },
                                            nom.q, nom.s, {});
  EXPECT_DOUBLE_EQ(same.q, nom.q);
  EXPECT_GE(same.best.valve.bandwidth_hz, nom.best.valve.bandwidth_hz);
}

TEST(SizingSearch, LeastBandwidthCurve) {
  Constructed p;
  SearchBox b = box();
  const std::vector<double> qs = {5, 8, 20, 40};
  const std::vector<double> s = least_bandwidth(
      b, [&](auto& c, auto& st) { return p(c, st); }, qs);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_TRUE(std::isnan(s[0]));  // below q_min: no bandwidth helps
  for (std::size_t i = 1; i < qs.size(); ++i) {
    const double f = b.f.lo + s[i] * (b.f.hi - b.f.lo);
    EXPECT_NEAR(f, 20 + 100 / qs[i], 0.06) << qs[i];
    EXPECT_GE(f, 20 + 100 / qs[i] - 1e-9);
  }
}

TEST(SizingSearch, SlewLimitMovesWithTheBandwidthAxis) {
  SearchBox b = box();
  b.slew = SizingBounds{60, 760};
  const ValveCandidate c = candidate_at(b, 10, 0.5);
  EXPECT_DOUBLE_EQ(c.bandwidth_hz, 62.5);
  EXPECT_DOUBLE_EQ(c.slew_limit_strokes_per_s, 410);
}

TEST(SizingSearch, MonotonicityCheckFindsAContradiction) {
  Constructed p;
  p.q_max = 12;
  std::vector<ValveCandidate> c(3);
  c[0].rated_flow_lpm_at_5bar = 10;  // feasible
  c[0].bandwidth_hz = 100;
  c[1].rated_flow_lpm_at_5bar = 20;  // more flow and bandwidth, fails (oscillation)
  c[1].bandwidth_hz = 110;
  c[2].rated_flow_lpm_at_5bar = 8;  // less of both, feasible
  c[2].bandwidth_hz = 50;
  const auto e = p(c, "");
  const nlohmann::json m = check_monotonicity(e);
  EXPECT_EQ(m["violations"], 2);  // (20, 110) fails while (10, 100) and (8, 50) pass
  EXPECT_EQ(m["examples"][0]["larger_fails_on"], "oscillation");
  const nlohmann::json ok = check_monotonicity(Constructed{}(c, ""));
  EXPECT_EQ(ok["violations"], 0);
}

}  // namespace
}  // namespace vdvp::studies

#include "studies/sizing_search.hpp"

#include <algorithm>
#include <cmath>

namespace vdvp::studies {

using nlohmann::json;

ValveCandidate candidate_at(const SearchBox& box, double q, double s) {
  ValveCandidate c;
  c.rated_flow_lpm_at_5bar = q;
  c.bandwidth_hz = box.f.lo + s * (box.f.hi - box.f.lo);
  if (box.slew) c.slew_limit_strokes_per_s = box.slew->lo + s * (box.slew->hi - box.slew->lo);
  c.kp = box.kp;
  c.ki_per_s = box.ki_per_s;
  return c;
}

double bandwidth_s_tolerance(const SearchBox& box) {
  const double span = box.f.hi - box.f.lo;
  if (span > 0) return std::max(box.f_tol / span, 1e-4);
  return 1.0 / 64;  // only the slew limit moves: 1/64 of its range
}

namespace {

json step_json(const std::string& stage, double q, double s, const CandidateEvaluation& e) {
  return {{"stage", stage},
          {"q", q},
          {"s", s},
          {"feasible", e.feasible},
          {"binding", e.binding.name},
          {"normalised", e.binding.normalised}};
}

}  // namespace

LexicographicResult lexicographic_bisection(const SearchBox& box, const SizingOracle& oracle,
                                            double q_floor, double s_floor,
                                            const std::vector<CandidateEvaluation>& known) {
  LexicographicResult r;
  r.trace = json::array();
  auto eval = [&](double q, double s, const std::string& stage) {
    const CandidateEvaluation e = oracle({candidate_at(box, q, s)}, stage).front();
    ++r.candidates;
    r.trace.push_back(step_json(stage, q, s, e));
    return e;
  };
  CandidateEvaluation least_bad;
  bool have_bad = false;
  auto note = [&](const CandidateEvaluation& e) {
    if (!have_bad || e.binding.normalised < least_bad.binding.normalised) least_bad = e;
    have_bad = true;
  };

  // 1. The flow axis at the top bandwidth: a geometric scan from q_floor to q.hi.
  const int n = std::max(2, box.line_points);
  std::vector<ValveCandidate> line;
  std::vector<double> qs;
  for (int i = 0; i < n; ++i) {
    const double q = q_floor > 0 && box.q.hi > q_floor
                         ? q_floor * std::pow(box.q.hi / q_floor, double(i) / (n - 1))
                         : q_floor + (box.q.hi - q_floor) * i / (n - 1);
    if (!qs.empty() && q <= qs.back()) continue;
    qs.push_back(q);
    line.push_back(candidate_at(box, q, 1.0));
  }
  const std::vector<CandidateEvaluation> scan = oracle(line, "line");
  r.candidates += static_cast<int>(line.size());
  int first = -1;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    r.trace.push_back(step_json("line", qs[i], 1.0, scan[i]));
    note(scan[i]);
    if (first < 0 && scan[i].feasible) first = static_cast<int>(i);
  }
  double up = 0, lo = q_floor;
  bool lo_infeasible = false;
  if (first >= 0) {
    up = qs[static_cast<std::size_t>(first)];
    if (first > 0) {
      lo = qs[static_cast<std::size_t>(first) - 1];
      lo_infeasible = true;
    }
  }
  // A stage-1 point feasible below the scan's first feasible flow tightens the bracket (if the
  // top bandwidth confirms it).
  for (const CandidateEvaluation& k : known) {
    const double q = k.valve.rated_flow_lpm_at_5bar;
    if (!k.feasible || q < q_floor || (first >= 0 && q >= up) || (lo_infeasible && q <= lo))
      continue;
    const CandidateEvaluation e = eval(q, 1.0, "bracket");
    note(e);
    if (e.feasible) {
      up = q;
      first = 0;
      // lo stays the largest infeasible scan point below it
    }
  }
  if (first < 0) {
    r.feasible = false;
    r.best = least_bad;
    r.q = least_bad.valve.rated_flow_lpm_at_5bar;
    return r;
  }
  if (!lo_infeasible && up > q_floor) {
    // The scan's first point was feasible or a known point moved `up` below it: check the floor.
    const CandidateEvaluation e = eval(q_floor, 1.0, "bracket");
    if (e.feasible) {
      up = q_floor;
    } else {
      lo_infeasible = true;
      lo = q_floor;
      note(e);
    }
  }
  // 2. Bisection on the flow.
  while (lo_infeasible && up - lo > box.q_tol) {
    const double mid = 0.5 * (lo + up);
    const CandidateEvaluation e = eval(mid, 1.0, "flow");
    if (e.feasible)
      up = mid;
    else
      lo = mid;
  }
  r.q = up;
  // 3. Bisection on the bandwidth at that flow.
  const double s_lo0 = (up == q_floor) ? std::clamp(s_floor, 0.0, 1.0) : 0.0;
  CandidateEvaluation at_top = eval(up, 1.0, "bandwidth");
  if (!at_top.feasible) {  // noise at the bracket's end: keep the bracket's evidence honest
    r.feasible = false;
    r.best = at_top;
    return r;
  }
  double s_up = 1.0, s_lo = s_lo0;
  CandidateEvaluation best = at_top;
  if (s_lo < 1.0) {
    const CandidateEvaluation e = eval(up, s_lo, "bandwidth");
    if (e.feasible) {
      s_up = s_lo;
      best = e;
    }
  } else {
    s_up = 1.0;
  }
  const double tol = bandwidth_s_tolerance(box);
  while (s_up > s_lo && s_up - s_lo > tol) {
    const double mid = 0.5 * (s_lo + s_up);
    const CandidateEvaluation e = eval(up, mid, "bandwidth");
    if (e.feasible) {
      s_up = mid;
      best = e;
    } else {
      s_lo = mid;
    }
  }
  r.feasible = true;
  r.s = s_up;
  r.best = best;
  return r;
}

std::vector<double> least_bandwidth(const SearchBox& box, const SizingOracle& oracle,
                                    const std::vector<double>& qs) {
  const std::size_t n = qs.size();
  std::vector<double> lo(n, 0.0), up(n, 1.0);
  std::vector<int> state(n, 0);  // 0: check s = 1, 1: check s = 0, 2: bisect, 3: done, 4: none
  const double tol = bandwidth_s_tolerance(box);
  while (true) {
    std::vector<ValveCandidate> batch;
    std::vector<std::size_t> who;
    std::vector<double> at;
    for (std::size_t i = 0; i < n; ++i) {
      double s = -1;
      if (state[i] == 0) s = 1.0;
      if (state[i] == 1) s = 0.0;
      if (state[i] == 2) {
        if (up[i] - lo[i] <= tol) {
          state[i] = 3;
          continue;
        }
        s = 0.5 * (lo[i] + up[i]);
      }
      if (s < 0) continue;
      batch.push_back(candidate_at(box, qs[i], s));
      who.push_back(i);
      at.push_back(s);
    }
    if (batch.empty()) break;
    const std::vector<CandidateEvaluation> e = oracle(batch, "curve");
    for (std::size_t k = 0; k < who.size(); ++k) {
      const std::size_t i = who[k];
      if (state[i] == 0) {
        state[i] = e[k].feasible ? 1 : 4;
      } else if (state[i] == 1) {
        if (e[k].feasible) {
          up[i] = 0.0;
          state[i] = 3;
        } else {
          state[i] = 2;
        }
      } else {
        (e[k].feasible ? up[i] : lo[i]) = at[k];
      }
    }
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = state[i] == 4 ? kSizingNaN : up[i];
  return out;
}

json check_monotonicity(const std::vector<CandidateEvaluation>& sample) {
  int pairs = 0, violations = 0;
  json examples = json::array();
  auto same = [](double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; };
  for (const CandidateEvaluation& a : sample)
    for (const CandidateEvaluation& b : sample) {
      if (&a == &b) continue;
      const ValveCandidate &x = a.valve, &y = b.valve;
      if (!same(x.kp, y.kp) || !same(x.ki_per_s, y.ki_per_s)) continue;
      const bool slew_ge = std::isnan(x.slew_limit_strokes_per_s) ||
                           x.slew_limit_strokes_per_s >= y.slew_limit_strokes_per_s;
      if (!(x.bandwidth_hz >= y.bandwidth_hz && slew_ge)) continue;
      // Bandwidth: a has at least b's bandwidth at the same or more flow.
      if (x.rated_flow_lpm_at_5bar < y.rated_flow_lpm_at_5bar) continue;
      ++pairs;
      if (!a.feasible && b.feasible) {
        ++violations;
        if (examples.size() < 5)
          examples.push_back({{"larger", {x.rated_flow_lpm_at_5bar, x.bandwidth_hz}},
                              {"smaller", {y.rated_flow_lpm_at_5bar, y.bandwidth_hz}},
                              {"larger_fails_on", a.binding.name}});
      }
    }
  return {{"dominating_pairs", pairs},
          {"violations", violations},
          {"examples", examples},
          {"note",
           "pairs of the stage-1 sample where a valve with at least the other's flow and bandwidth "
           "fails while the other passes; violations mean feasibility is not monotone in flow "
           "(a larger valve raises the loop gain)"}};
}

}  // namespace vdvp::studies

#include "fits/synthetic.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include "common/error.hpp"
#include "solvers/ode.hpp"

namespace vdvp::fits {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Eq. (6.1) as an ODE for CVODE: engine::stator_moment with the record's spring, inputs
// interpolated linearly between the record's samples exactly as the fit's integrator does.
class StatorOde : public solvers::OdeSystem {
 public:
  StatorOde(const StatorParams& s, SpringKind kind, const std::vector<double>& th,
            const StepRecord& r)
      : a_(with_spring(s, kind, th.data())), range_(s), r_(r) {}
  int size() const override { return 2; }
  bool rhs(double t, const double* y, double* yd) override {
    yd[0] = y[1];
    yd[1] = moment(t, y).M / a_.I_S;
    return std::isfinite(yd[1]);
  }
  bool has_jacobian() const override { return true; }
  bool jacobian(double t, const double* y, const double*, Eigen::Ref<Eigen::MatrixXd> J) override {
    const auto m = moment(t, y);
    J(0, 0) = 0.0;
    J(0, 1) = 1.0;
    J(1, 0) = m.dM_dbeta / a_.I_S;
    J(1, 1) = m.dM_dbeta_dot / a_.I_S;
    return true;
  }
  size_t k = 0;  // current sample interval

 private:
  engine::StatorMoment moment(double t, const double* y) const {
    return engine::stator_moment(a_, range_, y[0], y[1], {r_.m1_const, input(r_.p_D, t), 0.0});
  }
  double input(const std::vector<double>& v, double t) const {
    if (k + 1 >= r_.t.size()) return v.back();
    const double w = (t - r_.t[k]) / (r_.t[k + 1] - r_.t[k]);
    return v[k] + w * (v[k + 1] - v[k]);
  }
  const engine::AdjustmentSystem a_;
  const engine::StatorRange range_;
  const StepRecord& r_;
};

}  // namespace

Dataset synthetic_spring_points(SpringKind kind, const std::vector<double>& theta, int n,
                                double beta_min, double beta_max, double noise_N_per_mm,
                                uint64_t seed) {
  Prng rng(seed);
  Dataset d;
  d.source = "synthetic spring points";
  d.names = {"beta_deg", "k_N_per_mm"};
  d.columns.assign(2, {});
  for (int i = 0; i < n; ++i) {
    const double b = beta_min + (beta_max - beta_min) * i / std::max(n - 1, 1);
    d.columns[0].push_back(b / kDeg);
    d.columns[1].push_back(spring_rate(kind, theta.data(), b) * 1e-3 +
                           noise_N_per_mm * rng.normal());
    d.row_where.push_back("synthetic point " + std::to_string(i + 1));
  }
  return d;
}

StepProgram shipped_step_program() {
  StepProgram p;
  p.levels_bar = {1.0, 1.8, 2.2, 2.6, 3.0, 3.4, 3.8, 4.2, 4.6, 5.0, 4.0, 3.2, 2.4, 1.6, 1.0};
  p.noise_deg = 0.01;
  return p;
}

StepRecord synthetic_step_record(const StatorParams& s, SpringKind kind,
                                 const std::vector<double>& theta, const StepProgram& program,
                                 uint64_t seed) {
  StepRecord r;
  r.source = "synthetic step record";
  r.m1_const = program.m1_Nm;
  const double total = program.hold_s * program.levels_bar.size();
  const int n = static_cast<int>(std::llround(total / program.sample_s)) + 1;
  // Pressure: plateaus joined by a first-order lag (a regulated supply, not an ideal step).
  double p = program.levels_bar.empty() ? 0.0 : program.levels_bar[0] * 1e5;
  for (int i = 0; i < n; ++i) {
    const double t = i * program.sample_s;
    r.t.push_back(t);
    const size_t seg =
        std::min(static_cast<size_t>(t / program.hold_s + 1e-9), program.levels_bar.size() - 1);
    const double target = program.levels_bar[seg] * 1e5;
    if (i > 0) p = target + (p - target) * std::exp(-program.sample_s / program.lag_s);
    r.p_D.push_back(p);
  }
  r.beta.assign(n, 0.0);

  StatorOde ode(s, kind, theta, r);
  solvers::OdeOptions o;
  o.rtol = 1e-10;
  o.atol = {1e-12, 1e-9};
  o.max_step = program.sample_s;
  solvers::CvodeIntegrator cv(ode, o);
  // Static equilibrium for the first sample, by bisection on the moment.
  double lo = s.beta_min - 0.05, hi = s.beta_max + 0.05;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    const double M =
        stator_moment(s, kind, theta.data(), mid, 0.0, r.p_D[0], r.m1_const, nullptr).M;
    (M > 0 ? lo : hi) = mid;
  }
  double y0[2] = {0.5 * (lo + hi), 0.0};
  r.beta[0] = y0[0];
  cv.reset(0.0, y0);
  for (int i = 1; i < n; ++i) {
    // Restart at every sample: the input has a kink there.
    ode.k = static_cast<size_t>(i - 1);
    cv.set_stop_time(r.t[i]);
    cv.step_to(r.t[i]);
    r.beta[i] = cv.state()[0];
    double y[2] = {cv.state()[0], cv.state()[1]};
    cv.reset(r.t[i], y);
  }
  Prng rng(seed);
  for (auto& b : r.beta) b += program.noise_deg * kDeg * rng.normal();
  return r;
}

Dataset step_record_table(const StepRecord& r) {
  Dataset d;
  d.source = r.source;
  d.names = {"t_s", "p_D_bar", "beta_deg", "m1_nm"};
  d.columns.assign(4, {});
  for (size_t i = 0; i < r.t.size(); ++i) {
    d.columns[0].push_back(r.t[i]);
    d.columns[1].push_back(r.p_D[i] * 1e-5);
    d.columns[2].push_back(r.beta[i] / kDeg);
    d.columns[3].push_back(r.m1.empty() ? r.m1_const : r.m1[i]);
    d.row_where.push_back(r.source + " sample " + std::to_string(i + 1));
  }
  return d;
}

Dataset synthetic_leakage(const LeakageCoefficients& c, const LeakageDesign& design,
                          uint64_t seed) {
  Prng rng(seed);
  Dataset d;
  d.source = "synthetic leakage points";
  d.names = {"dp_bar", "q_lpm", "mu_cP"};
  d.text_names = {"path"};
  d.columns.assign(3, {});
  d.texts.assign(1, {});
  auto add = [&](const char* path, double dp, double q, double mu) {
    d.texts[0].push_back(path);
    d.columns[0].push_back(dp);
    d.columns[1].push_back(q * (1.0 + design.noise_rel * rng.normal()));
    d.columns[2].push_back(mu);
    d.row_where.push_back("synthetic leakage point " + std::to_string(d.row_where.size() + 1));
  };
  for (double mu : design.mu_cP)
    for (double dp : design.dp_pivot_bar) add("pivot", dp, c.pivot_flow_lpm(dp, mu), mu);
  for (double mu : design.mu_cP)
    for (double dp : design.dp_case_drain_bar) add("case_drain", dp, c.case_drain_flow_lpm(dp), mu);
  return d;
}

}  // namespace vdvp::fits

#include "fits/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace vdvp::fits {

namespace {

void common(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat, FitMetrics* m) {
  m->n = static_cast<int>(y.size());
  if (m->n == 0) return;
  const Eigen::VectorXd e = y - yhat;
  const double sse = e.squaredNorm();
  const double sst = (y.array() - y.mean()).square().sum();
  if (sst > 0.0) m->r2 = 1.0 - sse / sst;
  m->rmse = std::sqrt(sse / m->n);
  // Relative errors: a response that passes through zero (a mean moment changing sign) would
  // dominate them, so points with |y| negligible against the largest are left out and counted.
  const double floor = 1e-9 * y.cwiseAbs().maxCoeff();
  double sum = 0.0, worst = 0.0;
  int used = 0;
  for (int i = 0; i < m->n; ++i) {
    if (!(std::abs(y(i)) > floor)) {
      ++m->rel_error_excluded;
      continue;
    }
    const double rel = std::abs(e(i)) / std::abs(y(i));
    sum += rel;
    worst = std::max(worst, rel);
    ++used;
  }
  if (used > 0) {
    m->mean_rel_error = sum / used;
    m->max_rel_error = worst;
  }
}

}  // namespace

FitMetrics training_metrics(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat, int p,
                            const Eigen::VectorXd& leverage) {
  FitMetrics m;
  common(y, yhat, &m);
  m.p = p;
  m.exactly_determined = m.n == p;
  if (m.r2 && m.n > p) m.adj_r2 = 1.0 - (1.0 - *m.r2) * (m.n - 1) / static_cast<double>(m.n - p);
  if (leverage.size() == y.size() && m.n > p) {
    double press = 0.0;
    bool defined = true;
    for (int i = 0; i < m.n; ++i) {
      const double one_minus_h = 1.0 - leverage(i);
      if (!(one_minus_h > 1e-10)) {  // the point alone determines a coefficient
        defined = false;
        break;
      }
      const double loo = (y(i) - yhat(i)) / one_minus_h;
      press += loo * loo;
    }
    if (defined) {
      m.press = press;
      m.loo_rmse = std::sqrt(press / m.n);
      const double sst = (y.array() - y.mean()).square().sum();
      if (sst > 0.0) m.q2 = 1.0 - press / sst;
    }
  }
  return m;
}

FitMetrics validation_metrics(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat) {
  FitMetrics m;
  common(y, yhat, &m);
  return m;
}

nlohmann::json to_json(const FitMetrics& m) {
  auto opt = [](const std::optional<double>& v) -> nlohmann::json {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
  };
  nlohmann::json j = {{"n", m.n},
                      {"r2", opt(m.r2)},
                      {"rmse", opt(m.rmse)},
                      {"mean_rel_error", opt(m.mean_rel_error)},
                      {"max_rel_error", opt(m.max_rel_error)},
                      {"rel_error_excluded", m.rel_error_excluded}};
  if (m.p > 0) {
    j["p"] = m.p;
    j["exactly_determined"] = m.exactly_determined;
    j["adj_r2"] = opt(m.adj_r2);
    j["press"] = opt(m.press);
    j["loo_rmse"] = opt(m.loo_rmse);
    j["q2"] = opt(m.q2);
  }
  return j;
}

}  // namespace vdvp::fits

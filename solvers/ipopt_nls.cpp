#include "solvers/ipopt_nls.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>

namespace vdvp::solvers {

namespace {

constexpr double kIpoptInf = 1e19;  // Ipopt's default nlp_{lower,upper}_bound_inf

// The TNLP works on scaled variables z = x / typical and a scaled objective
// f = 0.5 ||r||^2 / f_scale, so Ipopt's absolute tolerances mean the same for any units.
class NlsTnlp : public Ipopt::TNLP {
 public:
  NlsTnlp(const NlsProblem& p, const NlsOptions& o, const std::vector<double>& typical)
      : p_(p), o_(o), s_(typical), n_(p.num_params), m_(p.num_residuals) {
    x_.resize(n_);
    r_.resize(m_);
    jac_.resize(static_cast<size_t>(m_) * n_);
    r_work_.resize(m_);
  }

  // Objective scale from the starting point; call before the solve.
  bool init_scale() {
    if (!residuals(p_.x0.data(), r_.data())) return false;
    double f0 = 0.0;
    for (double v : r_) f0 += 0.5 * v * v;
    f_scale_ = std::max(f0, 1e-300);
    return std::isfinite(f0);
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = n_;
    m = 0;
    nnz_jac_g = 0;
    nnz_h_lag = n_ * (n_ + 1) / 2;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index,
                       Ipopt::Number*, Ipopt::Number*) override {
    for (int j = 0; j < n; ++j) {
      const double lo = p_.lower.empty() ? -INFINITY : p_.lower[j];
      const double hi = p_.upper.empty() ? INFINITY : p_.upper[j];
      x_l[j] = std::isfinite(lo) ? lo / s_[j] : -kIpoptInf;
      x_u[j] = std::isfinite(hi) ? hi / s_[j] : kIpoptInf;
    }
    return true;
  }

  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*,
                          Ipopt::Number*, Ipopt::Index, bool, Ipopt::Number*) override {
    for (int j = 0; j < n; ++j) x[j] = p_.x0[j] / s_[j];
    return true;
  }

  bool eval_f(Ipopt::Index, const Ipopt::Number* z, bool new_x, Ipopt::Number& f) override {
    if (!update(z, new_x, false)) return false;
    double sum = 0.0;
    for (double v : r_) sum += 0.5 * v * v;
    f = sum / f_scale_;
    return std::isfinite(f);
  }

  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* z, bool new_x, Ipopt::Number* g) override {
    if (!update(z, new_x, true)) return false;
    for (int j = 0; j < n_; ++j) {
      double sum = 0.0;
      for (int i = 0; i < m_; ++i) sum += jac_[static_cast<size_t>(i) * n_ + j] * r_[i];
      g[j] = sum * s_[j] / f_scale_;
    }
    return true;
  }

  bool eval_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Number*) override {
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index,
                  Ipopt::Index*, Ipopt::Index*, Ipopt::Number*) override {
    return true;
  }

  bool eval_h(Ipopt::Index, const Ipopt::Number* z, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index* iRow,
              Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (values == nullptr) {
      int k = 0;
      for (int i = 0; i < n_; ++i)
        for (int j = 0; j <= i; ++j) {
          iRow[k] = i;
          jCol[k] = j;
          ++k;
        }
      return true;
    }
    if (!update(z, new_x, true)) return false;
    std::vector<double> second;
    if (o_.hessian == HessianMode::exact && p_.residual_hessian) {
      second.assign(static_cast<size_t>(n_) * n_, 0.0);
      if (!call([&] { return p_.residual_hessian(x_.data(), r_.data(), second.data()); }))
        return false;
    }
    int k = 0;
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j <= i; ++j) {
        double sum = 0.0;
        for (int q = 0; q < m_; ++q)
          sum += jac_[static_cast<size_t>(q) * n_ + i] * jac_[static_cast<size_t>(q) * n_ + j];
        if (!second.empty()) sum += second[static_cast<size_t>(i) * n_ + j];
        values[k++] = obj_factor * sum * s_[i] * s_[j] / f_scale_;
      }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* z,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    x_final_.resize(n);
    for (int j = 0; j < n; ++j) x_final_[j] = z[j] * s_[j];
  }

  Ipopt::SolverReturn status_ = Ipopt::UNASSIGNED;
  std::vector<double> x_final_;
  std::exception_ptr error_;

  // Residuals at x (unscaled), through the exception guard.
  bool residuals(const double* x, double* r) {
    return call([&] { return p_.residuals(x, r); }) &&
           std::all_of(r, r + m_, [](double v) { return std::isfinite(v); });
  }

  // Analytic or forward-difference Jacobian at x with r = r(x).
  bool jacobian(const double* x, const double* r, double* jac) {
    if (p_.jacobian) return call([&] { return p_.jacobian(x, jac); });
    std::vector<double> xp(x, x + n_);
    for (int j = 0; j < n_; ++j) {
      double h = o_.fd_relative_step * std::max(std::abs(x[j]), s_[j]);
      const double hi = p_.upper.empty() ? INFINITY : p_.upper[j];
      if (x[j] + h > hi) h = -h;  // stay inside the bounds
      xp[j] = x[j] + h;
      const bool ok = residuals(xp.data(), r_work_.data());
      xp[j] = x[j];
      if (!ok) return false;
      for (int i = 0; i < m_; ++i) jac[static_cast<size_t>(i) * n_ + j] = (r_work_[i] - r[i]) / h;
    }
    return true;
  }

 private:
  template <class F>
  bool call(F&& f) {
    try {
      return f();
    } catch (...) {
      if (!error_) error_ = std::current_exception();
      return false;
    }
  }

  bool update(const double* z, bool new_x, bool need_jac) {
    if (new_x || !have_r_) {
      for (int j = 0; j < n_; ++j) x_[j] = z[j] * s_[j];
      have_r_ = residuals(x_.data(), r_.data());
      have_jac_ = false;
      if (!have_r_) return false;
    }
    if (need_jac && !have_jac_) have_jac_ = jacobian(x_.data(), r_.data(), jac_.data());
    return have_r_ && (!need_jac || have_jac_);
  }

  const NlsProblem& p_;
  const NlsOptions& o_;
  std::vector<double> s_;
  int n_, m_;
  double f_scale_ = 1.0;
  std::vector<double> x_, r_, jac_, r_work_;
  bool have_r_ = false, have_jac_ = false;
};

const char* describe(Ipopt::SolverReturn s) {
  switch (s) {
    case Ipopt::SUCCESS:
      return "optimal solution found";
    case Ipopt::MAXITER_EXCEEDED:
      return "maximum number of iterations exceeded";
    case Ipopt::CPUTIME_EXCEEDED:
      return "CPU time exceeded";
    case Ipopt::STOP_AT_TINY_STEP:
      return "stopped at tiny step";
    case Ipopt::STOP_AT_ACCEPTABLE_POINT:
      return "solved to acceptable level";
    case Ipopt::LOCAL_INFEASIBILITY:
      return "converged to a locally infeasible point";
    case Ipopt::USER_REQUESTED_STOP:
      return "stopped by user";
    case Ipopt::DIVERGING_ITERATES:
      return "iterates diverging";
    case Ipopt::RESTORATION_FAILURE:
      return "restoration phase failed";
    case Ipopt::ERROR_IN_STEP_COMPUTATION:
      return "error in step computation";
    case Ipopt::INVALID_NUMBER_DETECTED:
      return "invalid number (NaN/inf) in a callback";
    case Ipopt::TOO_FEW_DEGREES_OF_FREEDOM:
      return "too few degrees of freedom";
    case Ipopt::INVALID_OPTION:
      return "invalid option";
    case Ipopt::OUT_OF_MEMORY:
      return "out of memory";
    default:
      return "internal error or not run";
  }
}

}  // namespace

const char* to_string(NlsStatus s) {
  switch (s) {
    case NlsStatus::converged:
      return "converged";
    case NlsStatus::acceptable:
      return "acceptable";
    case NlsStatus::max_iterations:
      return "max_iterations";
    default:
      return "failed";
  }
}

std::string NlsProblem::IsValid() const {
  if (num_params < 1) return "num_params must be >= 1";
  if (num_residuals < 1) return "num_residuals must be >= 1";
  if (!residuals) return "residuals callback missing";
  const size_t n = static_cast<size_t>(num_params);
  if (x0.size() != n) return "x0 must have num_params entries";
  if (!lower.empty() && lower.size() != n) return "lower must be empty or have num_params entries";
  if (!upper.empty() && upper.size() != n) return "upper must be empty or have num_params entries";
  if (!typical.empty() && typical.size() != n)
    return "typical must be empty or have num_params entries";
  for (size_t j = 0; j < n; ++j) {
    const std::string name = j < names.size() ? names[j] : "x[" + std::to_string(j) + "]";
    if (!std::isfinite(x0[j])) return name + ": x0 is not finite";
    const double lo = lower.empty() ? -INFINITY : lower[j];
    const double hi = upper.empty() ? INFINITY : upper[j];
    if (!(lo <= hi)) return name + ": lower bound above upper bound";
    if (x0[j] < lo || x0[j] > hi) return name + ": x0 outside its bounds";
    if (!typical.empty() && !(typical[j] > 0.0 && std::isfinite(typical[j])))
      return name + ": typical must be positive and finite";
  }
  return "";
}

bool nls_covariance(const Eigen::MatrixXd& J, const Eigen::VectorXd& r, Eigen::MatrixXd* cov,
                    Eigen::VectorXd* se, double* sigma2) {
  const int m = static_cast<int>(J.rows()), n = static_cast<int>(J.cols());
  *cov = Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  *se = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
  *sigma2 = 0.0;
  if (m <= n) return false;
  *sigma2 = r.squaredNorm() / (m - n);
  // Column-scale first: J^T J of parameters in different units is badly scaled even when the
  // problem itself is well posed.
  Eigen::VectorXd d = J.colwise().norm().transpose();
  for (int j = 0; j < n; ++j)
    if (!(d(j) > 0.0)) return false;
  const Eigen::MatrixXd Js = J * d.cwiseInverse().asDiagonal();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(Js);
  qr.setThreshold(1e-12);
  if (qr.rank() < n) return false;
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(n, n).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Rinv =
      R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(n, n));
  // (Js^T Js)^-1 = P R^-1 R^-T P^T
  const Eigen::MatrixXd inner = Rinv * Rinv.transpose();
  const auto& P = qr.colsPermutation();
  const Eigen::MatrixXd cs = P * inner * P.transpose();
  *cov = *sigma2 * d.cwiseInverse().asDiagonal() * cs * d.cwiseInverse().asDiagonal();
  *se = cov->diagonal().cwiseSqrt();
  return true;
}

NlsResult solve_nls(const NlsProblem& problem, const NlsOptions& options) {
  const std::string invalid = problem.IsValid();
  if (!invalid.empty()) throw std::invalid_argument("solve_nls: " + invalid);
  const int n = problem.num_params, m = problem.num_residuals;

  std::vector<double> typical = problem.typical;
  if (typical.empty()) {
    double big = 0.0;
    for (double v : problem.x0) big = std::max(big, std::abs(v));
    for (double v : problem.x0) typical.push_back(std::max({std::abs(v), 1e-3 * big, 1e-12}));
  }

  NlsResult out;
  Ipopt::SmartPtr<NlsTnlp> tnlp = new NlsTnlp(problem, options, typical);
  if (!tnlp->init_scale()) {
    if (tnlp->error_) std::rethrow_exception(tnlp->error_);
    out.message = "residuals not finite at the starting point";
    out.x = Eigen::Map<const Eigen::VectorXd>(problem.x0.data(), n);
    return out;
  }

  // A zero-residual start is the optimum; Ipopt on a zero objective would only see noise.
  Eigen::VectorXd r0(m);
  const bool exact_start = tnlp->residuals(problem.x0.data(), r0.data()) && r0.squaredNorm() == 0.0;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto opt = app->Options();
  opt->SetIntegerValue("print_level", options.print_level);
  opt->SetStringValue("sb", "yes");  // no banner on stdout
  opt->SetNumericValue("tol", options.tol);
  opt->SetIntegerValue("max_iter", options.max_iter);
  opt->SetStringValue("mu_strategy", "adaptive");
  opt->SetStringValue("nlp_scaling_method", "none");  // we scale ourselves
  if (options.hessian == HessianMode::limited_memory)
    opt->SetStringValue("hessian_approximation", "limited-memory");
  if (app->Initialize() != Ipopt::Solve_Succeeded)
    throw std::runtime_error("solve_nls: Ipopt failed to initialise");
  if (exact_start) {
    tnlp->x_final_ = problem.x0;
    tnlp->status_ = Ipopt::SUCCESS;
  } else {
    app->OptimizeTNLP(Ipopt::GetRawPtr(tnlp));
  }
  if (tnlp->error_) std::rethrow_exception(tnlp->error_);

  switch (tnlp->status_) {
    case Ipopt::SUCCESS:
      out.status = NlsStatus::converged;
      break;
    case Ipopt::STOP_AT_ACCEPTABLE_POINT:
      out.status = NlsStatus::acceptable;
      break;
    case Ipopt::MAXITER_EXCEEDED:
    case Ipopt::CPUTIME_EXCEEDED:
      out.status = NlsStatus::max_iterations;
      break;
    default:
      out.status = NlsStatus::failed;
  }
  out.message = exact_start ? "zero residuals at the starting point" : describe(tnlp->status_);
  if (auto stats = app->Statistics(); !exact_start && Ipopt::IsValid(stats))
    out.iterations = stats->IterationCount();

  out.x = tnlp->x_final_.empty() ? Eigen::Map<const Eigen::VectorXd>(problem.x0.data(), n)
                                 : Eigen::Map<const Eigen::VectorXd>(tnlp->x_final_.data(), n);
  out.residuals.resize(m);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> jac(m, n);
  if (!tnlp->residuals(out.x.data(), out.residuals.data()) ||
      !tnlp->jacobian(out.x.data(), out.residuals.data(), jac.data())) {
    if (tnlp->error_) std::rethrow_exception(tnlp->error_);
    out.status = NlsStatus::failed;
    out.message += "; residuals or Jacobian not finite at the result";
    return out;
  }
  out.jacobian = jac;
  out.rss = out.residuals.squaredNorm();
  out.dof = m - n;
  out.covariance_valid =
      nls_covariance(out.jacobian, out.residuals, &out.covariance, &out.std_errors, &out.sigma2);
  out.at_bound.assign(n, false);
  for (int j = 0; j < n; ++j) {
    const double tol = 1e-6 * typical[j];
    if (!problem.lower.empty() && std::abs(out.x(j) - problem.lower[j]) <= tol)
      out.at_bound[j] = true;
    if (!problem.upper.empty() && std::abs(out.x(j) - problem.upper[j]) <= tol)
      out.at_bound[j] = true;
  }
  return out;
}

}  // namespace vdvp::solvers

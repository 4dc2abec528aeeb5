#include "solvers/ipopt_nlp.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <cmath>
#include <exception>
#include <stdexcept>

namespace vdvp::solvers {

namespace {

constexpr double kIpoptInf = 1e19;  // Ipopt's default nlp_{lower,upper}_bound_inf

double ipopt_bound(double v) {
  if (std::isinf(v)) return v > 0 ? kIpoptInf : -kIpoptInf;
  return v;
}

class NlpTnlp : public Ipopt::TNLP {
 public:
  NlpTnlp(const NlpProblem& p, bool exact) : p_(p), exact_(exact) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = p_.n;
    m = p_.m;
    nnz_jac_g = static_cast<Ipopt::Index>(p_.jac_rows.size());
    nnz_h_lag = exact_ ? static_cast<Ipopt::Index>(p_.hess_rows.size()) : 0;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override {
    for (int j = 0; j < n; ++j) {
      x_l[j] = ipopt_bound(p_.x_lo[j]);
      x_u[j] = ipopt_bound(p_.x_hi[j]);
    }
    for (int i = 0; i < m; ++i) {
      g_l[i] = ipopt_bound(p_.g_lo[i]);
      g_u[i] = ipopt_bound(p_.g_hi[i]);
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*,
                          Ipopt::Number*, Ipopt::Index, bool, Ipopt::Number*) override {
    for (int j = 0; j < n; ++j) x[j] = p_.x0[j];
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    return guard([&] { return p_.objective(x, &f) && std::isfinite(f); });
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    return guard([&] { return p_.gradient(x, g) && finite(g, n); });
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m,
              Ipopt::Number* g) override {
    if (m == 0) return true;
    return guard([&] { return p_.constraints(x, g) && finite(g, m); });
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index nele,
                  Ipopt::Index* i_row, Ipopt::Index* j_col, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (int k = 0; k < nele; ++k) {
        i_row[k] = p_.jac_rows[k];
        j_col[k] = p_.jac_cols[k];
      }
      return true;
    }
    if (nele == 0) return true;
    return guard([&] { return p_.jacobian(x, values) && finite(values, nele); });
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number sigma, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index nele, Ipopt::Index* i_row,
              Ipopt::Index* j_col, Ipopt::Number* values) override {
    if (!exact_) return false;
    if (values == nullptr) {
      for (int k = 0; k < nele; ++k) {
        i_row[k] = p_.hess_rows[k];
        j_col[k] = p_.hess_cols[k];
      }
      return true;
    }
    return guard([&] { return p_.hessian(x, sigma, lambda, values) && finite(values, nele); });
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    x_.assign(x, x + n);
    g_.assign(g, g + m);
    lambda_.assign(lambda, lambda + m);
    f_ = obj_value;
  }

  static bool finite(const double* v, int n) {
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(v[i])) return false;
    return true;
  }
  template <class F>
  bool guard(F&& f) {
    if (error_) return false;
    try {
      return f();
    } catch (...) {
      error_ = std::current_exception();
      return false;
    }
  }

  const NlpProblem& p_;
  bool exact_;
  std::exception_ptr error_;
  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  std::vector<double> x_, g_, lambda_;
  double f_ = 0;
};

std::string describe(Ipopt::SolverReturn s) {
  switch (s) {
    case Ipopt::SUCCESS:
      return "optimal solution found";
    case Ipopt::MAXITER_EXCEEDED:
      return "maximum iterations exceeded";
    case Ipopt::STOP_AT_TINY_STEP:
      return "stopped at tiny step";
    case Ipopt::STOP_AT_ACCEPTABLE_POINT:
      return "solved to acceptable level";
    case Ipopt::LOCAL_INFEASIBILITY:
      return "converged to a locally infeasible point";
    case Ipopt::RESTORATION_FAILURE:
      return "restoration phase failed";
    case Ipopt::ERROR_IN_STEP_COMPUTATION:
      return "error in step computation";
    case Ipopt::INVALID_NUMBER_DETECTED:
      return "invalid number (NaN/inf) in a callback";
    case Ipopt::TOO_FEW_DEGREES_OF_FREEDOM:
      return "too few degrees of freedom";
    case Ipopt::DIVERGING_ITERATES:
      return "iterates diverging";
    default:
      return "internal error or not run";
  }
}

}  // namespace

const char* to_string(NlpStatus s) {
  switch (s) {
    case NlpStatus::converged:
      return "converged";
    case NlpStatus::acceptable:
      return "acceptable";
    case NlpStatus::infeasible:
      return "infeasible";
    case NlpStatus::max_iterations:
      return "max_iterations";
    default:
      return "failed";
  }
}

std::string NlpProblem::IsValid() const {
  if (n < 1) return "n must be >= 1";
  if (m < 0) return "m must be >= 0";
  const auto un = static_cast<std::size_t>(n), um = static_cast<std::size_t>(m);
  if (x0.size() != un || x_lo.size() != un || x_hi.size() != un)
    return "x0, x_lo and x_hi must have n entries";
  if (g_lo.size() != um || g_hi.size() != um) return "g_lo and g_hi must have m entries";
  if (!objective || !gradient) return "objective or gradient callback missing";
  if (m > 0 && (!constraints || !jacobian)) return "constraints or jacobian callback missing";
  if (jac_rows.size() != jac_cols.size()) return "jac_rows and jac_cols differ in length";
  for (std::size_t k = 0; k < jac_rows.size(); ++k)
    if (jac_rows[k] < 0 || jac_rows[k] >= m || jac_cols[k] < 0 || jac_cols[k] >= n)
      return "Jacobian entry " + std::to_string(k) + " out of range";
  if (hess_rows.size() != hess_cols.size()) return "hess_rows and hess_cols differ in length";
  for (std::size_t k = 0; k < hess_rows.size(); ++k)
    if (hess_cols[k] < 0 || hess_rows[k] < hess_cols[k] || hess_rows[k] >= n)
      return "Hessian entry " + std::to_string(k) + " not in the lower triangle";
  for (std::size_t j = 0; j < un; ++j) {
    if (!(x_lo[j] <= x_hi[j])) return "x[" + std::to_string(j) + "]: lower bound above upper";
    if (!(x0[j] >= x_lo[j] && x0[j] <= x_hi[j]))
      return "x[" + std::to_string(j) + "]: x0 outside its bounds";
  }
  for (std::size_t i = 0; i < um; ++i)
    if (!(g_lo[i] <= g_hi[i])) return "g[" + std::to_string(i) + "]: lower bound above upper";
  return "";
}

NlpResult solve_nlp(const NlpProblem& p, const NlpOptions& o) {
  if (const std::string e = p.IsValid(); !e.empty()) throw std::invalid_argument("solve_nlp: " + e);
  const bool exact = p.hessian && !o.force_limited_memory;
  Ipopt::SmartPtr<NlpTnlp> tnlp = new NlpTnlp(p, exact);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto opt = app->Options();
  opt->SetIntegerValue("print_level", o.print_level);
  opt->SetStringValue("sb", "yes");
  opt->SetNumericValue("tol", o.tol);
  opt->SetNumericValue("constr_viol_tol", o.constr_viol_tol);
  opt->SetIntegerValue("max_iter", o.max_iter);
  opt->SetStringValue("mu_strategy", "adaptive");
  if (!exact) opt->SetStringValue("hessian_approximation", "limited-memory");
  if (app->Initialize() != Ipopt::Solve_Succeeded)
    throw std::runtime_error("solve_nlp: Ipopt failed to initialise");
  app->OptimizeTNLP(Ipopt::GetRawPtr(tnlp));
  if (tnlp->error_) std::rethrow_exception(tnlp->error_);

  NlpResult r;
  switch (tnlp->status_) {
    case Ipopt::SUCCESS:
      r.status = NlpStatus::converged;
      break;
    case Ipopt::STOP_AT_ACCEPTABLE_POINT:
      r.status = NlpStatus::acceptable;
      break;
    case Ipopt::LOCAL_INFEASIBILITY:
      r.status = NlpStatus::infeasible;
      break;
    case Ipopt::MAXITER_EXCEEDED:
    case Ipopt::CPUTIME_EXCEEDED:
      r.status = NlpStatus::max_iterations;
      break;
    default:
      r.status = NlpStatus::failed;
  }
  r.message = describe(tnlp->status_);
  if (auto stats = app->Statistics(); Ipopt::IsValid(stats)) r.iterations = stats->IterationCount();
  r.x = tnlp->x_.empty() ? p.x0 : tnlp->x_;
  r.g = tnlp->g_;
  r.lambda = tnlp->lambda_;
  r.f = tnlp->f_;
  return r;
}

}  // namespace vdvp::solvers

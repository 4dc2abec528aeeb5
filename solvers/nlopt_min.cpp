#include "solvers/nlopt_min.hpp"

#include <nlopt.h>

#include <cmath>
#include <exception>
#include <memory>
#include <stdexcept>

namespace vdvp::solvers {

namespace {

struct CallbackData {
  const MinProblem* problem;
  nlopt_opt opt;
  int evaluations = 0;
  std::exception_ptr error;
};

double objective_thunk(unsigned, const double* x, double* grad, void* data) {
  auto* d = static_cast<CallbackData*>(data);
  ++d->evaluations;
  try {
    return d->problem->objective(x, grad);
  } catch (...) {
    d->error = std::current_exception();
    nlopt_force_stop(d->opt);
    return HUGE_VAL;
  }
}

struct ConstraintData {
  const std::function<double(const double*)>* g;
  CallbackData* parent;
};

double constraint_thunk(unsigned, const double* x, double* grad, void* data) {
  auto* d = static_cast<ConstraintData*>(data);
  if (grad) {
    d->parent->error = std::make_exception_ptr(
        std::invalid_argument("minimize_bounded: constraints are derivative-free only"));
    nlopt_force_stop(d->parent->opt);
    return HUGE_VAL;
  }
  try {
    return (*d->g)(x);
  } catch (...) {
    d->parent->error = std::current_exception();
    nlopt_force_stop(d->parent->opt);
    return HUGE_VAL;
  }
}

}  // namespace

const char* to_string(MinStatus s) {
  switch (s) {
    case MinStatus::converged:
      return "converged";
    case MinStatus::roundoff_limited:
      return "roundoff_limited";
    case MinStatus::max_evaluations:
      return "max_evaluations";
    case MinStatus::max_time:
      return "max_time";
    default:
      return "failed";
  }
}

std::string MinProblem::IsValid() const {
  if (num_params < 1) return "num_params must be >= 1";
  if (!objective) return "objective missing";
  for (const auto& g : inequality)
    if (!g) return "an inequality constraint is empty";
  const size_t n = static_cast<size_t>(num_params);
  if (x0.size() != n) return "x0 must have num_params entries";
  if (!lower.empty() && lower.size() != n) return "lower must be empty or have num_params entries";
  if (!upper.empty() && upper.size() != n) return "upper must be empty or have num_params entries";
  for (size_t j = 0; j < n; ++j) {
    const double lo = lower.empty() ? -INFINITY : lower[j];
    const double hi = upper.empty() ? INFINITY : upper[j];
    if (!std::isfinite(x0[j])) return "x0[" + std::to_string(j) + "] is not finite";
    if (!(lo <= hi)) return "bounds of x[" + std::to_string(j) + "] cross";
    if (x0[j] < lo || x0[j] > hi) return "x0[" + std::to_string(j) + "] outside its bounds";
  }
  return "";
}

MinResult minimize_bounded(const MinProblem& problem, const MinOptions& options) {
  const std::string invalid = problem.IsValid();
  if (!invalid.empty()) throw std::invalid_argument("minimize_bounded: " + invalid);
  const nlopt_algorithm alg = nlopt_algorithm_from_string(options.algorithm.c_str());
  if (static_cast<int>(alg) < 0)
    throw std::invalid_argument("minimize_bounded: unknown NLopt algorithm '" + options.algorithm +
                                "'");
  const unsigned n = static_cast<unsigned>(problem.num_params);
  std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)> opt(nlopt_create(alg, n), &nlopt_destroy);
  if (!opt) throw std::runtime_error("minimize_bounded: nlopt_create failed");

  CallbackData data{&problem, opt.get(), 0, nullptr};
  const bool ok_setup =
      nlopt_set_min_objective(opt.get(), objective_thunk, &data) == NLOPT_SUCCESS &&
      (problem.lower.empty() ||
       nlopt_set_lower_bounds(opt.get(), problem.lower.data()) == NLOPT_SUCCESS) &&
      (problem.upper.empty() ||
       nlopt_set_upper_bounds(opt.get(), problem.upper.data()) == NLOPT_SUCCESS) &&
      nlopt_set_xtol_rel(opt.get(), options.xtol_rel) == NLOPT_SUCCESS &&
      nlopt_set_ftol_rel(opt.get(), options.ftol_rel) == NLOPT_SUCCESS &&
      nlopt_set_ftol_abs(opt.get(), options.ftol_abs) == NLOPT_SUCCESS &&
      nlopt_set_maxeval(opt.get(), options.max_evaluations) == NLOPT_SUCCESS &&
      nlopt_set_maxtime(opt.get(), options.max_time_s) == NLOPT_SUCCESS &&
      (options.initial_step.empty() ||
       (options.initial_step.size() == n &&
        nlopt_set_initial_step(opt.get(), options.initial_step.data()) == NLOPT_SUCCESS)) &&
      nlopt_set_stopval(opt.get(), options.stopval) == NLOPT_SUCCESS;
  if (!ok_setup)
    throw std::invalid_argument("minimize_bounded: NLopt rejected the options for " +
                                options.algorithm);
  std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)> local(nullptr, &nlopt_destroy);
  if (!options.local_algorithm.empty()) {
    const nlopt_algorithm la = nlopt_algorithm_from_string(options.local_algorithm.c_str());
    if (static_cast<int>(la) < 0)
      throw std::invalid_argument("minimize_bounded: unknown NLopt algorithm '" +
                                  options.local_algorithm + "'");
    local.reset(nlopt_create(la, n));
    if (!local || nlopt_set_xtol_rel(local.get(), options.xtol_rel) != NLOPT_SUCCESS ||
        nlopt_set_ftol_rel(local.get(), options.ftol_rel) != NLOPT_SUCCESS ||
        nlopt_set_local_optimizer(opt.get(), local.get()) != NLOPT_SUCCESS)
      throw std::invalid_argument("minimize_bounded: " + options.algorithm + " refused " +
                                  options.local_algorithm + " as its local algorithm");
  }
  std::vector<ConstraintData> cdata;
  cdata.reserve(problem.inequality.size());
  for (const auto& g : problem.inequality) {
    cdata.push_back({&g, &data});
    if (nlopt_add_inequality_constraint(opt.get(), constraint_thunk, &cdata.back(),
                                        problem.constraint_tol) != NLOPT_SUCCESS)
      throw std::invalid_argument("minimize_bounded: " + options.algorithm +
                                  " does not take inequality constraints");
  }

  MinResult out;
  out.x = problem.x0;
  const nlopt_result rc = nlopt_optimize(opt.get(), out.x.data(), &out.f);
  if (data.error) std::rethrow_exception(data.error);
  out.evaluations = data.evaluations;
  out.message = nlopt_result_to_string(rc);
  switch (rc) {
    case NLOPT_SUCCESS:
    case NLOPT_STOPVAL_REACHED:
    case NLOPT_FTOL_REACHED:
    case NLOPT_XTOL_REACHED:
      out.status = MinStatus::converged;
      break;
    case NLOPT_ROUNDOFF_LIMITED:
      out.status = MinStatus::roundoff_limited;
      break;
    case NLOPT_MAXEVAL_REACHED:
      out.status = MinStatus::max_evaluations;
      break;
    case NLOPT_MAXTIME_REACHED:
      out.status = MinStatus::max_time;
      break;
    default:
      out.status = MinStatus::failed;
  }
  if (rc == NLOPT_INVALID_ARGS)
    throw std::invalid_argument("minimize_bounded: NLopt reports invalid arguments for " +
                                options.algorithm + " (global algorithms need finite bounds)");
  return out;
}

}  // namespace vdvp::solvers

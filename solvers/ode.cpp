#include "solvers/ode.hpp"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/error.hpp"
#include "solvers/sundials_kernels.hpp"

namespace vdvp::solvers {

std::string OdeOptions::IsValid(int n) const {
  if (!(rtol > 0.0 && rtol < 1.0)) return "rtol must be in (0, 1)";
  if (atol.size() != 1 && static_cast<int>(atol.size()) != n)
    return "atol must have 1 or " + std::to_string(n) + " entries";
  for (double a : atol)
    if (!(a > 0.0)) return "atol entries must be > 0";
  if (!(max_step >= 0.0)) return "max_step must be >= 0";
  if (!(initial_step >= 0.0)) return "initial_step must be >= 0";
  if (max_order < 1 || max_order > 5) return "max_order must be 1..5";
  if (max_steps < 1) return "max_steps must be >= 1";
  if (max_event_log < 0) return "max_event_log must be >= 0";
  if (jacobian_update_steps < 0) return "jacobian_update_steps must be >= 0";
  if (setup_update_steps < 0) return "setup_update_steps must be >= 0";
  if (!(gamma_change_limit >= 0.0)) return "gamma_change_limit must be >= 0";
  return "";
}

namespace {
// What the callbacks see: the system and, for error weights with references, the tolerances.
struct CallbackData {
  OdeSystem* system = nullptr;
  void* mem = nullptr;  // CVODE's, for the time of y in the error-weight callback
  double rtol = 0;
  std::vector<double> atol, v, s;
};
}  // namespace

struct CvodeIntegrator::Impl {
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;
  N_Vector atol = nullptr;
  N_Vector q = nullptr;
  N_Vector qatol = nullptr;
  N_Vector dky = nullptr, dky_q = nullptr;  // dense-output views onto caller arrays
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  std::string last_error;
  bool initialised = false;
  bool fresh = true;  // no step since the last (re)start: q holds the quadratures at t_
  OdeStats base;      // counters of the segments before the last restart at an event or reinit()
  // Events (all empty when the system has none).
  std::vector<EventSpec> specs;
  std::vector<int> roots;            // CVodeGetRootInfo
  std::vector<EventRecord> pending;  // fired at the last stop, not yet applied
  size_t pending_logged = 0;         // how many of them are the last entries of the log
  std::vector<EventRecord> log;
  long max_log = 0;
  long dropped = 0;
  bool stopped_at_event = false;
  bool terminated = false;
  double event_restart_h = 0.0;  // > 0 after a restart at an event: the step size before it
  CallbackData cb;               // CVODE's user data
};

namespace {

int rhs_cb(realtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* sys = static_cast<CallbackData*>(user)->system;
  return sys->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot)) ? 0 : 1;
}

int quad_cb(realtype t, N_Vector y, N_Vector qdot, void* user) {
  auto* sys = static_cast<CallbackData*>(user)->system;
  return sys->quadrature_rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(qdot)) ? 0 : 1;
}

int root_cb(realtype t, N_Vector y, realtype* g, void* user) {
  auto* sys = static_cast<CallbackData*>(user)->system;
  return sys->event_functions(t, N_VGetArrayPointer(y), g) ? 0 : 1;
}

int jac_cb(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void* user, N_Vector, N_Vector,
           N_Vector) {
  auto* sys = static_cast<CallbackData*>(user)->system;
  const int n = static_cast<int>(SUNDenseMatrix_Rows(J));
  Eigen::Map<Eigen::MatrixXd> Jm(SUNDenseMatrix_Data(J), n, n);  // SUNDIALS dense is column-major
  return sys->jacobian(t, N_VGetArrayPointer(y), N_VGetArrayPointer(fy), Jm) ? 0 : 1;
}

int ewt_cb(N_Vector y, N_Vector ewt, void* user) {
  auto* d = static_cast<CallbackData*>(user);
  const double* yv = N_VGetArrayPointer(y);
  double* w = N_VGetArrayPointer(ewt);
  const int n = static_cast<int>(d->v.size());
  // CVODE weighs the step from t_n with the state at t_n (zn[0]), so the current time is y's.
  double t = 0;
  if (CVodeGetCurrentTime(d->mem, &t) < 0) return -1;
  std::copy(yv, yv + n, d->v.begin());
  std::fill(d->s.begin(), d->s.end(), 1.0);
  d->system->error_reference(t, yv, d->v.data(), d->s.data());
  // s_i = +inf: y_i is outside the error test. Its weight is then tiny (not zero: CVODE's
  // difference quotients divide by it) and the others grow by sqrt(n / n_tested), so the RMS
  // norm over the tested states is what it was without y_i.
  int tested = 0;
  double w_min = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    if (d->s[i] == std::numeric_limits<double>::infinity()) {
      w[i] = 0;
      continue;
    }
    const double tol = d->s[i] * (d->rtol * std::abs(d->v[i]) + d->atol[i]);
    if (!(tol > 0) || !std::isfinite(tol)) return -1;
    w[i] = 1.0 / tol;
    w_min = std::min(w_min, w[i]);
    ++tested;
  }
  if (tested == 0) return -1;
  if (tested < n) {
    const double grow = std::sqrt(static_cast<double>(n) / tested);
    for (int i = 0; i < n; ++i) w[i] = w[i] > 0 ? w[i] * grow : 1e-12 * w_min;
  }
  return 0;
}

void err_cb(int, const char* module, const char* function, char* msg, void* data) {
  auto* impl = static_cast<std::string*>(data);
  *impl = std::string(module) + "/" + function + ": " + msg;
}

void check(int flag, const char* what) {
  if (flag < 0) throw SolverError(std::string("CVODE setup failed in ") + what);
}

}  // namespace

CvodeIntegrator::CvodeIntegrator(OdeSystem& system, const OdeOptions& o)
    : impl_(std::make_unique<Impl>()), system_(system) {
  const int n = system.size();
  if (const std::string e = o.IsValid(n); !e.empty()) throw InputError("solver options", e);
  check(SUNContext_Create(nullptr, &impl_->ctx), "SUNContext_Create");
  impl_->y = N_VNew_Serial(n, impl_->ctx);
  install_fast_vector_ops(impl_->y);  // before CVodeInit: its work vectors are clones of y
  impl_->dky = N_VNewEmpty_Serial(n, impl_->ctx);
  install_fast_vector_ops(impl_->dky);
  N_VConst(0.0, impl_->y);
  impl_->mem = CVodeCreate(CV_BDF, impl_->ctx);
  if (impl_->mem == nullptr) throw SolverError("CVodeCreate failed");
  check(CVodeSetErrHandlerFn(impl_->mem, err_cb, &impl_->last_error), "CVodeSetErrHandlerFn");
  check(CVodeInit(impl_->mem, rhs_cb, 0.0, impl_->y), "CVodeInit");
  impl_->cb.system = &system_;
  check(CVodeSetUserData(impl_->mem, &impl_->cb), "CVodeSetUserData");
  if (system.has_error_reference()) {
    impl_->cb.rtol = o.rtol;
    impl_->cb.atol = o.atol.size() == 1 ? std::vector<double>(n, o.atol[0]) : o.atol;
    impl_->cb.v.assign(n, 0.0);
    impl_->cb.s.assign(n, 1.0);
    impl_->cb.mem = impl_->mem;
    check(CVodeWFtolerances(impl_->mem, ewt_cb), "CVodeWFtolerances");
  } else if (o.atol.size() == 1) {
    check(CVodeSStolerances(impl_->mem, o.rtol, o.atol[0]), "CVodeSStolerances");
  } else {
    impl_->atol = N_VNew_Serial(n, impl_->ctx);
    for (int i = 0; i < n; ++i) NV_Ith_S(impl_->atol, i) = o.atol[i];
    check(CVodeSVtolerances(impl_->mem, o.rtol, impl_->atol), "CVodeSVtolerances");
  }
  impl_->A = SUNDenseMatrix(n, n, impl_->ctx);
  install_fast_matrix_ops(impl_->A);
  impl_->LS = make_dense_lu_solver(impl_->y, impl_->A, impl_->ctx);
  if (impl_->LS == nullptr) throw SolverError("could not create the dense LU solver");
  check(CVodeSetLinearSolver(impl_->mem, impl_->LS, impl_->A), "CVodeSetLinearSolver");
  if (o.use_analytic_jacobian && system.has_jacobian())
    check(CVodeSetJacFn(impl_->mem, jac_cb), "CVodeSetJacFn");
  if (o.max_step > 0) check(CVodeSetMaxStep(impl_->mem, o.max_step), "CVodeSetMaxStep");
  if (o.initial_step > 0) check(CVodeSetInitStep(impl_->mem, o.initial_step), "CVodeSetInitStep");
  check(CVodeSetMaxOrd(impl_->mem, o.max_order), "CVodeSetMaxOrd");
  check(CVodeSetMaxNumSteps(impl_->mem, o.max_steps), "CVodeSetMaxNumSteps");
  check(CVodeSetMaxErrTestFails(impl_->mem, 20), "CVodeSetMaxErrTestFails");
  if (o.jacobian_update_steps > 0)
    check(CVodeSetJacEvalFrequency(impl_->mem, o.jacobian_update_steps),
          "CVodeSetJacEvalFrequency");
  if (o.setup_update_steps > 0)
    check(CVodeSetLSetupFrequency(impl_->mem, o.setup_update_steps), "CVodeSetLSetupFrequency");
  if (o.gamma_change_limit > 0)
    check(CVodeSetDeltaGammaMaxLSetup(impl_->mem, o.gamma_change_limit),
          "CVodeSetDeltaGammaMaxLSetup");
  if (o.stability_limit_detection)
    check(CVodeSetStabLimDet(impl_->mem, SUNTRUE), "CVodeSetStabLimDet");
  if (system.quadrature_size() > 0) {
    impl_->q = N_VNew_Serial(system.quadrature_size(), impl_->ctx);
    install_fast_vector_ops(impl_->q);
    impl_->dky_q = N_VNewEmpty_Serial(system.quadrature_size(), impl_->ctx);
    install_fast_vector_ops(impl_->dky_q);
    N_VConst(0.0, impl_->q);
    check(CVodeQuadInit(impl_->mem, quad_cb, impl_->q), "CVodeQuadInit");
    const std::vector<double> qa = system.quadrature_atol();
    if (!qa.empty()) {  // integrals of fast outputs need their own error control (else biased)
      impl_->qatol = N_VNew_Serial(system.quadrature_size(), impl_->ctx);
      for (int i = 0; i < system.quadrature_size(); ++i) NV_Ith_S(impl_->qatol, i) = qa[i];
      check(CVodeQuadSVtolerances(impl_->mem, o.rtol, impl_->qatol), "CVodeQuadSVtolerances");
      check(CVodeSetQuadErrCon(impl_->mem, SUNTRUE), "CVodeSetQuadErrCon");
    }
  }
  check(CVodeSetMaxConvFails(impl_->mem, 50), "CVodeSetMaxConvFails");
  impl_->max_log = o.max_event_log;
  impl_->specs = system.event_specs();
  const int ne = static_cast<int>(impl_->specs.size());
  if (ne > 0) {  // no root finding at all otherwise: event-free systems run exactly as before
    std::vector<int> dir(ne);
    for (int k = 0; k < ne; ++k) {
      dir[k] = impl_->specs[k].direction;
      if (dir[k] < -1 || dir[k] > 1)
        throw InputError("event specs",
                         "event '" + impl_->specs[k].name + "': direction must be -1, 0 or +1");
    }
    check(CVodeRootInit(impl_->mem, ne, root_cb), "CVodeRootInit");
    check(CVodeSetRootDirection(impl_->mem, dir.data()), "CVodeSetRootDirection");
    // A g that is exactly zero at a (re)start is usual here (a reset onto the switching surface).
    check(CVodeSetNoInactiveRootWarn(impl_->mem), "CVodeSetNoInactiveRootWarn");
    impl_->roots.resize(ne);
    impl_->pending.reserve(ne);
  }
}

CvodeIntegrator::~CvodeIntegrator() {
  if (impl_->mem) CVodeFree(&impl_->mem);
  if (impl_->LS) SUNLinSolFree(impl_->LS);
  if (impl_->A) SUNMatDestroy(impl_->A);
  if (impl_->atol) N_VDestroy(impl_->atol);
  if (impl_->q) N_VDestroy(impl_->q);
  if (impl_->qatol) N_VDestroy(impl_->qatol);
  if (impl_->y) N_VDestroy(impl_->y);
  if (impl_->dky) N_VDestroy(impl_->dky);
  if (impl_->dky_q) N_VDestroy(impl_->dky_q);
  if (impl_->ctx) SUNContext_Free(&impl_->ctx);
}

void CvodeIntegrator::reset(double t0, const double* y0) {
  const int n = system_.size();
  double* y = N_VGetArrayPointer(impl_->y);
  for (int i = 0; i < n; ++i) y[i] = y0[i];
  check(CVodeReInit(impl_->mem, t0, impl_->y), "CVodeReInit");
  if (impl_->q) {
    N_VConst(0.0, impl_->q);
    check(CVodeQuadReInit(impl_->mem, impl_->q), "CVodeQuadReInit");
  }
  t_ = t0;
  impl_->initialised = true;
  impl_->fresh = true;
  impl_->base = OdeStats{};
  impl_->pending.clear();
  impl_->pending_logged = 0;
  impl_->log.clear();
  impl_->dropped = 0;
  impl_->stopped_at_event = false;
  impl_->terminated = false;
  impl_->event_restart_h = 0.0;
}

// A new initial-value problem from (t, y) that continues the quadratures and counters;
// y = nullptr restarts from impl_->y (changed in place by on_event).
void CvodeIntegrator::restart(double t, const double* y) {
  if (impl_->q && !impl_->fresh) {  // else q already holds the values at the last (re)start
    if (CVodeGetQuadDky(impl_->mem, t, 0, impl_->q) < 0)
      throw SolverError("restart at t = " + std::to_string(t) + " s outside the last step");
  }
  if (y != nullptr) std::copy(y, y + system_.size(), N_VGetArrayPointer(impl_->y));
  const OdeStats now = stats();  // CVodeReInit zeroes CVODE's counters
  impl_->base.steps = now.steps;
  impl_->base.rhs_evals = now.rhs_evals;
  impl_->base.jac_evals = now.jac_evals;
  impl_->base.error_test_failures = now.error_test_failures;
  impl_->base.nonlinear_failures = now.nonlinear_failures;
  check(CVodeReInit(impl_->mem, t, impl_->y), "CVodeReInit");
  if (impl_->q) check(CVodeQuadReInit(impl_->mem, impl_->q), "CVodeQuadReInit");
  t_ = t;
  impl_->fresh = true;
  impl_->pending.clear();
  impl_->pending_logged = 0;
  impl_->stopped_at_event = false;
  impl_->terminated = false;
  impl_->event_restart_h = 0.0;
}

void CvodeIntegrator::reinit(double t, const double* y) { restart(t, y); }

void CvodeIntegrator::set_stop_time(double tstop) {
  check(CVodeSetStopTime(impl_->mem, tstop), "CVodeSetStopTime");  // CVodeReInit keeps it
}

void CvodeIntegrator::apply_pending_events() {
  if (system_.on_event(t_, N_VGetArrayPointer(impl_->y), impl_->pending)) {
    for (size_t i = impl_->log.size() - impl_->pending_logged; i < impl_->log.size(); ++i)
      impl_->log[i].reset = true;
    realtype h = 0;
    CVodeGetLastStep(impl_->mem, &h);
    restart(t_, nullptr);
    impl_->event_restart_h = h;
  } else {
    impl_->pending.clear();
    impl_->pending_logged = 0;
  }
}

double CvodeIntegrator::one_step(double tout) {
  if (impl_->terminated) return t_;
  if (!impl_->pending.empty()) apply_pending_events();
  impl_->stopped_at_event = false;
  if (impl_->event_restart_h > 0) {
    // CVODE sizes the first step of a restart by the distance to tout (at most a tenth of it)
    // and refuses a tout within roundoff. An event just short of the caller's target (events
    // at output times) would restart with a needlessly tiny step or not at all, so aim the
    // first step at least one pre-event step ahead; one-step mode passes tout anyway.
    tout = std::max(tout, t_ + impl_->event_restart_h);
    impl_->event_restart_h = 0.0;
  }
  realtype t = t_;
  const int flag = CVode(impl_->mem, tout, impl_->y, &t, CV_ONE_STEP);
  impl_->fresh = false;
  if (flag < 0) {
    std::ostringstream msg;
    msg.precision(9);
    msg << "integration failed at t = " << t_ << " s (" << impl_->last_error << "); state:";
    const double* y = N_VGetArrayPointer(impl_->y);
    for (int i = 0; i < system_.size(); ++i) msg << (i ? ", " : " ") << y[i];
    throw SolverError(msg.str());
  }
  t_ = t;
  if (flag == CV_ROOT_RETURN) {
    check(CVodeGetRootInfo(impl_->mem, impl_->roots.data()), "CVodeGetRootInfo");
    for (size_t k = 0; k < impl_->roots.size(); ++k) {
      if (impl_->roots[k] == 0) continue;
      const EventSpec& spec = impl_->specs[k];
      impl_->pending.push_back({t_, static_cast<int>(k), spec.name, impl_->roots[k], false});
      if (static_cast<long>(impl_->log.size()) < impl_->max_log) {
        impl_->log.push_back(impl_->pending.back());
        ++impl_->pending_logged;
      } else {
        ++impl_->dropped;
      }
      if (spec.terminal) impl_->terminated = true;
    }
    impl_->stopped_at_event = true;
  }
  return t_;
}

double CvodeIntegrator::step_to(double tout) {
  while (t_ < tout && !impl_->terminated) one_step(tout);
  return t_;
}

bool CvodeIntegrator::stopped_at_event() const { return impl_->stopped_at_event; }
bool CvodeIntegrator::terminated() const { return impl_->terminated; }
const std::vector<EventRecord>& CvodeIntegrator::event_log() const { return impl_->log; }
long CvodeIntegrator::events_dropped() const { return impl_->dropped; }

void CvodeIntegrator::clear_event_log() {
  impl_->log.clear();
  impl_->dropped = 0;
  impl_->pending_logged = 0;
}

void CvodeIntegrator::interpolate(double t, double* y) const {
  N_VSetArrayPointer(y, impl_->dky);
  const int flag = CVodeGetDky(impl_->mem, t, 0, impl_->dky);
  if (flag < 0)
    throw SolverError("dense output requested outside the last step at t = " + std::to_string(t));
}

void CvodeIntegrator::interpolate_quadrature(double t, double* q) const {
  const int nq = system_.quadrature_size();
  if (nq == 0) return;
  N_VSetArrayPointer(q, impl_->dky_q);
  const int flag = CVodeGetQuadDky(impl_->mem, t, 0, impl_->dky_q);
  if (flag < 0)
    throw SolverError("quadrature output requested outside the last step at t = " +
                      std::to_string(t));
}

const double* CvodeIntegrator::state() const { return N_VGetArrayPointer(impl_->y); }

long CvodeIntegrator::steps() const {
  long v = 0;
  CVodeGetNumSteps(impl_->mem, &v);
  return impl_->base.steps + v;
}

OdeStats CvodeIntegrator::stats() const {
  OdeStats s;
  const OdeStats& b = impl_->base;
  // Before the first step of a (re)start CVODE's linear-solver counters still hold the values of
  // the previous segment (they are zeroed at the first step), which base already counts.
  if (impl_->fresh) {
    s = b;
    s.last_order = 0;
    s.last_step = 0.0;
    return s;
  }
  long v = 0;
  CVodeGetNumSteps(impl_->mem, &v);
  s.steps = b.steps + v;
  CVodeGetNumRhsEvals(impl_->mem, &v);
  s.rhs_evals = b.rhs_evals + v;
  long lin_rhs = 0;
  CVodeGetNumLinRhsEvals(impl_->mem, &lin_rhs);
  s.rhs_evals += lin_rhs;
  CVodeGetNumJacEvals(impl_->mem, &v);
  s.jac_evals = b.jac_evals + v;
  CVodeGetNumErrTestFails(impl_->mem, &v);
  s.error_test_failures = b.error_test_failures + v;
  CVodeGetNumNonlinSolvConvFails(impl_->mem, &v);
  s.nonlinear_failures = b.nonlinear_failures + v;
  int q = 0;
  CVodeGetLastOrder(impl_->mem, &q);
  s.last_order = q;
  realtype h = 0;
  CVodeGetLastStep(impl_->mem, &h);
  s.last_step = h;
  return s;
}

}  // namespace vdvp::solvers

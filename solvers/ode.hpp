#pragma once
// A small wrapper around SUNDIALS CVODE(S) (BDF, Newton, dense direct linear solver) for stiff
// systems. CVODES is CVODE plus quadratures: integrals of outputs ride along with the steps but
// stay out of the Newton system and the error test, so revolution means are exact integrals.
// The system is const-free state-outside-model: the caller owns y; CVODE only sees callbacks.
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

namespace vdvp::solvers {

// One event (root) function g_k of a system. CVODE locates its sign changes inside each step.
struct EventSpec {
  std::string name;
  int direction = 0;      // +1: fires only when g rises through 0; -1: only when it falls; 0: both
  bool terminal = false;  // the integration stops at this event
};

struct EventRecord {
  double t = 0;
  int index = -1;  // into event_specs()
  std::string name;
  int direction = 0;   // +1 rising, -1 falling (the actual crossing)
  bool reset = false;  // the system changed the state at this event (known once applied)
};

class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  virtual int size() const = 0;
  // dy/dt = f(t, y). Must not allocate in hot loops. Return false on a recoverable failure
  // (e.g. a non-finite intermediate) so CVODE retries with a smaller step.
  virtual bool rhs(double t, const double* y, double* ydot) = 0;
  // Dense Jacobian df/dy (column-major, J(i, j) = dfi/dyj). fy = f(t, y) is supplied.
  virtual bool has_jacobian() const { return false; }
  virtual bool jacobian(double /*t*/, const double* /*y*/, const double* /*fy*/,
                        Eigen::Ref<Eigen::MatrixXd> /*J*/) {
    return false;
  }
  // Optional quadratures q' = g(t, y) (not fed back into f).
  virtual int quadrature_size() const { return 0; }
  virtual bool quadrature_rhs(double /*t*/, const double* /*y*/, double* /*qdot*/) { return false; }
  // Absolute tolerances of the quadratures; empty = quadratures stay out of the error test.
  virtual std::vector<double> quadrature_atol() const { return {}; }
  // Event (root) functions g_k(t, y), k < event_specs().size(); CVODE locates sign changes.
  // The specs are read once, when the integrator is built. Return false on failure: the
  // integration then fails with a SolverError. CVODE compares g at the ends of each step, so
  // two crossings inside one step cancel: keep max_step below the shortest time between events.
  virtual std::vector<EventSpec> event_specs() const { return {}; }
  virtual bool event_functions(double /*t*/, const double* /*y*/, double* /*g*/) { return true; }
  // Called at a located event with the events that fired there (same t; their reset flags are
  // still false). May change y in place (a state reset); returns true if it did -- and also when
  // it switched something the right-hand side depends on, since that is a discontinuity too.
  // The integrator then restarts from (t, y) as a new initial-value problem (CVodeReInit) with
  // the quadratures keeping their values at t.
  virtual bool on_event(double /*t*/, double* /*y*/, const std::vector<EventRecord>& /*fired*/) {
    return false;
  }
  // Optional error weights. With has_error_reference(), the local error of component i is
  // weighed by 1 / (s_i (rtol |v_i| + atol_i)) instead of CVODE's 1 / (rtol |y_i| + atol_i), with
  // v = v(t, y) and s = s(t, y) > 0 filled by error_reference (on entry v = y, s = 1). v_i = y_i -
  // r_i is the error test of y_i - r_i as the state: a pressure whose flow is set by a small drop
  // to a neighbour is held relative to that drop. s_i = dy_i/dp_i with v_i = p_i holds a state
  // y_i = y(p_i) (a mass) to the error of its pressure p_i. s_i = +inf takes y_i out of the error
  // test (an integral that only closes a balance); the norm is then the RMS over the others.
  virtual bool has_error_reference() const { return false; }
  virtual void error_reference(double /*t*/, const double* /*y*/, double* /*v*/,
                               double* /*s*/) const {}
};

struct OdeOptions {
  double rtol = 1e-6;
  std::vector<double> atol = {1e-8};  // one value for all components, or one per component
  double max_step = 0.0;              // 0 = unlimited (seconds)
  double initial_step = 0.0;          // 0 = CVODE's estimate
  int max_order = 5;                  // BDF order limit (1..5)
  long max_steps = 500000;            // per call to advance()
  bool use_analytic_jacobian = true;  // else CVODE's internal difference quotient
  long max_event_log = 100000;        // events kept in the log; later ones are counted, not kept
  // Newton/Jacobian reuse and BDF stability (CVODE's defaults when 0/false): steps between
  // Jacobian updates (msbj), between linear-solver setups (msbp), the relative change of gamma
  // that forces a setup (dgmax), and the detection of BDF stability limits at orders 3-5.
  int jacobian_update_steps = 0;
  int setup_update_steps = 0;
  double gamma_change_limit = 0.0;
  bool stability_limit_detection = false;
  // "" when valid, else the name of the bad field and why.
  std::string IsValid(int n) const;
};

struct OdeStats {
  long steps = 0;
  long rhs_evals = 0;  // includes those spent on difference-quotient Jacobians
  long jac_evals = 0;
  long error_test_failures = 0;
  long nonlinear_failures = 0;
  int last_order = 0;
  double last_step = 0.0;
  long failures() const { return error_test_failures + nonlinear_failures; }
};

class CvodeIntegrator {
 public:
  CvodeIntegrator(OdeSystem& system, const OdeOptions& options);
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  // Starts the integration afresh at t0 with state y0: quadratures zeroed, statistics zeroed,
  // event log cleared, terminated() cleared.
  void reset(double t0, const double* y0);
  // Restarts from (t, y) after a discontinuity the caller knows about, keeping the quadratures
  // (their values at t: with quadratures t must lie inside the last step, else SolverError and
  // nothing changes), the statistics and the event log. Clears terminated(); events not yet
  // applied are dropped (on_event is not called for them). History before t is gone.
  void reinit(double t, const double* y);
  // Takes internal steps until t >= tout (never beyond tstop when set); returns the time reached.
  // Stops early, at the event time, when a terminal event fires.
  // Throws SolverError with the time and the state when CVODE fails.
  double step_to(double tout);
  // One internal step towards tout. Returns at the event time when an event fires: the event is
  // logged at once but applied lazily, so the caller may still interpolate() up to the event time
  // (the state just before any reset); the next one_step()/step_to() first calls
  // system.on_event(...) and, if it reports a change, restarts from the event (reinit), then
  // continues. After such a restart at t the interpolation history before t is gone.
  // Events at a terminal stop are logged but never applied (nothing follows them).
  double one_step(double tout);
  bool stopped_at_event() const;  // the last one_step() ended at an event
  // A terminal event fired; one_step()/step_to() then return time() at once.
  bool terminated() const;
  const std::vector<EventRecord>& event_log() const;
  long events_dropped() const;  // beyond max_event_log
  void clear_event_log();
  // Dense output anywhere inside the last step: y(t) from CVODE's interpolating polynomial.
  void interpolate(double t, double* y) const;
  // Quadratures at t inside the last step (zero at reset, continued through restarts).
  void interpolate_quadrature(double t, double* q) const;
  void set_stop_time(double tstop);
  double time() const { return t_; }
  const double* state() const;
  // Counters since reset(), summed over the restarts at events and reinit().
  OdeStats stats() const;
  long steps() const;  // internal steps so far (cheap; stats() queries every counter)

 private:
  struct Impl;
  void restart(double t, const double* y);
  void apply_pending_events();
  std::unique_ptr<Impl> impl_;
  OdeSystem& system_;
  double t_ = 0.0;
};

}  // namespace vdvp::solvers

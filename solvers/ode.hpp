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
  bool reset = false;  // the system changed the state at this event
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
  virtual std::vector<EventSpec> event_specs() const { return {}; }
  virtual bool event_functions(double /*t*/, const double* /*y*/, double* /*g*/) { return true; }
  // Called at a located event with the events that fired there. May change y in place (a state
  // reset); returns true if it did.
  virtual bool on_event(double /*t*/, double* /*y*/, const std::vector<EventRecord>& /*fired*/) {
    return false;
  }
};

struct OdeOptions {
  double rtol = 1e-6;
  std::vector<double> atol = {1e-8};  // one value for all components, or one per component
  double max_step = 0.0;              // 0 = unlimited (seconds)
  double initial_step = 0.0;          // 0 = CVODE's estimate
  int max_order = 5;                  // BDF order limit (1..5)
  long max_steps = 500000;            // per call to advance()
  bool use_analytic_jacobian = true;  // else CVODE's internal difference quotient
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

  // Starts (or restarts, e.g. after a discontinuity) the integration at t0 with state y0.
  void reset(double t0, const double* y0);
  // Takes internal steps until t >= tout (never beyond tstop when set); returns the time reached.
  // Throws SolverError with the time and the state when CVODE fails.
  double step_to(double tout);
  // One internal step towards tout.
  double one_step(double tout);
  // Dense output anywhere inside the last step: y(t) from CVODE's interpolating polynomial.
  void interpolate(double t, double* y) const;
  // Quadratures at t inside the last step (zero at reset).
  void interpolate_quadrature(double t, double* q) const;
  void set_stop_time(double tstop);
  double time() const { return t_; }
  const double* state() const;
  OdeStats stats() const;
  long steps() const;  // internal steps so far (cheap; stats() queries every counter)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  OdeSystem& system_;
  double t_ = 0.0;
};

}  // namespace vdvp::solvers

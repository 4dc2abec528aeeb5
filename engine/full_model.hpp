#pragma once
// The full lumped-parameter pump model (Ch. 3 DC and port modules + Ch. 6 adjustment system),
// composed from the components of engine/pump_components.hpp for one case, as an ODE system for
// CVODE. The state vector lives outside.
//
// State layout: p_DC1..p_DCn, p_HP, p_LP [Pa abs]; with a free stator also beta [rad],
// dbeta/dt [rad/s], p_SC [Pa abs] and, when driven by a flow Q_D(t), p_D [Pa abs]; then the
// states of the outlet load (a line's pressure, a relief poppet's opening).
#include <memory>
#include <vector>

#include "engine/case.hpp"
#include "engine/geometry_tables.hpp"
#include "engine/pump_components.hpp"
#include "engine/system.hpp"
#include "solvers/ode.hpp"

namespace vdvp::engine {

// How add_pump() wires the pump: the model of the DOE and transient runs (the defaults, with the
// stator mode of the case) or a plant of a control system (speed and load from a duty cycle).
struct PumpWiring {
  StatorMode::Kind stator = StatorMode::Kind::kLocked;
  ShaftSpeed speed = ShaftSpeed::kConstant;         // kInput: "dc.omega" left to the caller
  LoadCoefficients load = LoadCoefficients::kCase;  // kInputs: "outlet.load_a", "outlet.load_b"
};

// Adds the components of the full model for case c, named dc, stator (with balance when locked,
// chambers when free) and outlet (a LineLoad when the case's outlet is a line, else an Outlet),
// and connects them. Left to the caller: the chambers' drive ("chambers.q_d" or
// "chambers.p_d_drive") with a free stator, and the inputs the wiring names above.
void add_pump(SystemBuilder& b, const Case& c, const CaseFluid& f,
              std::shared_ptr<const GeometryTables> geo, std::shared_ptr<const AreaTable> areas,
              const PumpWiring& w);

// Instantaneous quantities at one state, for outputs and statistics. Flows in m^3/s, moments N m,
// pressures Pa (absolute unless named gauge).
struct Observables {
  double t = 0, phi = 0;                          // time, shaft angle (DC 1 centroid angle) [rad]
  std::vector<double> p_dc, q_hp, q_lp, q_floor;  // per DC; q_* positive into the DC
  double p_hp = 0, p_lp = 0, p_a = 0;
  double q_a = 0;         // delivered flow (3.24), positive to the load
  double q_in = 0;        // suction inflow (3.27)
  double q_delivery = 0;  // flow from the DCs into the delivery port, -sum Q_rHPi
  double q_suction = 0;   // flow from the suction port into the DCs, sum Q_rLPi
  double q_floor_sum = 0;
  double q_kin = 0;                    // kinematic flow: delivery-stroke parts of dV/dt (Sec. 5.4)
  double m_dc = 0, m_vo = 0, m_1 = 0;  // (3.54) and (3.81) corrected (tip loads, bore-normal vane
                                       // arm, distributed oil), (3.82); positive increases beta
  // Shaft torque, positive when it resists rotation: m_p energy-consistent (3.41 with the vane
  // tip loads: -sum p_i dV_i/dphi + inertia), m_p_text (3.41) as printed.
  double m_p = 0;
  double m_p_text = 0;
  double beta = 0, beta_dot = 0;
  double p_d_gauge = 0;  // control pressure; with a locked stator the p_D that would hold it (8.2)
  double p_sc_gauge = 0;
  double q_d = 0, q_se_d = 0, q_case = 0;
  double mass_stored = 0;  // mass in the DCs and ports over the tank density [m^3]
};

// Outputs integrated exactly as CVODES quadratures, so revolution means are not sampled.
enum Quadrature : int {
  kQuadQa,
  kQuadQin,
  kQuadQdelivery,
  kQuadQsuction,
  kQuadQfloor,
  kQuadQkin,
  kQuadM1,
  kQuadMdc,
  kQuadMvo,
  kQuadMp,
  kQuadMpText,
  kQuadPhp,
  kQuadPlp,
  kQuadPa,
  kQuadPd,
  kQuadBeta,
  // Mass flows / rho(p_tank): from the tank, to the outlet, floor make-up. Integrated as states
  // of the chambers (DisplacementChambers), not by the quadratures: quadrature_size() stops here
  // and integrals() fills them from the state.
  kQuadMassIn,
  kQuadMassOut,
  kQuadMassFloor,
  kQuadCount
};

class FullPumpModel final : public solvers::OdeSystem {
 public:
  FullPumpModel(const Case& c, std::shared_ptr<const GeometryTables> geo,
                std::shared_ptr<const AreaTable> areas);
  ~FullPumpModel() override;

  int size() const override { return sys_->size(); }
  bool rhs(double t, const double* y, double* ydot) override { return sys_->rhs(t, y, ydot); }
  bool has_jacobian() const override { return true; }
  bool jacobian(double t, const double* y, const double* fy,
                Eigen::Ref<Eigen::MatrixXd> J) override {
    return sys_->jacobian(t, y, fy, J);
  }
  int quadrature_size() const override { return kQuadMassIn; }
  bool quadrature_rhs(double t, const double* y, double* q) override {
    return sys_->quadrature_rhs(t, y, q);
  }
  std::vector<double> quadrature_atol() const override { return sys_->quadrature_atol(); }
  std::vector<solvers::EventSpec> event_specs() const override { return sys_->event_specs(); }
  bool event_functions(double t, const double* y, double* g) override {
    return sys_->event_functions(t, y, g);
  }
  bool on_event(double t, double* y, const std::vector<solvers::EventRecord>& fired) override {
    return sys_->on_event(t, y, fired);
  }

  bool has_error_reference() const override { return true; }
  void error_reference(double t, const double* y, double* v, double* s) const override;

  void initial_state(double* y) const { sys_->initial_state(y); }
  std::vector<double> abs_tolerances() const { return sys_->abs_tolerances(); }
  void observe(double t, const double* y, Observables& o) const;

  // The pressures of the DCs and ports (n_dc() + 2: DCs, p_hp, p_lp [Pa abs]) of a state at t,
  // and the other way (the DC and port masses of y; its other states are left alone).
  void pressures(double t, const double* y, double* p) const;
  // q[0, kQuadCount): the quadratures (q[0, kQuadMassIn), the integrator's) completed with the
  // integrated mass flows of the state y at the same time.
  void integrals(const double* y, double* q) const;
  void set_pressures(double t, const double* p, double* y) const;
  // Every DC and port pressure of y at t below p_limit [Pa abs] (DisplacementChambers).
  bool pressures_below(double t, const double* y, double p_limit) const;

  int n_dc() const { return n_dc_; }
  // The masses of the ports (DisplacementChambers: states 0 .. n_dc() - 1 are the DCs').
  int i_hp() const { return n_dc_; }
  int i_lp() const { return n_dc_ + 1; }
  int i_beta() const { return i_beta_; }
  int i_pd() const { return i_pd_; }
  int i_line() const { return i_line_; }  // an outlet line's pressure state, -1 without one
  bool free_stator() const { return i_beta_ >= 0; }
  const Case& case_() const { return c_; }
  const System& system() const { return *sys_; }
  System& system() { return *sys_; }

 private:
  Case c_;
  std::unique_ptr<System> sys_;
  const DisplacementChambers* dc_ = nullptr;
  mutable std::vector<int> hints_;  // pressures()' fluid-table cells (speed only)
  int n_dc_, i_beta_ = -1, i_pd_ = -1;
  // Error references (error_reference): the load-side pressure of the load orifice, a line
  // state (i_line_ >= 0) or the outlet evaluated at p_HP, and the tank pressure behind the filter.
  int i_line_ = -1;
  std::unique_ptr<Outlet> load_;
  double p_tank_ = 0;
  // Signal indices read by observe().
  struct Probes;
  std::unique_ptr<Probes> probes_;
};

}  // namespace vdvp::engine

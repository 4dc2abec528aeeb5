#pragma once
// The full model of Ch. 3 and 6 as components (engine/component.hpp): the displacement chambers
// with their ports, the outlet load, the stator (locked or free), the control and spring
// chambers, and time-table inputs. engine/pump_system.hpp wires them for a case.
#include <memory>
#include <optional>
#include <vector>

#include "engine/case.hpp"
#include "engine/component.hpp"
#include "engine/geometry_tables.hpp"
#include "engine/stator.hpp"

namespace vdvp::engine {

class FluidTable;  // engine/fluid_table.hpp

// Fluid properties the orifices and volumes of one case share (Sec. 3.7).
struct CaseFluid {
  double rho = 0, mu = 0, orifice_c = 0, inv_ps = 0;  // orifice_c = Cd sqrt(2/rho) (3.19)
  double T_C = 0, air = 0;
  bool upstream_density = true;  // Case::solver.orifice_density == kUpstream
  std::shared_ptr<const OilModel> oil;
  double k_mix(double p_abs) const;     // (3.21), floored at 1 kPa for Newton iterates
  double k_mix_dp(double p_abs) const;  // its derivative
  // k_mix, k_mix_dp and rho_hat = exp(ln rho_mix) at one pressure, with one oil evaluation;
  // ln rho_mix is the density whose tangent modulus is k_mix (r_air ln p + the oil's
  // int dp / K_oil, same 1 kPa floor). The density ratios of the upstream-density orifices are
  // quotients of rho_hat, with no exp per flow.
  struct Point {
    double K, K_dp, rho_hat;
  };
  Point point(double p_abs) const;
  double rho_hat_tank = 0;           // point(p_tank).rho_hat, set by case_fluid()
  std::optional<TaitIsotherm> tait;  // the oil at T_C when it is a Tait isotherm (case_fluid())
  OilModel::State oil_at(double p_abs) const;  // the oil at T_C: through tait when it is set
  // Turbulent orifice (3.19-3.20): q = Cd A tanh(dp/ps) sqrt(2|dp|/rho), and dq/d(dp).
  void orifice(double area, double dp, double& q, double& dq) const;
};
CaseFluid case_fluid(const Case& c);

// The shaft speed the chambers turn at: the case's constant omega (phi = omega t, the DOE and
// the periodic steady state), or an input (a duty cycle's speed) with the shaft angle phi a state.
enum class ShaftSpeed { kConstant, kInput };

// Displacement chambers, delivery and suction ports and the suction filter (Ch. 3).
// States m_dc1..m_dcN, m_hp, m_lp: the mass in each volume over the density at tank pressure
// [m^3], and, at ShaftSpeed::kInput, phi [rad] (phi' = omega). The pressures are outputs (p_hp,
// p_lp; per DC through p()): p = rho_hat^-1(rho_hat_tank m / V) (3.21-3.22). Masses, not
// pressures, because the flows between the volumes then cancel exactly in the right-hand side:
// the total mass is a linear invariant, which BDF keeps to round-off, where pressure states lost
// up to 3e-4 of the mass drawn per revolution (the error of the low-K, air-laden chambers). Each
// state is still held to its pressure's tolerance (error_reference; atol in Pa).
// Inputs beta, beta_dot (kinematics), q_a (the flow the outlet takes from the delivery port),
// g_a = d q_a / d p_hp (its conductance, for the Jacobian) and, at ShaftSpeed::kInput, omega
// [rad/s]. Outputs the flows and moments of Sec. 3.8-3.10: m_dc and m_p are the energy-consistent
// stator moment and shaft torque (with the vane tip loads), m_p_text the torque of (3.41) as
// printed. The mass balance: states m_in (from the tank), m_out (to the outlet) and m_floor
// (make-up) integrate the mass flows over the density at tank pressure [m^3]. States, not
// quadratures: inside the Newton system with the volumes, their sum with the volumes' masses is
// an invariant of every iterate (the Jacobian's columns sum to zero), where quadratures took the
// flows of the converged state and left the Newton residual, up to 3e-4 of the mass drawn per
// revolution, in the balance. They are outside the error test.
class DisplacementChambers final : public Component {
 public:
  DisplacementChambers(const Case& c, const CaseFluid& f, std::shared_ptr<const GeometryTables> geo,
                       std::shared_ptr<const AreaTable> areas,
                       ShaftSpeed speed = ShaftSpeed::kConstant);
  enum Out {
    kMdc,
    kMvo0,
    kCadd,
    kQdelivery,
    kQsuction,
    kQin,
    kQfloor,
    kQkin,
    kMp,
    kMpText,
    kMassStored,
    kPhp,
    kPlp,
    kOutCount
  };
  enum In { kBeta, kBetaDot, kQa, kGa, kOmega };
  struct Work;  // per-DC intermediate results (Scratch)
  std::unique_ptr<Scratch> make_scratch() const override;
  void initial_state(double* x) const override;
  bool evaluate_outputs(const Context& c, Scratch* s, double* y) const override;
  bool derivatives(const Context& c, Scratch* s, double* xdot) const override;
  bool jacobian(const Context& c, Scratch* s, JacobianBlocks& J) const override;
  // Each mass is held to the tolerance of its pressure: v = p, scale = d m / d p = m / K.
  bool has_error_reference() const override { return true; }
  void error_reference(const Scratch* s, const double* x, double* v, double* scale) const override;
  // The states <-> the pressures p (n_dc() DCs, then p_hp, p_lp [Pa abs]) at shaft angle phi and
  // stator angle beta (the DC volumes); to_state() leaves phi's state alone. to_pressures() gives
  // NaN for a mass that no pressure has; hints (n_dc() + 2, FluidTable::from_density) only speed
  // up the next call.
  void to_state(double phi, double beta, const double* p, double* x) const;
  void to_pressures(double phi, double beta, const double* x, double* p, int* hints) const;
  // Every DC and port pressure of x below p_limit (and the masses positive), without inverting
  // the fluid: a mass over its volume against the density at p_limit.
  bool pressures_below(double phi, double beta, const double* x, double p_limit) const;
  int n_dc() const { return n_dc_; }
  // Index of the shaft angle among this component's states; -1 at constant speed.
  int i_phi() const { return i_phi_; }
  // Indices of the integrated mass flows m_in, m_out, m_floor among its states.
  int i_mass_in() const { return i_mass_; }
  int i_mass_out() const { return i_mass_ + 1; }
  int i_mass_floor() const { return i_mass_ + 2; }
  // Per-DC values of the last evaluation on `s`: pressure, port flows, floor make-up.
  static const std::vector<double>& p(const Scratch* s);
  static const std::vector<double>& q_hp(const Scratch* s);
  static const std::vector<double>& q_lp(const Scratch* s);
  static const std::vector<double>& q_floor(const Scratch* s);

 private:
  void kinematics(Work& w) const;
  double volume(int i, double phi, double beta) const;  // V of DC i (the table's)
  bool phi_column(const Context& ctx, Work& w, JacobianBlocks& J) const;
  Case c_;
  CaseFluid f_;
  std::shared_ptr<const FluidTable> fluid_;  // f_.point() tabulated for the volumes
  std::shared_ptr<const GeometryTables> geo_;
  std::shared_ptr<const AreaTable> areas_;
  int n_dc_, i_phi_ = -1, i_mass_ = -1;
};

// Where a load's p = a Q^2 + b Q takes a and b from: the case (8.23 as configured), or inputs
// "load_a" [Pa/(m^3/s)^2] and "load_b" [Pa/(m^3/s)] (a duty cycle's load, changing with time).
enum class LoadCoefficients { kCase, kInputs };

// The outlet of Sec. 3.8 / Eq. 8.23 behind the load orifice: fixed pressure (3.24), load line
// (3.25) or impedance (8.23). Input p_hp; outputs q_a, p_a, g_a = d q_a / d p_hp and p_a_gauge.
// With LoadCoefficients::kInputs the load is the impedance with a, b from the inputs.
class Outlet final : public Component {
 public:
  Outlet(std::string name, const Case& c, const CaseFluid& f, const OutletModel& m,
         LoadCoefficients coefficients = LoadCoefficients::kCase);
  bool evaluate_outputs(const Context& c, Scratch* s, double* y) const override;
  bool jacobian(const Context& c, Scratch* s, JacobianBlocks& J) const override;
  // q (m^3/s), dq/dp_up and p_a for the upstream pressure p_up [Pa abs].
  void flow(double p_up, double& q, double& dq, double& p_a, double& dpa) const;
  // The same for the impedance p_A = a Q|Q| + b Q behind the load orifice.
  void impedance_flow(double p_up, double a, double b, double& q, double& dq, double& p_a,
                      double& dpa) const;

 private:
  bool inputs_;
  OutletModel m_;
  double p_out_, a_load_, k_;  // fixed outlet pressure [Pa abs]; k = Cd sqrt(2/rho) A_load
  CaseFluid f_;
};

// A locked stator (the DOE of Sec. 8.2.2): outputs beta and beta_dot = 0.
class FixedStator final : public Component {
 public:
  FixedStator(std::string name, double beta);
  bool constant() const override { return true; }
  bool evaluate_outputs(const Context& c, Scratch* s, double* y) const override;

 private:
  double beta_;
};

// The moment balance of a locked stator: M_vo = M_vo0 (no beta''), M_1 (3.82) and the control
// pressure that would hold it (8.2). Inputs m_dc, mvo0; outputs m_vo, m_1, p_d_gauge.
class HoldingPressure final : public Component {
 public:
  HoldingPressure(std::string name, const AdjustmentSystem& a, double beta);
  bool evaluate_outputs(const Context& c, Scratch* s, double* y) const override;

 private:
  AdjustmentSystem a_;
  double m_spring_;
};

// A free stator (6.1)-(6.2): states beta, beta_dot; inputs m_dc, mvo0, c_add (the vane and oil
// inertia coupling), p_d_gauge, p_sc_gauge; outputs beta_ddot, m_vo, m_1.
// The integrator's absolute tolerances on beta and beta_dot. The defaults are the full model's
// (its DOE and Table-2 results are computed with them); the simplified plant scales them to its
// 7/rev ripple (control/simplified_plant.hpp).
struct StatorTolerances {
  double beta = 1e-7;      // [rad]
  double beta_dot = 1e-4;  // [rad/s]
};
class Stator final : public Component {
 public:
  Stator(std::string name, const AdjustmentSystem& a, const StatorRange& r, double beta0,
         const StatorTolerances& tol = {});
  std::unique_ptr<Scratch> make_scratch() const override;
  void initial_state(double* x) const override;
  bool evaluate_outputs(const Context& c, Scratch* s, double* y) const override;
  bool derivatives(const Context& c, Scratch* s, double* xdot) const override;
  bool jacobian(const Context& c, Scratch* s, JacobianBlocks& J) const override;

 private:
  AdjustmentSystem a_;
  StatorRange r_;
  double beta0_;
};

// Control and spring chambers (6.8)-(6.11) with the pivot leakage and case drain (6.14-6.19).
// States p_sc and, when driven by a flow, p_d [Pa abs]. Inputs beta, beta_dot and either
// p_d_drive (gauge, when the control pressure is imposed) or q_d (the control flow into D).
// Outputs p_d_gauge, p_sc_gauge, q_se, q_case and, for a controller's model of the chamber,
// k_mix_d = K_mix at p_D abs (3.21) and v_d = V_D0 + dV_D/dbeta beta (6.9).
class AdjustmentChambers final : public Component {
 public:
  AdjustmentChambers(std::string name, const Case& c, const CaseFluid& f, bool flow_driven);
  void initial_state(double* x) const override;
  bool evaluate_outputs(const Context& c, Scratch* s, double* y) const override;
  bool derivatives(const Context& c, Scratch* s, double* xdot) const override;
  enum Out { kPd, kPsc, kQse, kQcase, kKmixD, kVd };

 private:
  double v_d(double beta) const;
  AdjustmentSystem a_;
  CaseFluid f_;
  double p_tank_, p_floor_, p_d0_;
  bool flow_;
};

// A piecewise-linear time table as a source: output "value" [SI].
class TableSource final : public Component {
 public:
  TableSource(std::string name, std::string output, std::string unit, TimeTable table);
  bool evaluate_outputs(const Context& c, Scratch* s, double* y) const override;

 private:
  TimeTable table_;
};

}  // namespace vdvp::engine

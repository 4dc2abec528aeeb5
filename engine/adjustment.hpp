#pragma once
// Adjustment system (Ch. 6): the stator's parameters, the control and spring chambers and their
// leakage. The equation of motion itself is engine/stator.hpp.
#include <array>
#include <string>

#include "engine/spring.hpp"

namespace vdvp::engine {

// Pivot groove leakage (6.14-6.16) and case drain (6.17-6.19). The printed coefficients take
// pressures in bar and viscosity in cP and return L/min; they are kept in those units here.
struct LeakageModel {
  bool pivot_enabled = true;
  std::array<double, 4> c1 = {0.217, -0.62, 0.22, 0.83};  // cubic in log10(mu_cP), highest first
  std::array<double, 3> c2 = {6.73e-5, 4.37e-3, 0.196};   // quadratic in mu_cP, highest first
  double c3 = 97.42, c4 = 0.19;

  double c1_of(double mu_cP) const;
  double c2_of(double mu_cP) const;
  // Signed flow from the higher to the lower pressure [m^3/s] for dp in Pa, mu in Pa s.
  double pivot_flow(double dp_Pa, double mu_Pa_s) const;
  double pivot_flow_ddp(double dp_Pa, double mu_Pa_s) const;
  double case_drain_flow(double dp_Pa) const;
  double case_drain_flow_ddp(double dp_Pa) const;
};

struct AdjustmentSystem {
  double I_S = 1.03e-3;  // stator inertia [kg m^2]
  double C_S = 7.66;     // damping (6.3) [kg m^2/s]
  double b_L = 0.090;    // spring arm [m]
  double l_f = 0.0428;   // spring free length [m]
  double l_0 = 0.030;    // spring length at beta = 0 [m]
  double k_stop = 1e5;   // end-stop stiffness (6.2) [N m/rad]
  SpringModel spring;
  double tau_rc = -1.0e-4;     // control chamber moment factor [m^3]; negative: p_D decreases beta
  double tau_sc = 0.5e-4;      // spring chamber moment factor [m^3]
  double V_D0 = 15e-6;         // control chamber volume at beta = 0, incl. line (6.9) [m^3]
  double dVD_dbeta = -1.0e-4;  // [m^3/rad]; equals tau_rc by virtual work
  double V_SC0 = 20e-6;        // spring chamber volume at beta = 0 (6.11) [m^3]
  double dVSC_dbeta = 0.5e-4;  // [m^3/rad]
  LeakageModel leakage;

  // The stator equation (6.1)-(6.2) over these parameters: engine/stator.hpp.
  std::string IsValid() const;
};

}  // namespace vdvp::engine

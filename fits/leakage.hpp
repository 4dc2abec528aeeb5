#pragma once
// Leakage coefficients of the adjustment system (Sec. 6.5) from (dp, Q, mu) data, e.g. CFD
// runs: pivot groove Q_SE,D (6.14-6.16) and case drain Q_case (6.17-6.19). Units as printed:
// dp in bar, Q in L/min, mu in cP.
//
// Method: first the dissertation's two stages. For each viscosity fit the impedance model
// dp = R_t Q^2 + R_l Q (6.12), linear in (R_t, R_l); completing the square (6.13) gives
// c1 = 1 / R_t and c2 = R_l / (2 R_t); then regress c1(mu_k) as a cubic in log10 mu (6.15) and
// c2(mu_k) as a quadratic in mu (6.16). Both stages are linear and checkable on their own
// (R^2 per viscosity), so they need no start and give one. Then, by default, the 7 pivot
// coefficients are refined together on the flow residuals of (6.14) over all points (Ipopt).
// Why: CFD sets dp and computes Q, so the scatter is in Q; stage 1 regresses dp on Q (errors in
// the regressor) and stage 2 fits derived ratios such as R_l / 2R_t that are noisy where R_l is
// small. With 0.3 % scatter in Q the joint fit recovers c1(mu), c2(mu) 2-5x closer (measured in
// tests/fits/test_leakage.cpp) and minimises the error in Q the plant actually sees. The
// two-stage values stay in the report for comparison.
#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fits/dataset.hpp"
#include "engine/io/pump_io.hpp"

namespace vdvp::fits {

// Eq. (6.14)-(6.19), highest power first; defaults are the dissertation's values.
struct LeakageCoefficients {
  std::array<double, 4> c1 = {0.217, -0.62, 0.22, 0.83};  // in log10(mu_cP)
  std::array<double, 3> c2 = {6.73e-5, 4.37e-3, 0.196};   // in mu_cP
  double c3 = 97.42, c4 = 0.19;
  double c1_of(double mu_cP) const;
  double c2_of(double mu_cP) const;
  double pivot_flow_lpm(double dp_bar, double mu_cP) const;  // (6.14)
  double case_drain_flow_lpm(double dp_bar) const;           // (6.17)
};

// Impedance fit (6.12) of one group of points.
struct ImpedanceFit {
  double mu_cP = 0.0;
  int n = 0;
  double R_t = 0.0;      // bar / (L/min)^2
  double R_l = 0.0;      // bar / (L/min)
  double c1 = 0.0;       // 1 / R_t, (L/min)^2 / bar
  double c2 = 0.0;       // R_l / (2 R_t), L/min
  double r2_flow = 0.0;  // of (6.13) on Q
};

struct PivotFit {
  std::vector<ImpedanceFit> per_viscosity;
  double r2_c1 = 0.0, r2_c2 = 0.0;  // stage-2 regressions
  std::vector<double> r2_model;     // (6.14) with c1(mu), c2(mu), per viscosity, on Q
  double r2_model_mean = 0.0;       // the dissertation's "average R^2" (0.9998)
  double r2_overall = 0.0;          // all pivot points at once
  double rmse_lpm = 0.0;
  bool refined = false;
  std::string method;
};

struct CaseDrainFit {
  int n = 0;
  double r2 = 0.0, rmse_lpm = 0.0;
  std::vector<ImpedanceFit> per_viscosity;  // to show (in)sensitivity to mu
  double c3_spread = 0.0;                   // (max - min) / mean of per-viscosity c3
};

struct LeakageFit {
  bool has_pivot = false, has_case_drain = false;
  LeakageCoefficients coefficients;  // fitted where data was given, defaults elsewhere
  LeakageCoefficients two_stage;     // the stage-2 regression before any joint refinement
  PivotFit pivot;
  CaseDrainFit case_drain;
  std::vector<std::string> warnings;
};

struct LeakageOptions {
  bool joint_refine = true;  // false: stop after the dissertation's two stages
};

// Columns: path (text: pivot | case_drain), dp_bar, q_lpm, mu_cP. Throws InputError (naming
// file/line/column) for non-finite or implausible values (unit checks), an unknown path,
// fewer than 3 points at a viscosity, fewer than 4 pivot viscosities (the cubic in log10 mu)
// or a fitted R_t <= 0 (points that do not curve like (6.12)).
LeakageFit fit_leakage(const Dataset& d, const LeakageOptions& o = {});

// The engine's leakage JSON (engine::parse_leakage): {"pivot": {"c1_log10mu_cubic": [4],
// "c2_mu_quadratic": [3]}, "case_drain": {"c3", "c4"}}, only the parts that were fitted.
nlohmann::json to_engine_json(const LeakageFit& f, const std::string& note = "");
nlohmann::json to_json(const LeakageFit& f);  // full report
// Parity / residual CSV: path, mu_cP, dp_bar, q_lpm observed and from the fitted model.
void write_parity_csv(const LeakageFit& f, const Dataset& d, const std::string& path);

}  // namespace vdvp::fits

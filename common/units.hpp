#pragma once
// Units at the boundary. SI inside the engine; engineering units only in files and on the
// command line, with the unit in the key. Every conversion says its direction in its name
// (bar_to_pa, never kBar), and every ratio is named "<unit> per <unit>".
#include <numbers>
#include <optional>
#include <string>

namespace vdvp::units {

inline constexpr double kPi = std::numbers::pi;

inline constexpr double kPaPerBar = 1e5;
inline constexpr double kRadPerDeg = kPi / 180.0;
inline constexpr double kDegPerRad = 180.0 / kPi;
inline constexpr double kMmPerM = 1e3;
inline constexpr double kMm2PerM2 = 1e6;
inline constexpr double kMm3PerM3 = 1e9;
inline constexpr double kCcPerM3 = 1e6;
inline constexpr double kM3sPerLpm = 1e-3 / 60.0;
inline constexpr double kCpPerPaS = 1e3;
inline constexpr double kNPerMPerNPerMm = 1e3;  // a rate in N/mm is 1e3 N/m
inline constexpr double kMPerMm = 1e-3;
inline constexpr double kM2PerMm2 = 1e-6;
inline constexpr double kM3PerMm3 = 1e-9;
inline constexpr double kM3PerCc = 1e-6;

constexpr double bar_to_pa(double bar) { return bar * kPaPerBar; }
constexpr double pa_to_bar(double pa) { return pa / kPaPerBar; }
constexpr double deg_to_rad(double deg) { return deg * kRadPerDeg; }
constexpr double rad_to_deg(double rad) { return rad * kDegPerRad; }
constexpr double rpm_to_rad_per_s(double rpm) { return rpm * 2 * kPi / 60.0; }
constexpr double rad_per_s_to_rpm(double w) { return w * 60.0 / (2 * kPi); }
constexpr double mm_to_m(double mm) { return mm * kMPerMm; }
constexpr double m_to_mm(double m) { return m * kMmPerM; }
constexpr double mm2_to_m2(double mm2) { return mm2 * kM2PerMm2; }
constexpr double m2_to_mm2(double m2) { return m2 * kMm2PerM2; }
constexpr double mm3_to_m3(double mm3) { return mm3 * kM3PerMm3; }
constexpr double m3_to_mm3(double m3) { return m3 * kMm3PerM3; }
constexpr double cc_to_m3(double cc) { return cc * kM3PerCc; }
constexpr double m3_to_cc(double m3) { return m3 * kCcPerM3; }
constexpr double lpm_to_m3_per_s(double lpm) { return lpm * kM3sPerLpm; }
constexpr double m3_per_s_to_lpm(double q) { return q / kM3sPerLpm; }
constexpr double cp_to_pa_s(double cp) { return cp * 1e-3; }
constexpr double pa_s_to_cp(double mu) { return mu * kCpPerPaS; }
constexpr double n_per_mm_to_n_per_m(double k) { return k * kNPerMPerNPerMm; }
constexpr double n_per_m_to_n_per_mm(double k) { return k * 1e-3; }

// SI value per unit for the unit names files carry ("rpm", "bar", "deg", "L/min", "N m", ...):
// value_SI = factor * value. "" and "-" are dimensionless. nullopt for a name not known here.
std::optional<double> si_per_unit(const std::string& unit);

}  // namespace vdvp::units

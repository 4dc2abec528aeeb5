#include "control/scenario.hpp"

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <sstream>

#include "common/error.hpp"
#include "common/random.hpp"
#include "engine/geometry.hpp"
#include "engine/pump.hpp"

namespace vdvp::control {

namespace {

constexpr double kKelvin = 273.15;
constexpr double kPTank = 1.01325e5;  // the pressure the kinematic anchors are taken at

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

void check_in(double v, double lo, double hi, const std::string& where, const char* key,
              const char* what) {
  if (!(v >= lo && v <= hi))
    throw InputError(where + ": " + key,
                     std::string(what) + " " + fmt(v) + " is outside " + fmt(lo) + ".." + fmt(hi));
}

}  // namespace

// --- Walther / ASTM D341 --------------------------------------------------------------------

WaltherLine WaltherLine::through(double T1_C, double nu1, double T2_C, double nu2) {
  const double y1 = std::log10(std::log10(nu1 + 0.7)), y2 = std::log10(std::log10(nu2 + 0.7));
  const double x1 = std::log10(T1_C + kKelvin), x2 = std::log10(T2_C + kKelvin);
  WaltherLine w;
  w.B = (y1 - y2) / (x2 - x1);
  w.A = y1 + w.B * x1;
  return w;
}

double WaltherLine::nu_cSt(double T_C) const {
  return std::pow(10.0, std::pow(10.0, A - B * std::log10(T_C + kKelvin))) - 0.7;
}

WaltherLine WaltherLine::typical_atf() {
  // L1382: "5cP to 180cP ... a typical ATF ... between roughly 3 degC and 107 degC [6]".
  const engine::Hlp32Oil rho;
  const double nu_cold = 180e-3 / rho.density(kPTank, 3.0) * 1e6;
  const double nu_hot = 5e-3 / rho.density(kPTank, 107.0) * 1e6;
  return through(3.0, nu_cold, 107.0, nu_hot);
}

// --- the extended oil -----------------------------------------------------------------------

ExtendedOil::ExtendedOil(std::shared_ptr<const engine::Hlp32Oil> base) : base_(std::move(base)) {
  const double B = WaltherLine::typical_atf().B;
  auto through_base = [&](double T_C) {
    const double nu = base_->viscosity(kPTank, T_C) / base_->density(kPTank, T_C) * 1e6;  // cSt
    WaltherLine w;
    w.B = B;
    w.A = std::log10(std::log10(nu + 0.7)) + B * std::log10(T_C + kKelvin);
    return w;
  };
  cold_ = through_base(engine::Hlp32Oil::kTMinC);
  hot_ = through_base(engine::Hlp32Oil::kTMaxC);
}

double ExtendedOil::viscosity(double p_abs_Pa, double T_C) const {
  if (T_C >= engine::Hlp32Oil::kTMinC && T_C <= engine::Hlp32Oil::kTMaxC)
    return base_->viscosity(p_abs_Pa, T_C);
  const bool cold = T_C < engine::Hlp32Oil::kTMinC;
  const double T_e = cold ? engine::Hlp32Oil::kTMinC : engine::Hlp32Oil::kTMaxC;
  const WaltherLine& w = cold ? cold_ : hot_;
  // mu(p, T) = mu_base(p, T_e) * [nu_W(T) rho(T)] / [nu_W(T_e) rho(T_e)], at tank pressure.
  const double ratio =
      w.nu_cSt(T_C) * base_->density(kPTank, T_C) / (w.nu_cSt(T_e) * base_->density(kPTank, T_e));
  return base_->viscosity(p_abs_Pa, T_e) * ratio;
}

void ExtendedOil::check_range(double p_abs_Pa, double T_C, const std::string& where) const {
  if (!(p_abs_Pa >= engine::Hlp32Oil::kPMinPa && p_abs_Pa <= engine::Hlp32Oil::kPMaxPa))
    throw InputError(where, "pressure " + fmt(p_abs_Pa / 1e5) +
                                " bar (absolute) is outside the hlp32 oil range 0.9..1000 bar");
  if (!(T_C >= kTMinC && T_C <= kTMaxC))
    throw InputError(where, "temperature " + fmt(T_C) +
                                " degC is outside the hlp32+walther oil range -40..150 degC");
}

// --- scenarios ------------------------------------------------------------------------------

void check_scenario(const Scenario& s, const std::string& where) {
  const ScenarioLimits L;
  const std::string w = where + (s.name.empty() ? "" : " '" + s.name + "'");
  if (!std::isnan(s.temperature_C))
    check_in(s.temperature_C, L.t_lo, L.t_hi, w, "temperature_C",
             "temperature [degC] (the extended oil model's range)");
  if (!std::isnan(s.air_fraction))
    check_in(s.air_fraction, L.air_lo, L.air_hi, w, "air_fraction",
             "entrained air fraction (Eq. 3.21)");
  check_in(s.spring_rate_factor, L.spring_lo, L.spring_hi, w, "spring_rate_factor",
           "spring-rate factor (Table 4: 0.83..1.17)");
  check_in(s.tau_rc_factor, L.tau_lo, L.tau_hi, w, "tau_rc_factor", "tau_RC factor");
  check_in(s.v_d0_factor, L.vd0_lo, L.vd0_hi, w, "v_d0_factor", "V_D0 factor");
}

DutySystem apply_scenario(const DutySystem& sys, const Scenario& s, DutyCycle* cycle) {
  const std::string where = sys.where.empty() ? std::string("scenario") : sys.where + ": scenario";
  check_scenario(s, where);
  const std::string w = where + (s.name.empty() ? "" : " '" + s.name + "'");
  if (!sys.pump) throw InputError(w, "the system has no pump");
  const bool oil_state = !std::isnan(s.temperature_C) || !std::isnan(s.air_fraction);
  if (oil_state && !cycle)
    throw InputError(w + (std::isnan(s.temperature_C) ? ": air_fraction" : ": temperature_C"),
                     "the oil state lives in the duty cycle's header (the plant reads it "
                     "there): pass the cycle");

  auto pump = std::make_shared<engine::Pump>(*sys.pump);
  engine::AdjustmentSystem& a = pump->adjustment;
  // (6.7) or the linear rate, scaled: the whole law moves with the rate (Table 4 is a rate spread).
  if (a.spring.kind == engine::SpringModel::Kind::kProgressive) {
    a.spring.a *= s.spring_rate_factor;
    a.spring.b *= s.spring_rate_factor;
  }
  a.spring.k_linear *= s.spring_rate_factor;
  a.tau_rc *= s.tau_rc_factor;
  a.dVD_dbeta *= s.tau_rc_factor;  // = tau_RC by virtual work: the same area and arm
  a.V_D0 *= s.v_d0_factor;
  const double v_end = a.V_D0 + a.dVD_dbeta * pump->geometry.beta_max;
  const double v_start = a.V_D0 + a.dVD_dbeta * pump->geometry.beta_min;
  if (!(std::min(v_end, v_start) > 0))
    throw InputError(w + ": v_d0_factor",
                     "V_D0 x " + fmt(s.v_d0_factor) + " with tau_RC x " + fmt(s.tau_rc_factor) +
                         " leaves no control-chamber volume at the stator's travel end (" +
                         fmt(std::min(v_end, v_start) * 1e6) + " cc; Eq. 6.9)");
  if (const std::string e = a.IsValid(); !e.empty()) throw InputError(w, e);

  if (!std::isnan(s.temperature_C)) {
    if (auto h = std::dynamic_pointer_cast<const engine::Hlp32Oil>(pump->oil))
      pump->oil = std::make_shared<ExtendedOil>(h);
    pump->oil->check_range(cycle->meta.p_tank_abs_Pa, s.temperature_C, w + ": temperature_C");
    cycle->meta.temperature_C = s.temperature_C;
  }
  if (!std::isnan(s.air_fraction)) cycle->meta.air_fraction = s.air_fraction;

  DutySystem out = sys;
  out.pump = std::move(pump);
  if (!s.name.empty()) out.name = sys.name + " [" + s.name + "]";
  return out;
}

// --- grids ----------------------------------------------------------------------------------

std::vector<Scenario> scenario_grid(const ScenarioAxes& ax) {
  auto axis = [](const std::vector<double>& v, double nominal) {
    return v.empty() ? std::vector<double>{nominal} : v;
  };
  const auto T = axis(ax.temperature_C, NAN), air = axis(ax.air_fraction, NAN),
             k = axis(ax.spring_rate_factor, 1.0), tau = axis(ax.tau_rc_factor, 1.0),
             vd = axis(ax.v_d0_factor, 1.0);
  auto part = [](const std::vector<double>& v, const char* tag, double x) {
    std::ostringstream os;
    if (v.size() > 1 || !(std::isnan(x) || x == 1.0)) os << tag << std::setprecision(6) << x;
    return os.str();
  };
  std::vector<Scenario> out;
  for (double t : T)
    for (double r : air)
      for (double kk : k)
        for (double tr : tau)
          for (double v : vd) {
            Scenario s;
            s.temperature_C = t;
            s.air_fraction = r;
            s.spring_rate_factor = kk;
            s.tau_rc_factor = tr;
            s.v_d0_factor = v;
            std::string n;
            for (const std::string& p : {part(T, "T", t), part(air, "air", r), part(k, "k", kk),
                                         part(tau, "tau", tr), part(vd, "vd", v)})
              if (!p.empty()) n += (n.empty() ? "" : "_") + p;
            s.name = n.empty() ? "nominal" : n;
            out.push_back(s);
          }
  return out;
}

ScenarioAxes worst_case_axes() {
  ScenarioAxes a;
  a.temperature_C = {-40.0, 150.0};
  a.air_fraction = {0.03, 0.09};
  a.spring_rate_factor = {0.83, 1.17};
  a.tau_rc_factor = {0.95, 1.05};
  a.v_d0_factor = {0.9, 1.1};
  return a;
}

// --- Monte Carlo ----------------------------------------------------------------------------

Scenario monte_carlo_scenario(const MonteCarloRanges& r, std::uint64_t seed, int k) {
  std::uint64_t st = seed + static_cast<std::uint64_t>(k) * 0x9E3779B97F4A7C15ull;
  Rng rng(splitmix64(st));
  Scenario s;
  char name[32];
  std::snprintf(name, sizeof name, "mc-%04d", k);
  s.name = name;
  s.temperature_C = rng.uniform(r.t_lo, r.t_hi);
  s.air_fraction = rng.uniform(r.air_lo, r.air_hi);
  // Normal with sigma = spread / 3, truncated at +-spread by rejection (3 sigma: 0.27 % redrawn).
  double z = rng.normal();
  while (std::abs(z) > 3.0) z = rng.normal();
  s.spring_rate_factor = 1.0 + z * r.spring_spread / 3.0;
  s.tau_rc_factor = rng.uniform(r.tau_lo, r.tau_hi);
  s.v_d0_factor = rng.uniform(r.vd0_lo, r.vd0_hi);
  return s;
}

std::vector<Scenario> monte_carlo_scenarios(const ScenarioSet& set) {
  if (set.monte_carlo_samples < 0)
    throw InputError("scenarios: monte_carlo.samples", "expected >= 0");
  const MonteCarloRanges& r = set.ranges;
  const ScenarioLimits L;
  // Each range ordered and inside what apply_scenario accepts.
  auto ordered = [](double lo, double hi, double min, double max, const char* key) {
    if (!(lo <= hi && lo >= min && hi <= max))
      throw InputError(std::string("scenarios: monte_carlo.") + key,
                       "expected " + fmt(min) + " <= lo <= hi <= " + fmt(max) + ", got " + fmt(lo) +
                           ".." + fmt(hi));
  };
  ordered(r.t_lo, r.t_hi, L.t_lo, L.t_hi, "temperature_C");
  ordered(r.air_lo, r.air_hi, L.air_lo, L.air_hi, "air_fraction");
  ordered(r.tau_lo, r.tau_hi, L.tau_lo, L.tau_hi, "tau_rc_factor");
  ordered(r.vd0_lo, r.vd0_hi, L.vd0_lo, L.vd0_hi, "v_d0_factor");
  if (!(r.spring_spread >= 0 && 1 - r.spring_spread >= L.spring_lo &&
        1 + r.spring_spread <= L.spring_hi))
    throw InputError(
        "scenarios: monte_carlo.spring_rate_spread",
        "expected 0 <= spread <= " + fmt(L.spring_hi - 1) + ", got " + fmt(r.spring_spread));
  std::vector<Scenario> out;
  out.reserve(static_cast<std::size_t>(set.monte_carlo_samples));
  for (int k = 0; k < set.monte_carlo_samples; ++k) {
    out.push_back(monte_carlo_scenario(r, set.seed, k));
    check_scenario(out.back(), "scenarios: monte_carlo");
  }
  return out;
}

}  // namespace vdvp::control

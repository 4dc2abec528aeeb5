// vdvp analyze baseline: the Sec. 7.4 linear analysis of the baseline valve block, G_sys =
// [G_A, G_CMD] (7.10-7.12), at the smallest and largest gain products of the schedules'
// operating range (and optionally one given product), as text, JSON and a Bode CSV.
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "cli/commands.hpp"
#include "common/error.hpp"
#include "control/baseline_linear.hpp"
#include "control/io/baseline_io.hpp"

namespace vdvp::cli {
std::function<int()> add_analyze_flow_gain(CLI::App& analyze);  // cli/cmd_analyze_flow_gain.cpp
std::function<int()> add_analyze_pi_tune(CLI::App& analyze);    // cli/cmd_analyze_pi_tune.cpp
namespace {

using nlohmann::json;

struct AnalyzeArgs {
  std::string schedules, bode;
  double p_gain = 0.0;
  bool p_gain_given = false;
  bool json = false, tangent = false, pump_off = false;
};

json optional_json(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

json g_cmd_json(const control::GCmdAnalysis& a, double k3b, double delay_s) {
  json j = {{"k3b_bar_per_v", k3b},
            {"dc_gain_lpm_per_v", a.dc_gain},
            {"bandwidth_hz", a.bandwidth_hz},
            {"rise_time_s", a.rise_time_s},
            {"step_rise_time_s", a.step_rise_time_s},
            {"gain_margin", optional_json(a.gain_margin)},
            {"gain_margin_hz", optional_json(a.gain_margin_hz)},
            {"phase_margin_deg", optional_json(a.phase_margin_deg)},
            {"phase_margin_hz", optional_json(a.phase_margin_hz)},
            {"resonance_hz", optional_json(a.resonance_hz)},
            {"resonance_magnitude_lpm_per_v", optional_json(a.resonance_magnitude)},
            {"delay_s", delay_s}};
  j["notes"] = json::array(
      {"bandwidth_hz: half-power (-3.01 dB) point below the DC gain; rise_time_s is 7.13-7.14 "
       "from it, step_rise_time_s the 10-90 % rise of the exact step response (delay included)"});
  if (!a.phase_margin_deg)
    j["notes"].push_back(
        "phase_margin_deg null: |G_CMD| stays below 1 at every frequency (largest " +
        std::to_string(a.dc_gain) +
        " (L/min)/V at DC), so there is no gain crossover and the "
        "phase margin is infinite");
  return j;
}

// [re, im] pairs [rad/s] for a pole-zero map.
json roots_json(const std::vector<std::complex<double>>& r) {
  json j = json::array();
  for (const auto& z : r) j.push_back({z.real(), z.imag()});
  return j;
}

json g_a_json(const control::GaAnalysis& a, const control::BaselineLinear& lin, double p_a_bar) {
  json j = {{"p_gain", a.p_gain}, {"dc_gain_lpm_per_bar", a.dc_gain}};
  if (std::isfinite(p_a_bar)) j["p_a_abs_bar"] = p_a_bar;
  j["band_2x_hz"] =
      a.band_2x_hz ? json::array({a.band_2x_hz->first, a.band_2x_hz->second}) : json(nullptr);
  j["bands_2x_hz"] = json::array();
  for (const auto& b : a.bands_2x_hz) j["bands_2x_hz"].push_back({b.first, b.second});
  j["crossovers"] = json::array();
  for (const auto& c : a.crossovers)
    j["crossovers"].push_back({{"hz", c.hz}, {"phase_margin_deg", c.phase_margin_deg}});
  j["phase_crossovers"] = json::array();
  for (const auto& c : a.phase_crossovers)
    j["phase_crossovers"].push_back({{"hz", c.hz}, {"gain_margin", c.gain_margin}});
  j["rhp_zeros_hz"] = a.rhp_zeros_hz;
  j["rhp_zeros_rad_s"] = json::array();
  for (const auto& z : a.rhp_zeros) j["rhp_zeros_rad_s"].push_back({z.real(), z.imag()});
  j["resonance_hz"] = optional_json(a.resonance_hz);
  j["resonance_magnitude_lpm_per_bar"] = optional_json(a.resonance_magnitude);
  j["poles_rad_s"] = roots_json(solvers::poles(lin.g_a));  // the map of Fig. 71
  j["zeros_rad_s"] = roots_json(solvers::zeros(lin.g_a));
  return j;
}

std::string fmt(double v, int prec = 4) {
  std::ostringstream s;
  s << std::setprecision(prec) << v;
  return s.str();
}

std::string g_a_text(const std::string& title, const control::GaAnalysis& a) {
  std::ostringstream s;
  s << "G_A at " << title << ": P = K2 K3A = " << fmt(a.p_gain) << ", G_A(0) = " << fmt(a.dc_gain)
    << " (L/min)/bar\n";
  s << "  |G_A| >= 2 |G_A(0)|: ";
  if (a.band_2x_hz)
    s << fmt(a.band_2x_hz->first) << " - " << fmt(a.band_2x_hz->second) << " Hz\n";
  else
    s << "nowhere\n";
  if (a.resonance_hz) s << "  resonance " << fmt(a.resonance_hz.value()) << " Hz\n";
  s << "  gain crossovers:";
  if (a.crossovers.empty()) s << " none";
  for (const auto& c : a.crossovers)
    s << " " << fmt(c.hz) << " Hz (phase margin " << fmt(c.phase_margin_deg, 3) << " deg)";
  s << "\n  right-half-plane zeros:";
  if (a.rhp_zeros.empty()) s << " none";
  for (const auto& z : a.rhp_zeros)
    s << " " << fmt(z.real())
      << (z.imag() != 0 ? (z.imag() > 0 ? "+" : "-") + fmt(std::abs(z.imag())) + "j" : "")
      << " rad/s";
  s << "\n";
  return s.str();
}

void write_bode(const std::string& path, const control::BaselineLinear& cmd,
                const std::vector<std::pair<std::string, const control::BaselineLinear*>>& ga) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot open the Bode CSV for writing");
  const solvers::FrequencyResponse hc(cmd.g_cmd, cmd.g_cmd_delay_s);
  std::vector<solvers::FrequencyResponse> ha;
  out << "frequency_hz,g_cmd_magnitude_lpm_per_v,g_cmd_magnitude_db,g_cmd_phase_deg";
  for (const auto& [name, lin] : ga) {
    ha.emplace_back(lin->g_a);
    out << ",g_a_" << name << "_magnitude_lpm_per_bar,g_a_" << name << "_magnitude_db,g_a_" << name
        << "_phase_deg";
  }
  out << "\n" << std::setprecision(10);
  // 0.01 .. 1000 Hz, 50 points per decade.
  for (int i = 0; i <= 250; ++i) {
    const double f = 0.01 * std::pow(10.0, i / 50.0), w = 2.0 * std::numbers::pi * f;
    out << f << "," << hc.magnitude(w) << "," << 20 * std::log10(hc.magnitude(w)) << ","
        << hc.phase_deg(w);
    for (const auto& h : ha)
      out << "," << h.magnitude(w) << "," << 20 * std::log10(h.magnitude(w)) << ","
          << h.phase_deg(w);
    out << "\n";
  }
  if (!out) throw InputError(path, "writing the Bode CSV failed");
}

int run_baseline(const AnalyzeArgs& a) {
  if (a.p_gain_given && !(a.p_gain > 0.0 && std::isfinite(a.p_gain)))
    throw InputError("--p-gain", "the gain product P = K2 K3A must be a finite number > 0, got " +
                                     fmt(a.p_gain));
  control::BaselineSchedules s = a.schedules.empty()
                                     ? control::reconstructed_gain_schedules()
                                     : control::read_baseline_schedules(a.schedules);
  if (a.pump_off) s = s.pump_off();
  const auto mode = a.tangent ? control::Linearisation::kTangent : control::Linearisation::kSecant;
  const control::GainRange range = control::gain_product_range(s, mode);
  const double k3b = control::max_k3b(s);
  const control::BaselineParams params;

  // G_CMD does not depend on P; its gain is K3B.
  const control::BaselineLinear cmd = control::linearise({1.0, 1.0, k3b}, params);
  const control::BaselineLinear lo = control::linearise({range.p_min, 1.0, k3b}, params);
  const control::BaselineLinear hi = control::linearise({range.p_max, 1.0, k3b}, params);
  const control::GCmdAnalysis gc = control::analyse_g_cmd(cmd);
  const control::GaAnalysis ga_lo = control::analyse_g_a(lo), ga_hi = control::analyse_g_a(hi);
  std::optional<control::BaselineLinear> at;
  std::optional<control::GaAnalysis> ga_at;
  if (a.p_gain_given) {
    at = control::linearise({a.p_gain, 1.0, k3b}, params);
    ga_at = control::analyse_g_a(*at);
  }

  if (!a.bode.empty()) {
    std::vector<std::pair<std::string, const control::BaselineLinear*>> cols = {{"min_gain", &lo},
                                                                                {"max_gain", &hi}};
    if (at) cols.emplace_back("at_p_gain", &*at);
    write_bode(a.bode, cmd, cols);
  }

  const std::string source = a.schedules.empty() ? "built-in reconstruction" : a.schedules;
  if (a.json) {
    json j;
    j["g_cmd"] = g_cmd_json(gc, k3b, cmd.g_cmd_delay_s);
    // G_CMD's pole-zero map with the delay as a 3rd-order Pade approximant (the analysis
    // itself keeps the delay exact).
    const solvers::TransferFunction pz = cmd.g_cmd * solvers::pade_delay(cmd.g_cmd_delay_s, 3);
    j["g_cmd"]["pade3_poles_rad_s"] = roots_json(solvers::poles(pz));
    j["g_cmd"]["pade3_zeros_rad_s"] = roots_json(solvers::zeros(pz));
    j["g_a"]["min_gain"] = g_a_json(ga_lo, lo, range.p_a_at_min);
    j["g_a"]["max_gain"] = g_a_json(ga_hi, hi, range.p_a_at_max);
    if (ga_at)
      j["g_a"]["at_p_gain"] = g_a_json(*ga_at, *at, std::numeric_limits<double>::quiet_NaN());
    j["linearisation"] = a.tangent ? "tangent" : "secant";
    j["schedules"] = source;
    j["schedule_set"] = a.pump_off ? "pump_off" : "pump_on";
    j["k_a"] = params.k_a;
    j["k1_lpm_per_bar"] = params.k1_lpm_per_bar;
    j["operating_range_abs_bar"] = {control::kOperatingPMinBar, control::kOperatingPMaxBar};
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::ostringstream o;
  o << "Baseline valve block, linear analysis (Sec. 7.4), " << (a.tangent ? "tangent" : "secant")
    << " gains from " << source << (a.pump_off ? " (pump-off set)" : "") << "\n";
  o << "G_CMD (K3B = " << fmt(k3b) << " bar/V, delay " << fmt(cmd.g_cmd_delay_s * 1e3)
    << " ms): G_CMD(0) = " << fmt(gc.dc_gain) << " (L/min)/V\n";
  o << "  bandwidth " << fmt(gc.bandwidth_hz) << " Hz, rise time (7.14) "
    << fmt(gc.rise_time_s * 1e3) << " ms (exact step: " << fmt(gc.step_rise_time_s * 1e3)
    << " ms)\n";
  o << "  gain margin ";
  if (gc.gain_margin)
    o << fmt(*gc.gain_margin) << " at " << fmt(*gc.gain_margin_hz) << " Hz";
  else
    o << "infinite";
  o << ", phase margin ";
  if (gc.phase_margin_deg)
    o << fmt(*gc.phase_margin_deg, 3) << " deg at " << fmt(*gc.phase_margin_hz) << " Hz";
  else
    o << "infinite (|G_CMD| < 1 everywhere)";
  o << "\n";
  if (gc.resonance_hz) o << "  resonance " << fmt(*gc.resonance_hz) << " Hz\n";
  o << g_a_text("the minimum gain product (p_A = " + fmt(range.p_a_at_min) + " bar abs)", ga_lo);
  o << g_a_text("the maximum gain product (p_A = " + fmt(range.p_a_at_max) + " bar abs)", ga_hi);
  if (ga_at) o << g_a_text("the given gain product", *ga_at);
  if (!a.bode.empty()) o << "wrote " << a.bode << "\n";
  std::cout << o.str();
  return 0;
}

std::function<int()> setup(CLI::App& sub) {
  sub.require_subcommand(1);
  auto a = std::make_shared<AnalyzeArgs>();
  CLI::App* b = sub.add_subcommand(
      "baseline", "linear analysis of the baseline valve block, G_A and G_CMD (Sec. 7.4)");
  b->add_flag("--json", a->json,
              "print {g_cmd: {bandwidth_hz, rise_time_s, gain_margin, gain_margin_hz, "
              "phase_margin_deg, resonance_hz, ...}, g_a: {min_gain: {p_gain, band_2x_hz, "
              "crossovers, rhp_zeros_hz, resonance_hz, ...}, max_gain: {...}}}");
  b->add_option("--bode", a->bode,
                "write the Bode data (0.01-1000 Hz) as CSV: frequency_hz, magnitudes in "
                "(L/min)/V or (L/min)/bar and dB, phases in deg");
  CLI::Option* pg =
      b->add_option("--p-gain", a->p_gain,
                    "also analyse G_A at this gain product P = K2 K3A (> 0), as g_a.at_p_gain");
  b->add_option("--schedules", a->schedules,
                "gain schedules CSV (as studies/control/baseline-schedules.csv; default: the "
                "same reconstruction built in)");
  b->add_flag("--tangent", a->tangent,
              "incremental gains d(K p)/dp instead of the text's secant gains");
  b->add_flag("--pump-off", a->pump_off, "use the pump-off V3 gains (K3A x 0.58, K3B x 0.40)");
  const std::function<int()> flow_gain = add_analyze_flow_gain(sub);
  const std::function<int()> pi_tune = add_analyze_pi_tune(sub);
  CLI::App* tune = sub.get_subcommand("pi-tune");
  return [a, pg, b, flow_gain, pi_tune, tune]() {
    if (tune->parsed()) return pi_tune();
    if (!b->parsed()) return flow_gain();
    a->p_gain_given = pg->count() > 0;
    return run_baseline(*a);
  };
}

const Registrar reg{
    {"analyze", setup,
     "linear analyses (baseline valve block: Sec. 7.4; valve flow gain: Sec. 8.1; PI tuning: "
     "Sec. 8.2.3)"}};

}  // namespace
}  // namespace vdvp::cli

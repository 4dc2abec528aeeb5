#include "control/io/fblz_io.hpp"

#include <limits>

#include "common/error.hpp"
#include "common/json.hpp"
#include "common/units.hpp"

namespace vdvp::control {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A two-way option: returns true for `yes`, false for `no`, `fallback` when absent.
bool choice(const JsonReader& r, const char* key, const char* no, const char* yes, bool fallback) {
  if (!r.has(key)) return fallback;
  const std::string v = r.string(key);
  if (v == yes) return true;
  if (v == no) return false;
  throw InputError(r.path(key),
                   "expected \"" + std::string(no) + "\" or \"" + yes + "\", got \"" + v + "\"");
}

}  // namespace

FblzParams parse_fblz(const nlohmann::json& j, const std::string& where,
                      const FblzParams& defaults) {
  const JsonReader r(j, where);
  r.only({"type",
          "flow_pole_hz",
          "flow_feedforward",
          "displacement_pole_hz",
          "displacement_feedforward",
          "chamber_term",
          "m1_star",
          "beta_filter_hz",
          "flow_filter_hz",
          "dp_min_bar",
          "feedforward",
          "ff_filter_hz",
          "fb_kp_per_bar",
          "fb_ki_per_bar_s",
          "fb_filter_hz",
          "beta_max_deg",
          "beta_d_min_fraction",
          "beta_d_max_fraction",
          "displacement_cc_per_rev",
          "initial_beta_fraction"});
  if (const std::string type = r.string("type"); type != "fblz")
    throw InputError(r.path("type"), "expected \"fblz\", got \"" + type + "\"");
  FblzParams p = defaults;
  p.flow_pole_hz = r.number_in("flow_pole_hz", 1e-3, 1e5, p.flow_pole_hz);
  p.flow_feedforward =
      choice(r, "flow_feedforward", "printed", "exact", p.flow_feedforward == 1.0) ? 1.0 : -0.01;
  p.displacement_pole_hz = r.number_in("displacement_pole_hz", 1e-3, 1e5, p.displacement_pole_hz);
  p.displacement_feedforward =
      choice(r, "displacement_feedforward", "printed", "exact", p.displacement_feedforward == 1.0)
          ? 1.0
          : -0.001;
  p.keep_chamber_term = choice(r, "chamber_term", "dropped", "kept", p.keep_chamber_term);
  p.m1_mean_only = choice(r, "m1_star", "full", "mean", p.m1_mean_only);
  p.beta_filter_hz = r.number_in("beta_filter_hz", 1e-3, 1e6, p.beta_filter_hz);
  p.flow_filter_hz = r.number_in("flow_filter_hz", 1e-3, 1e6, p.flow_filter_hz);
  p.valve.dp_min =
      units::bar_to_pa(r.number_in("dp_min_bar", 1e-6, 100, units::pa_to_bar(p.valve.dp_min)));
  p.feedforward_derived = choice(r, "feedforward", "printed", "derived", p.feedforward_derived);
  p.ff_filter_hz = r.number_in("ff_filter_hz", 1e-3, 1e5, p.ff_filter_hz);
  p.fb_kp_per_bar = r.number_in("fb_kp_per_bar", -kInf, kInf, p.fb_kp_per_bar);
  p.fb_ki_per_bar_s = r.number_in("fb_ki_per_bar_s", -kInf, kInf, p.fb_ki_per_bar_s);
  p.fb_filter_hz = r.number_in("fb_filter_hz", 1e-3, 1e5, p.fb_filter_hz);
  p.beta_max =
      units::deg_to_rad(r.number_in("beta_max_deg", 0.1, 30, units::rad_to_deg(p.beta_max)));
  p.clamp_lo = r.number_in("beta_d_min_fraction", 0, 1, p.clamp_lo);
  p.clamp_hi = r.number_in("beta_d_max_fraction", 0, 1, p.clamp_hi);
  if (!(p.clamp_lo < p.clamp_hi))
    throw InputError(r.path("beta_d_min_fraction"), "must be below beta_d_max_fraction");
  p.displacement_m3_per_rev = units::cc_to_m3(r.number_in(
      "displacement_cc_per_rev", 0.1, 1000, units::m3_to_cc(p.displacement_m3_per_rev)));
  p.initial_fraction = r.number_in("initial_beta_fraction", 0, 1, p.initial_fraction);
  if (const std::string why = p.IsValid(); !why.empty()) throw InputError(where, why);
  return p;
}

}  // namespace vdvp::control

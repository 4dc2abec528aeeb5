#include "results/column_units.hpp"

#include <array>
#include <utility>
#include <vector>

namespace vdvp::results {
namespace {

// Unit tokens as they appear in names, and the unit they mean. Case-sensitive: `_C` is
// degrees Celsius, `_cP` centipoise.
constexpr std::array<std::pair<std::string_view, std::string_view>, 24> kTokens = {{
    {"lpm", "L/min"}, {"bar", "bar"}, {"nm", "N*m"},   {"deg", "deg"}, {"rpm", "rpm"}, {"pct", "%"},
    {"hz", "Hz"},     {"Hz", "Hz"},   {"s", "s"},      {"ms", "ms"},   {"mm", "mm"},   {"m", "m"},
    {"m2", "m^2"},    {"m3", "m^3"},  {"mm2", "mm^2"}, {"cc", "cm^3"}, {"C", "degC"},  {"K", "K"},
    {"Pa", "Pa"},     {"pa", "Pa"},   {"kg", "kg"},    {"w", "W"},     {"kw", "kW"},   {"cP", "cP"},
}};

// Names whose unit is not in a suffix.
constexpr std::array<std::pair<std::string_view, std::string_view>, 12> kNames = {{
    {"eta_v", "1"},
    {"eta_m", "1"},
    {"eta_t", "1"},
    {"eta_t_energy", "1"},
    {"eta_m_text", "1"},
    {"revolutions", "rev"},
    {"steady", "0/1"},
    {"steady_change", "1"},
    {"attempts", "1"},
    {"gain_margin", "1"},
    {"phase_margin", "deg"},
    {"n_vanes", "1"},
}};

std::string_view token_unit(std::string_view t) {
  if (t == "rev") return "rev";
  for (const auto& [k, u] : kTokens)
    if (k == t) return u;
  return {};
}

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  size_t a = 0;
  for (size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == '_') {
      out.push_back(s.substr(a, i - a));
      a = i + 1;
    }
  return out;
}

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

}  // namespace

std::string column_unit(std::string_view name) {
  for (const auto& [n, u] : kNames)
    if (n == name) return std::string(u);
  if (name == "fraction" || ends_with(name, "_fraction") || ends_with(name, "_factor") ||
      ends_with(name, "_ratio") || name.rfind("eta_", 0) == 0)
    return "1";
  const auto t = split(name);
  // The last unit token after the first (the first is the quantity's symbol: `m_dc_mean_nm`
  // is a moment, not metres); `A_per_B` is A/B, `X_per_B` with no unit A is 1/B.
  for (size_t k = t.size(); k-- > 1;) {
    const std::string_view u = token_unit(t[k]);
    if (u.empty()) continue;
    if (k >= 2 && t[k - 1] == "per") {
      const std::string_view a = k >= 3 ? token_unit(t[k - 2]) : std::string_view{};
      return (a.empty() ? std::string("1") : std::string(a)) + "/" + std::string(u);
    }
    return std::string(u);
  }
  return "";
}

}  // namespace vdvp::results

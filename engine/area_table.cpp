#include "engine/area_table.hpp"

#include <charconv>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "common/error.hpp"

namespace vdvp::engine {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

std::string fmt(double x) {
  char buf[32];
  // 15 significant digits: exact for the decimal values people type, readable for converted ones.
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 15);
  return std::string(buf, r.ptr);
}

}  // namespace

AreaTable::AreaTable(int n_dc, int n_phi, std::vector<double> beta_levels_rad)
    : n_dc_(n_dc), n_phi_(n_phi), beta_(std::move(beta_levels_rad)) {
  if (n_dc < 1 || n_phi < 2 || beta_.empty())
    throw std::invalid_argument("AreaTable: need n_dc >= 1, n_phi >= 2, one beta level");
  for (size_t k = 1; k < beta_.size(); ++k)
    if (!(beta_[k] > beta_[k - 1]))
      throw std::invalid_argument("AreaTable: beta levels must increase strictly");
  dphi_ = 2.0 * std::numbers::pi / n_phi;
  inv_dphi_ = n_phi / (2.0 * std::numbers::pi);
  data_.assign(2 * static_cast<size_t>(n_dc) * beta_.size() * n_phi, 0.0);
}

void AreaTable::evaluate(int dc, double phi_rad, double beta_rad, double& a_hp,
                         double& a_lp) const {
  assert(dc >= 0 && dc < n_dc_ && std::isfinite(phi_rad) && std::isfinite(beta_rad));
  // Periodic phi: x in [0, n_phi) grid units.
  double x = phi_rad * inv_dphi_;
  x -= n_phi_ * std::floor(x / n_phi_);
  int i0 = static_cast<int>(x);
  if (i0 >= n_phi_) {  // x rounded up to n_phi for phi just below a multiple of 2*pi
    i0 = 0;
    x = 0.0;
  }
  const double f = x - i0;
  const int i1 = (i0 + 1 == n_phi_) ? 0 : i0 + 1;

  // Levels: clamp outside, linear inside.
  const int nl = n_levels();
  int l0 = 0;
  double w = 0.0;
  if (beta_rad >= beta_[nl - 1]) {
    l0 = nl - 1;
  } else if (beta_rad > beta_[0]) {
    while (beta_rad >= beta_[l0 + 1]) ++l0;
    w = (beta_rad - beta_[l0]) / (beta_[l0 + 1] - beta_[l0]);
  }
  const int l1 = (l0 + 1 < nl) ? l0 + 1 : l0;

  const double* b0 = data_.data() + 2 * static_cast<size_t>((dc * nl + l0) * n_phi_);
  const double* b1 = data_.data() + 2 * static_cast<size_t>((dc * nl + l1) * n_phi_);
  const double hp0 = b0[2 * i0] + f * (b0[2 * i1] - b0[2 * i0]);
  const double lp0 = b0[2 * i0 + 1] + f * (b0[2 * i1 + 1] - b0[2 * i0 + 1]);
  const double hp1 = b1[2 * i0] + f * (b1[2 * i1] - b1[2 * i0]);
  const double lp1 = b1[2 * i0 + 1] + f * (b1[2 * i1 + 1] - b1[2 * i0 + 1]);
  a_hp = hp0 + w * (hp1 - hp0);
  a_lp = lp0 + w * (lp1 - lp0);
}

void AreaTable::validate(const std::string& where) const {
  for (int dc = 0; dc < n_dc_; ++dc)
    for (int lv = 0; lv < n_levels(); ++lv)
      for (int i = 0; i < n_phi_; ++i)
        for (int port = 0; port < 2; ++port) {
          const double a = data_[index(dc, lv, i) + port];
          if (!(std::isfinite(a) && a >= 0.0))
            throw InputError(where, std::string(port == 0 ? "A_HP" : "A_LP") + " of dc " +
                                        std::to_string(dc + 1) + " at beta_deg " +
                                        fmt(beta_[lv] * kDegPerRad) + ", phi_deg " +
                                        fmt(i * dphi_ * kDegPerRad) +
                                        " is negative or not finite (" + fmt(a) + " m^2)");
        }
}

}  // namespace vdvp::engine

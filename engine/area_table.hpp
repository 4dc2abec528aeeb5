#pragma once
// Equivalent area files A_rHPi(phi, beta), A_rLPi(phi, beta) of Sec. 3.6: per DC, a uniform
// periodic grid in phi at a few displacement levels; linear in phi, linear in beta between
// levels and held constant outside the first/last level (Sec. 3.6 uses 20/50/100 %).
#include <cassert>
#include <string>
#include <vector>

namespace vdvp::engine {

class AreaTable {
 public:
  // Zero-filled. n_dc >= 1, n_phi >= 2, beta levels non-empty and strictly increasing, else
  // std::invalid_argument (a programming error: readers validate user data first).
  AreaTable(int n_dc, int n_phi, std::vector<double> beta_levels_rad);

  int n_dc() const { return n_dc_; }
  int n_phi() const { return n_phi_; }
  int n_levels() const { return static_cast<int>(beta_.size()); }
  const std::vector<double>& beta_levels() const { return beta_; }
  double phi_step() const { return dphi_; }  // rad; grid point iphi sits at iphi*phi_step()

  // Grid access, m^2. dc and level are 0-based.
  double& hp(int dc, int level, int iphi) { return data_[index(dc, level, iphi)]; }
  double& lp(int dc, int level, int iphi) { return data_[index(dc, level, iphi) + 1]; }
  double hp(int dc, int level, int iphi) const { return data_[index(dc, level, iphi)]; }
  double lp(int dc, int level, int iphi) const { return data_[index(dc, level, iphi) + 1]; }

  // Hot path (7 calls per ODE right-hand side): no allocation, O(levels) with a handful of
  // levels. phi is any real (wrapped into [0, 2*pi)); beta is clamped to the level range.
  void evaluate(int dc, double phi_rad, double beta_rad, double& a_hp, double& a_lp) const;

  // Throws InputError(where, ...) on a negative or non-finite entry, naming the DC (1-based),
  // the level (beta in deg) and phi (deg).
  void validate(const std::string& where) const;

 private:
  // HP and LP interleaved, phi fastest within a (dc, level) block: one cache line per lookup.
  int index(int dc, int level, int iphi) const {
    assert(dc >= 0 && dc < n_dc_ && level >= 0 && level < n_levels() && iphi >= 0 && iphi < n_phi_);
    return 2 * ((dc * n_levels() + level) * n_phi_ + iphi);
  }

  int n_dc_, n_phi_;
  double dphi_, inv_dphi_;
  std::vector<double> beta_;
  std::vector<double> data_;
};

// Reading and writing area files as CSV: engine/io/area_csv.hpp.

}  // namespace vdvp::engine

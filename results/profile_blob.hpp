#pragma once
// The compact BLOB that stores one phi-resolved profile (format in results/README.md):
// 16-byte header {magic "VDPF", uint32 version = 1, uint32 n_rows, uint32 n_cols} followed by
// n_rows x (1 + n_cols) little-endian float64, row-major, column 0 = phi_deg. One layout so
// numpy reads it with np.frombuffer(blob, "<f8", offset=16).reshape(n_rows, 1 + n_cols).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace vdvp::results {

struct Profile {
  std::string name;
  std::vector<double> phi_deg;
  std::vector<std::string> columns;
  std::vector<double> values;  // row-major, phi_deg.size() x columns.size()
};

inline constexpr char kProfileMagic[4] = {'V', 'D', 'P', 'F'};
inline constexpr uint32_t kProfileFormatVersion = 1;
inline constexpr size_t kProfileHeaderBytes = 16;

// Asserts values.size() == phi_deg.size() * columns.size() (a bug in the evaluator otherwise).
std::string encode_profile(const Profile& p);
// Fills phi_deg and values; name and columns are stored beside the BLOB. Throws
// std::runtime_error on a malformed BLOB (wrong magic, version or length).
void decode_profile(std::string_view blob, Profile& p);

}  // namespace vdvp::results

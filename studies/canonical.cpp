#include "studies/canonical.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "common/error.hpp"

namespace vdvp::studies {
namespace {

void append_double(double x, std::string& out) {
  if (!std::isfinite(x)) {
    throw InputError("canonical_json", "number is not finite (JSON cannot hold NaN or inf)");
  }
  // Whole numbers in int64 range are written as integers so 1500 and 1500.0 agree.
  // 2^63 itself is not representable as int64, hence the strict upper bound.
  if (x == std::trunc(x) && x >= -9223372036854775808.0 && x < 9223372036854775808.0) {
    out += std::to_string(static_cast<int64_t>(x));
    return;
  }
  if (x == std::trunc(x) && x >= 9223372036854775808.0 && x < 18446744073709551616.0) {
    out += std::to_string(static_cast<uint64_t>(x));  // agrees with number_unsigned
    return;
  }
  std::array<char, 64> buf{};
  auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), x);
  (void)ec;  // 64 chars always suffice for the shortest round-trip form of a double
  out.append(buf.data(), end);
}

void append(const nlohmann::json& j, std::string& out) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
      out += "null";
      break;
    case nlohmann::json::value_t::boolean:
      out += j.get<bool>() ? "true" : "false";
      break;
    case nlohmann::json::value_t::number_integer:
      out += std::to_string(j.get<int64_t>());
      break;
    case nlohmann::json::value_t::number_unsigned:
      out += std::to_string(j.get<uint64_t>());
      break;
    case nlohmann::json::value_t::number_float:
      append_double(j.get<double>(), out);
      break;
    case nlohmann::json::value_t::string:
      out += j.dump();  // nlohmann's escaping is fixed: \" \\ \n etc., \u00XX for controls
      break;
    case nlohmann::json::value_t::array: {
      out += '[';
      bool first = true;
      for (const auto& e : j) {
        if (!first) out += ',';
        first = false;
        append(e, out);
      }
      out += ']';
      break;
    }
    case nlohmann::json::value_t::object: {
      // nlohmann::json stores objects in a std::map, so iteration is already byte-wise sorted.
      out += '{';
      bool first = true;
      for (const auto& [k, v] : j.items()) {
        if (!first) out += ',';
        first = false;
        out += nlohmann::json(k).dump();
        out += ':';
        append(v, out);
      }
      out += '}';
      break;
    }
    case nlohmann::json::value_t::binary:
    case nlohmann::json::value_t::discarded:
      throw InputError("canonical_json", "binary or discarded JSON values have no canonical form");
  }
}

// FIPS 180-4, Sec. 4.2.2: first 32 bits of the fractional parts of the cube roots of the
// first 64 primes.
constexpr std::array<uint32_t, 64> kK = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

constexpr uint32_t rotr(uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

// Processes one 64-byte block (FIPS 180-4, Sec. 6.2.2).
void compress(std::array<uint32_t, 8>& h, const unsigned char* block) {
  std::array<uint32_t, 64> w{};
  for (int t = 0; t < 16; ++t) {
    w[t] = (uint32_t{block[4 * t]} << 24) | (uint32_t{block[4 * t + 1]} << 16) |
           (uint32_t{block[4 * t + 2]} << 8) | uint32_t{block[4 * t + 3]};
  }
  for (int t = 16; t < 64; ++t) {
    const uint32_t s0 = rotr(w[t - 15], 7) ^ rotr(w[t - 15], 18) ^ (w[t - 15] >> 3);
    const uint32_t s1 = rotr(w[t - 2], 17) ^ rotr(w[t - 2], 19) ^ (w[t - 2] >> 10);
    w[t] = w[t - 16] + s0 + w[t - 7] + s1;
  }
  uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
  for (int t = 0; t < 64; ++t) {
    const uint32_t big_s1 = rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25);
    const uint32_t ch = (e & f) ^ (~e & g);
    const uint32_t t1 = hh + big_s1 + ch + kK[t] + w[t];
    const uint32_t big_s0 = rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22);
    const uint32_t maj = (a & b) ^ (a & c) ^ (b & c);
    const uint32_t t2 = big_s0 + maj;
    hh = g;
    g = f;
    f = e;
    e = d + t1;
    d = c;
    c = b;
    b = a;
    a = t1 + t2;
  }
  h[0] += a;
  h[1] += b;
  h[2] += c;
  h[3] += d;
  h[4] += e;
  h[5] += f;
  h[6] += g;
  h[7] += hh;
}

}  // namespace

std::string canonical_json(const nlohmann::json& j) {
  std::string out;
  append(j, out);
  return out;
}

std::string sha256_hex(std::string_view bytes) {
  // Initial hash value, FIPS 180-4 Sec. 5.3.3.
  std::array<uint32_t, 8> h = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                               0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t n = bytes.size();
  size_t full = n - n % 64;
  for (size_t i = 0; i < full; i += 64) compress(h, data + i);

  // Padding (Sec. 5.1.1): 0x80, zeros, then the message length in bits as 64-bit big-endian.
  std::array<unsigned char, 128> tail{};
  const size_t rest = n - full;
  if (rest > 0) std::memcpy(tail.data(), data + full, rest);
  tail[rest] = 0x80;
  const size_t tail_len = rest + 1 + 8 <= 64 ? 64 : 128;
  const uint64_t bits = static_cast<uint64_t>(n) * 8;
  for (int i = 0; i < 8; ++i) tail[tail_len - 1 - i] = static_cast<unsigned char>(bits >> (8 * i));
  for (size_t i = 0; i < tail_len; i += 64) compress(h, tail.data() + i);

  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(64);
  for (uint32_t word : h) {
    for (int shift = 28; shift >= 0; shift -= 4) hex += kHex[(word >> shift) & 0xf];
  }
  return hex;
}

namespace {

void erase_notes(nlohmann::json& j) {
  if (j.is_object()) {
    j.erase("note");
    for (auto& [k, v] : j.items()) erase_notes(v);
  } else if (j.is_array()) {
    for (auto& v : j) erase_notes(v);
  }
}

// What of an engine case decides its result: a named file counts by its content hash, not its
// path (so a moved study keeps its keys and an edited file gets a new one), and the free text
// ("name", "note", the pump's "notes") not at all.
nlohmann::json key_view(const nlohmann::json& c) {
  if (!c.is_object() || !c.contains("operating_point")) return c;
  nlohmann::json v = c;
  if (v.contains("files_sha256") && v["files_sha256"].is_object()) {
    for (const auto& [ptr, hex] : c["files_sha256"].items()) {
      const nlohmann::json::json_pointer p(ptr);
      if (v.contains(p)) v[p] = {{"sha256", hex}};
    }
    v.erase("files_sha256");
  }
  v.erase("name");
  if (v.contains("pump") && v["pump"].is_object()) {
    v["pump"].erase("name");
    v["pump"].erase("notes");
  }
  for (const char* part : {"pump", "operating_point", "model"})
    if (v.contains(part)) erase_notes(v[part]);
  v.erase("note");
  return v;
}

}  // namespace

std::string case_key(const nlohmann::json& resolved_case, const std::string& model_version) {
  nlohmann::json wrapped = {{"case", key_view(resolved_case)}, {"model_version", model_version}};
  return sha256_hex(canonical_json(wrapped));
}

}  // namespace vdvp::studies

#pragma once
// Canonical serialisation and the case key used for resume and dedup (issue 3, item 5).
// Two cases that mean the same thing must hash the same on any platform: keys are sorted,
// there is no whitespace, and numbers are normalised so that 1500, 1500.0 and 1.5e3 agree.
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace vdvp::studies {

// Sorted keys, no whitespace. Numbers: a value that is a whole number representable as a
// 64-bit integer is written as that integer (so 1500 == 1500.0, -0.0 -> 0); any other double
// is written in the shortest form that round-trips (std::to_chars). Strings are escaped as
// nlohmann::json does. Throws vdvp::InputError for NaN or infinity.
std::string canonical_json(const nlohmann::json& j);

// SHA-256 (FIPS 180-4) of the bytes, as 64 lower-case hex digits.
std::string sha256_hex(std::string_view bytes);

// SHA-256 hex of canonical_json({"case": resolved_case, "model_version": model_version}).
std::string case_key(const nlohmann::json& resolved_case, const std::string& model_version);

}  // namespace vdvp::studies

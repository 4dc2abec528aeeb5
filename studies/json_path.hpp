#pragma once
// Dotted paths into a JSON document ("operating_point.speed_rpm", "factors.0.max"), as a study's
// factors and `vdvp ... --set` name the value they change: one splitting rule and one rule for
// what addresses an array element, so both read a path the same way.
#include <string>
#include <vector>

namespace vdvp::studies {

// "a.b.c" -> {"a", "b", "c"}. Empty segments are kept ("a..b", "", ".a"), for the caller to refuse.
std::vector<std::string> split_dotted_path(const std::string& path);

// A segment that addresses an array element: 1 to 9 decimal digits, so std::stoul of it cannot
// overflow even a 32-bit unsigned long.
bool is_array_index(const std::string& segment);

}  // namespace vdvp::studies

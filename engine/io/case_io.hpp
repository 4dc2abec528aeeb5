#pragma once
// Reading a case file into engine::Case. The pump is inline or a path relative to the case file.
#include <nlohmann/json.hpp>
#include <string>

#include "engine/case.hpp"

namespace vdvp::engine {

// `j` is a case object whose "pump" is an inline object or a path relative to base_dir.
Case parse_case(const nlohmann::json& j, const std::string& where, const std::string& base_dir);
Case load_case(const std::string& path);

}  // namespace vdvp::engine

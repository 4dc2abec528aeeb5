#pragma once
// The files a pump definition names, and making those names independent of the working
// directory (studies/json_io.hpp inlines pumps into resolved cases with them).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace vdvp::engine {

// A file a pump definition names: "area_file", and "adjustment.spring" / "adjustment.leakage"
// when given as a path. `pointer` is the JSON pointer inside the pump ("/area_file"), `key` the
// dotted key for messages, `path` as written.
struct NamedFile {
  std::string pointer;
  std::string key;
  std::string path;
};
std::vector<NamedFile> pump_named_files(const nlohmann::json& pump);

// A copy of `pump` with every relative named file made absolute against base_dir (itself made
// absolute against the working directory), so the definition means the same file from any
// working directory; parse_pump (engine/io/pump_io.hpp) resolves relative names the same way.
nlohmann::json pump_with_absolute_files(const nlohmann::json& pump, const std::string& base_dir);

}  // namespace vdvp::engine

#include "engine/io/named_files.hpp"

#include <filesystem>

namespace vdvp::engine {

std::vector<NamedFile> pump_named_files(const nlohmann::json& pump) {
  std::vector<NamedFile> out;
  if (!pump.is_object()) return out;
  if (pump.contains("area_file") && pump["area_file"].is_string())
    out.push_back({"/area_file", "area_file", pump["area_file"].get<std::string>()});
  if (pump.contains("adjustment") && pump["adjustment"].is_object()) {
    const nlohmann::json& a = pump["adjustment"];
    for (const char* key : {"spring", "leakage"})
      if (a.contains(key) && a[key].is_string())
        out.push_back({std::string("/adjustment/") + key, std::string("adjustment.") + key,
                       a[key].get<std::string>()});
  }
  return out;
}

nlohmann::json pump_with_absolute_files(const nlohmann::json& pump, const std::string& base_dir) {
  namespace fs = std::filesystem;
  nlohmann::json out = pump;
  for (const NamedFile& f : pump_named_files(pump)) {
    const fs::path p(f.path);
    if (p.is_relative())
      out[nlohmann::json::json_pointer(f.pointer)] =
          fs::absolute(fs::path(base_dir) / p).lexically_normal().string();
  }
  return out;
}

}  // namespace vdvp::engine

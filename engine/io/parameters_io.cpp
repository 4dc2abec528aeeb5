#include "engine/io/parameters_io.hpp"

#include <algorithm>
#include <sstream>

#include "common/error.hpp"

namespace vdvp::engine {

std::vector<double> read_parameters(const JsonReader& r, const std::vector<ParameterDecl>& decls) {
  for (const auto& [key, value] : r.raw().items()) {
    if (key == "note") continue;
    if (std::none_of(decls.begin(), decls.end(), [&](const auto& d) { return d.key == key; })) {
      std::ostringstream m;
      m << "unknown key '" << key << "'; allowed keys:";
      for (const auto& d : decls) m << " " << d.key << " (" << d.description << ")";
      throw InputError(r.path(key.c_str()), m.str());
    }
  }
  std::vector<double> v;
  for (const auto& d : decls) {
    if (d.required && !r.has(d.key.c_str()))
      throw InputError(r.path(d.key.c_str()), "missing required key (" + d.description + ")");
    v.push_back(r.number_in(d.key.c_str(), d.lo, d.hi, d.value));
  }
  return v;
}

nlohmann::json parameters_json(const std::vector<ParameterDecl>& decls,
                               const std::vector<double>& values) {
  nlohmann::json j = nlohmann::json::object();
  for (size_t i = 0; i < decls.size(); ++i) j[decls[i].key] = values.at(i);
  return j;
}

}  // namespace vdvp::engine

#pragma once
// Reading a component's declared parameters (engine/component.hpp ParameterDecl) from a JSON
// object: the keys, units, defaults and ranges come from the declaration alone.
#include <nlohmann/json.hpp>
#include <vector>

#include "common/json.hpp"
#include "engine/component.hpp"

namespace vdvp::engine {

// Values in the keys' units, in declaration order. Unknown keys (and "note" is allowed),
// missing required keys and values outside the declared range throw InputError naming the key.
std::vector<double> read_parameters(const JsonReader& r, const std::vector<ParameterDecl>& decls);
nlohmann::json parameters_json(const std::vector<ParameterDecl>& decls,
                               const std::vector<double>& values);

}  // namespace vdvp::engine

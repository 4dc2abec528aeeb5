#include "studies/outcome.hpp"

#include <stdexcept>

namespace vdvp::studies {

std::vector<uint8_t> encode_outcome(const CaseOutcome& o) {
  nlohmann::json j;
  j["status"] = o.status;
  j["exit_class"] = o.exit_class;
  j["error"] = o.error;
  j["wall_time_s"] = o.wall_time_s;
  j["solver"] = o.solver;
  nlohmann::json names = nlohmann::json::array(), values = nlohmann::json::array();
  for (const auto& [n, v] : o.scalars) {
    names.push_back(n);
    values.push_back(v);  // CBOR keeps NaN/inf (JSON text would turn them into null)
  }
  j["scalar_names"] = std::move(names);
  j["scalar_values"] = std::move(values);
  nlohmann::json profiles = nlohmann::json::array();
  for (const auto& p : o.profiles)
    profiles.push_back(
        {{"name", p.name}, {"phi_deg", p.phi_deg}, {"columns", p.columns}, {"values", p.values}});
  j["profiles"] = std::move(profiles);
  j["warnings"] = o.warnings;
  return nlohmann::json::to_cbor(j);
}

CaseOutcome decode_outcome(const std::vector<uint8_t>& bytes) {
  const nlohmann::json j = nlohmann::json::from_cbor(bytes);
  CaseOutcome o;
  o.status = j.at("status").get<std::string>();
  o.exit_class = j.at("exit_class").get<std::string>();
  o.error = j.at("error").get<std::string>();
  o.wall_time_s = j.at("wall_time_s").get<double>();
  o.solver = j.at("solver");
  const auto& names = j.at("scalar_names");
  const auto& values = j.at("scalar_values");
  if (names.size() != values.size()) throw std::runtime_error("decode_outcome: scalar count");
  for (size_t i = 0; i < names.size(); ++i)
    o.scalars.emplace_back(names[i].get<std::string>(), values[i].get<double>());
  for (const auto& p : j.at("profiles")) {
    Profile q;
    q.name = p.at("name").get<std::string>();
    q.phi_deg = p.at("phi_deg").get<std::vector<double>>();
    q.columns = p.at("columns").get<std::vector<std::string>>();
    q.values = p.at("values").get<std::vector<double>>();
    o.profiles.push_back(std::move(q));
  }
  if (j.contains("warnings")) o.warnings = j.at("warnings");
  return o;
}

}  // namespace vdvp::studies

#pragma once
// A study: a base case, factors addressed by path into it, and a design that expands into
// fully resolved cases. The schema is documented with examples in studies/doe/README.md.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace vdvp::studies {

struct DesignPoint {
  int64_t index;                 // position in the design, 0-based
  nlohmann::json resolved_case;  // fully resolved case (pump inlined), factors applied
  std::vector<std::pair<std::string, double>> factors;  // typed factor columns, design order
};

// What a study's points are: engine cases ("base_case", run by engine_evaluator) or duty-cycle
// runs of a control system ("base_duty", run by duty_evaluator, studies/duty_evaluator.hpp).
enum class StudyKind { engine, duty };

struct Study {
  std::string name;
  StudyKind kind = StudyKind::engine;
  std::string source_path;
  nlohmann::json definition;                // the study JSON as given (for provenance)
  std::vector<std::string> factor_columns;  // column names, design order
  bool record_profiles = false;
  std::vector<DesignPoint> points;  // expanded design
};

// What loading checks beyond the schema. `engine` (the default) parses every expanded point's
// resolved case with engine::parse_case, the check `vdvp simulate` applies, so a study holding an
// impossible case is refused before anything is registered. `schema_only` skips that, for tests
// of the schema on placeholder pumps.
enum class CaseCheck { engine, schema_only };

// Loads and expands a study file. Throws vdvp::InputError: "<file>:<line>:<col>: ..." for
// malformed JSON, "<file>: <key or factor>: why" for a schema violation, "<file>: design point
// <i> (<column>=<value>, ...): <engine's message>" for a point the engine refuses.
Study load_study(const std::string& path, CaseCheck check = CaseCheck::engine);

// Same from an in-memory object; relative file references resolve against `path`'s directory.
Study parse_study(const nlohmann::json& j, const std::string& path,
                  CaseCheck check = CaseCheck::engine);

}  // namespace vdvp::studies

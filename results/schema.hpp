#pragma once
// Schema of the results database and its migrations. The version lives in PRAGMA user_version;
// PRAGMA application_id marks the file as vdvp's. Documented in results/README.md.
#include <cstdint>
#include <string>
#include <vector>

#include "results/sqlite.hpp"

namespace vdvp::results {

inline constexpr int32_t kApplicationId = 0x76647670;  // "vdvp" in ASCII
inline constexpr int kSchemaVersion = 2;

struct Migration {
  int to_version;   // user_version after this step
  std::string sql;  // DDL/DML run inside the migration transaction
};

// Step k takes the schema from version k-1 to k; version 0 is an empty file.
const std::vector<Migration>& migrations();

// Runs the steps with from < to_version <= target in one IMMEDIATE transaction, then sets
// user_version = target and application_id. A failure rolls everything back.
void migrate(Db& db, int from, int target, const std::vector<Migration>& steps = migrations());

}  // namespace vdvp::results

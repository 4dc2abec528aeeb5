#pragma once
// Schema of the results database and its migrations. The version lives in PRAGMA user_version;
// PRAGMA application_id marks the file as vdvp's. Documented in results/README.md.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "results/sqlite.hpp"

namespace vdvp::results {

inline constexpr int32_t kApplicationId = 0x76647670;  // "vdvp" in ASCII
inline constexpr int kSchemaVersion = 3;               // the one place the version is bumped

struct Migration {
  int to_version;   // user_version after this step
  std::string sql;  // DDL/DML run inside the migration transaction
  // Optional code run after `sql` in the same transaction (for steps SQL alone cannot say).
  std::function<void(Db&)> apply = nullptr;
};

// Step k takes the schema from version k-1 to k; version 0 is an empty file.
const std::vector<Migration>& migrations();

// Adds the unit of each name (results/column_units.hpp) to the units table; a name already
// there keeps its row. Call inside the caller's transaction.
void record_units(Db& db, const std::vector<std::string>& names);

// Runs the steps with from < to_version <= target in one IMMEDIATE transaction, then sets
// user_version = target and application_id. A failure rolls everything back.
void migrate(Db& db, int from, int target, const std::vector<Migration>& steps = migrations());

}  // namespace vdvp::results

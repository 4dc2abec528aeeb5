#include "results/schema.hpp"

#include <cassert>

#include "results/column_units.hpp"

namespace vdvp::results {
namespace {

// Version 1. Times are ISO-8601 UTC text. Factors and scalars are long tables (one row per
// name) so new outputs need no schema change; per-study wide views pivot them.
const char* kSchemaV1 = R"sql(
CREATE TABLE meta(
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
) WITHOUT ROWID;

CREATE TABLE studies(
  study_id        INTEGER PRIMARY KEY,
  name            TEXT NOT NULL UNIQUE,
  definition      TEXT NOT NULL CHECK(json_valid(definition)),
  source_path     TEXT,
  factor_columns  TEXT NOT NULL CHECK(json_valid(factor_columns)),
  model_version   TEXT NOT NULL,
  record_profiles INTEGER NOT NULL DEFAULT 0,
  n_cases         INTEGER NOT NULL,
  view_name       TEXT NOT NULL UNIQUE,
  created_at      TEXT NOT NULL,
  finished_at     TEXT,
  vdvp_version    TEXT NOT NULL,
  git_sha         TEXT NOT NULL,
  git_dirty       INTEGER NOT NULL,
  build_type      TEXT NOT NULL,
  host            TEXT NOT NULL
);

CREATE TABLE runs(
  run_id       INTEGER PRIMARY KEY,
  study_id     INTEGER NOT NULL REFERENCES studies(study_id),
  status       TEXT NOT NULL CHECK(status IN ('running','finished','interrupted','aborted')),
  started_at   TEXT NOT NULL,
  finished_at  TEXT,
  threads      INTEGER NOT NULL,
  ranks        INTEGER NOT NULL,
  pid          INTEGER NOT NULL,
  host         TEXT NOT NULL,
  vdvp_version TEXT NOT NULL,
  git_sha      TEXT NOT NULL,
  git_dirty    INTEGER NOT NULL,
  build_type   TEXT NOT NULL,
  n_todo       INTEGER NOT NULL,
  n_done       INTEGER,
  n_failed     INTEGER
);

CREATE TABLE cases(
  case_id         INTEGER PRIMARY KEY,
  study_id        INTEGER NOT NULL REFERENCES studies(study_id),
  idx             INTEGER NOT NULL CHECK(idx >= 0),
  key             TEXT NOT NULL CHECK(length(key) = 64),
  params          TEXT NOT NULL CHECK(json_valid(params)),
  status          TEXT NOT NULL DEFAULT 'pending'
                  CHECK(status IN ('pending','running','done','failed')),
  exit_class      TEXT CHECK(exit_class IN ('ok','bad_input','solver_failure','other')),
  error           TEXT,
  wall_time_s     REAL,
  steps           INTEGER,
  rhs_evals       INTEGER,
  jac_evals       INTEGER,
  solver_failures INTEGER,
  solver          TEXT CHECK(solver IS NULL OR json_valid(solver)),
  attempts        INTEGER NOT NULL DEFAULT 0,
  run_id          INTEGER REFERENCES runs(run_id),
  started_at      TEXT,
  finished_at     TEXT,
  UNIQUE(study_id, key),
  UNIQUE(study_id, idx)
);
CREATE INDEX cases_by_status ON cases(study_id, status);

CREATE TABLE case_factors(
  case_id INTEGER NOT NULL REFERENCES cases(case_id) ON DELETE CASCADE,
  name    TEXT NOT NULL,
  value   REAL,
  PRIMARY KEY(case_id, name)
) WITHOUT ROWID;

CREATE TABLE scalars(
  case_id INTEGER NOT NULL REFERENCES cases(case_id) ON DELETE CASCADE,
  name    TEXT NOT NULL,
  value   REAL,
  PRIMARY KEY(case_id, name)
) WITHOUT ROWID;

CREATE TABLE profiles(
  profile_id INTEGER PRIMARY KEY,
  case_id    INTEGER NOT NULL REFERENCES cases(case_id) ON DELETE CASCADE,
  name       TEXT NOT NULL,
  n_rows     INTEGER NOT NULL,
  n_cols     INTEGER NOT NULL,
  columns    TEXT NOT NULL CHECK(json_valid(columns)),
  data       BLOB NOT NULL,
  UNIQUE(case_id, name)
);

CREATE TABLE fits(
  fit_id         INTEGER PRIMARY KEY,
  kind           TEXT NOT NULL,
  train_study    TEXT REFERENCES studies(name),
  validate_study TEXT REFERENCES studies(name),
  result         TEXT NOT NULL CHECK(json_valid(result)),
  created_at     TEXT NOT NULL,
  vdvp_version   TEXT NOT NULL,
  git_sha        TEXT NOT NULL,
  git_dirty      INTEGER NOT NULL,
  build_type     TEXT NOT NULL,
  host           TEXT NOT NULL
);

CREATE TABLE fit_cases(
  fit_id  INTEGER NOT NULL REFERENCES fits(fit_id) ON DELETE CASCADE,
  case_id INTEGER NOT NULL REFERENCES cases(case_id),
  PRIMARY KEY(fit_id, case_id)
) WITHOUT ROWID;

CREATE VIEW case_summary AS
  SELECT s.name AS study, c.case_id, c.idx AS "index", c.key, c.status, c.exit_class,
         c.error, c.wall_time_s, c.attempts, c.steps, c.rhs_evals, c.jac_evals,
         c.solver_failures
  FROM cases c JOIN studies s USING(study_id);

CREATE VIEW case_scalars AS
  SELECT s.name AS study, c.case_id, c.idx AS "index", c.key, c.status, x.name, x.value
  FROM scalars x JOIN cases c USING(case_id) JOIN studies s USING(study_id);

CREATE VIEW case_inputs AS
  SELECT s.name AS study, c.case_id, c.idx AS "index", c.key, c.status, f.name, f.value
  FROM case_factors f JOIN cases c USING(case_id) JOIN studies s USING(study_id);
)sql";

// Version 2 (additive; a version-1 file migrates in place on its first read-write open):
// - cases.status gains 'invalid': an input error, never retried on resume (a run failure,
//   'failed', is retried as before);
// - cases.reused_from_case / reused_from: the result was not computed for this study but
//   copied from an earlier case with the same key (case_id and that study's name);
// - runs.heartbeat_at: the runner's lease, renewed while it runs (a 'running' run whose
//   heartbeat is old is stale even if its pid now belongs to another process);
// - units: column name -> unit of every factor and output stored (results/column_units.hpp);
// - cases_by_key: the lookup of the result cache across studies.
const char* kSchemaV2 = R"sql(
ALTER TABLE cases ADD COLUMN reused_from_case INTEGER REFERENCES cases(case_id);
ALTER TABLE cases ADD COLUMN reused_from TEXT;
ALTER TABLE runs ADD COLUMN heartbeat_at TEXT;
CREATE INDEX cases_by_key ON cases(key, status);
CREATE TABLE units(
  name TEXT PRIMARY KEY,
  unit TEXT NOT NULL
) WITHOUT ROWID;
)sql";

// The status CHECK cannot be altered with ALTER TABLE. Widening it is one of the changes
// SQLite documents as safe through writable_schema (every stored row satisfies the new
// constraint; the on-disk format is unchanged): rewrite the CREATE text, bump schema_version
// so every connection reloads the schema, and check integrity before the commit.
void widen_case_status(Db& db) {
  const std::string from = "CHECK(status IN ('pending','running','done','failed'))";
  const std::string to = "CHECK(status IN ('pending','running','done','failed','invalid'))";
  const int64_t cookie = db.scalar_int("PRAGMA schema_version");
  db.exec("PRAGMA writable_schema = ON");
  try {
    auto up = db.prepare(
        "UPDATE sqlite_master SET sql = replace(sql, ?1, ?2) "
        "WHERE type = 'table' AND name = 'cases' AND instr(sql, ?1) > 0");
    up.bind(1, from).bind(2, to).run();
    if (sqlite3_changes(db.get()) != 1)
      throw StoreError("migration to schema 2: the cases table has no status CHECK to widen",
                       SQLITE_CORRUPT);
    db.exec("PRAGMA schema_version = " + std::to_string(cookie + 1));
  } catch (...) {
    db.exec("PRAGMA writable_schema = OFF");
    throw;
  }
  db.exec("PRAGMA writable_schema = OFF");
  auto check = db.prepare("PRAGMA quick_check");
  const std::string ok = check.step() ? check.col_text(0) : "";
  check.reset();
  if (ok != "ok") throw StoreError("migration to schema 2: quick_check says " + ok, SQLITE_CORRUPT);
}

// Units of the columns an older file already holds.
void fill_units(Db& db) {
  std::vector<std::string> names;
  {
    auto q = db.prepare("SELECT name FROM case_factors UNION SELECT name FROM scalars");
    while (q.step()) names.push_back(q.col_text(0));
  }
  record_units(db, names);
}

void to_v2(Db& db) {
  widen_case_status(db);
  // Input errors an older vdvp stored as failed: from now on they are not retried either.
  db.exec("UPDATE cases SET status='invalid' WHERE status='failed' AND exit_class='bad_input'");
  fill_units(db);
}

// Version 3: the validity warnings of a result (issue 11), a JSON array of {"code", "message"};
// NULL until the case is evaluated (and for cases stored before version 3).
const char* kSchemaV3 = R"sql(
ALTER TABLE cases ADD COLUMN warnings TEXT CHECK(warnings IS NULL OR json_valid(warnings));
)sql";

}  // namespace

void record_units(Db& db, const std::vector<std::string>& names) {
  auto ins = db.prepare("INSERT OR IGNORE INTO units(name, unit) VALUES(?, ?)");
  for (const auto& n : names) ins.bind(1, n).bind(2, column_unit(n)).run();
}

const std::vector<Migration>& migrations() {
  static const std::vector<Migration> steps = {{1, kSchemaV1}, {2, kSchemaV2, to_v2}, {3, kSchemaV3}};
  return steps;
}

void migrate(Db& db, int from, int target, const std::vector<Migration>& steps) {
  assert(from <= target);
  Transaction tx(db);
  for (const auto& m : steps) {
    if (m.to_version > from && m.to_version <= target) {
      db.exec(m.sql);
      if (m.apply) m.apply(db);
    }
  }
  db.exec("PRAGMA application_id = " + std::to_string(kApplicationId));
  db.exec("PRAGMA user_version = " + std::to_string(target));
  auto st = db.prepare("INSERT OR REPLACE INTO meta(key, value) VALUES('schema_version', ?)");
  st.bind(1, static_cast<int64_t>(target)).run();
  if (from == 0) {
    auto c = db.prepare(
        "INSERT OR REPLACE INTO meta(key, value) VALUES('created_at', "
        "strftime('%Y-%m-%dT%H:%M:%fZ','now')), ('format', 'vdvp results database')");
    c.run();
  }
  tx.commit();
}

}  // namespace vdvp::results

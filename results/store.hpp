#pragma once
// The results database: one SQLite file in WAL mode holding studies, their cases, scalar
// outputs, profiles and fits (schema in results/README.md). Opening validates the file before
// anything is written: a file that is not vdvp's, from a newer schema, read-only or locked
// throws InputError (exit 2) and the file is left untouched.
//
// Threading: a Store is one connection; use it from one thread at a time. During a sweep the
// Writer owns the store; readers open their own Store (WAL: readers are never blocked).
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "results/profile_blob.hpp"
#include "results/schema.hpp"
#include "results/sqlite.hpp"

namespace vdvp::results {

struct StoreOptions {
  bool read_only = false;  // queries only; the file must exist
  // Read-write, but the file must already be a vdvp database: a reader that also records
  // (vdvp fit) must not turn a mistyped --db into a new empty database.
  bool must_exist = false;
  int busy_timeout_ms = 5000;  // wait this long for another process's lock, then fail
  bool IsValid(std::string* error) const;
};

// What the sweep registers. Definition and factor values are compared on resume.
struct StudySpec {
  std::string name;
  std::string definition;  // the study JSON text as given (provenance)
  std::string source_path;
  std::vector<std::string> factor_columns;  // design order
  std::string model_version;                // part of every case key
  bool record_profiles = false;
};

struct CaseSpec {
  int64_t index = 0;   // position in the design
  std::string key;     // SHA-256 hex of the canonical case + model version
  std::string params;  // canonical JSON of the resolved case
  std::vector<std::pair<std::string, double>> factors;
};

struct RunSpec {
  int threads = 1;
  int ranks = 1;
  bool retry_failed = true;  // failed cases are evaluated again on resume (invalid ones never)
  // A 'running' run of the study whose heartbeat is older than this is stale (its process is
  // gone even if its pid now names another process); the runner renews it every few seconds.
  double lease_s = 60;
  // Take the study over from a run that still looks live (the user knows it is gone).
  bool force = false;
};

struct TodoCase {
  int64_t case_id = 0;
  int64_t index = 0;
};

struct RunPlan {
  int64_t study_id = 0;
  int64_t run_id = 0;
  int64_t total = 0;            // cases in the study
  int64_t already_done = 0;     // skipped: done before this run
  int64_t already_failed = 0;   // failed before this run (in todo when retry_failed)
  int64_t already_invalid = 0;  // input errors: never evaluated again
  int64_t reused = 0;           // copied now from a case of another study with the same key
  int64_t added = 0;            // cases new to the study (all of them for a new study)
  std::vector<TodoCase> todo;   // in design order
};

// What begin_run would do, without doing it (vdvp sweep --dry-run). cached: done under the
// same key (in this study, or in another one and so copied); failed_before: an input error
// or a run failure under the same key and no done result; fresh: the rest, to be computed.
struct RunPreview {
  int64_t total = 0;
  int64_t fresh = 0;
  int64_t cached = 0;
  int64_t failed_before = 0;
};

// One evaluated case as the writer stores it. Non-finite scalars are stored as NULL.
struct CaseResult {
  int64_t case_id = 0;
  // done | failed (stored as 'invalid' when exit_class is bad_input: an input error cannot
  // succeed on a retry, so resume skips it)
  std::string status = "done";
  std::string exit_class = "ok";  // ok | bad_input | solver_failure | other
  std::string error;
  double wall_time_s = 0;
  nlohmann::json solver;  // {"steps","rhs_evals","jac_evals","failures"} or null
  std::vector<std::pair<std::string, double>> scalars;
  std::vector<Profile> profiles;
  nlohmann::json warnings;  // array of {"code","message"}; null = none known (stored NULL)
};

struct StudyInfo {
  int64_t study_id = 0;
  std::string name, definition, source_path, model_version, view_name;
  std::vector<std::string> factor_columns;
  bool record_profiles = false;
  int64_t n_cases = 0;
  std::string created_at;
  std::optional<std::string> finished_at;  // unset while running, after an interrupt or kill
  std::string vdvp_version, git_sha, build_type, host;
  bool git_dirty = false;
  std::map<std::string, int64_t> status_counts;  // pending/running/done/failed/invalid
};

struct CaseRow {
  int64_t case_id = 0;
  int64_t index = 0;
  std::string key, status, exit_class, error, params;
  std::optional<double> wall_time_s;
  int64_t attempts = 0;
  std::string reused_from;  // the study whose result this is, when copied; "" if computed here
  nlohmann::json solver;    // null when not evaluated
  nlohmann::json warnings;  // array of {"code","message"}; null when not evaluated
  std::vector<std::pair<std::string, std::optional<double>>> factors;  // design order
  std::vector<std::pair<std::string, std::optional<double>>> scalars;  // by name
};

// One done case with the requested values (factor columns or scalar outputs).
struct CaseScalars {
  int64_t case_id;
  std::string key;
  std::map<std::string, double> values;
};

class Store {
 public:
  // Throws InputError naming the path and the reason when the file is not usable.
  explicit Store(const std::string& path, const StoreOptions& options = {});
  Store(Store&&) noexcept = default;
  Store& operator=(Store&&) noexcept = default;

  const std::string& path() const { return path_; }
  Db& db() { return db_; }
  const Db& db() const { return db_; }

  // --- sweep side -----------------------------------------------------------------------
  // One transaction: creates the study, or grows the stored one (same model version, every
  // stored case key still in the design; stored cases keep their rows and results and take
  // their new design index), inserts the new cases as pending, copies the result of every
  // pending case that is already done (or invalid) under the same key in another study
  // (reused_from names it), records a run and returns what is left to do. Throws InputError
  // on a shrunk or changed study (naming the cases that differ) or when another live
  // process is sweeping the same study (unless run.force).
  RunPlan begin_run(const StudySpec& study, const std::vector<CaseSpec>& cases, const RunSpec& run);
  // The counts begin_run would plan, writing nothing; the same InputErrors for a conflict.
  // Works on a read-only store.
  RunPreview preview_run(const StudySpec& study, const std::vector<CaseSpec>& cases) const;
  // Renews the run's lease (runs.heartbeat_at = now). The Writer calls it.
  void heartbeat(int64_t run_id);
  // One transaction: marks `started` running, then stores `results`. Used by the Writer.
  void write_batch(int64_t run_id, const std::vector<int64_t>& started,
                   const std::vector<CaseResult>& results);
  // Closes the run; the study is marked finished when no case is pending or running.
  void finish_run(int64_t run_id, bool interrupted, int64_t n_done, int64_t n_failed);

  // --- queries --------------------------------------------------------------------------
  std::vector<std::string> study_names() const;
  std::optional<StudyInfo> find_study(const std::string& name) const;
  StudyInfo study(const std::string& name) const;  // throws InputError if absent
  // status "" = all; else one of pending/running/done/failed, or "warning": the cases whose
  // result carries validity warnings (any status). In design order.
  std::vector<CaseRow> list_cases(const std::string& study, const std::string& status = "") const;
  // Done cases of `study` having every one of `names` (factor columns or scalar outputs;
  // a factor wins over a scalar of the same name), in design order.
  std::vector<CaseScalars> select_scalars(const std::string& study,
                                          const std::vector<std::string>& names) const;
  std::vector<Profile> profiles(int64_t case_id) const;
  // Column name -> unit of every factor and output stored (the units table).
  std::map<std::string, std::string> units() const;
  int schema_version() const { return version_; }
  // Stores a fit result (JSON text) and the cases it used; returns fit_id.
  int64_t insert_fit(const std::string& kind, const std::string& train_study,
                     const std::string& validate_study, const std::string& json,
                     const std::vector<int64_t>& case_ids);

 private:
  struct StoredCase {
    int64_t case_id = 0, index = 0;
    std::string status;
  };
  struct Registration {
    int64_t study_id = 0;  // 0: a new study
    std::vector<std::string> factor_columns;
    std::unordered_map<std::string, StoredCase> by_key;
  };
  struct Source {
    int64_t case_id = 0, original_case = 0;
    std::string status, original_study;
  };
  void write_batch_tx(int64_t run_id, const std::vector<int64_t>& started,
                      const std::vector<CaseResult>& results);
  void finish_run_tx(int64_t run_id, bool interrupted, int64_t n_done, int64_t n_failed);
  void refresh_study_view(int64_t study_id);
  int64_t study_id_or_throw(const std::string& name) const;
  // The stored study under spec.name and its cases; throws InputError when the design is not
  // the stored one or a superset of it.
  Registration check_registration(const StudySpec& spec, const std::vector<CaseSpec>& cases) const;
  // A case of another study with this key whose outcome can stand for it: done (with
  // profiles when they are needed) preferred over invalid, the original over a copy.
  std::optional<Source> find_source(const std::string& key, int64_t study_id,
                                    bool need_profiles) const;
  bool failed_elsewhere(const std::string& key, int64_t study_id) const;
  [[noreturn]] void rethrow_fault(const StoreError& e) const;

  std::string path_;
  StoreOptions options_;
  Db db_;
  int version_ = kSchemaVersion;  // a read-only store may hold an older schema
};

// The message for a store fault while results are written: what happened to FILE (disk
// full, locked, I/O error), that nothing already stored was lost, and how to resume.
// `detail` is SQLite's text; `busy_timeout_ms` the wait before a lock error (-1: unknown).
std::string fault_message(const std::string& path, int code, const std::string& detail,
                          int busy_timeout_ms = -1);

// Rewrites an error of the open/begin phase into InputError when it means "locked" or
// "read-only"; other errors are rethrown unchanged.
[[noreturn]] void rethrow_as_input_error(const std::string& path, const StoreError& e,
                                         int busy_timeout_ms);

}  // namespace vdvp::results

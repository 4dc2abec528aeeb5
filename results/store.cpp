#include "results/store.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <tuple>
#include <unordered_map>

#include "common/error.hpp"
#include "results/export.hpp"
#include "results/provenance.hpp"
#include "results/schema.hpp"

namespace vdvp::results {
namespace {

namespace fs = std::filesystem;
constexpr const char* kNow = "strftime('%Y-%m-%dT%H:%M:%fZ','now')";
constexpr std::array<const char*, 5> kStatuses = {"pending", "running", "done", "failed",
                                                  "invalid"};
bool is_status(const std::string& s) {
  return std::find(kStatuses.begin(), kStatuses.end(), s) != kStatuses.end();
}

bool has_write_bits(const std::string& p) {
  struct stat st {};
  if (stat(p.c_str(), &st) != 0) return false;
  return (st.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) != 0;
}

// The permission bits are honoured even for root (who could write anyway): a results file
// someone made read-only is meant to stay as it is.
void check_writable(const std::string& path, bool exists) {
  if (exists && (access(path.c_str(), W_OK) != 0 || !has_write_bits(path)))
    throw InputError(path, "database file is read-only; vdvp sweep needs to write to it");
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(path, "directory " + dir.string() + " does not exist");
  const std::string d = dir.string();
  if (access(d.c_str(), W_OK | X_OK) != 0 || !has_write_bits(d))
    throw InputError(path, "directory " + d +
                               " is read-only; SQLite must create the -wal and -shm files "
                               "beside the database");
}

bool writable(const std::string& path) {
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  return access(path.c_str(), W_OK) == 0 && has_write_bits(path) &&
         access(dir.c_str(), W_OK | X_OK) == 0 && has_write_bits(dir.string());
}

// file: URI with ?immutable=1 (no locking, no -shm): only for files nobody can write.
std::string immutable_uri(const std::string& path) {
  std::string uri = "file:";
  for (unsigned char c : fs::absolute(path).string()) {
    if (c == '%' || c == '?' || c == '#' || c < 0x21 || c > 0x7e) {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      uri += buf;
    } else {
      uri += static_cast<char>(c);
    }
  }
  return uri + "?immutable=1";
}

void check_sqlite_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char head[16] = {};
  in.read(head, 16);
  if (in.gcount() != 16 || std::memcmp(head, "SQLite format 3", 16) != 0)
    throw InputError(path, "not a SQLite database, so not a vdvp results database");
}

std::string sanitize(const std::string& name) {
  std::string out;
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

std::string sql_literal(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += '\'';
    out += c;
  }
  out += '\'';
  return out;
}

std::optional<int64_t> json_int(const nlohmann::json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return std::nullopt;
  return j[key].is_number_integer() ? j[key].get<int64_t>()
                                    : static_cast<int64_t>(j[key].get<double>());
}

void bind_opt_int(Stmt& st, int i, const std::optional<int64_t>& v) {
  if (v)
    st.bind(i, *v);
  else
    st.bind_null(i);
}

bool process_alive(int64_t pid) {
  if (pid <= 0) return false;
  return kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

}  // namespace

bool StoreOptions::IsValid(std::string* error) const {
  if (busy_timeout_ms < 0) {
    if (error) *error = "busy_timeout_ms must be >= 0";
    return false;
  }
  return true;
}

std::string fault_message(const std::string& path, int code, const std::string& detail,
                          int busy_timeout_ms) {
  const std::string kept =
      " Nothing already stored was lost: every case committed before this point is intact "
      "in the database.";
  const std::string waited =
      busy_timeout_ms >= 0 ? " (waited " + std::to_string(busy_timeout_ms) + " ms)" : "";
  switch (code & 0xFF) {
    case SQLITE_FULL:
      return path + ": the disk is full (or the database reached its size limit) while storing " +
             "results [" + detail + "]." + kept +
             " Free some space, then run the same command again to resume: only the cases "
             "not yet stored are computed.";
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return path + ": database is locked by another process" + waited + " [" + detail + "]." +
             kept +
             " When the other process has finished, run the same command again; it resumes "
             "where this one stopped.";
    case SQLITE_IOERR:
      return path + ": I/O error while storing results [" + detail + "]." + kept +
             " Check the disk, then run the same command again to resume.";
    case SQLITE_READONLY:
      return path + ": the database became read-only while storing results [" + detail + "]." +
             kept + " Make it writable, then run the same command again to resume.";
    default:
      return path + ": " + detail;
  }
}

void Store::rethrow_fault(const StoreError& e) const {
  throw StoreError(fault_message(path_, e.code(), e.what(), options_.busy_timeout_ms), e.code());
}

void rethrow_as_input_error(const std::string& path, const StoreError& e, int busy_timeout_ms) {
  switch (e.code() & 0xFF) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED: {
      std::string msg = fault_message(path, e.code(), e.what(), busy_timeout_ms);
      throw InputError(path, msg.substr(path.size() + 2));
    }
    case SQLITE_READONLY:
      throw InputError(path, std::string("database is read-only: ") + e.what());
    case SQLITE_CANTOPEN:
      throw InputError(path, std::string("cannot open database: ") + e.what());
    case SQLITE_NOTADB:
      throw InputError(path, "not a SQLite database, so not a vdvp results database");
    case SQLITE_CORRUPT:
      throw InputError(path, std::string("database is corrupt: ") + e.what());
    default:
      throw e;
  }
}

Store::Store(const std::string& path, const StoreOptions& options)
    : path_(path), options_(options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("StoreOptions", why);
  if (path.empty()) throw InputError("--db", "database path is empty");
  std::error_code ec;
  const auto st = fs::status(path, ec);
  bool exists = fs::exists(st);
  if (exists && fs::is_directory(st)) throw InputError(path, "is a directory, not a database");
  if (!exists && (options.read_only || options.must_exist))
    throw InputError(path, "no such database");
  bool empty_file = exists && fs::file_size(path, ec) == 0;
  if (!options.read_only) check_writable(path, exists);
  // Creating a new database: two processes at once would both see an empty file and both
  // create the schema ("table meta already exists"), or read a header half-way through the
  // other's creation. An flock on the directory serialises the creators for the rest of the
  // constructor; the second then finds the finished schema. Not a lock on the file itself:
  // closing any descriptor of the database would drop SQLite's fcntl locks on it.
  struct CreateLock {
    int fd = -1;
    ~CreateLock() {
      if (fd >= 0) ::close(fd);  // releases the flock
    }
  } create_lock;
  if (!options.read_only && (!exists || empty_file)) {
    fs::path dir = fs::path(path).parent_path();
    if (dir.empty()) dir = ".";
    create_lock.fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (create_lock.fd >= 0)
      while (::flock(create_lock.fd, LOCK_EX) != 0 && errno == EINTR) {
      }
    exists = fs::exists(path, ec);
    empty_file = exists && fs::file_size(path, ec) == 0;
  }
  if (exists && !empty_file) check_sqlite_header(path);

  // A reader opens read-write when it may (then closing the last connection removes the
  // -wal/-shm files as usual; query_only keeps it from writing), else read-only, and on
  // read-only media, where SQLite cannot create the -shm file, as an immutable file.
  int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  if (options.read_only) flags = writable(path) ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY;
  int64_t app = 0, version = 0, objects = 0;
  auto read_header = [&](const std::string& name, int f) {
    db_ = Db(name, f);
    sqlite3_busy_timeout(db_.get(), options.busy_timeout_ms);
    // One read transaction: the three figures from one snapshot, not from either side of
    // another process's commit.
    db_.exec("BEGIN");
    app = db_.scalar_int("PRAGMA application_id");
    version = db_.scalar_int("PRAGMA user_version");
    objects = db_.scalar_int("SELECT count(*) FROM sqlite_master");
    db_.exec("COMMIT");
  };
  try {
    try {
      read_header(path, flags);
    } catch (const StoreError& e) {
      const int code = e.code() & 0xFF;
      const bool no_shm = code == SQLITE_READONLY || code == SQLITE_CANTOPEN;
      if (!(options.read_only && flags == SQLITE_OPEN_READONLY && no_shm &&
            !fs::exists(path + "-wal", ec)))
        throw;
      db_ = Db();
      read_header(immutable_uri(path), SQLITE_OPEN_READONLY | SQLITE_OPEN_URI);
    }
  } catch (const StoreError& e) {
    rethrow_as_input_error(path, e, options.busy_timeout_ms);
  }

  bool init = false, upgrade = false;
  if (app == kApplicationId) {
    if (version > kSchemaVersion)
      throw InputError(path, "database schema version " + std::to_string(version) +
                                 " is newer than this vdvp supports (" +
                                 std::to_string(kSchemaVersion) + "); use a newer vdvp");
    if (version < 1) throw InputError(path, "vdvp database without a schema version");
    // An older file stays readable as it is (the queries fall back to what it has); a
    // read-write open migrates it in place.
    if (version < kSchemaVersion) {
      if (options.read_only)
        version_ = static_cast<int>(version);
      else
        upgrade = true;
    }
  } else if (app == 0 && objects == 0) {
    if (options.read_only || options.must_exist)
      throw InputError(path, "empty database, not a vdvp results database");
    init = true;
  } else {
    throw InputError(path, "SQLite database that is not a vdvp results database (application_id " +
                               std::to_string(app) + ")");
  }

  if (options.read_only) {
    db_.exec("PRAGMA query_only = ON");
    return;
  }
  try {
    // WAL: readers never block the writer and vice versa; NORMAL sync is crash-consistent.
    auto jm = db_.prepare("PRAGMA journal_mode = WAL");
    std::string mode = jm.step() ? jm.col_text(0) : "";
    jm.reset();  // an unfinished statement would block the COMMIT below
    if (mode != "wal")
      throw InputError(path, "cannot switch the database to WAL mode (got '" + mode + "')");
    db_.exec("PRAGMA synchronous = NORMAL; PRAGMA foreign_keys = ON");
    if (init) {
      try {
        migrate(db_, 0, kSchemaVersion);
      } catch (const StoreError&) {
        // Another process created the schema between our header read and our write lock
        // (migrate's BEGIN IMMEDIATE then sees its tables: "table meta already exists").
        // The failed transaction rolled back; accept the file if it is now a vdvp database.
        if (db_.scalar_int("PRAGMA application_id") != kApplicationId) throw;
        const int64_t now = db_.scalar_int("PRAGMA user_version");
        if (now > kSchemaVersion)
          throw InputError(path, "database schema version " + std::to_string(now) +
                                     " is newer than this vdvp supports (" +
                                     std::to_string(kSchemaVersion) + "); use a newer vdvp");
        if (now < 1) throw;
        if (now < kSchemaVersion) migrate(db_, static_cast<int>(now), kSchemaVersion);
      }
    }
    if (upgrade) migrate(db_, static_cast<int>(version), kSchemaVersion);
  } catch (const StoreError& e) {
    rethrow_as_input_error(path, e, options.busy_timeout_ms);
  }
}

Store::Registration Store::check_registration(const StudySpec& spec,
                                              const std::vector<CaseSpec>& cases) const {
  const std::string where = "study '" + spec.name + "'";
  if (spec.name.empty()) throw InputError("study", "name is empty");
  {
    std::unordered_map<std::string, int64_t> seen;
    for (const auto& c : cases) {
      auto [it, fresh] = seen.emplace(c.key, c.index);
      if (!fresh)
        throw InputError(where, "design points " + std::to_string(it->second) + " and " +
                                    std::to_string(c.index) + " resolve to the same case (key " +
                                    c.key + ")");
    }
  }
  Registration reg;
  {
    auto q =
        db_.prepare("SELECT study_id, model_version, factor_columns FROM studies WHERE name=?");
    q.bind(1, spec.name);
    if (!q.step()) return reg;
    reg.study_id = q.col_int(0);
    const std::string mv = q.col_text(1);
    reg.factor_columns = nlohmann::json::parse(q.col_text(2)).get<std::vector<std::string>>();
    if (mv != spec.model_version)
      throw InputError(path_ + ": " + where,
                       "was run with model version '" + mv + "' but this vdvp has '" +
                           spec.model_version +
                           "'; give the study a new name or use another database");
  }
  {
    auto q = db_.prepare("SELECT key, case_id, idx, status FROM cases WHERE study_id=?");
    q.bind(1, reg.study_id);
    while (q.step()) reg.by_key[q.col_text(0)] = {q.col_int(1), q.col_int(2), q.col_text(3)};
  }
  // A study may grow (its stored cases all still in the design), not shrink or change.
  std::unordered_map<std::string, int64_t> wanted;
  for (const auto& c : cases) wanted.emplace(c.key, c.index);
  std::vector<const StoredCase*> missing;
  for (const auto& [key, sc] : reg.by_key)
    if (!wanted.count(key)) missing.push_back(&sc);
  if (missing.empty()) return reg;
  std::sort(missing.begin(), missing.end(),
            [](const StoredCase* a, const StoredCase* b) { return a->index < b->index; });
  int64_t added = 0;
  for (const auto& c : cases) added += reg.by_key.count(c.key) ? 0 : 1;
  std::string list;
  auto fq = db_.prepare("SELECT name, value FROM case_factors WHERE case_id=? ORDER BY name");
  const size_t shown = std::min<size_t>(missing.size(), 5);
  for (size_t i = 0; i < shown; ++i) {
    std::string fs;
    fq.bind(1, missing[i]->case_id);
    std::map<std::string, std::string> vals;
    while (fq.step()) vals[fq.col_text(0)] = fq.is_null(1) ? "" : format_number(fq.col_double(1));
    fq.reset();
    for (const auto& f : reg.factor_columns)
      if (vals.count(f)) fs += (fs.empty() ? "" : ", ") + f + "=" + vals[f];
    list += (i ? "; " : "") + std::string("design point ") + std::to_string(missing[i]->index) +
            (fs.empty() ? "" : " (" + fs + ")");
  }
  if (missing.size() > shown) list += "; ...";
  throw InputError(path_ + ": " + where,
                   std::to_string(missing.size()) + " of its " + std::to_string(reg.by_key.size()) +
                       " stored case(s) are not in this definition (" + list + ")" +
                       (added ? " and " + std::to_string(added) + " of its points are new" : "") +
                       "; a study may grow under its name (new levels, points or samples) but "
                       "not shrink or change: give the changed study a new name or use another "
                       "database");
}

std::optional<Store::Source> Store::find_source(const std::string& key, int64_t study_id,
                                                bool need_profiles) const {
  const bool v2 = version_ >= 2;
  auto q = db_.prepare(
      std::string("SELECT c.case_id, c.status, s.name, ") +
      (v2 ? "c.reused_from_case, c.reused_from " : "NULL, NULL ") +
      "FROM cases c JOIN studies s USING(study_id) WHERE c.key=?1 AND c.study_id<>?2 AND "
      "(c.status='invalid' OR (c.status='done' AND (?3=0 OR EXISTS(SELECT 1 FROM profiles p "
      "WHERE p.case_id=c.case_id)))) ORDER BY c.status='done' DESC, " +
      (v2 ? "c.reused_from_case IS NULL DESC, " : "") + "c.case_id LIMIT 1");
  q.bind(1, key).bind(2, study_id).bind(3, need_profiles ? 1 : 0);
  if (!q.step()) return std::nullopt;
  Source src;
  src.case_id = q.col_int(0);
  src.status = q.col_text(1);
  src.original_case = q.is_null(3) ? src.case_id : q.col_int(3);
  src.original_study = q.is_null(4) ? q.col_text(2) : q.col_text(4);
  return src;
}

bool Store::failed_elsewhere(const std::string& key, int64_t study_id) const {
  auto q = db_.prepare(
      "SELECT 1 FROM cases WHERE key=? AND study_id<>? AND status IN ('failed','invalid') "
      "LIMIT 1");
  q.bind(1, key).bind(2, study_id);
  return q.step();
}

RunPreview Store::preview_run(const StudySpec& spec, const std::vector<CaseSpec>& cases) const {
  RunPreview p;
  const Registration reg = check_registration(spec, cases);
  p.total = static_cast<int64_t>(cases.size());
  for (const auto& c : cases) {
    auto it = reg.by_key.find(c.key);
    const std::string status = it == reg.by_key.end() ? "" : it->second.status;
    if (status == "done") {
      ++p.cached;
      continue;
    }
    if (status == "invalid") {
      ++p.failed_before;
      continue;
    }
    // As begin_run: a pending case takes a done or invalid result of another study, a
    // failed one only a done result.
    const auto src = find_source(c.key, reg.study_id, spec.record_profiles);
    if (src && src->status == "done")
      ++p.cached;
    else if (status == "failed" || src || failed_elsewhere(c.key, reg.study_id))
      ++p.failed_before;
    else
      ++p.fresh;
  }
  return p;
}

RunPlan Store::begin_run(const StudySpec& spec, const std::vector<CaseSpec>& cases,
                         const RunSpec& run) {
  const std::string where = "study '" + spec.name + "'";
  if (spec.name.empty()) throw InputError("study", "name is empty");
  const auto& prov = provenance();
  RunPlan plan;
  try {
    Transaction tx(db_);
    const Registration reg = check_registration(spec, cases);
    plan.study_id = reg.study_id;
    bool grown = false;
    for (const auto& c : cases) {
      auto it = reg.by_key.find(c.key);
      if (it == reg.by_key.end() || it->second.index != c.index) grown = true;
    }
    if (plan.study_id == 0) {
      std::string view = "study_" + sanitize(spec.name);
      for (int k = 2;; ++k) {
        auto q = db_.prepare("SELECT 1 FROM studies WHERE view_name = ?");
        q.bind(1, view);
        if (!q.step()) break;
        view = "study_" + sanitize(spec.name) + "_" + std::to_string(k);
      }
      auto ins = db_.prepare(
          std::string(
              "INSERT INTO studies(name, definition, source_path, factor_columns, model_version, "
              "record_profiles, n_cases, view_name, created_at, vdvp_version, git_sha, git_dirty, "
              "build_type, host) VALUES(?,?,?,?,?,?,?,?,") +
          kNow + ",?,?,?,?,?)");
      ins.bind(1, spec.name)
          .bind(2, spec.definition)
          .bind(3, spec.source_path)
          .bind(4, nlohmann::json(spec.factor_columns).dump())
          .bind(5, spec.model_version)
          .bind(6, spec.record_profiles ? 1 : 0)
          .bind(7, static_cast<int64_t>(cases.size()))
          .bind(8, view)
          .bind(9, prov.vdvp_version)
          .bind(10, prov.git_sha)
          .bind(11, prov.git_dirty ? 1 : 0)
          .bind(12, prov.build_type)
          .bind(13, prov.host);
      ins.run();
      plan.study_id = sqlite3_last_insert_rowid(db_.get());
    } else if (grown) {
      // The grown definition is now the study's; the stored cases stay as they are.
      auto up = db_.prepare(
          "UPDATE studies SET definition=?, source_path=?, factor_columns=?, n_cases=? "
          "WHERE study_id=?");
      up.bind(1, spec.definition)
          .bind(2, spec.source_path)
          .bind(3, nlohmann::json(spec.factor_columns).dump())
          .bind(4, static_cast<int64_t>(cases.size()))
          .bind(5, plan.study_id)
          .run();
    }

    // A run still 'running' is live while its lease holds: its heartbeat is fresh and (on
    // this host) its pid exists. A pid alone can be reused by another process after a crash,
    // so an old heartbeat makes the run stale even then. --force takes a live run over.
    {
      auto q = db_.prepare(
          "SELECT run_id, pid, host, heartbeat_at, "
          "(julianday('now') - julianday(heartbeat_at)) * 86400.0 FROM runs "
          "WHERE study_id=? AND status='running'");
      q.bind(1, plan.study_id);
      std::vector<int64_t> stale;
      while (q.step()) {
        const int64_t id = q.col_int(0), pid = q.col_int(1);
        const std::string host = q.col_text(2);
        const bool has_beat = !q.is_null(3);
        const double age = has_beat ? q.col_double(4) : 0.0;
        bool live;
        if (host == prov.host)
          live = pid != getpid() && process_alive(pid) && (!has_beat || age <= run.lease_s);
        else
          live = has_beat && age <= run.lease_s;  // no pid to check on another host
        if (live && !run.force) {
          std::string msg = "is being swept by process " + std::to_string(pid) + " on " + host +
                            " (run " + std::to_string(id);
          if (has_beat) msg += ", last heartbeat " + format_number(std::round(age)) + " s ago";
          msg += "); if that process is gone, wait until its heartbeat is " +
                 format_number(run.lease_s) +
                 " s old or take the study over with `vdvp sweep --force`";
          throw InputError(path_ + ": " + where, msg);
        }
        stale.push_back(id);
      }
      auto up = db_.prepare(std::string("UPDATE runs SET status='aborted', finished_at=") + kNow +
                            " WHERE run_id=?");
      for (int64_t id : stale) up.bind(1, id).run();
    }

    // Stored cases take their index in the grown design (a new level can shift them); two
    // passes so no two rows ever hold one index.
    {
      std::vector<std::pair<int64_t, int64_t>> moved;  // case_id, new index
      int64_t top = static_cast<int64_t>(cases.size());
      for (const auto& [k, sc] : reg.by_key) top = std::max(top, sc.index + 1);
      for (const auto& c : cases) {
        auto it = reg.by_key.find(c.key);
        if (it != reg.by_key.end() && it->second.index != c.index)
          moved.emplace_back(it->second.case_id, c.index);
      }
      auto up = db_.prepare("UPDATE cases SET idx=? WHERE case_id=?");
      for (const auto& [id, idx] : moved) up.bind(1, top + idx).bind(2, id).run();
      for (const auto& [id, idx] : moved) up.bind(1, idx).bind(2, id).run();
    }
    // New factor columns: the stored cases' factor rows follow the definition.
    const bool new_columns =
        plan.study_id != 0 && !reg.by_key.empty() && reg.factor_columns != spec.factor_columns;
    auto ins_case = db_.prepare(
        "INSERT INTO cases(study_id, idx, key, params, status) VALUES(?,?,?,?,'pending')");
    auto ins_factor =
        db_.prepare("INSERT OR REPLACE INTO case_factors(case_id, name, value) VALUES(?,?,?)");
    auto del_factors = db_.prepare("DELETE FROM case_factors WHERE case_id=?");
    std::set<std::string> factor_names;
    for (const auto& c : cases) {
      for (const auto& f : c.factors) factor_names.insert(f.first);
      auto it = reg.by_key.find(c.key);
      if (it != reg.by_key.end()) {
        if (new_columns) {
          del_factors.bind(1, it->second.case_id).run();
          for (const auto& [name, value] : c.factors)
            ins_factor.bind(1, it->second.case_id).bind(2, name).bind(3, value).run();
        }
        continue;
      }
      ins_case.bind(1, plan.study_id).bind(2, c.index).bind(3, c.key).bind(4, c.params).run();
      const int64_t id = sqlite3_last_insert_rowid(db_.get());
      ++plan.added;
      for (const auto& [name, value] : c.factors)
        ins_factor.bind(1, id).bind(2, name).bind(3, value).run();
    }
    record_units(db_, {factor_names.begin(), factor_names.end()});

    // Cases left 'running' by a killed run are simply not done: evaluate them again.
    {
      auto up =
          db_.prepare("UPDATE cases SET status='pending' WHERE study_id=? AND status='running'");
      up.bind(1, plan.study_id).run();
    }
    // The result cache across studies: a case done (or refused as invalid input) under the
    // same key in another study is copied, not computed again.
    {
      std::vector<std::tuple<int64_t, std::string, std::string>> open;  // id, key, status
      {
        auto q = db_.prepare(
            "SELECT case_id, key, status FROM cases WHERE study_id=? AND status IN "
            "('pending','failed') ORDER BY idx");
        q.bind(1, plan.study_id);
        while (q.step()) open.emplace_back(q.col_int(0), q.col_text(1), q.col_text(2));
      }
      if (!open.empty()) {
        std::string cols;
        {
          const std::set<std::string> own = {
              "case_id",  "study_id",         "idx",         "key",       "params", "run_id",
              "attempts", "reused_from_case", "reused_from", "started_at"};
          auto ti = db_.prepare("SELECT name FROM pragma_table_info('cases')");
          while (ti.step())
            if (!own.count(ti.col_text(0))) cols += (cols.empty() ? "" : ", ") + ti.col_text(0);
        }
        auto copy_case = db_.prepare(
            "UPDATE cases SET (" + cols + ") = (SELECT " + cols +
            " FROM cases WHERE case_id=?1), reused_from_case=?2, reused_from=?3, attempts=0, "
            "run_id=NULL, started_at=NULL WHERE case_id=?4");
        auto del_s = db_.prepare("DELETE FROM scalars WHERE case_id=?");
        auto copy_s = db_.prepare(
            "INSERT INTO scalars(case_id, name, value) SELECT ?1, name, value FROM scalars "
            "WHERE case_id=?2");
        auto del_p = db_.prepare("DELETE FROM profiles WHERE case_id=?");
        auto copy_p = db_.prepare(
            "INSERT INTO profiles(case_id, name, n_rows, n_cols, columns, data) SELECT ?1, name, "
            "n_rows, n_cols, columns, data FROM profiles WHERE case_id=?2");
        for (const auto& [id, key, status] : open) {
          const auto src = find_source(key, plan.study_id, spec.record_profiles);
          if (!src || (status == "failed" && src->status != "done")) continue;
          copy_case.bind(1, src->case_id)
              .bind(2, src->original_case)
              .bind(3, src->original_study)
              .bind(4, id)
              .run();
          del_s.bind(1, id).run();
          copy_s.bind(1, id).bind(2, src->case_id).run();
          del_p.bind(1, id).run();
          if (spec.record_profiles) copy_p.bind(1, id).bind(2, src->case_id).run();
          ++plan.reused;
        }
      }
    }
    {
      auto q = db_.prepare("SELECT case_id, idx, status FROM cases WHERE study_id=? ORDER BY idx");
      q.bind(1, plan.study_id);
      while (q.step()) {
        const std::string s = q.col_text(2);
        ++plan.total;
        if (s == "done") {
          ++plan.already_done;
          continue;
        }
        if (s == "invalid") {
          ++plan.already_invalid;  // an input error: a retry gives the same error
          continue;
        }
        if (s == "failed") {
          ++plan.already_failed;
          if (!run.retry_failed) continue;
        }
        plan.todo.push_back({q.col_int(0), q.col_int(1)});
      }
    }
    {
      auto ins =
          db_.prepare(std::string("INSERT INTO runs(study_id, status, started_at, heartbeat_at, "
                                  "threads, ranks, pid, host, vdvp_version, "
                                  "git_sha, git_dirty, build_type, n_todo) VALUES(?, 'running', ") +
                      kNow + ", " + kNow + ", ?,?,?,?,?,?,?,?,?)");
      ins.bind(1, plan.study_id)
          .bind(2, run.threads)
          .bind(3, run.ranks)
          .bind(4, static_cast<int64_t>(getpid()))
          .bind(5, prov.host)
          .bind(6, prov.vdvp_version)
          .bind(7, prov.git_sha)
          .bind(8, prov.git_dirty ? 1 : 0)
          .bind(9, prov.build_type)
          .bind(10, static_cast<int64_t>(plan.todo.size()));
      ins.run();
      plan.run_id = sqlite3_last_insert_rowid(db_.get());
    }
    {
      auto up = db_.prepare("UPDATE studies SET finished_at = NULL WHERE study_id=?");
      up.bind(1, plan.study_id).run();
    }
    refresh_study_view(plan.study_id);
    tx.commit();
  } catch (const StoreError& e) {
    rethrow_as_input_error(path_, e, options_.busy_timeout_ms);
  }
  return plan;
}

void Store::heartbeat(int64_t run_id) {
  try {
    Transaction tx(db_);
    auto up = db_.prepare(std::string("UPDATE runs SET heartbeat_at=") + kNow + " WHERE run_id=?");
    up.bind(1, run_id).run();
    tx.commit();
  } catch (const StoreError& e) {
    rethrow_fault(e);
  }
}

std::map<std::string, std::string> Store::units() const {
  std::map<std::string, std::string> out;
  if (version_ < 2) return out;
  auto q = db_.prepare("SELECT name, unit FROM units ORDER BY name");
  while (q.step()) out[q.col_text(0)] = q.col_text(1);
  return out;
}

void Store::write_batch(int64_t run_id, const std::vector<int64_t>& started,
                        const std::vector<CaseResult>& results) {
  if (started.empty() && results.empty()) return;
  try {
    write_batch_tx(run_id, started, results);
  } catch (const StoreError& e) {
    rethrow_fault(e);  // the transaction rolled back: what was committed before stands
  }
}

void Store::write_batch_tx(int64_t run_id, const std::vector<int64_t>& started,
                           const std::vector<CaseResult>& results) {
  Transaction tx(db_);
  if (!started.empty()) {
    auto st = db_.prepare(std::string("UPDATE cases SET status='running', run_id=?, started_at=") +
                          kNow + " WHERE case_id=? AND status<>'done'");
    for (int64_t id : started) st.bind(1, run_id).bind(2, id).run();
  }
  if (!results.empty()) {
    auto up = db_.prepare(std::string("UPDATE cases SET status=?, exit_class=?, error=?, "
                                      "wall_time_s=?, steps=?, rhs_evals=?, "
                                      "jac_evals=?, solver_failures=?, solver=?, "
                                      "attempts=attempts+1, run_id=?, warnings=?, finished_at=") +
                          kNow + " WHERE case_id=?");
    auto del_s = db_.prepare("DELETE FROM scalars WHERE case_id=?");
    auto ins_s = db_.prepare("INSERT INTO scalars(case_id, name, value) VALUES(?,?,?)");
    auto del_p = db_.prepare("DELETE FROM profiles WHERE case_id=?");
    auto ins_p = db_.prepare(
        "INSERT INTO profiles(case_id, name, n_rows, n_cols, columns, data) VALUES(?,?,?,?,?,?)");
    std::set<std::string> names;
    for (const auto& r : results) {
      // An input error is its own status: resume never retries it (a run failure it does).
      const bool invalid = r.status == "failed" && r.exit_class == "bad_input";
      up.bind(1, invalid ? std::string("invalid") : r.status).bind(2, r.exit_class);
      if (r.error.empty())
        up.bind_null(3);
      else
        up.bind(3, r.error);
      up.bind(4, r.wall_time_s);
      bind_opt_int(up, 5, json_int(r.solver, "steps"));
      bind_opt_int(up, 6, json_int(r.solver, "rhs_evals"));
      bind_opt_int(up, 7, json_int(r.solver, "jac_evals"));
      bind_opt_int(up, 8, json_int(r.solver, "failures"));
      if (r.solver.is_null())
        up.bind_null(9);
      else
        up.bind(9, r.solver.dump());
      up.bind(10, run_id);
      if (r.warnings.is_null())
        up.bind_null(11);
      else
        up.bind(11, r.warnings.dump());
      up.bind(12, r.case_id);
      up.run();
      if (sqlite3_changes(db_.get()) != 1)
        throw StoreError("write_batch: no case with case_id " + std::to_string(r.case_id),
                         SQLITE_MISUSE);
      del_s.bind(1, r.case_id).run();
      for (const auto& [name, value] : r.scalars) {
        ins_s.bind(1, r.case_id).bind(2, name).bind(3, value).run();
        names.insert(name);
      }
      del_p.bind(1, r.case_id).run();
      for (const auto& p : r.profiles) {
        const std::string blob = encode_profile(p);
        ins_p.bind(1, r.case_id)
            .bind(2, p.name)
            .bind(3, static_cast<int64_t>(p.phi_deg.size()))
            .bind(4, static_cast<int64_t>(p.columns.size()))
            .bind(5, nlohmann::json(p.columns).dump())
            .bind_blob(6, blob.data(), blob.size());
        ins_p.run();
      }
    }
    record_units(db_, {names.begin(), names.end()});
  }
  // Every batch renews the run's lease.
  auto beat = db_.prepare(std::string("UPDATE runs SET heartbeat_at=") + kNow + " WHERE run_id=?");
  beat.bind(1, run_id).run();
  tx.commit();
}

void Store::finish_run(int64_t run_id, bool interrupted, int64_t n_done, int64_t n_failed) {
  try {
    finish_run_tx(run_id, interrupted, n_done, n_failed);
  } catch (const StoreError& e) {
    rethrow_fault(e);
  }
}

void Store::finish_run_tx(int64_t run_id, bool interrupted, int64_t n_done, int64_t n_failed) {
  Transaction tx(db_);
  auto up = db_.prepare(std::string("UPDATE runs SET status=?, finished_at=") + kNow +
                        ", n_done=?, n_failed=? WHERE run_id=?");
  up.bind(1, interrupted ? "interrupted" : "finished")
      .bind(2, n_done)
      .bind(3, n_failed)
      .bind(4, run_id);
  up.run();
  auto q = db_.prepare("SELECT study_id FROM runs WHERE run_id=?");
  q.bind(1, run_id);
  if (!q.step()) throw StoreError("finish_run: no run " + std::to_string(run_id), SQLITE_MISUSE);
  const int64_t study_id = q.col_int(0);
  q.reset();
  auto reset =
      db_.prepare("UPDATE cases SET status='pending' WHERE study_id=? AND status='running'");
  reset.bind(1, study_id).run();
  auto left = db_.prepare("SELECT count(*) FROM cases WHERE study_id=? AND status='pending'");
  left.bind(1, study_id);
  left.step();
  const bool complete = !interrupted && left.col_int(0) == 0;
  left.reset();
  auto fin = db_.prepare(std::string("UPDATE studies SET finished_at = ") +
                         (complete ? kNow : "NULL") + " WHERE study_id=?");
  fin.bind(1, study_id).run();
  refresh_study_view(study_id);
  tx.commit();
}

void Store::refresh_study_view(int64_t study_id) {
  std::string view;
  std::vector<std::string> factors;
  {
    auto q = db_.prepare("SELECT view_name, factor_columns FROM studies WHERE study_id=?");
    q.bind(1, study_id);
    if (!q.step()) return;
    view = q.col_text(0);
    factors = nlohmann::json::parse(q.col_text(1)).get<std::vector<std::string>>();
  }
  std::vector<std::string> outputs;
  {
    auto q = db_.prepare(
        "SELECT DISTINCT x.name FROM scalars x JOIN cases c USING(case_id) WHERE c.study_id=? "
        "ORDER BY x.name");
    q.bind(1, study_id);
    while (q.step()) outputs.push_back(q.col_text(0));
  }
  std::set<std::string> used = {"case_id",    "index",       "key",      "status",
                                "exit_class", "wall_time_s", "attempts", "error"};
  std::string sql = "CREATE VIEW " + quote_ident(view) +
                    " AS SELECT c.case_id, c.idx AS \"index\", c.key, c.status, c.exit_class";
  auto column = [&](const char* table, const std::string& name) {
    std::string as = name;
    if (used.count(as)) as = std::string(table) + "_" + name;
    if (!used.insert(as).second) return;
    sql += ", (SELECT value FROM " + std::string(table) +
           " WHERE case_id=c.case_id AND name=" + sql_literal(name) + ") AS " + quote_ident(as);
  };
  for (const auto& f : factors) column("case_factors", f);
  for (const auto& s : outputs) {
    if (std::find(factors.begin(), factors.end(), s) != factors.end()) continue;  // factor wins
    column("scalars", s);
  }
  sql += ", c.wall_time_s, c.attempts, c.error";
  if (used.insert("reused_from").second) sql += ", c.reused_from";
  sql += " FROM cases c WHERE c.study_id=" + std::to_string(study_id);
  db_.exec("DROP VIEW IF EXISTS " + quote_ident(view));
  db_.exec(sql);
}

std::vector<std::string> Store::study_names() const {
  std::vector<std::string> out;
  auto q = db_.prepare("SELECT name FROM studies ORDER BY study_id");
  while (q.step()) out.push_back(q.col_text(0));
  return out;
}

std::optional<StudyInfo> Store::find_study(const std::string& name) const {
  auto q = db_.prepare(
      "SELECT study_id, name, definition, source_path, model_version, view_name, factor_columns, "
      "record_profiles, n_cases, created_at, finished_at, vdvp_version, git_sha, build_type, "
      "host, git_dirty FROM studies WHERE name=?");
  q.bind(1, name);
  if (!q.step()) return std::nullopt;
  StudyInfo s;
  s.study_id = q.col_int(0);
  s.name = q.col_text(1);
  s.definition = q.col_text(2);
  s.source_path = q.col_text(3);
  s.model_version = q.col_text(4);
  s.view_name = q.col_text(5);
  s.factor_columns = nlohmann::json::parse(q.col_text(6)).get<std::vector<std::string>>();
  s.record_profiles = q.col_int(7) != 0;
  s.n_cases = q.col_int(8);
  s.created_at = q.col_text(9);
  if (!q.is_null(10)) s.finished_at = q.col_text(10);
  s.vdvp_version = q.col_text(11);
  s.git_sha = q.col_text(12);
  s.build_type = q.col_text(13);
  s.host = q.col_text(14);
  s.git_dirty = q.col_int(15) != 0;
  auto c = db_.prepare("SELECT status, count(*) FROM cases WHERE study_id=? GROUP BY status");
  c.bind(1, s.study_id);
  for (const auto& st : kStatuses) s.status_counts[st] = 0;
  while (c.step()) s.status_counts[c.col_text(0)] = c.col_int(1);
  return s;
}

StudyInfo Store::study(const std::string& name) const {
  auto s = find_study(name);
  if (!s) {
    std::string known;
    for (const auto& n : study_names()) known += (known.empty() ? "" : ", ") + n;
    throw InputError(
        path_, "no study named '" + name + "' (studies: " + (known.empty() ? "none" : known) + ")");
  }
  return *s;
}

int64_t Store::study_id_or_throw(const std::string& name) const { return study(name).study_id; }

std::vector<CaseRow> Store::list_cases(const std::string& study_name,
                                       const std::string& status) const {
  const bool warning = status == "warning";
  if (!status.empty() && !warning && !is_status(status))
    throw InputError("--status", "'" + status +
                                     "' is not one of pending, running, done, failed, invalid, "
                                     "warning");
  const StudyInfo info = study(study_name);
  const std::string filter =
      status.empty() ? ""
      : warning      ? (version_ >= 3
                            ? " AND coalesce(json_array_length(c.warnings), 0) > 0 AND ?2 = 'warning'"
                            : " AND 0 AND ?2 = 'warning'")
                     : " AND c.status = ?2";
  std::vector<CaseRow> rows;
  std::unordered_map<int64_t, size_t> at;
  {
    auto q = db_.prepare(
        std::string("SELECT c.case_id, c.idx, c.key, c.status, c.exit_class, c.error, c.params, "
                    "c.wall_time_s, c.attempts, c.solver, ") +
        (version_ >= 2 ? "c.reused_from" : "NULL") + ", " +
        (version_ >= 3 ? "c.warnings" : "NULL") + " FROM cases c WHERE c.study_id = ?1" +
        filter + " ORDER BY c.idx");
    q.bind(1, info.study_id);
    if (!status.empty()) q.bind(2, status);
    while (q.step()) {
      CaseRow r;
      r.case_id = q.col_int(0);
      r.index = q.col_int(1);
      r.key = q.col_text(2);
      r.status = q.col_text(3);
      r.exit_class = q.col_text(4);
      r.error = q.col_text(5);
      r.params = q.col_text(6);
      r.wall_time_s = q.col_opt_double(7);
      r.attempts = q.col_int(8);
      if (!q.is_null(9)) r.solver = nlohmann::json::parse(q.col_text(9));
      r.reused_from = q.col_text(10);
      if (!q.is_null(11)) r.warnings = nlohmann::json::parse(q.col_text(11));
      at[r.case_id] = rows.size();
      rows.push_back(std::move(r));
    }
  }
  std::unordered_map<std::string, size_t> factor_pos;
  for (size_t i = 0; i < info.factor_columns.size(); ++i) factor_pos[info.factor_columns[i]] = i;
  auto load = [&](const char* table, bool is_factor) {
    auto q = db_.prepare(std::string("SELECT x.case_id, x.name, x.value FROM ") + table +
                         " x JOIN cases c USING(case_id) WHERE c.study_id = ?1" + filter +
                         " ORDER BY x.case_id, x.name");
    q.bind(1, info.study_id);
    if (!status.empty()) q.bind(2, status);
    while (q.step()) {
      auto it = at.find(q.col_int(0));
      if (it == at.end()) continue;
      auto& dst = is_factor ? rows[it->second].factors : rows[it->second].scalars;
      dst.emplace_back(q.col_text(1), q.col_opt_double(2));
    }
  };
  load("case_factors", true);
  load("scalars", false);
  for (auto& r : rows) {
    std::stable_sort(r.factors.begin(), r.factors.end(), [&](const auto& a, const auto& b) {
      auto pa = factor_pos.count(a.first) ? factor_pos[a.first] : factor_pos.size();
      auto pb = factor_pos.count(b.first) ? factor_pos[b.first] : factor_pos.size();
      return pa < pb;
    });
  }
  return rows;
}

std::vector<CaseScalars> Store::select_scalars(const std::string& study_name,
                                               const std::vector<std::string>& names) const {
  const int64_t study_id = study_id_or_throw(study_name);
  std::set<std::string> wanted(names.begin(), names.end());
  std::vector<CaseScalars> out;
  if (wanted.empty()) {
    auto q = db_.prepare(
        "SELECT case_id, key FROM cases WHERE study_id=? AND status='done' ORDER BY idx");
    q.bind(1, study_id);
    while (q.step()) out.push_back({q.col_int(0), q.col_text(1), {}});
    return out;
  }
  std::string in;
  for (size_t i = 0; i < wanted.size(); ++i) in += (i ? ",?" : "?");
  // pri 0 (factor) sorts first and so wins over a scalar output of the same name.
  auto q = db_.prepare(
      "SELECT c.case_id, c.key, v.name, v.value FROM cases c JOIN ("
      "  SELECT case_id, name, value, 0 AS pri FROM case_factors"
      "  UNION ALL SELECT case_id, name, value, 1 AS pri FROM scalars) v USING(case_id) "
      "WHERE c.study_id = ? AND c.status = 'done' AND v.value IS NOT NULL AND v.name IN (" +
      in + ") ORDER BY c.idx, v.pri");
  int i = 1;
  q.bind(i++, study_id);
  for (const auto& n : wanted) q.bind(i++, n);
  CaseScalars cur{-1, {}, {}};
  auto flush = [&] {
    if (cur.case_id >= 0 && cur.values.size() == wanted.size()) out.push_back(std::move(cur));
    cur = CaseScalars{-1, {}, {}};
  };
  while (q.step()) {
    const int64_t id = q.col_int(0);
    if (id != cur.case_id) {
      flush();
      cur.case_id = id;
      cur.key = q.col_text(1);
    }
    cur.values.emplace(q.col_text(2), q.col_double(3));
  }
  flush();
  return out;
}

std::vector<Profile> Store::profiles(int64_t case_id) const {
  std::vector<Profile> out;
  auto q = db_.prepare("SELECT name, columns, data FROM profiles WHERE case_id=? ORDER BY name");
  q.bind(1, case_id);
  while (q.step()) {
    Profile p;
    p.name = q.col_text(0);
    p.columns = nlohmann::json::parse(q.col_text(1)).get<std::vector<std::string>>();
    decode_profile(q.col_blob(2), p);
    out.push_back(std::move(p));
  }
  return out;
}

int64_t Store::insert_fit(const std::string& kind, const std::string& train_study,
                          const std::string& validate_study, const std::string& json,
                          const std::vector<int64_t>& case_ids) {
  if (kind.empty()) throw InputError("insert_fit", "kind is empty");
  if (!nlohmann::json::accept(json)) throw InputError("insert_fit", "result is not valid JSON");
  if (!train_study.empty()) study_id_or_throw(train_study);
  if (!validate_study.empty()) study_id_or_throw(validate_study);
  const auto& prov = provenance();
  Transaction tx(db_);
  auto ins = db_.prepare(
      std::string(
          "INSERT INTO fits(kind, train_study, validate_study, result, created_at, vdvp_version, "
          "git_sha, git_dirty, build_type, host) VALUES(?,?,?,?,") +
      kNow + ",?,?,?,?,?)");
  ins.bind(1, kind);
  if (train_study.empty())
    ins.bind_null(2);
  else
    ins.bind(2, train_study);
  if (validate_study.empty())
    ins.bind_null(3);
  else
    ins.bind(3, validate_study);
  ins.bind(4, json)
      .bind(5, prov.vdvp_version)
      .bind(6, prov.git_sha)
      .bind(7, prov.git_dirty ? 1 : 0)
      .bind(8, prov.build_type)
      .bind(9, prov.host);
  ins.run();
  const int64_t fit_id = sqlite3_last_insert_rowid(db_.get());
  auto exists = db_.prepare("SELECT 1 FROM cases WHERE case_id=?");
  auto link = db_.prepare("INSERT OR IGNORE INTO fit_cases(fit_id, case_id) VALUES(?,?)");
  for (int64_t id : case_ids) {
    exists.bind(1, id);
    const bool ok = exists.step();
    exists.reset();
    if (!ok) throw InputError("insert_fit", "case_id " + std::to_string(id) + " does not exist");
    link.bind(1, fit_id).bind(2, id).run();
  }
  tx.commit();
  return fit_id;
}

}  // namespace vdvp::results

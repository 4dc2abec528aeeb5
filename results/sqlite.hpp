#pragma once
// Minimal RAII around the SQLite C API: one connection, prepared statements, transactions.
// Errors become StoreError (a run-time failure of the store, exit 1) unless the caller maps
// them to InputError (bad database given by the user, exit 2) before anything is written.
#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace vdvp::results {

// The store failed while running (disk full, I/O error, lock held too long).
class StoreError : public std::runtime_error {
 public:
  StoreError(const std::string& what, int code) : std::runtime_error(what), code_(code) {}
  int code() const { return code_; }  // the SQLite extended result code
 private:
  int code_;
};

class Stmt;

class Db {
 public:
  Db() = default;
  // flags as for sqlite3_open_v2. Throws StoreError if SQLite cannot open the path.
  Db(const std::string& path, int flags);
  ~Db();
  Db(Db&& o) noexcept : db_(o.db_) { o.db_ = nullptr; }
  Db& operator=(Db&& o) noexcept;
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;

  sqlite3* get() const { return db_; }
  explicit operator bool() const { return db_ != nullptr; }
  void exec(const std::string& sql);  // one or more statements without parameters
  Stmt prepare(std::string_view sql) const;
  int64_t scalar_int(const std::string& sql) const;  // first column of the first row
  [[noreturn]] void fail(int rc, std::string_view context) const;

 private:
  sqlite3* db_ = nullptr;
};

class Stmt {
 public:
  Stmt(const Db& db, std::string_view sql);
  ~Stmt();
  Stmt(Stmt&& o) noexcept : db_(o.db_), st_(o.st_) { o.st_ = nullptr; }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  // Binds are 1-based like SQLite's. A non-finite double binds NULL (SQL has no NaN).
  Stmt& bind(int i, int64_t v);
  Stmt& bind(int i, int v) { return bind(i, static_cast<int64_t>(v)); }
  Stmt& bind(int i, double v);
  Stmt& bind(int i, std::string_view v);
  Stmt& bind(int i, const char* v) { return bind(i, std::string_view(v)); }
  Stmt& bind(int i, const std::string& v) { return bind(i, std::string_view(v)); }
  Stmt& bind_blob(int i, const void* data, size_t n);
  Stmt& bind_null(int i);
  Stmt& bind_opt(int i, const std::optional<double>& v);

  bool step();  // true while a row is available; throws on error
  void run();   // step to completion, then reset for reuse
  void reset();

  bool is_null(int col) const;
  int64_t col_int(int col) const;
  double col_double(int col) const;
  std::optional<double> col_opt_double(int col) const;
  std::string col_text(int col) const;
  std::string col_blob(int col) const;

 private:
  const Db* db_;
  sqlite3_stmt* st_ = nullptr;
};

// BEGIN IMMEDIATE on construction (takes the write lock now, so SQLITE_BUSY surfaces here and
// not half-way through), ROLLBACK on destruction unless commit() was called.
class Transaction {
 public:
  explicit Transaction(Db& db);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Db& db_;
  bool open_ = false;
};

// Quotes an SQL identifier ("name" with embedded quotes doubled).
std::string quote_ident(std::string_view name);

}  // namespace vdvp::results

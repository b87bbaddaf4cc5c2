// Internal to the SQLite store (sqlite_job_store.cc, sqlite_schedules.cc): prepared statements,
// write transactions, the pooled connection lease, and row helpers shared by both files.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "jobs/store/sqlite_job_store.h"

namespace dlcc::jobs::internal {

// Busy and locked (the primary codes of every extended one) are StoreBusy: temporary.
inline bool IsBusy(int rc) {
  return (rc & 0xff) == SQLITE_BUSY || (rc & 0xff) == SQLITE_LOCKED;
}

[[noreturn]] inline void Fail(sqlite3* db, const std::string& what) {
  const std::string message =
      "job store: " + what + ": " + (db != nullptr ? sqlite3_errmsg(db) : "no database");
  if (db != nullptr && IsBusy(sqlite3_extended_errcode(db))) throw StoreBusy(message);
  throw StoreError(message);
}

// One prepared statement; binds by 1-based index, steps, reads columns. Finalized on scope exit.
class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr) !=
        SQLITE_OK) {
      Fail(db, "prepare " + std::string(sql.substr(0, 60)));
    }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& Bind(int index, std::string_view text) {
    Check(sqlite3_bind_text(stmt_, index, text.data(), static_cast<int>(text.size()),
                            SQLITE_TRANSIENT));
    return *this;
  }
  Statement& BindOptionalText(int index, std::string_view text) {
    if (text.empty()) return BindNull(index);
    return Bind(index, text);
  }
  Statement& Bind(int index, int64_t value) {
    Check(sqlite3_bind_int64(stmt_, index, value));
    return *this;
  }
  Statement& Bind(int index, int value) { return Bind(index, static_cast<int64_t>(value)); }
  Statement& Bind(int index, double value) {
    Check(sqlite3_bind_double(stmt_, index, value));
    return *this;
  }
  Statement& BindNull(int index) {
    Check(sqlite3_bind_null(stmt_, index));
    return *this;
  }
  // True while there is a row.
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    Fail(db_, "step");
  }
  void Run() {
    while (Step()) {
    }
  }
  std::string Text(int column) const {
    const auto* text = sqlite3_column_text(stmt_, column);
    return text == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(text));
  }
  int64_t Int(int column) const { return sqlite3_column_int64(stmt_, column); }
  double Real(int column) const { return sqlite3_column_double(stmt_, column); }
  bool IsNull(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }
  std::optional<int64_t> OptionalInt(int column) const {
    if (IsNull(column)) return std::nullopt;
    return Int(column);
  }

 private:
  void Check(int rc) {
    if (rc != SQLITE_OK) Fail(db_, "bind");
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

inline void Execute(sqlite3* db, const char* sql) {
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &message);
  if (rc != SQLITE_OK) {
    std::string text = message != nullptr ? message : "unknown error";
    sqlite3_free(message);
    text += " (in " + std::string(sql).substr(0, 40) + ")";
    if (IsBusy(rc)) throw StoreBusy(std::string("job store: ") + text);
    throw StoreError(std::string("job store: ") + text);
  }
}

// BEGIN IMMEDIATE ... COMMIT, rolled back when left by an exception. Writers of this process
// queue on `writers` first: SQLite's own busy handler sleeps in steps of up to 100 ms, which
// showed as a 80 ms p99 of POST /v1/jobs under concurrent submissions.
class WriteTransaction {
 public:
  WriteTransaction(sqlite3* db, std::mutex& writers) : lock_(writers), db_(db) {
    Execute(db_, "BEGIN IMMEDIATE");
  }
  ~WriteTransaction() {
    if (!committed_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  WriteTransaction(const WriteTransaction&) = delete;
  WriteTransaction& operator=(const WriteTransaction&) = delete;
  void Commit() {
    Execute(db_, "COMMIT");
    committed_ = true;
  }

 private:
  std::lock_guard<std::mutex> lock_;
  sqlite3* db_;
  bool committed_ = false;
};


// Inserts one queued job row (of `sweep_id`, empty for none); returns its seq.
int64_t InsertJobRow(sqlite3* db, const NewJob& job, std::string_view sweep_id);
// Inserts a sweep row with `job_count` jobs; returns its seq.
int64_t InsertSweepRow(sqlite3* db, const NewSweep& sweep, int64_t job_count);

}  // namespace dlcc::jobs::internal

namespace dlcc::jobs {

// A connection borrowed from the pool for one call.
class SqliteJobStore::Lease {
 public:
  explicit Lease(SqliteJobStore& store) : store_(store) {
    {
      const std::lock_guard<std::mutex> lock(store_.pool_mutex_);
      if (!store_.idle_.empty()) {
        db_ = store_.idle_.back();
        store_.idle_.pop_back();
      }
    }
    if (db_ == nullptr) db_ = store_.Open();
  }
  ~Lease() {
    const std::lock_guard<std::mutex> lock(store_.pool_mutex_);
    store_.idle_.push_back(db_);
  }
  Lease(const Lease&) = delete;
  Lease& operator=(const Lease&) = delete;
  sqlite3* db() const { return db_; }

 private:
  SqliteJobStore& store_;
  sqlite3* db_ = nullptr;
};

}  // namespace dlcc::jobs

// The embedded job store: one SQLite database file in WAL mode (readers never wait for the
// writer), its schema from the numbered migrations in jobs/store/migrations/sqlite/ (compiled in,
// each applied once in a transaction, recorded in schema_migrations).
//
// Connections: a small pool; each call borrows one for its duration, so concurrent calls use
// different connections (one per thread at a time) and SQLite's own locking serialises writers;
// write transactions begin IMMEDIATE and wait up to `busy_timeout_ms` for the write lock.
// Durability: synchronous=NORMAL survives a killed process (the case the daemon is built for);
// `synchronous_full` also survives power loss at the cost of an fsync per commit.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "jobs/store/job_store.h"

struct sqlite3;

namespace dlcc::jobs {

struct SqliteStoreOptions {
  std::string path;              // database file; created with its folder if missing
  int busy_timeout_ms = 10000;   // how long a writer waits for the lock before failing
  bool synchronous_full = false;
};

// Errors of the database itself (cannot open, disk full, corrupt) are thrown as StoreError.
class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class SqliteJobStore final : public JobStore {
 public:
  // Opens (creating if needed) and migrates the database. Throws StoreError.
  explicit SqliteJobStore(SqliteStoreOptions options);
  ~SqliteJobStore() override;
  SqliteJobStore(const SqliteJobStore&) = delete;
  SqliteJobStore& operator=(const SqliteJobStore&) = delete;

  int schema_version() const { return schema_version_; }

  InsertOutcome Insert(const NewJob& job, int64_t max_queued) override;
  std::optional<JobRecord> Get(std::string_view id) override;
  JobPage List(const JobFilter& filter) override;
  std::optional<JobRecord> ClaimNext(int64_t now_ms) override;
  void SaveProgress(std::string_view id, std::string_view snapshot, int64_t now_ms) override;
  bool Finish(std::string_view id, JobStatus status, std::string_view error,
              const std::optional<JobResultRef>& result, int64_t now_ms) override;
  bool Requeue(std::string_view id, bool count_attempt, int64_t now_ms) override;
  std::optional<JobStatus> Cancel(std::string_view id, int64_t now_ms) override;
  RecoveryReport RecoverInterrupted(int64_t now_ms) override;
  std::map<JobStatus, int64_t> CountByStatus() override;
  std::vector<JobRecord> FinishedBefore(int64_t finished_before_ms, int limit) override;
  bool Delete(std::string_view id) override;
  int64_t ResultBytes() override;

 private:
  class Lease;
  sqlite3* Open();
  void Migrate();

  const SqliteStoreOptions options_;
  int schema_version_ = 0;
  std::mutex pool_mutex_;
  std::vector<sqlite3*> idle_;
};

}  // namespace dlcc::jobs

// The embedded job store: one SQLite database file in WAL mode (readers never wait for the
// writer), its schema from the numbered migrations in jobs/store/migrations/sqlite/ (compiled in,
// each applied once in a transaction, recorded in schema_migrations).
//
// Connections: a small pool; each call borrows one for its duration, so concurrent calls use
// different connections (one per thread at a time) and SQLite's own locking serialises writers;
// write transactions begin IMMEDIATE and wait up to `busy_timeout_ms` for the write lock.
// Durability: synchronous=NORMAL survives a killed process (the case the daemon is built for);
// `synchronous_full` also survives power loss at the cost of an fsync per commit.
// Checkpoints (copying the WAL into the database, with an fsync) run on a background thread of
// the store, not inside a committing request, which kept them out of POST /v1/jobs' latency.
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>
#include <string>
#include <vector>

#include "jobs/store/job_store.h"

struct sqlite3;

namespace dlcc::jobs {

// Thrown instead of a plain StoreError when SQLite answers SQLITE_BUSY or SQLITE_LOCKED: the
// database's lock was held (by another process or connection) for all of `busy_timeout_ms`.
// Nothing was written; the same call may succeed later, so dlccd answers 503 `store-busy` with
// Retry-After (server/http_api.cc), not 500.
class StoreBusy : public StoreError {
 public:
  using StoreError::StoreError;
};

struct SqliteStoreOptions {
  std::string path;              // database file; created with its folder if missing
  int busy_timeout_ms = 10000;   // how long a writer waits for the lock before failing
  bool synchronous_full = false;
  int checkpoint_interval_ms = 500;  // background WAL checkpoints; 0: SQLite's own, on commit
};

class SqliteJobStore final : public JobStore {
 public:
  // Opens (creating if needed) and migrates the database. Throws StoreError.
  explicit SqliteJobStore(SqliteStoreOptions options);
  ~SqliteJobStore() override;
  SqliteJobStore(const SqliteJobStore&) = delete;
  SqliteJobStore& operator=(const SqliteJobStore&) = delete;

  int schema_version() const override { return schema_version_; }
  std::string location() const override { return "sqlite:" + options_.path; }

  InsertOutcome Insert(const NewJob& job, int64_t max_queued) override;
  std::optional<JobRecord> Get(std::string_view id) override;
  JobPage List(const JobFilter& filter) override;
  bool shared() const override { return false; }
  std::optional<JobRecord> ClaimNext(int64_t now_ms, const WorkerLease& lease) override;
  LeaseRenewal RenewLeases(const WorkerLease& lease, int64_t now_ms) override;
  void SaveProgress(std::string_view id, std::string_view snapshot, int64_t now_ms) override;
  bool Finish(std::string_view id, std::string_view owner, JobStatus status,
              std::string_view error, const std::optional<JobResultRef>& result,
              int64_t now_ms) override;
  bool Requeue(std::string_view id, std::string_view owner, bool count_attempt,
               int64_t now_ms) override;
  std::optional<JobStatus> Cancel(std::string_view id, int64_t now_ms) override;
  RecoveryReport RecoverInterrupted(int64_t now_ms, RecoveryScope scope) override;
  std::map<JobStatus, int64_t> CountByStatus() override;
  std::vector<JobRecord> FinishedBefore(int64_t finished_before_ms, int limit) override;
  bool Delete(std::string_view id) override;
  int64_t ResultBytes() override;
  InsertSweepOutcome InsertSweep(const NewSweep& sweep, const std::vector<NewJob>& jobs,
                                 int64_t max_queued) override;
  std::optional<SweepRecord> GetSweep(std::string_view id) override;
  SweepPage ListSweeps(const SweepFilter& filter) override;
  std::vector<JobRecord> SweepJobs(std::string_view id) override;
  std::optional<std::vector<std::string>> CancelSweep(std::string_view id, int64_t now_ms) override;
  InsertOutcome::Kind InsertSchedule(const ScheduleRecord& schedule, ScheduleRecord* stored) override;
  std::optional<ScheduleRecord> GetSchedule(std::string_view id) override;
  std::vector<ScheduleRecord> ListSchedules(std::optional<int64_t> before_seq, int limit) override;
  bool UpdateSchedule(const ScheduleRecord& schedule, std::optional<int64_t> baseline_ms) override;
  bool DeleteSchedule(std::string_view id) override;
  FireOutcome FireSchedule(const FireRequest& request) override;
  std::vector<ScheduleRun> ScheduleRuns(std::string_view id, int limit) override;

 private:
  class Lease;
  sqlite3* Open();
  void Migrate();
  void CloseIdle();  // closes the pooled connections (every lease returned)
  void CheckpointLoop();

  const SqliteStoreOptions options_;
  int schema_version_ = 0;
  std::mutex pool_mutex_;
  std::mutex write_mutex_;  // one write transaction of this process at a time
  std::vector<sqlite3*> idle_;
  std::mutex checkpoint_mutex_;
  std::condition_variable checkpoint_wake_;
  bool checkpoint_stop_ = false;
  std::thread checkpointer_;
};

}  // namespace dlcc::jobs

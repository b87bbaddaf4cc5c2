// The job store for several instances: one PostgreSQL database that any number of dlccd
// processes, on any number of hosts, serve and work at once (job_store.h).
//
// Claims lock the chosen row with FOR UPDATE SKIP LOCKED, so two instances claiming at the same
// moment take different jobs and never wait for each other; the claim gives the claiming
// instance a lease, which its heartbeat renews and which any instance takes back once it has
// expired (the instance died or was cut off). Schema: the numbered migrations in
// jobs/store/migrations/postgresql/ (compiled in), applied under a transaction-level advisory
// lock, so instances started together apply each exactly once.
//
// Connections: a small pool; each call borrows one for its duration. A call that loses its
// connection, or whose transaction PostgreSQL rolls back for a deadlock or a serialisation
// conflict, or that lost a race on a unique key, is retried once on a fresh transaction.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "jobs/store/job_store.h"

namespace dlcc::jobs {

struct PostgresStoreOptions {
  std::string url;  // postgresql://user@host:port/database?... (libpq's connection URI)
  int pool_size = 8;  // idle connections kept; more are opened while needed
};

class PostgresJobStore final : public JobStore {
 public:
  // Connects and migrates. Throws StoreError (unreachable server, refused login, a schema newer
  // than this program's).
  explicit PostgresJobStore(PostgresStoreOptions options);
  ~PostgresJobStore() override;
  PostgresJobStore(const PostgresJobStore&) = delete;
  PostgresJobStore& operator=(const PostgresJobStore&) = delete;

  int schema_version() const override { return schema_version_; }
  std::string location() const override { return location_; }

  bool shared() const override { return true; }
  InsertOutcome Insert(const NewJob& job, int64_t max_queued) override;
  std::optional<JobRecord> Get(std::string_view id) override;
  JobPage List(const JobFilter& filter) override;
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
  struct Connection;  // one libpqxx connection (defined in the .cc, which alone sees libpqxx)
  class Borrowed;
  template <typename Body>
  auto Transact(Body&& body);
  std::unique_ptr<Connection> Connect();
  void Migrate();

  const PostgresStoreOptions options_;
  const std::string location_;  // the URL without its password
  int schema_version_ = 0;
  std::mutex pool_mutex_;
  std::vector<std::unique_ptr<Connection>> idle_;
};

}  // namespace dlcc::jobs

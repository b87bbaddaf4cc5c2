#include "jobs/store/sqlite_job_store.h"
#include "jobs/store/submission_rule.h"

#include <sqlite3.h>

#include <chrono>
#include <algorithm>
#include <filesystem>
#include <thread>
#include <utility>

#include "jobs/store/internal_sqlite.h"

namespace dlcc::jobs {

namespace internal {
// The migrations, compiled in from jobs/store/migrations/sqlite/ (see CMakeLists.txt).
extern const char* const kSqliteMigration0001;
extern const char* const kSqliteMigration0002;
extern const char* const kSqliteMigration0003;
extern const char* const kSqliteMigration0004;
extern const char* const kSqliteMigration0005;
}  // namespace internal

namespace internal {

int64_t InsertJobRow(sqlite3* db, const NewJob& job, std::string_view sweep_id) {
  Statement insert(db,
                   "INSERT INTO jobs (id, name, sweep_id, status, priority, max_attempts, "
                   "time_limit_s, idempotency_key, description, created_ms, sweep_index, "
                   "sweep_values, schedule_id) VALUES (?1, ?2, ?3, 'queued', ?4, ?5, ?6, ?7, ?8, "
                   "?9, ?10, ?11, ?12)");
  insert.Bind(1, job.id)
      .Bind(2, job.name)
      .BindOptionalText(3, sweep_id)
      .Bind(4, job.priority)
      .Bind(5, job.max_attempts)
      .Bind(6, job.time_limit_s)
      .BindOptionalText(7, job.idempotency_key)
      .Bind(8, job.description)
      .Bind(9, job.created_ms);
  if (job.sweep_index) insert.Bind(10, *job.sweep_index); else insert.BindNull(10);
  insert.BindOptionalText(11, job.sweep_values).BindOptionalText(12, job.schedule_id).Run();
  return sqlite3_last_insert_rowid(db);
}

int64_t InsertSweepRow(sqlite3* db, const NewSweep& sweep, int64_t job_count) {
  Statement insert(db,
                   "INSERT INTO sweeps (id, name, description, idempotency_key, job_count, "
                   "schedule_id, created_ms) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  insert.Bind(1, sweep.id)
      .Bind(2, sweep.name)
      .Bind(3, sweep.description)
      .BindOptionalText(4, sweep.idempotency_key)
      .Bind(5, job_count)
      .BindOptionalText(6, sweep.schedule_id)
      .Bind(7, sweep.created_ms)
      .Run();
  return sqlite3_last_insert_rowid(db);
}

}  // namespace internal

namespace {

using namespace internal;


struct Migration {
  int version;
  const char* sql;
};
const Migration kMigrations[] = {
    {1, internal::kSqliteMigration0001},
    {2, internal::kSqliteMigration0002},
    {3, internal::kSqliteMigration0003},
    {4, internal::kSqliteMigration0004},
    {5, internal::kSqliteMigration0005},
};

constexpr const char* kJobColumns =
    "seq, id, name, sweep_id, status, priority, attempts, max_attempts, time_limit_s, "
    "cancel_requested, idempotency_key, description, error, created_ms, started_ms, finished_ms, "
    "sweep_index, sweep_values, lease_owner, schedule_id";
constexpr int kJobColumnCount = 20;  // the columns after these are a query's own

JobRecord ReadJob(const Statement& row) {
  JobRecord job;
  job.seq = row.Int(0);
  job.id = row.Text(1);
  job.name = row.Text(2);
  job.sweep_id = row.Text(3);
  job.status = ParseJobStatus(row.Text(4)).value_or(JobStatus::kFailed);
  job.priority = static_cast<int>(row.Int(5));
  job.attempts = static_cast<int>(row.Int(6));
  job.max_attempts = static_cast<int>(row.Int(7));
  job.time_limit_s = row.Real(8);
  job.cancel_requested = row.Int(9) != 0;
  job.idempotency_key = row.Text(10);
  job.description = row.Text(11);
  job.error = row.Text(12);
  job.created_ms = row.Int(13);
  job.started_ms = row.OptionalInt(14);
  job.finished_ms = row.OptionalInt(15);
  if (auto index = row.OptionalInt(16)) job.sweep_index = static_cast<int>(*index);
  job.sweep_values = row.Text(17);
  job.lease_owner = row.Text(18);
  job.schedule_id = row.Text(19);
  return job;
}

int64_t QueuedCount(sqlite3* db) {
  Statement count(db, "SELECT COUNT(*) FROM jobs WHERE status = 'queued'");
  count.Step();
  return count.Int(0);
}

constexpr const char* kSweepColumns =
    "seq, id, name, description, idempotency_key, schedule_id, job_count, cancel_requested, "
    "created_ms";

SweepRecord ReadSweep(const Statement& row) {
  SweepRecord sweep;
  sweep.seq = row.Int(0);
  sweep.id = row.Text(1);
  sweep.name = row.Text(2);
  sweep.description = row.Text(3);
  sweep.idempotency_key = row.Text(4);
  sweep.schedule_id = row.Text(5);
  sweep.job_count = static_cast<int>(row.Int(6));
  sweep.cancel_requested = row.Int(7) != 0;
  sweep.created_ms = row.Int(8);
  return sweep;
}

// Fills counts and finished_ms of a sweep from its jobs.
void AddSweepCounts(sqlite3* db, SweepRecord* sweep) {
  sweep->counts = ZeroStatusCounts();
  Statement counts(db, "SELECT status, COUNT(*), MAX(finished_ms) FROM jobs WHERE sweep_id = ?1 GROUP BY status");
  counts.Bind(1, sweep->id);
  int64_t finished = 0, last = 0;
  while (counts.Step()) {
    if (auto status = ParseJobStatus(counts.Text(0))) {
      sweep->counts[*status] = counts.Int(1);
      if (IsFinished(*status)) {
        finished += counts.Int(1);
        last = std::max(last, counts.Int(2));
      }
    }
  }
  if (finished == sweep->job_count) sweep->finished_ms = last;
}

std::optional<JobRecord> SelectJob(sqlite3* db, std::string_view where, std::string_view key) {
  Statement select(db, std::string("SELECT ") + kJobColumns + " FROM jobs WHERE " +
                           std::string(where));
  select.Bind(1, key);
  if (!select.Step()) return std::nullopt;
  return ReadJob(select);
}

void EndAttempt(sqlite3* db, std::string_view id, int64_t now_ms, std::string_view outcome) {
  Statement(db,
            "UPDATE attempts SET ended_ms = ?1, outcome = ?2 WHERE job_id = ?3 AND number = "
            "(SELECT attempts FROM jobs WHERE id = ?3)")
      .Bind(1, now_ms)
      .Bind(2, outcome)
      .Bind(3, id)
      .Run();
}

}  // namespace

SqliteJobStore::SqliteJobStore(SqliteStoreOptions options) : options_(std::move(options)) {
  const std::filesystem::path folder = std::filesystem::path(options_.path).parent_path();
  if (!folder.empty()) {
    std::error_code error;
    std::filesystem::create_directories(folder, error);
    if (error) throw StoreError("job store: cannot create " + folder.string() + ": " + error.message());
  }
  try {
    Migrate();
  } catch (...) {
    // No destructor runs for a constructor that throws (a database from a newer dlccd, say): the
    // connections Migrate opened would leak (LeakSanitizer saw them).
    CloseIdle();
    throw;
  }
  if (options_.checkpoint_interval_ms > 0) checkpointer_ = std::thread([this] { CheckpointLoop(); });
}

void SqliteJobStore::CloseIdle() {
  const std::lock_guard<std::mutex> lock(pool_mutex_);
  for (sqlite3* db : idle_) sqlite3_close_v2(db);
  idle_.clear();
}

SqliteJobStore::~SqliteJobStore() {
  {
    const std::lock_guard<std::mutex> lock(checkpoint_mutex_);
    checkpoint_stop_ = true;
  }
  checkpoint_wake_.notify_all();
  if (checkpointer_.joinable()) checkpointer_.join();
  CloseIdle();
}

void SqliteJobStore::CheckpointLoop() {
  std::unique_lock<std::mutex> lock(checkpoint_mutex_);
  while (!checkpoint_wake_.wait_for(lock, std::chrono::milliseconds(options_.checkpoint_interval_ms),
                                    [this] { return checkpoint_stop_; })) {
    lock.unlock();
    try {
      Lease lease(*this);
      // PASSIVE never waits for readers or the writer; what it cannot copy now, it copies later.
      sqlite3_wal_checkpoint_v2(lease.db(), nullptr, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr);
    } catch (const StoreError&) {
      // The next request reports a broken database; the checkpointer just tries again.
    }
    lock.lock();
  }
}

sqlite3* SqliteJobStore::Open() {
  sqlite3* db = nullptr;
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
  if (sqlite3_open_v2(options_.path.c_str(), &db, flags, nullptr) != SQLITE_OK) {
    std::string message = db != nullptr ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close_v2(db);
    throw StoreError("job store: cannot open " + options_.path + ": " + message);
  }
  sqlite3_busy_timeout(db, options_.busy_timeout_ms);
  try {
    // Switching a database that another connection is creating to WAL can be refused
    // (SQLITE_BUSY) without SQLite asking the busy handler: wait and try again, up to the busy
    // timeout (instances starting together on a new file hit it, 10 in 60 trials).
    for (int waited_ms = 0;; waited_ms += 10) {
      try {
        Execute(db, "PRAGMA journal_mode = WAL");
        break;
      } catch (const StoreBusy&) {
        if (waited_ms >= options_.busy_timeout_ms) throw;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    Execute(db, options_.synchronous_full ? "PRAGMA synchronous = FULL" : "PRAGMA synchronous = NORMAL");
    Execute(db, "PRAGMA foreign_keys = ON");
    if (options_.checkpoint_interval_ms > 0) Execute(db, "PRAGMA wal_autocheckpoint = 0");
  } catch (...) {
    sqlite3_close_v2(db);
    throw;
  }
  return db;
}

void SqliteJobStore::Migrate() {
  Lease lease(*this);
  sqlite3* db = lease.db();
  Execute(db,
          "CREATE TABLE IF NOT EXISTS schema_migrations (version INTEGER PRIMARY KEY, "
          "applied_ms INTEGER NOT NULL)");
  for (const Migration& migration : kMigrations) {
    WriteTransaction transaction(db, write_mutex_);
    Statement applied(db, "SELECT 1 FROM schema_migrations WHERE version = ?1");
    applied.Bind(1, migration.version);
    if (!applied.Step()) {
      Execute(db, migration.sql);
      Statement(db,
                "INSERT INTO schema_migrations (version, applied_ms) VALUES (?1, "
                "CAST(strftime('%s','now') AS INTEGER) * 1000)")
          .Bind(1, migration.version)
          .Run();
    }
    transaction.Commit();
    schema_version_ = migration.version;
  }
  Statement newest(db, "SELECT MAX(version) FROM schema_migrations");
  if (newest.Step() && newest.Int(0) > schema_version_) {
    throw StoreError("job store: the database has schema version " +
                     std::to_string(newest.Int(0)) + ", newer than this program's " +
                     std::to_string(schema_version_) + "; upgrade dlccd");
  }
}

InsertOutcome SqliteJobStore::Insert(const NewJob& job, int64_t max_queued) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  InsertOutcome outcome;
  outcome.kind = store_internal::ApplySubmissionRule<JobRecord>(
      job.idempotency_key, job.description, 1, max_queued,
      {[&] { return SelectJob(db, "idempotency_key = ?1", job.idempotency_key); },
       [&] { return QueuedCount(db); },
       [&] { return NewJobRecord(job, InsertJobRow(db, job, job.sweep_id), job.sweep_id); }},
      &outcome.job);
  if (outcome.kind == InsertOutcome::Kind::kCreated) transaction.Commit();
  return outcome;
}

std::optional<JobRecord> SqliteJobStore::Get(std::string_view id) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  // One read transaction, so the job, its progress and its result are one snapshot.
  Execute(db, "BEGIN");
  struct End {
    sqlite3* db;
    ~End() { sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr); }
  } end{db};
  std::optional<JobRecord> job = SelectJob(db, "id = ?1", id);
  if (!job) return job;
  Statement progress(db, "SELECT snapshot FROM progress WHERE job_id = ?1");
  progress.Bind(1, id);
  if (progress.Step()) job->progress = progress.Text(0);
  Statement result(db, "SELECT directory, summary FROM results WHERE job_id = ?1");
  result.Bind(1, id);
  if (result.Step()) {
    job->result_directory = result.Text(0);
    job->summary = result.Text(1);
  }
  return job;
}

JobPage SqliteJobStore::List(const JobFilter& filter) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  // Every condition is always present; a NULL parameter switches it off.
  // The result's summary comes along, for listings that show the headline numbers.
  Statement select(db, std::string("SELECT ") + kJobColumns +
                           ", (SELECT summary FROM results r WHERE r.job_id = jobs.id)"
                           " FROM jobs WHERE (?1 IS NULL OR status = ?1) AND (?2 IS NULL OR name "
                           "= ?2) AND (?3 IS NULL OR sweep_id = ?3) AND (?4 IS NULL OR "
                           "created_ms >= ?4) AND (?5 IS NULL OR created_ms < ?5) AND (?6 IS "
                           "NULL OR seq < ?6) AND (?8 IS NULL OR schedule_id = ?8) ORDER BY seq "
                           "DESC LIMIT ?7");
  if (filter.status) select.Bind(1, JobStatusName(*filter.status)); else select.BindNull(1);
  if (filter.name) select.Bind(2, *filter.name); else select.BindNull(2);
  if (filter.sweep_id) select.Bind(3, *filter.sweep_id); else select.BindNull(3);
  if (filter.created_from_ms) select.Bind(4, *filter.created_from_ms); else select.BindNull(4);
  if (filter.created_to_ms) select.Bind(5, *filter.created_to_ms); else select.BindNull(5);
  if (filter.before_seq) select.Bind(6, *filter.before_seq); else select.BindNull(6);
  select.Bind(7, filter.limit + 1);  // one more tells whether there is a next page
  if (filter.schedule_id) select.Bind(8, *filter.schedule_id); else select.BindNull(8);
  JobPage page;
  while (select.Step()) {
    page.jobs.push_back(ReadJob(select));
    page.jobs.back().summary = select.Text(kJobColumnCount);
  }
  if (static_cast<int>(page.jobs.size()) > filter.limit) {
    page.jobs.pop_back();
    page.next_before_seq = page.jobs.back().seq;
  }
  return page;
}

std::optional<JobRecord> SqliteJobStore::ClaimNext(int64_t now_ms, const WorkerLease& lease_of) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  // Fair sharing: among the queued jobs of the highest priority, one per group (each sweep is a
  // group, single jobs together are one), take the group with the fewest running jobs, then the
  // one that started a job least recently (round robin: with one worker nothing is running when
  // it claims), then the oldest job in it.
  std::optional<int64_t> seq;
  {
    Statement heads(db,
                    "WITH top AS (SELECT MAX(priority) AS p FROM jobs WHERE status = 'queued'), "
                    "heads AS (SELECT COALESCE(sweep_id, '') AS g, MIN(seq) AS seq FROM jobs, top "
                    "WHERE status = 'queued' AND priority = top.p GROUP BY g), "
                    "running AS (SELECT COALESCE(sweep_id, '') AS g, COUNT(*) AS n FROM jobs "
                    "WHERE status = 'running' GROUP BY g) "
                    "SELECT heads.seq FROM heads LEFT JOIN running USING (g) ORDER BY "
                    "COALESCE(running.n, 0), (CASE heads.g WHEN '' THEN (SELECT MAX(started_ms) "
                    "FROM jobs WHERE sweep_id IS NULL) ELSE (SELECT MAX(started_ms) FROM jobs "
                    "WHERE sweep_id = heads.g) END) NULLS FIRST, heads.seq LIMIT 1");
    if (heads.Step()) seq = heads.Int(0);
  }
  if (!seq) return std::nullopt;
  Statement claim(db, std::string("UPDATE jobs SET status = 'running', attempts = attempts + 1, "
                                  "started_ms = ?1, lease_owner = ?3, lease_expires_ms = ?4 WHERE "
                                  "seq = ?2 AND status = 'queued' RETURNING ") +
                          kJobColumns);
  claim.Bind(1, now_ms).Bind(2, *seq).Bind(3, lease_of.owner).Bind(4, now_ms + lease_of.duration_ms);
  if (!claim.Step()) return std::nullopt;
  JobRecord job = ReadJob(claim);
  claim.Run();
  Statement(db, "INSERT OR REPLACE INTO attempts (job_id, number, started_ms) VALUES (?1, ?2, ?3)")
      .Bind(1, job.id)
      .Bind(2, job.attempts)
      .Bind(3, now_ms)
      .Run();
  transaction.Commit();
  return job;
}

LeaseRenewal SqliteJobStore::RenewLeases(const WorkerLease& lease_of, int64_t now_ms) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  Statement(db, "UPDATE jobs SET lease_expires_ms = ?2 WHERE status = 'running' AND lease_owner = ?1")
      .Bind(1, lease_of.owner)
      .Bind(2, now_ms + lease_of.duration_ms)
      .Run();
  LeaseRenewal renewal;
  Statement held(db, "SELECT id, cancel_requested FROM jobs WHERE status = 'running' AND lease_owner = ?1");
  held.Bind(1, lease_of.owner);
  while (held.Step()) {
    renewal.held.push_back(held.Text(0));
    if (held.Int(1) != 0) renewal.cancel_requested.push_back(held.Text(0));
  }
  transaction.Commit();
  return renewal;
}

void SqliteJobStore::SaveProgress(std::string_view id, std::string_view snapshot, int64_t now_ms) {
  Lease lease(*this);
  Statement(lease.db(),
            "INSERT INTO progress (job_id, updated_ms, snapshot) SELECT ?1, ?2, ?3 WHERE EXISTS "
            "(SELECT 1 FROM jobs WHERE id = ?1) ON CONFLICT (job_id) DO UPDATE SET updated_ms = "
            "excluded.updated_ms, snapshot = excluded.snapshot")
      .Bind(1, id)
      .Bind(2, now_ms)
      .Bind(3, snapshot)
      .Run();
}

bool SqliteJobStore::Finish(std::string_view id, std::string_view owner, JobStatus status,
                            std::string_view error, const std::optional<JobResultRef>& result,
                            int64_t now_ms) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  Statement update(db,
                   "UPDATE jobs SET status = ?1, error = ?2, finished_ms = ?3 WHERE id = ?4 AND "
                   "status = 'running' AND lease_owner = ?5");
  update.Bind(1, JobStatusName(status))
      .BindOptionalText(2, error)
      .Bind(3, now_ms)
      .Bind(4, id)
      .Bind(5, owner)
      .Run();
  if (sqlite3_changes(db) == 0) return false;
  EndAttempt(db, id, now_ms, JobStatusName(status));
  if (result) {
    Statement(db,
              "INSERT OR REPLACE INTO results (job_id, directory, summary, bytes, created_ms) "
              "VALUES (?1, ?2, ?3, ?4, ?5)")
        .Bind(1, id)
        .Bind(2, result->directory)
        .Bind(3, result->summary)
        .Bind(4, result->bytes)
        .Bind(5, now_ms)
        .Run();
  }
  transaction.Commit();
  return true;
}

bool SqliteJobStore::Requeue(std::string_view id, std::string_view owner, bool count_attempt,
                             int64_t now_ms) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  {
    Statement holder(db, "SELECT 1 FROM jobs WHERE id = ?1 AND status = 'running' AND lease_owner = ?2");
    holder.Bind(1, id).Bind(2, owner);
    if (!holder.Step()) return false;
  }
  if (count_attempt) {
    EndAttempt(db, id, now_ms, "requeued");
  } else {
    Statement(db,
              "DELETE FROM attempts WHERE job_id = ?1 AND number = (SELECT attempts FROM jobs "
              "WHERE id = ?1)")
        .Bind(1, id)
        .Run();
  }
  Statement(db,
            "UPDATE jobs SET status = 'queued', started_ms = NULL, attempts = attempts - ?2 "
            "WHERE id = ?1 AND status = 'running'")
      .Bind(1, id)
      .Bind(2, count_attempt ? 0 : 1)
      .Run();
  const bool changed = sqlite3_changes(db) > 0;
  transaction.Commit();
  return changed;
}

std::optional<JobStatus> SqliteJobStore::Cancel(std::string_view id, int64_t now_ms) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  Statement(db,
            "UPDATE jobs SET status = 'cancelled', finished_ms = ?2, error = ?3 WHERE id = ?1 AND "
            "status = 'queued'")
      .Bind(1, id)
      .Bind(2, now_ms)
      .Bind(3, CancelledWhileQueued())
      .Run();
  Statement(db, "UPDATE jobs SET cancel_requested = 1 WHERE id = ?1 AND status = 'running'")
      .Bind(1, id)
      .Run();
  Statement status(db, "SELECT status FROM jobs WHERE id = ?1");
  status.Bind(1, id);
  std::optional<JobStatus> now;
  if (status.Step()) now = ParseJobStatus(status.Text(0));
  transaction.Commit();
  return now;
}

RecoveryReport SqliteJobStore::RecoverInterrupted(int64_t now_ms, RecoveryScope scope) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  RecoveryReport report;
  struct Interrupted {
    std::string id;
    int attempts, max_attempts;
    bool cancel_requested;
  };
  std::vector<Interrupted> interrupted;
  {
    Statement running(db,
                      "SELECT id, attempts, max_attempts, cancel_requested FROM jobs WHERE status "
                      "= 'running' AND (?1 OR COALESCE(lease_expires_ms, 0) < ?2)");
    running.Bind(1, scope == RecoveryScope::kEveryRunningJob ? 1 : 0).Bind(2, now_ms);
    while (running.Step()) {
      interrupted.push_back({running.Text(0), static_cast<int>(running.Int(1)), static_cast<int>(running.Int(2)),
                             running.Int(3) != 0});
    }
  }
  for (const Interrupted& job : interrupted) {
    const std::string& id = job.id;
    EndAttempt(db, id, now_ms, "interrupted");
    const RecoveryAction action = RecoveryFor(job.attempts, job.max_attempts, job.cancel_requested);
    if (action.requeue) {
      Statement(db, "UPDATE jobs SET status = 'queued', started_ms = NULL WHERE id = ?1")
          .Bind(1, id)
          .Run();
      report.requeued.push_back(id);
    } else {
      Statement(db, "UPDATE jobs SET status = ?3, finished_ms = ?2, error = ?4 WHERE id = ?1")
          .Bind(1, id)
          .Bind(2, now_ms)
          .Bind(3, JobStatusName(action.status))
          .Bind(4, action.error)
          .Run();
      report.failed.push_back(id);
    }
  }
  transaction.Commit();
  return report;
}

std::map<JobStatus, int64_t> SqliteJobStore::CountByStatus() {
  Lease lease(*this);
  std::map<JobStatus, int64_t> counts = ZeroStatusCounts();
  Statement select(lease.db(), "SELECT status, COUNT(*) FROM jobs GROUP BY status");
  while (select.Step()) {
    if (auto status = ParseJobStatus(select.Text(0))) counts[*status] = select.Int(1);
  }
  return counts;
}

std::vector<JobRecord> SqliteJobStore::FinishedBefore(int64_t finished_before_ms, int limit) {
  Lease lease(*this);
  Statement select(lease.db(), std::string("SELECT ") + kJobColumns +
                                   " FROM jobs WHERE finished_ms IS NOT NULL AND finished_ms < "
                                   "?1 ORDER BY finished_ms LIMIT ?2");
  select.Bind(1, finished_before_ms).Bind(2, limit);
  std::vector<JobRecord> jobs;
  while (select.Step()) jobs.push_back(ReadJob(select));
  for (JobRecord& job : jobs) {
    Statement result(lease.db(), "SELECT directory FROM results WHERE job_id = ?1");
    result.Bind(1, job.id);
    if (result.Step()) job.result_directory = result.Text(0);
  }
  return jobs;
}

bool SqliteJobStore::Delete(std::string_view id) {
  Lease lease(*this);
  Statement(lease.db(), "DELETE FROM jobs WHERE id = ?1").Bind(1, id).Run();
  return sqlite3_changes(lease.db()) > 0;
}

InsertSweepOutcome SqliteJobStore::InsertSweep(const NewSweep& sweep,
                                               const std::vector<NewJob>& jobs,
                                               int64_t max_queued) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  InsertSweepOutcome outcome;
  const auto stored_under_key = [&]() -> std::optional<SweepRecord> {
    Statement existing(db, std::string("SELECT ") + kSweepColumns + " FROM sweeps WHERE idempotency_key = ?1");
    existing.Bind(1, sweep.idempotency_key);
    if (!existing.Step()) return std::nullopt;
    SweepRecord record = ReadSweep(existing);
    AddSweepCounts(db, &record);
    return record;
  };
  const auto insert = [&] {
    const int64_t seq = InsertSweepRow(db, sweep, static_cast<int64_t>(jobs.size()));
    for (const NewJob& job : jobs) InsertJobRow(db, job, sweep.id);
    SweepRecord record = NewSweepRecord(sweep, seq, static_cast<int>(jobs.size()));
    AddSweepCounts(db, &record);
    return record;
  };
  outcome.kind = store_internal::ApplySubmissionRule<SweepRecord>(
      sweep.idempotency_key, sweep.description, static_cast<int64_t>(jobs.size()), max_queued,
      {stored_under_key, [&] { return QueuedCount(db); }, insert}, &outcome.sweep);
  if (outcome.kind == InsertOutcome::Kind::kCreated) transaction.Commit();
  return outcome;
}

std::optional<SweepRecord> SqliteJobStore::GetSweep(std::string_view id) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  Statement select(db, std::string("SELECT ") + kSweepColumns + " FROM sweeps WHERE id = ?1");
  select.Bind(1, id);
  if (!select.Step()) return std::nullopt;
  SweepRecord sweep = ReadSweep(select);
  AddSweepCounts(db, &sweep);
  return sweep;
}

SweepPage SqliteJobStore::ListSweeps(const SweepFilter& filter) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  Statement select(db, std::string("SELECT ") + kSweepColumns +
                           " FROM sweeps WHERE (?1 IS NULL OR schedule_id = ?1) AND (?2 IS NULL "
                           "OR seq < ?2) ORDER BY seq DESC LIMIT ?3");
  if (filter.schedule_id) select.Bind(1, *filter.schedule_id); else select.BindNull(1);
  if (filter.before_seq) select.Bind(2, *filter.before_seq); else select.BindNull(2);
  select.Bind(3, filter.limit + 1);
  SweepPage page;
  while (select.Step()) page.sweeps.push_back(ReadSweep(select));
  if (static_cast<int>(page.sweeps.size()) > filter.limit) {
    page.sweeps.pop_back();
    page.next_before_seq = page.sweeps.back().seq;
  }
  for (SweepRecord& sweep : page.sweeps) AddSweepCounts(db, &sweep);
  return page;
}

std::vector<JobRecord> SqliteJobStore::SweepJobs(std::string_view id) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  std::string columns;
  for (const char* c = kJobColumns; *c != 0; ++c) columns += *c;
  Statement select(db, "SELECT " + columns +
                           ", (SELECT directory FROM results r WHERE r.job_id = jobs.id), (SELECT "
                           "summary FROM results r WHERE r.job_id = jobs.id) FROM jobs WHERE "
                           "sweep_id = ?1 ORDER BY sweep_index");
  select.Bind(1, id);
  std::vector<JobRecord> jobs;
  while (select.Step()) {
    JobRecord job = ReadJob(select);
    job.result_directory = select.Text(kJobColumnCount);
    job.summary = select.Text(kJobColumnCount + 1);
    jobs.push_back(std::move(job));
  }
  return jobs;
}

std::optional<std::vector<std::string>> SqliteJobStore::CancelSweep(std::string_view id,
                                                                    int64_t now_ms) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  Statement(db, "UPDATE sweeps SET cancel_requested = 1 WHERE id = ?1").Bind(1, id).Run();
  if (sqlite3_changes(db) == 0) return std::nullopt;
  Statement(db,
            "UPDATE jobs SET status = 'cancelled', finished_ms = ?2, error = ?3 WHERE sweep_id = ?1 "
            "AND status = 'queued'")
      .Bind(1, id)
      .Bind(2, now_ms)
      .Bind(3, SweepCancelledWhileQueued())
      .Run();
  std::vector<std::string> running;
  {
    Statement select(db, "SELECT id FROM jobs WHERE sweep_id = ?1 AND status = 'running'");
    select.Bind(1, id);
    while (select.Step()) running.push_back(select.Text(0));
  }
  Statement(db, "UPDATE jobs SET cancel_requested = 1 WHERE sweep_id = ?1 AND status = 'running'")
      .Bind(1, id)
      .Run();
  transaction.Commit();
  return running;
}

int64_t SqliteJobStore::ResultBytes() {
  Lease lease(*this);
  Statement select(lease.db(), "SELECT COALESCE(SUM(bytes), 0) FROM results");
  select.Step();
  return select.Int(0);
}

}  // namespace dlcc::jobs

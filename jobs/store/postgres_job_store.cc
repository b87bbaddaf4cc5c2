#include "jobs/store/postgres_job_store.h"
#include "jobs/store/submission_rule.h"

#include <pqxx/pqxx>

#include "jobs/store/open_store.h"

#include <algorithm>
#include <utility>

namespace dlcc::jobs {

namespace internal {
// The migrations, compiled in from jobs/store/migrations/postgresql/ (see CMakeLists.txt).
extern const char* const kPostgresMigration0001;
extern const char* const kPostgresMigration0002;
}  // namespace internal

namespace {

struct Migration {
  int version;
  const char* sql;
};
const Migration kMigrations[] = {
    {1, internal::kPostgresMigration0001},
    {2, internal::kPostgresMigration0002},
};

// Any constant of ours: the advisory lock migrations take (one per database).
constexpr int64_t kMigrationLock = 0x646c6363;  // "dlcc"

// A text parameter that is NULL when empty (libpqxx sends a null const char* as SQL NULL).
const char* OrNull(const std::string& text) { return text.empty() ? nullptr : text.c_str(); }

// An optional number as a text parameter (NULL when absent); cast in the SQL.
class Number {
 public:
  explicit Number(std::optional<int64_t> value)
      : null_(!value), text_(value ? std::to_string(*value) : std::string()) {}
  const char* get() const { return null_ ? nullptr : text_.c_str(); }

 private:
  bool null_;
  std::string text_;
};

constexpr const char* kJobColumns =
    "seq, id, name, sweep_id, status, priority, attempts, max_attempts, time_limit_s, "
    "cancel_requested, idempotency_key, description, error, created_ms, started_ms, finished_ms, "
    "sweep_index, sweep_values, lease_owner, schedule_id";
constexpr int kJobColumnCount = 20;  // the columns after these are a query's own

std::string Text(const pqxx::field& field) { return field.is_null() ? std::string() : field.c_str(); }
std::optional<int64_t> OptionalInt(const pqxx::field& field) {
  if (field.is_null()) return std::nullopt;
  return field.as<int64_t>();
}

JobRecord ReadJob(const pqxx::row& row) {
  JobRecord job;
  job.seq = row[0].as<int64_t>();
  job.id = Text(row[1]);
  job.name = Text(row[2]);
  job.sweep_id = Text(row[3]);
  job.status = ParseJobStatus(Text(row[4])).value_or(JobStatus::kFailed);
  job.priority = row[5].as<int>();
  job.attempts = row[6].as<int>();
  job.max_attempts = row[7].as<int>();
  job.time_limit_s = row[8].as<double>();
  job.cancel_requested = row[9].as<bool>();
  job.idempotency_key = Text(row[10]);
  job.description = Text(row[11]);
  job.error = Text(row[12]);
  job.created_ms = row[13].as<int64_t>();
  job.started_ms = OptionalInt(row[14]);
  job.finished_ms = OptionalInt(row[15]);
  if (auto index = OptionalInt(row[16])) job.sweep_index = static_cast<int>(*index);
  job.sweep_values = Text(row[17]);
  job.lease_owner = Text(row[18]);
  job.schedule_id = Text(row[19]);
  return job;
}

int64_t InsertJobRow(pqxx::work& tx, const NewJob& job, const std::string& sweep_id) {
  const Number index(job.sweep_index ? std::optional<int64_t>(*job.sweep_index) : std::nullopt);
  return tx
      .exec_params1("INSERT INTO jobs (id, name, sweep_id, status, priority, max_attempts, "
                    "time_limit_s, idempotency_key, description, created_ms, sweep_index, "
                    "sweep_values, schedule_id) VALUES ($1, $2, $3, 'queued', $4, $5, $6, $7, $8, "
                    "$9, $10::integer, $11, $12) RETURNING seq",
                    job.id, job.name, OrNull(sweep_id), job.priority, job.max_attempts,
                    job.time_limit_s, OrNull(job.idempotency_key), job.description, job.created_ms,
                    index.get(), OrNull(job.sweep_values), OrNull(job.schedule_id))[0]
      .as<int64_t>();
}

int64_t InsertSweepRow(pqxx::work& tx, const NewSweep& sweep, int64_t job_count) {
  return tx
      .exec_params1("INSERT INTO sweeps (id, name, description, idempotency_key, job_count, "
                    "schedule_id, created_ms) VALUES ($1, $2, $3, $4, $5, $6, $7) RETURNING seq",
                    sweep.id, sweep.name, sweep.description, OrNull(sweep.idempotency_key),
                    job_count, OrNull(sweep.schedule_id), sweep.created_ms)[0]
      .as<int64_t>();
}

int64_t QueuedCount(pqxx::work& tx) {
  return tx.exec1("SELECT COUNT(*) FROM jobs WHERE status = 'queued'")[0].as<int64_t>();
}

std::optional<JobRecord> SelectJob(pqxx::work& tx, const std::string& where, const std::string& key) {
  const pqxx::result rows =
      tx.exec_params(std::string("SELECT ") + kJobColumns + " FROM jobs WHERE " + where, key);
  if (rows.empty()) return std::nullopt;
  return ReadJob(rows[0]);
}

void EndAttempt(pqxx::work& tx, const std::string& id, int64_t now_ms, const std::string& outcome) {
  tx.exec_params("UPDATE attempts SET ended_ms = $1, outcome = $2 WHERE job_id = $3 AND number = "
                 "(SELECT attempts FROM jobs WHERE id = $3)",
                 now_ms, outcome, id);
}

constexpr const char* kSweepColumns =
    "seq, id, name, description, idempotency_key, schedule_id, job_count, cancel_requested, "
    "created_ms";

SweepRecord ReadSweep(const pqxx::row& row) {
  SweepRecord sweep;
  sweep.seq = row[0].as<int64_t>();
  sweep.id = Text(row[1]);
  sweep.name = Text(row[2]);
  sweep.description = Text(row[3]);
  sweep.idempotency_key = Text(row[4]);
  sweep.schedule_id = Text(row[5]);
  sweep.job_count = row[6].as<int>();
  sweep.cancel_requested = row[7].as<bool>();
  sweep.created_ms = row[8].as<int64_t>();
  return sweep;
}

void AddSweepCounts(pqxx::work& tx, SweepRecord* sweep) {
  sweep->counts = ZeroStatusCounts();
  int64_t finished = 0, last = 0;
  for (const pqxx::row& row :
       tx.exec_params("SELECT status, COUNT(*), COALESCE(MAX(finished_ms), 0) FROM jobs WHERE "
                      "sweep_id = $1 GROUP BY status",
                      sweep->id)) {
    if (auto status = ParseJobStatus(Text(row[0]))) {
      sweep->counts[*status] = row[1].as<int64_t>();
      if (IsFinished(*status)) {
        finished += row[1].as<int64_t>();
        last = std::max(last, row[2].as<int64_t>());
      }
    }
  }
  if (finished == sweep->job_count) sweep->finished_ms = last;
}

constexpr const char* kScheduleColumns =
    "seq, id, name, description, paused, baseline_ms, last_slot_ms, idempotency_key, created_ms, "
    "updated_ms";

ScheduleRecord ReadSchedule(const pqxx::row& row) {
  ScheduleRecord s;
  s.seq = row[0].as<int64_t>();
  s.id = Text(row[1]);
  s.name = Text(row[2]);
  s.description = Text(row[3]);
  s.paused = row[4].as<bool>();
  s.baseline_ms = row[5].as<int64_t>();
  s.last_slot_ms = OptionalInt(row[6]);
  s.idempotency_key = Text(row[7]);
  s.created_ms = row[8].as<int64_t>();
  s.updated_ms = row[9].as<int64_t>();
  return s;
}

std::optional<ScheduleRecord> SelectSchedule(pqxx::work& tx, const std::string& where,
                                             const std::string& key) {
  const pqxx::result rows = tx.exec_params(
      std::string("SELECT ") + kScheduleColumns + " FROM schedules WHERE " + where, key);
  if (rows.empty()) return std::nullopt;
  return ReadSchedule(rows[0]);
}

}  // namespace

struct PostgresJobStore::Connection {
  explicit Connection(const std::string& url) : pq(url) {}
  pqxx::connection pq;
};

// A connection borrowed from the pool for one call; a broken one is not given back.
class PostgresJobStore::Borrowed {
 public:
  explicit Borrowed(PostgresJobStore& store) : store_(store) {
    {
      const std::lock_guard<std::mutex> lock(store_.pool_mutex_);
      if (!store_.idle_.empty()) {
        connection_ = std::move(store_.idle_.back());
        store_.idle_.pop_back();
      }
    }
    if (!connection_ || !connection_->pq.is_open()) connection_ = store_.Connect();
  }
  ~Borrowed() {
    if (!connection_ || !connection_->pq.is_open() || broken_) return;
    const std::lock_guard<std::mutex> lock(store_.pool_mutex_);
    if (static_cast<int>(store_.idle_.size()) < store_.options_.pool_size) {
      store_.idle_.push_back(std::move(connection_));
    }
  }
  Borrowed(const Borrowed&) = delete;
  Borrowed& operator=(const Borrowed&) = delete;
  pqxx::connection& connection() { return connection_->pq; }
  void MarkBroken() { broken_ = true; }

 private:
  PostgresJobStore& store_;
  std::unique_ptr<Connection> connection_;
  bool broken_ = false;
};

// Runs `body(tx)` in one transaction, committed when the body returns normally. Retried once on
// a fresh connection for the failures a second try can fix; every failure leaves as StoreError.
template <typename Body>
auto PostgresJobStore::Transact(Body&& body) {
  for (int attempt = 1;; ++attempt) {
    try {
      Borrowed borrowed(*this);
      try {
        pqxx::work tx(borrowed.connection());
        auto result = body(tx);
        tx.commit();
        return result;
      } catch (const pqxx::broken_connection&) {
        borrowed.MarkBroken();
        throw;
      }
    } catch (const pqxx::broken_connection& e) {
      if (attempt >= 2) throw StoreError(std::string("job store: connection lost: ") + e.what());
    } catch (const pqxx::transaction_rollback& e) {
      if (attempt >= 2) throw StoreError(std::string("job store: ") + e.what());
    } catch (const pqxx::unique_violation& e) {
      // Two instances inserted the same idempotency key at once: the retry finds the winner's.
      if (attempt >= 2) throw StoreError(std::string("job store: ") + e.what());
    } catch (const pqxx::failure& e) {
      throw StoreError(std::string("job store: ") + e.what());
    }
  }
}

PostgresJobStore::PostgresJobStore(PostgresStoreOptions options)
    : options_(std::move(options)), location_(RedactStoreUrl(options_.url)) {
  Migrate();
}

PostgresJobStore::~PostgresJobStore() = default;

std::unique_ptr<PostgresJobStore::Connection> PostgresJobStore::Connect() {
  try {
    return std::make_unique<Connection>(options_.url);
  } catch (const std::exception& e) {
    // libpq's message can carry the password of a URL that has one: name the host only.
    std::string message = e.what();
    while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
    throw StoreError("job store: cannot connect to PostgreSQL: " + message);
  }
}

void PostgresJobStore::Migrate() {
  schema_version_ = Transact([](pqxx::work& tx) {
    // Instances starting together queue here; the first applies, the others find it applied.
    tx.exec_params("SELECT pg_advisory_xact_lock($1)", kMigrationLock);
    tx.exec("CREATE TABLE IF NOT EXISTS schema_migrations (version INTEGER PRIMARY KEY, "
            "applied_ms BIGINT NOT NULL)");
    int version = 0;
    for (const Migration& migration : kMigrations) {
      if (tx.exec_params("SELECT 1 FROM schema_migrations WHERE version = $1", migration.version)
              .empty()) {
        tx.exec(migration.sql);
        tx.exec_params("INSERT INTO schema_migrations (version, applied_ms) VALUES ($1, "
                       "(EXTRACT(EPOCH FROM now()) * 1000)::bigint)",
                       migration.version);
      }
      version = migration.version;
    }
    const int64_t newest =
        tx.exec1("SELECT COALESCE(MAX(version), 0) FROM schema_migrations")[0].as<int64_t>();
    if (newest > version) {
      throw StoreError("job store: the database has schema version " + std::to_string(newest) +
                       ", newer than this program's " + std::to_string(version) +
                       "; upgrade dlccd");
    }
    return version;
  });
}

InsertOutcome PostgresJobStore::Insert(const NewJob& job, int64_t max_queued) {
  return Transact([&](pqxx::work& tx) {
    InsertOutcome outcome;
    outcome.kind = store_internal::ApplySubmissionRule<JobRecord>(
        job.idempotency_key, job.description, 1, max_queued,
        {[&] { return SelectJob(tx, "idempotency_key = $1", job.idempotency_key); },
         [&] { return QueuedCount(tx); },
         [&] { return NewJobRecord(job, InsertJobRow(tx, job, job.sweep_id), job.sweep_id); }},
        &outcome.job);
    return outcome;
  });
}

std::optional<JobRecord> PostgresJobStore::Get(std::string_view id_view) {
  const std::string id(id_view);
  return Transact([&](pqxx::work& tx) {
    const pqxx::result rows = tx.exec_params(
        std::string("SELECT ") + kJobColumns +
            ", (SELECT snapshot FROM progress p WHERE p.job_id = jobs.id), (SELECT directory "
            "FROM results r WHERE r.job_id = jobs.id), (SELECT summary FROM results r WHERE "
            "r.job_id = jobs.id) FROM jobs WHERE id = $1",
        id);
    std::optional<JobRecord> job;
    if (rows.empty()) return job;
    job = ReadJob(rows[0]);
    job->progress = Text(rows[0][kJobColumnCount]);
    job->result_directory = Text(rows[0][kJobColumnCount + 1]);
    job->summary = Text(rows[0][kJobColumnCount + 2]);
    return job;
  });
}

JobPage PostgresJobStore::List(const JobFilter& filter) {
  const std::string status = filter.status ? JobStatusName(*filter.status) : "";
  const std::string name = filter.name.value_or("");
  const std::string sweep = filter.sweep_id.value_or("");
  const std::string schedule = filter.schedule_id.value_or("");
  const Number from(filter.created_from_ms), to(filter.created_to_ms), before(filter.before_seq);
  return Transact([&](pqxx::work& tx) {
    // Every condition is always present; a NULL parameter switches it off.
    const pqxx::result rows = tx.exec_params(
        std::string("SELECT ") + kJobColumns +
            ", (SELECT summary FROM results r WHERE r.job_id = jobs.id) FROM jobs WHERE ($1::text "
            "IS NULL OR status = $1::text) AND ($2::text IS NULL OR name = $2::text) AND "
            "($3::text IS NULL OR sweep_id = $3::text) AND ($4::bigint IS NULL OR created_ms >= "
            "$4::bigint) AND ($5::bigint IS NULL OR created_ms < $5::bigint) AND ($6::bigint IS "
            "NULL OR seq < $6::bigint) AND ($8::text IS NULL OR schedule_id = $8::text) ORDER BY "
            "seq DESC LIMIT $7",
        filter.status ? status.c_str() : nullptr, filter.name ? name.c_str() : nullptr,
        filter.sweep_id ? sweep.c_str() : nullptr, from.get(), to.get(), before.get(),
        filter.limit + 1, filter.schedule_id ? schedule.c_str() : nullptr);
    JobPage page;
    for (const pqxx::row& row : rows) {
      page.jobs.push_back(ReadJob(row));
      page.jobs.back().summary = Text(row[kJobColumnCount]);
    }
    if (static_cast<int>(page.jobs.size()) > filter.limit) {
      page.jobs.pop_back();
      page.next_before_seq = page.jobs.back().seq;
    }
    return page;
  });
}

std::optional<JobRecord> PostgresJobStore::ClaimNext(int64_t now_ms, const WorkerLease& lease) {
  return Transact([&](pqxx::work& tx) {
    // Fair sharing as in the SQLite store: among the queued jobs of the highest priority, the
    // group (a sweep; single jobs together) with the fewest running jobs, then the one that
    // started a job least recently, then the oldest job. The chosen row is locked; a row another
    // instance is claiming at this moment is skipped, so the next one in that order is taken.
    const pqxx::result chosen = tx.exec(
        "WITH top AS (SELECT MAX(priority) AS p FROM jobs WHERE status = 'queued'), "
        "groups AS (SELECT DISTINCT COALESCE(sweep_id, '') AS g FROM jobs, top "
        "WHERE status = 'queued' AND priority = top.p), "
        "stats AS (SELECT g, (SELECT COUNT(*) FROM jobs r WHERE r.status = 'running' AND "
        "COALESCE(r.sweep_id, '') = groups.g) AS n, CASE g WHEN '' THEN (SELECT MAX(started_ms) "
        "FROM jobs s WHERE s.sweep_id IS NULL) ELSE (SELECT MAX(started_ms) FROM jobs s WHERE "
        "s.sweep_id = groups.g) END AS last FROM groups) "
        "SELECT j.seq FROM jobs j JOIN stats ON COALESCE(j.sweep_id, '') = stats.g, top "
        "WHERE j.status = 'queued' AND j.priority = top.p "
        "ORDER BY stats.n, stats.last NULLS FIRST, j.seq LIMIT 1 FOR UPDATE OF j SKIP LOCKED");
    std::optional<JobRecord> job;
    if (chosen.empty()) return job;
    const pqxx::result claimed = tx.exec_params(
        std::string("UPDATE jobs SET status = 'running', attempts = attempts + 1, started_ms = "
                    "$1, lease_owner = $3, lease_expires_ms = $4 WHERE seq = $2 AND status = "
                    "'queued' RETURNING ") +
            kJobColumns,
        now_ms, chosen[0][0].as<int64_t>(), lease.owner, now_ms + lease.duration_ms);
    if (claimed.empty()) return job;
    job = ReadJob(claimed[0]);
    tx.exec_params("INSERT INTO attempts (job_id, number, started_ms, owner) VALUES ($1, $2, $3, "
                   "$4) ON CONFLICT (job_id, number) DO UPDATE SET started_ms = excluded.started_ms, "
                   "ended_ms = NULL, outcome = NULL, owner = excluded.owner",
                   job->id, job->attempts, now_ms, lease.owner);
    return job;
  });
}

LeaseRenewal PostgresJobStore::RenewLeases(const WorkerLease& lease, int64_t now_ms) {
  return Transact([&](pqxx::work& tx) {
    LeaseRenewal renewal;
    for (const pqxx::row& row :
         tx.exec_params("UPDATE jobs SET lease_expires_ms = $2 WHERE status = 'running' AND "
                        "lease_owner = $1 RETURNING id, cancel_requested",
                        lease.owner, now_ms + lease.duration_ms)) {
      renewal.held.push_back(Text(row[0]));
      if (row[1].as<bool>()) renewal.cancel_requested.push_back(Text(row[0]));
    }
    return renewal;
  });
}

void PostgresJobStore::SaveProgress(std::string_view id_view, std::string_view snapshot_view,
                                    int64_t now_ms) {
  const std::string id(id_view), snapshot(snapshot_view);
  Transact([&](pqxx::work& tx) {
    tx.exec_params("INSERT INTO progress (job_id, updated_ms, snapshot) SELECT $1, $2, $3 WHERE "
                   "EXISTS (SELECT 1 FROM jobs WHERE id = $1) ON CONFLICT (job_id) DO UPDATE SET "
                   "updated_ms = excluded.updated_ms, snapshot = excluded.snapshot",
                   id, now_ms, snapshot);
    return 0;
  });
}

bool PostgresJobStore::Finish(std::string_view id_view, std::string_view owner_view,
                              JobStatus status, std::string_view error_view,
                              const std::optional<JobResultRef>& result, int64_t now_ms) {
  const std::string id(id_view), owner(owner_view), error(error_view);
  return Transact([&](pqxx::work& tx) {
    const pqxx::result updated = tx.exec_params(
        "UPDATE jobs SET status = $1, error = $2, finished_ms = $3 WHERE id = $4 AND status = "
        "'running' AND lease_owner = $5",
        JobStatusName(status), OrNull(error), now_ms, id, owner);
    if (updated.affected_rows() == 0) return false;
    EndAttempt(tx, id, now_ms, JobStatusName(status));
    if (result) {
      tx.exec_params("INSERT INTO results (job_id, directory, summary, bytes, created_ms) VALUES "
                     "($1, $2, $3, $4, $5) ON CONFLICT (job_id) DO UPDATE SET directory = "
                     "excluded.directory, summary = excluded.summary, bytes = excluded.bytes, "
                     "created_ms = excluded.created_ms",
                     id, result->directory, result->summary, result->bytes, now_ms);
    }
    return true;
  });
}

bool PostgresJobStore::Requeue(std::string_view id_view, std::string_view owner_view,
                               bool count_attempt, int64_t now_ms) {
  const std::string id(id_view), owner(owner_view);
  return Transact([&](pqxx::work& tx) {
    if (tx.exec_params("SELECT 1 FROM jobs WHERE id = $1 AND status = 'running' AND lease_owner "
                       "= $2 FOR UPDATE",
                       id, owner)
            .empty()) {
      return false;
    }
    if (count_attempt) {
      EndAttempt(tx, id, now_ms, "requeued");
    } else {
      tx.exec_params("DELETE FROM attempts WHERE job_id = $1 AND number = (SELECT attempts FROM "
                     "jobs WHERE id = $1)",
                     id);
    }
    tx.exec_params("UPDATE jobs SET status = 'queued', started_ms = NULL, lease_expires_ms = "
                   "NULL, attempts = attempts - $2 WHERE id = $1",
                   id, count_attempt ? 0 : 1);
    return true;
  });
}

std::optional<JobStatus> PostgresJobStore::Cancel(std::string_view id_view, int64_t now_ms) {
  const std::string id(id_view);
  return Transact([&](pqxx::work& tx) {
    const pqxx::result rows = tx.exec_params(
        "UPDATE jobs SET status = CASE status WHEN 'queued' THEN 'cancelled' ELSE status END, "
        "finished_ms = CASE status WHEN 'queued' THEN $2 ELSE finished_ms END, error = CASE "
        "status WHEN 'queued' THEN $3 ELSE error END, cancel_requested = (cancel_requested OR "
        "status = 'running') WHERE id = $1 RETURNING status",
        id, now_ms, CancelledWhileQueued());
    std::optional<JobStatus> status;
    if (!rows.empty()) status = ParseJobStatus(Text(rows[0][0]));
    return status;
  });
}

RecoveryReport PostgresJobStore::RecoverInterrupted(int64_t now_ms, RecoveryScope scope) {
  return Transact([&](pqxx::work& tx) {
    RecoveryReport report;
    // Locked and skipped when another instance is recovering (or finishing) the same job.
    const pqxx::result interrupted = tx.exec_params(
        "SELECT id, attempts, max_attempts, cancel_requested FROM jobs WHERE status = "
        "'running' AND ($1 OR COALESCE(lease_expires_ms, 0) < $2) FOR UPDATE SKIP LOCKED",
        scope == RecoveryScope::kEveryRunningJob, now_ms);
    for (const pqxx::row& row : interrupted) {
      const std::string id = Text(row[0]);
      const int attempts = row[1].as<int>(), max_attempts = row[2].as<int>();
      const bool cancel_requested = row[3].as<bool>();
      EndAttempt(tx, id, now_ms, "interrupted");
      const RecoveryAction action = RecoveryFor(attempts, max_attempts, cancel_requested);
      if (action.requeue) {
        tx.exec_params("UPDATE jobs SET status = 'queued', started_ms = NULL, lease_expires_ms = "
                       "NULL WHERE id = $1",
                       id);
        report.requeued.push_back(id);
      } else {
        tx.exec_params("UPDATE jobs SET status = $3, finished_ms = $2, error = $4 WHERE id = $1", id, now_ms,
                       JobStatusName(action.status), action.error);
        report.failed.push_back(id);
      }
    }
    return report;
  });
}

std::map<JobStatus, int64_t> PostgresJobStore::CountByStatus() {
  return Transact([](pqxx::work& tx) {
    std::map<JobStatus, int64_t> counts = ZeroStatusCounts();
    for (const pqxx::row& row : tx.exec("SELECT status, COUNT(*) FROM jobs GROUP BY status")) {
      if (auto status = ParseJobStatus(Text(row[0]))) counts[*status] = row[1].as<int64_t>();
    }
    return counts;
  });
}

std::vector<JobRecord> PostgresJobStore::FinishedBefore(int64_t finished_before_ms, int limit) {
  return Transact([&](pqxx::work& tx) {
    std::vector<JobRecord> jobs;
    for (const pqxx::row& row :
         tx.exec_params(std::string("SELECT ") + kJobColumns +
                            ", (SELECT directory FROM results r WHERE r.job_id = jobs.id) FROM "
                            "jobs WHERE finished_ms IS NOT NULL AND finished_ms < $1 ORDER BY "
                            "finished_ms LIMIT $2",
                        finished_before_ms, limit)) {
      jobs.push_back(ReadJob(row));
      jobs.back().result_directory = Text(row[kJobColumnCount]);
    }
    return jobs;
  });
}

bool PostgresJobStore::Delete(std::string_view id_view) {
  const std::string id(id_view);
  return Transact([&](pqxx::work& tx) {
    return tx.exec_params("DELETE FROM jobs WHERE id = $1", id).affected_rows() > 0;
  });
}

int64_t PostgresJobStore::ResultBytes() {
  return Transact([](pqxx::work& tx) {
    return tx.exec1("SELECT COALESCE(SUM(bytes), 0) FROM results")[0].as<int64_t>();
  });
}

InsertSweepOutcome PostgresJobStore::InsertSweep(const NewSweep& sweep,
                                                 const std::vector<NewJob>& jobs,
                                                 int64_t max_queued) {
  return Transact([&](pqxx::work& tx) {
    InsertSweepOutcome outcome;
    const auto stored_under_key = [&]() -> std::optional<SweepRecord> {
      const pqxx::result existing = tx.exec_params(
          std::string("SELECT ") + kSweepColumns + " FROM sweeps WHERE idempotency_key = $1",
          sweep.idempotency_key);
      if (existing.empty()) return std::nullopt;
      SweepRecord record = ReadSweep(existing[0]);
      AddSweepCounts(tx, &record);
      return record;
    };
    const auto insert = [&] {
      const int64_t seq = InsertSweepRow(tx, sweep, static_cast<int64_t>(jobs.size()));
      for (const NewJob& job : jobs) InsertJobRow(tx, job, sweep.id);
      SweepRecord record = NewSweepRecord(sweep, seq, static_cast<int>(jobs.size()));
      AddSweepCounts(tx, &record);
      return record;
    };
    outcome.kind = store_internal::ApplySubmissionRule<SweepRecord>(
        sweep.idempotency_key, sweep.description, static_cast<int64_t>(jobs.size()), max_queued,
        {stored_under_key, [&] { return QueuedCount(tx); }, insert}, &outcome.sweep);
    return outcome;
  });
}

std::optional<SweepRecord> PostgresJobStore::GetSweep(std::string_view id_view) {
  const std::string id(id_view);
  return Transact([&](pqxx::work& tx) {
    std::optional<SweepRecord> sweep;
    const pqxx::result rows =
        tx.exec_params(std::string("SELECT ") + kSweepColumns + " FROM sweeps WHERE id = $1", id);
    if (rows.empty()) return sweep;
    sweep = ReadSweep(rows[0]);
    AddSweepCounts(tx, &*sweep);
    return sweep;
  });
}

SweepPage PostgresJobStore::ListSweeps(const SweepFilter& filter) {
  const std::string schedule = filter.schedule_id.value_or("");
  const Number before(filter.before_seq);
  return Transact([&](pqxx::work& tx) {
    SweepPage page;
    for (const pqxx::row& row :
         tx.exec_params(std::string("SELECT ") + kSweepColumns +
                            " FROM sweeps WHERE ($1::text IS NULL OR schedule_id = $1::text) AND "
                            "($2::bigint IS NULL OR seq < $2::bigint) ORDER BY seq DESC LIMIT $3",
                        filter.schedule_id ? schedule.c_str() : nullptr, before.get(),
                        filter.limit + 1)) {
      page.sweeps.push_back(ReadSweep(row));
    }
    if (static_cast<int>(page.sweeps.size()) > filter.limit) {
      page.sweeps.pop_back();
      page.next_before_seq = page.sweeps.back().seq;
    }
    for (SweepRecord& sweep : page.sweeps) AddSweepCounts(tx, &sweep);
    return page;
  });
}

std::vector<JobRecord> PostgresJobStore::SweepJobs(std::string_view id_view) {
  const std::string id(id_view);
  return Transact([&](pqxx::work& tx) {
    std::vector<JobRecord> jobs;
    for (const pqxx::row& row :
         tx.exec_params(std::string("SELECT ") + kJobColumns +
                            ", (SELECT directory FROM results r WHERE r.job_id = jobs.id), "
                            "(SELECT summary FROM results r WHERE r.job_id = jobs.id) FROM jobs "
                            "WHERE sweep_id = $1 ORDER BY sweep_index",
                        id)) {
      JobRecord job = ReadJob(row);
      job.result_directory = Text(row[kJobColumnCount]);
      job.summary = Text(row[kJobColumnCount + 1]);
      jobs.push_back(std::move(job));
    }
    return jobs;
  });
}

std::optional<std::vector<std::string>> PostgresJobStore::CancelSweep(std::string_view id_view,
                                                                      int64_t now_ms) {
  const std::string id(id_view);
  return Transact([&](pqxx::work& tx) {
    std::optional<std::vector<std::string>> running;
    if (tx.exec_params("UPDATE sweeps SET cancel_requested = TRUE WHERE id = $1", id)
            .affected_rows() == 0) {
      return running;
    }
    tx.exec_params("UPDATE jobs SET status = 'cancelled', finished_ms = $2, error = $3 WHERE sweep_id = $1 "
                   "AND status = 'queued'",
                   id, now_ms, SweepCancelledWhileQueued());
    running.emplace();
    for (const pqxx::row& row :
         tx.exec_params("UPDATE jobs SET cancel_requested = TRUE WHERE sweep_id = $1 AND status = "
                        "'running' RETURNING id",
                        id)) {
      running->push_back(Text(row[0]));
    }
    return running;
  });
}

InsertOutcome::Kind PostgresJobStore::InsertSchedule(const ScheduleRecord& schedule,
                                                     ScheduleRecord* stored) {
  return Transact([&](pqxx::work& tx) {
    const auto insert = [&] {
      ScheduleRecord record = schedule;
      record.seq =
          tx.exec_params1("INSERT INTO schedules (id, name, description, paused, baseline_ms, "
                        "idempotency_key, created_ms, updated_ms) VALUES ($1, $2, $3, $4, $5, $6, "
                        "$7, $7) RETURNING seq",
                        schedule.id, schedule.name, schedule.description, schedule.paused,
                        schedule.baseline_ms, OrNull(schedule.idempotency_key), schedule.created_ms)[0]
              .as<int64_t>();
      record.updated_ms = schedule.created_ms;
      return record;
    };
    // A schedule queues no job when stored: no queue limit.
    return store_internal::ApplySubmissionRule<ScheduleRecord>(
        schedule.idempotency_key, schedule.description, 0, 0,
        {[&] { return SelectSchedule(tx, "idempotency_key = $1", schedule.idempotency_key); }, {}, insert},
        stored);
  });
}

std::optional<ScheduleRecord> PostgresJobStore::GetSchedule(std::string_view id_view) {
  const std::string id(id_view);
  return Transact([&](pqxx::work& tx) { return SelectSchedule(tx, "id = $1", id); });
}

std::vector<ScheduleRecord> PostgresJobStore::ListSchedules(std::optional<int64_t> before_seq,
                                                            int limit) {
  const Number before(before_seq);
  return Transact([&](pqxx::work& tx) {
    std::vector<ScheduleRecord> out;
    for (const pqxx::row& row :
         tx.exec_params(std::string("SELECT ") + kScheduleColumns +
                            " FROM schedules WHERE ($1::bigint IS NULL OR seq < $1::bigint) ORDER "
                            "BY seq DESC LIMIT $2",
                        before.get(), limit)) {
      out.push_back(ReadSchedule(row));
    }
    return out;
  });
}

bool PostgresJobStore::UpdateSchedule(const ScheduleRecord& schedule,
                                      std::optional<int64_t> baseline_ms) {
  const Number baseline(baseline_ms);
  return Transact([&](pqxx::work& tx) {
    return tx
               .exec_params("UPDATE schedules SET name = $2, description = $3, paused = $4, "
                            "updated_ms = $5, baseline_ms = COALESCE($6::bigint, baseline_ms), "
                            "last_slot_ms = CASE WHEN $6::bigint IS NULL THEN last_slot_ms ELSE "
                            "NULL END WHERE id = $1",
                            schedule.id, schedule.name, schedule.description, schedule.paused,
                            schedule.updated_ms, baseline.get())
               .affected_rows() > 0;
  });
}

bool PostgresJobStore::DeleteSchedule(std::string_view id_view) {
  const std::string id(id_view);
  return Transact([&](pqxx::work& tx) {
    return tx.exec_params("DELETE FROM schedules WHERE id = $1", id).affected_rows() > 0;
  });
}

FireOutcome PostgresJobStore::FireSchedule(const FireRequest& request) {
  const ScheduleRun& run = request.run;
  return Transact([&](pqxx::work& tx) {
    // The schedule's row lock serialises instances firing the same schedule: the second one
    // waits here, then sees the slot handled.
    std::optional<ScheduleRecord> schedule = SelectSchedule(tx, "id = $1 FOR UPDATE", run.schedule_id);
    if (!schedule) return FireOutcome::kNoSchedule;
    const bool advances = run.trigger != "manual";
    if (advances && schedule->last_slot_ms && *schedule->last_slot_ms >= run.slot_ms) {
      return FireOutcome::kAlreadyHandled;
    }
    if (!tx.exec_params("SELECT 1 FROM schedule_runs WHERE schedule_id = $1 AND slot_ms = $2 AND "
                        "trigger = $3",
                        run.schedule_id, run.slot_ms, run.trigger)
             .empty()) {
      return FireOutcome::kAlreadyHandled;
    }
    std::string sweep_id, job_id;
    if (request.sweep) {
      InsertSweepRow(tx, *request.sweep, static_cast<int64_t>(request.jobs.size()));
      sweep_id = request.sweep->id;
      for (const NewJob& job : request.jobs) InsertJobRow(tx, job, sweep_id);
    } else if (!request.jobs.empty()) {
      InsertJobRow(tx, request.jobs.front(), "");
      job_id = request.jobs.front().id;
    }
    tx.exec_params("INSERT INTO schedule_runs (schedule_id, slot_ms, trigger, fired_ms, outcome, "
                   "detail, sweep_id, job_id) VALUES ($1, $2, $3, $4, $5, $6, $7, $8)",
                   run.schedule_id, run.slot_ms, run.trigger, run.fired_ms, run.outcome, run.detail,
                   OrNull(sweep_id), OrNull(job_id));
    if (advances) {
      tx.exec_params("UPDATE schedules SET last_slot_ms = $2 WHERE id = $1", run.schedule_id,
                     run.slot_ms);
    }
    // The history keeps the newest `history_limit` runs.
    tx.exec_params("DELETE FROM schedule_runs WHERE schedule_id = $1 AND (slot_ms, trigger) NOT IN "
                   "(SELECT slot_ms, trigger FROM schedule_runs WHERE schedule_id = $1 ORDER BY "
                   "fired_ms DESC, slot_ms DESC LIMIT $2)",
                   run.schedule_id, request.history_limit);
    return FireOutcome::kFired;
  });
}

std::vector<ScheduleRun> PostgresJobStore::ScheduleRuns(std::string_view id_view, int limit) {
  const std::string id(id_view);
  return Transact([&](pqxx::work& tx) {
    std::vector<ScheduleRun> runs;
    for (const pqxx::row& row :
         tx.exec_params("SELECT schedule_id, slot_ms, trigger, fired_ms, outcome, detail, "
                        "sweep_id, job_id FROM schedule_runs WHERE schedule_id = $1 ORDER BY "
                        "fired_ms DESC, slot_ms DESC LIMIT $2",
                        id, limit)) {
      ScheduleRun r;
      r.schedule_id = Text(row[0]);
      r.slot_ms = row[1].as<int64_t>();
      r.trigger = Text(row[2]);
      r.fired_ms = row[3].as<int64_t>();
      r.outcome = Text(row[4]);
      r.detail = Text(row[5]);
      r.sweep_id = Text(row[6]);
      r.job_id = Text(row[7]);
      runs.push_back(std::move(r));
    }
    return runs;
  });
}

}  // namespace dlcc::jobs

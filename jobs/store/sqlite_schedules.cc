// SqliteJobStore: the schedule half (job_store.h). Firing a slot is one transaction: the run
// row (its primary key is the slot), the sweep or job it starts, and last_slot_ms.
#include <sqlite3.h>

#include "jobs/store/internal_sqlite.h"
#include "jobs/store/submission_rule.h"
#include "jobs/store/sqlite_job_store.h"

namespace dlcc::jobs {
namespace {

using namespace internal;

constexpr const char* kScheduleColumns =
    "seq, id, name, description, paused, baseline_ms, last_slot_ms, idempotency_key, created_ms, "
    "updated_ms";

ScheduleRecord ReadSchedule(const Statement& row) {
  ScheduleRecord s;
  s.seq = row.Int(0);
  s.id = row.Text(1);
  s.name = row.Text(2);
  s.description = row.Text(3);
  s.paused = row.Int(4) != 0;
  s.baseline_ms = row.Int(5);
  s.last_slot_ms = row.OptionalInt(6);
  s.idempotency_key = row.Text(7);
  s.created_ms = row.Int(8);
  s.updated_ms = row.Int(9);
  return s;
}

std::optional<ScheduleRecord> SelectSchedule(sqlite3* db, std::string_view where, std::string_view key) {
  Statement select(db, std::string("SELECT ") + kScheduleColumns + " FROM schedules WHERE " + std::string(where));
  select.Bind(1, key);
  if (!select.Step()) return std::nullopt;
  return ReadSchedule(select);
}

}  // namespace

InsertOutcome::Kind SqliteJobStore::InsertSchedule(const ScheduleRecord& schedule, ScheduleRecord* stored) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  const auto insert = [&] {
    Statement(db,
              "INSERT INTO schedules (id, name, description, paused, baseline_ms, idempotency_key, "
              "created_ms, updated_ms) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?7)")
        .Bind(1, schedule.id)
        .Bind(2, schedule.name)
        .Bind(3, schedule.description)
        .Bind(4, schedule.paused ? 1 : 0)
        .Bind(5, schedule.baseline_ms)
        .BindOptionalText(6, schedule.idempotency_key)
        .Bind(7, schedule.created_ms)
        .Run();
    ScheduleRecord record = schedule;
    record.seq = sqlite3_last_insert_rowid(db);
    record.updated_ms = schedule.created_ms;
    return record;
  };
  // A schedule queues no job when stored: no queue limit.
  const InsertOutcome::Kind kind = store_internal::ApplySubmissionRule<ScheduleRecord>(
      schedule.idempotency_key, schedule.description, 0, 0,
      {[&] { return SelectSchedule(db, "idempotency_key = ?1", schedule.idempotency_key); }, {}, insert}, stored);
  if (kind == InsertOutcome::Kind::kCreated) transaction.Commit();
  return kind;
}

std::optional<ScheduleRecord> SqliteJobStore::GetSchedule(std::string_view id) {
  Lease lease(*this);
  return SelectSchedule(lease.db(), "id = ?1", id);
}

std::vector<ScheduleRecord> SqliteJobStore::ListSchedules(std::optional<int64_t> before_seq, int limit) {
  Lease lease(*this);
  Statement select(lease.db(), std::string("SELECT ") + kScheduleColumns +
                                   " FROM schedules WHERE (?1 IS NULL OR seq < ?1) ORDER BY seq DESC LIMIT ?2");
  if (before_seq) select.Bind(1, *before_seq); else select.BindNull(1);
  select.Bind(2, limit);
  std::vector<ScheduleRecord> out;
  while (select.Step()) out.push_back(ReadSchedule(select));
  return out;
}

bool SqliteJobStore::UpdateSchedule(const ScheduleRecord& schedule, std::optional<int64_t> baseline_ms) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  Statement update(db,
                   "UPDATE schedules SET name = ?2, description = ?3, paused = ?4, updated_ms = ?5, "
                   "baseline_ms = COALESCE(?6, baseline_ms), last_slot_ms = CASE WHEN ?6 IS NULL "
                   "THEN last_slot_ms ELSE NULL END WHERE id = ?1");
  update.Bind(1, schedule.id)
      .Bind(2, schedule.name)
      .Bind(3, schedule.description)
      .Bind(4, schedule.paused ? 1 : 0)
      .Bind(5, schedule.updated_ms);
  if (baseline_ms) update.Bind(6, *baseline_ms); else update.BindNull(6);
  update.Run();
  const bool changed = sqlite3_changes(db) > 0;
  transaction.Commit();
  return changed;
}

bool SqliteJobStore::DeleteSchedule(std::string_view id) {
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  Statement(db, "DELETE FROM schedules WHERE id = ?1").Bind(1, id).Run();
  const bool changed = sqlite3_changes(db) > 0;
  transaction.Commit();
  return changed;
}

FireOutcome SqliteJobStore::FireSchedule(const FireRequest& request) {
  const ScheduleRun& run = request.run;
  Lease lease(*this);
  sqlite3* db = lease.db();
  WriteTransaction transaction(db, write_mutex_);
  std::optional<ScheduleRecord> schedule = SelectSchedule(db, "id = ?1", run.schedule_id);
  if (!schedule) return FireOutcome::kNoSchedule;
  const bool advances = run.trigger != "manual";
  if (advances && schedule->last_slot_ms && *schedule->last_slot_ms >= run.slot_ms) {
    return FireOutcome::kAlreadyHandled;
  }
  {
    Statement exists(db, "SELECT 1 FROM schedule_runs WHERE schedule_id = ?1 AND slot_ms = ?2 AND trigger = ?3");
    exists.Bind(1, run.schedule_id).Bind(2, run.slot_ms).Bind(3, run.trigger);
    if (exists.Step()) return FireOutcome::kAlreadyHandled;
  }
  std::string sweep_id, job_id;
  if (request.sweep) {
    InsertSweepRow(db, *request.sweep, static_cast<int64_t>(request.jobs.size()));
    sweep_id = request.sweep->id;
    for (const NewJob& job : request.jobs) InsertJobRow(db, job, sweep_id);
  } else if (!request.jobs.empty()) {
    InsertJobRow(db, request.jobs.front(), "");
    job_id = request.jobs.front().id;
  }
  Statement(db,
            "INSERT INTO schedule_runs (schedule_id, slot_ms, trigger, fired_ms, outcome, detail, "
            "sweep_id, job_id) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)")
      .Bind(1, run.schedule_id)
      .Bind(2, run.slot_ms)
      .Bind(3, run.trigger)
      .Bind(4, run.fired_ms)
      .Bind(5, run.outcome)
      .Bind(6, run.detail)
      .BindOptionalText(7, sweep_id)
      .BindOptionalText(8, job_id)
      .Run();
  if (advances) {
    Statement(db, "UPDATE schedules SET last_slot_ms = ?2 WHERE id = ?1")
        .Bind(1, run.schedule_id)
        .Bind(2, run.slot_ms)
        .Run();
  }
  // The history keeps the newest `history_limit` runs; their sweeps and jobs stay (retention
  // removes those).
  Statement(db,
            "DELETE FROM schedule_runs WHERE schedule_id = ?1 AND rowid NOT IN (SELECT rowid FROM "
            "schedule_runs WHERE schedule_id = ?1 ORDER BY fired_ms DESC, slot_ms DESC LIMIT ?2)")
      .Bind(1, run.schedule_id)
      .Bind(2, request.history_limit)
      .Run();
  transaction.Commit();
  return FireOutcome::kFired;
}

std::vector<ScheduleRun> SqliteJobStore::ScheduleRuns(std::string_view id, int limit) {
  Lease lease(*this);
  Statement select(lease.db(),
                   "SELECT schedule_id, slot_ms, trigger, fired_ms, outcome, detail, sweep_id, "
                   "job_id FROM schedule_runs WHERE schedule_id = ?1 ORDER BY fired_ms DESC, "
                   "slot_ms DESC LIMIT ?2");
  select.Bind(1, id).Bind(2, limit);
  std::vector<ScheduleRun> runs;
  while (select.Step()) {
    ScheduleRun r;
    r.schedule_id = select.Text(0);
    r.slot_ms = select.Int(1);
    r.trigger = select.Text(2);
    r.fired_ms = select.Int(3);
    r.outcome = select.Text(4);
    r.detail = select.Text(5);
    r.sweep_id = select.Text(6);
    r.job_id = select.Text(7);
    runs.push_back(std::move(r));
  }
  return runs;
}

}  // namespace dlcc::jobs

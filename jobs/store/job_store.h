// The durable job store: every accepted job, its attempts, its last progress snapshot and where
// its result files are, the sweeps and the schedules. Three interfaces (JobQueue, SweepStore,
// ScheduleStore) that one JobStore implements, so the daemon runs on the embedded SQLite store
// (sqlite_job_store.h) or, for several instances, on PostgreSQL, unchanged. The rules the
// backends share are written once: submission (submission_rule.h), failure reasons and the
// records of what was just stored (below).
//
// State machine of a job (every transition is one transaction):
//   queued -> running      ClaimNext (attempts + 1, a lease for the claiming instance)
//   running -> succeeded | failed | cancelled   Finish (by the lease holder only)
//   running -> queued      Requeue (shutdown), RecoverInterrupted (a crash; attempts left)
//   running -> failed      RecoverInterrupted (no attempts left)
//   queued -> cancelled    Cancel; a running job only gets cancel_requested, its worker ends it.
//
// Leases: a running job belongs to the instance that claimed it until its lease expires. The
// holder renews its leases (RenewLeases) well before they run out; an instance that dies stops
// renewing, and any instance's RecoverInterrupted(kExpiredLeases) then puts its jobs back in the
// queue. Finish and Requeue check the holder, so a worker that lost its lease (a long pause) can
// never overwrite the outcome of the instance that took the job over.
// Thread-safe: every method may be called from any thread, and (for a shared store) from any
// number of instances, at once.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace dlcc::jobs {

enum class JobStatus { kQueued, kRunning, kSucceeded, kFailed, kCancelled };
inline constexpr JobStatus kAllJobStatuses[] = {JobStatus::kQueued, JobStatus::kRunning,
                                                JobStatus::kSucceeded, JobStatus::kFailed,
                                                JobStatus::kCancelled};
const char* JobStatusName(JobStatus status);  // "queued", "running", ...
std::optional<JobStatus> ParseJobStatus(std::string_view name);
inline bool IsFinished(JobStatus status) {
  return status == JobStatus::kSucceeded || status == JobStatus::kFailed ||
         status == JobStatus::kCancelled;
}

struct JobRecord {
  int64_t seq = 0;            // submission order
  std::string id;
  std::string name;
  std::string sweep_id;       // empty for a single job
  std::string schedule_id;    // the schedule that started it (or its sweep), empty: by hand
  JobStatus status = JobStatus::kQueued;
  int priority = 0;           // higher runs first
  int attempts = 0;
  int max_attempts = 3;
  double time_limit_s = 0;
  bool cancel_requested = false;
  std::string idempotency_key;  // empty when none was given
  std::string description;      // the job JSON as submitted
  std::string error;            // JSON object when failed, else empty
  int64_t created_ms = 0;
  std::optional<int64_t> started_ms, finished_ms;
  std::optional<int> sweep_index;  // position in its sweep
  std::string sweep_values;        // JSON {pointer: value} of its sweep parameters
  std::string lease_owner;         // the instance that claimed it (last), empty when never run
  // Filled by Get and SweepJobs only (not by List or ClaimNext):
  std::string progress;          // last stored snapshot (JSON), empty when none
  std::string result_directory;  // relative to the data directory, empty when no result
  std::string summary;           // JSON, empty when no result (List fills this one too)
};

struct NewJob {
  std::string id;
  std::string name;
  std::string sweep_id;
  std::string schedule_id;  // empty: submitted by hand
  int priority = 0;
  int max_attempts = 3;
  double time_limit_s = 3600;
  std::string idempotency_key;  // empty: none
  std::string description;
  int64_t created_ms = 0;
  std::optional<int> sweep_index;
  std::string sweep_values;
};

struct NewSweep {
  std::string id;
  std::string name;
  std::string description;
  std::string idempotency_key;
  std::string schedule_id;  // empty: submitted by hand
  int64_t created_ms = 0;
};

struct SweepRecord {
  int64_t seq = 0;
  std::string id;
  std::string name;
  std::string description;
  std::string idempotency_key;
  std::string schedule_id;
  int job_count = 0;
  bool cancel_requested = false;
  int64_t created_ms = 0;
  std::map<JobStatus, int64_t> counts;   // its jobs by status
  std::optional<int64_t> finished_ms;    // when its last job finished, once all have
};

struct SweepFilter {
  std::optional<std::string> schedule_id;
  std::optional<int64_t> before_seq;
  int limit = 50;
};

struct SweepPage {
  std::vector<SweepRecord> sweeps;  // newest first
  std::optional<int64_t> next_before_seq;
};

struct InsertOutcome {
  enum class Kind {
    kCreated,    // stored; `job` is the new record
    kExisting,   // the idempotency key was used before with the same description: `job` is it
    kConflict,   // the key was used before with another description: `job` is the original
    kQueueFull,  // `max_queued` jobs are already queued: nothing stored
  };
  Kind kind = Kind::kCreated;
  JobRecord job;
};

struct InsertSweepOutcome {
  InsertOutcome::Kind kind = InsertOutcome::Kind::kCreated;  // as for jobs
  SweepRecord sweep;
};

struct ScheduleRecord {
  int64_t seq = 0;
  std::string id;
  std::string name;
  std::string description;   // JSON
  bool paused = false;
  int64_t baseline_ms = 0;
  std::optional<int64_t> last_slot_ms;
  std::string idempotency_key;
  int64_t created_ms = 0, updated_ms = 0;
};

struct ScheduleRun {
  std::string schedule_id;
  int64_t slot_ms = 0;
  std::string trigger;   // cron, missed, manual
  int64_t fired_ms = 0;
  std::string outcome;   // started, skipped, missed, invalid
  std::string detail;
  std::string sweep_id, job_id;  // what it started, if anything
};

// One slot of a schedule handled in one transaction: the run recorded, the sweep (with its
// jobs) or the job stored, last_slot_ms advanced (cron and missed triggers), old runs beyond
// `history_limit` dropped from the history.
struct FireRequest {
  ScheduleRun run;
  std::optional<NewSweep> sweep;
  std::vector<NewJob> jobs;  // the sweep's jobs, or the one job
  int history_limit = 30;
};
enum class FireOutcome { kFired, kAlreadyHandled, kNoSchedule };

struct JobFilter {
  std::optional<JobStatus> status;
  std::optional<std::string> name;      // exact match
  std::optional<std::string> sweep_id;
  std::optional<std::string> schedule_id;
  std::optional<int64_t> created_from_ms, created_to_ms;  // inclusive, exclusive
  std::optional<int64_t> before_seq;    // page token: only jobs older than this
  int limit = 50;
};

struct JobPage {
  std::vector<JobRecord> jobs;          // newest first
  std::optional<int64_t> next_before_seq;  // set when there may be more
};

struct JobResultRef {
  std::string directory;  // relative to the data directory
  std::string summary;    // JSON
  int64_t bytes = 0;
};

// Errors of the database itself (cannot connect, disk full, corrupt) are thrown as StoreError.
class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Who holds a claimed job, and for how long after each claim or renewal.
struct WorkerLease {
  std::string owner;          // the instance: unique per process start
  int64_t duration_ms = 30000;
};

// The holder's running jobs after a renewal.
struct LeaseRenewal {
  std::vector<std::string> held;              // still this instance's (leases extended)
  std::vector<std::string> cancel_requested;  // of those, the ones a cancel reached
};

enum class RecoveryScope {
  kEveryRunningJob,  // start-up of the only instance: whatever runs was interrupted
  kExpiredLeases,    // any time, with other instances alive: only jobs whose lease ran out
};

// What start-up recovery did with jobs that were running when the process died.
struct RecoveryReport {
  std::vector<std::string> requeued, failed;
};

// Why a job ended without a result: the `code` of the error JSON a failed or cancelled job
// stores (schemas/openapi.yaml, JobError), named in one place for the service and both stores.
enum class FailureReason {
  kCancelled,    // on request (or its sweep was cancelled)
  kTimeLimit,    // ran longer than its time_limit_s
  kUnsolvable,   // the task cannot be solved (problems say why)
  kInvalid,      // a stored job this version no longer decodes
  kInterrupted,  // its process stopped while it ran, on its last attempt
  kStorage,      // the result could not be written
  kInternal,     // the solver failed
};
const char* FailureReasonName(FailureReason reason);  // "cancelled", "time_limit", ...
// The stored error text: {"code": <name>, "message": <message>}.
std::string FailureJson(FailureReason reason, std::string_view message);
// The failures both stores write themselves, in words, once.
std::string CancelledWhileQueued();         // a queued job cancelled
std::string SweepCancelledWhileQueued();    // a queued job of a cancelled sweep
std::string CancelledWhenItsProcessStopped();  // a cancel requested, its process gone
std::string InterruptedOnItsLastAttempt(int attempts, int max_attempts);

// What recovery does with a running job whose process is gone, the same in every backend: back
// in the queue while it has attempts left and no cancel was asked for; otherwise it ends,
// cancelled (a cancel was asked for) or failed (interrupted on its last attempt), with `error`.
struct RecoveryAction {
  bool requeue = false;
  JobStatus status = JobStatus::kQueued;  // when it ends
  std::string error;                      // when it ends
};
RecoveryAction RecoveryFor(int attempts, int max_attempts, bool cancel_requested);

// Every status with a count of 0 (counts by status list all five).
std::map<JobStatus, int64_t> ZeroStatusCounts();
// The record of `job` as stored with `seq` in `sweep_id` (empty: none), before anything ran.
JobRecord NewJobRecord(const NewJob& job, int64_t seq, std::string_view sweep_id);
// The record of `sweep` as stored with `seq` and `job_count` jobs (its counts not yet filled).
SweepRecord NewSweepRecord(const NewSweep& sweep, int64_t seq, int job_count);

// The job queue: submitting, claiming under a lease, finishing, cancelling, recovering, listing
// and retiring jobs.
class JobQueue {
 public:
  virtual ~JobQueue() = default;

  virtual InsertOutcome Insert(const NewJob& job, int64_t max_queued) = 0;
  virtual std::optional<JobRecord> Get(std::string_view id) = 0;
  virtual JobPage List(const JobFilter& filter) = 0;
  // The queued job of highest priority, oldest first, now running under `lease`; none when the
  // queue is empty. Fair between sweeps: see the implementations.
  virtual std::optional<JobRecord> ClaimNext(int64_t now_ms, const WorkerLease& lease) = 0;
  // Extends every lease `lease.owner` holds to now + duration.
  virtual LeaseRenewal RenewLeases(const WorkerLease& lease, int64_t now_ms) = 0;
  virtual void SaveProgress(std::string_view id, std::string_view snapshot, int64_t now_ms) = 0;
  // running -> final status, with the result (succeeded) or an error JSON (failed, cancelled).
  // False when the job was not running under `owner`'s lease (nothing changed).
  virtual bool Finish(std::string_view id, std::string_view owner, JobStatus status,
                      std::string_view error, const std::optional<JobResultRef>& result,
                      int64_t now_ms) = 0;
  // running -> queued. `count_attempt` false gives the attempt back (an orderly shutdown).
  virtual bool Requeue(std::string_view id, std::string_view owner, bool count_attempt,
                       int64_t now_ms) = 0;
  // A queued job is cancelled at once; a running one is marked cancel_requested. Returns the
  // job's status afterwards, none when there is no such job.
  virtual std::optional<JobStatus> Cancel(std::string_view id, int64_t now_ms) = 0;
  // Running jobs whose worker is gone (all of them, or those with an expired lease): requeued
  // while they have attempts left, else failed with the reason.
  virtual RecoveryReport RecoverInterrupted(int64_t now_ms, RecoveryScope scope) = 0;
  virtual std::map<JobStatus, int64_t> CountByStatus() = 0;
  // Finished jobs older than `finished_before_ms`, oldest first, at most `limit`.
  virtual std::vector<JobRecord> FinishedBefore(int64_t finished_before_ms, int limit) = 0;
  virtual bool Delete(std::string_view id) = 0;
  virtual int64_t ResultBytes() = 0;  // total size of stored results
};

// Sweeps: a sweep and its jobs, stored and cancelled as one.
class SweepStore {
 public:
  virtual ~SweepStore() = default;

  // The sweep and all its jobs in one transaction (all or nothing). The jobs' sweep_id is set to
  // the sweep's. Queue-full when the jobs would take the queue beyond `max_queued`.
  virtual InsertSweepOutcome InsertSweep(const NewSweep& sweep, const std::vector<NewJob>& jobs,
                                         int64_t max_queued) = 0;
  virtual std::optional<SweepRecord> GetSweep(std::string_view id) = 0;
  virtual SweepPage ListSweeps(const SweepFilter& filter) = 0;
  // Its jobs by sweep_index, with result directory and summary.
  virtual std::vector<JobRecord> SweepJobs(std::string_view id) = 0;
  // Marks the sweep cancelled and cancels its queued jobs; returns the ids of its running jobs
  // (now cancel_requested), for the caller to stop. None when there is no such sweep.
  virtual std::optional<std::vector<std::string>> CancelSweep(std::string_view id, int64_t now_ms) = 0;
};

// Schedules and their runs: each slot fired exactly once, across instances.
class ScheduleStore {
 public:
  virtual ~ScheduleStore() = default;

  // kCreated, or kExisting / kConflict for a used idempotency key (then `stored` is the original).
  virtual InsertOutcome::Kind InsertSchedule(const ScheduleRecord& schedule, ScheduleRecord* stored) = 0;
  virtual std::optional<ScheduleRecord> GetSchedule(std::string_view id) = 0;
  virtual std::vector<ScheduleRecord> ListSchedules(std::optional<int64_t> before_seq, int limit) = 0;
  // Rewrites name, description and paused; `baseline_ms`, when set, restarts the slot count
  // from there (a changed cron or zone must not fire the slots it would have had).
  virtual bool UpdateSchedule(const ScheduleRecord& schedule, std::optional<int64_t> baseline_ms) = 0;
  virtual bool DeleteSchedule(std::string_view id) = 0;
  // kAlreadyHandled: that slot (schedule, slot, trigger) was handled before, or a later cron
  // slot was; nothing changed.
  virtual FireOutcome FireSchedule(const FireRequest& request) = 0;
  virtual std::vector<ScheduleRun> ScheduleRuns(std::string_view id, int limit) = 0;  // newest first
};

// A store: one database holding the queue, the sweeps and the schedules (SQLite or PostgreSQL),
// each part behind its own interface, with what is said of the store as a whole.
class JobStore : public JobQueue, public SweepStore, public ScheduleStore {
 public:
  ~JobStore() override = default;

  // True when several instances may work this store at once (PostgreSQL); then start-up
  // recovery must wait for leases to expire instead of taking every running job back.
  virtual bool shared() const = 0;
  // Where the data is, for logs ("sqlite:PATH", the URL without its password).
  virtual std::string location() const = 0;
  virtual int schema_version() const = 0;
};

}  // namespace dlcc::jobs

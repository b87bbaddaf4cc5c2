// The scheduler: stores schedules (jobs/schedule/schedule_spec.h) and fires them. Every tick it
// computes, for each active schedule, the cron slots due since the last one it handled (the next
// fire time derives from the stored schedule, never from memory, so restarts change nothing) and
// handles the latest: a run is started, or skipped (`forbid` while the previous run is
// unfinished), or, after downtime longer than the grace period, run once or recorded as missed
// by the missed-run policy. Handling a slot is one store transaction (JobStore::FireSchedule),
// so a slot is never handled twice, even across a crash at that moment.
// Manual triggers ("run now") always start a run.
//
// Clock: `SchedulerOptions::clock_ms` (the system clock by default; tests give a clock they move).
// Ownership: uses the job service (validation, cancellation, the store) and must not outlive it.
// Thread-safe: the HTTP routes call it while its tick thread runs.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "jobs/job_service.h"
#include "jobs/schedule/schedule_spec.h"

namespace dlcc::jobs {

struct SchedulerOptions {
  std::function<int64_t()> clock_ms;  // ms since the epoch; empty: the system clock
  int tick_ms = 500;                  // how often due slots are looked for
  int64_t grace_ms = 60000;           // a slot later than this is "missed" (the daemon was down)
};

class Scheduler {
 public:
  Scheduler(JobService& service, SchedulerOptions options = {});
  ~Scheduler();  // Stop()
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  void Start();  // the tick thread
  void Stop();
  // Handles every schedule's due slot now (the tick thread calls this).
  void Tick();
  int64_t Now() const;
  // Ticks completed (every schedule looked at) since the start: a test that moves the clock
  // waits for two more to know the scheduler has seen the new time.
  int64_t ticks() const { return ticks_.load(); }

  struct Change {
    SubmitResult::Kind kind = SubmitResult::Kind::kInvalid;  // kCreated also for a good PATCH
    ScheduleRecord schedule;
    std::vector<SweepProblem> problems;
  };
  Change Create(std::string_view body, const std::string& idempotency_key);
  // none: no such schedule.
  std::optional<Change> Patch(const std::string& id, std::string_view body);
  bool Delete(const std::string& id);
  std::optional<ScheduleRecord> Get(const std::string& id) { return store_.GetSchedule(id); }
  std::vector<ScheduleRecord> List(std::optional<int64_t> before_seq, int limit) {
    return store_.ListSchedules(before_seq, limit);
  }
  // Starts a run now, whatever the policies say; none: no such schedule.
  std::optional<ScheduleRun> Trigger(const std::string& id);
  std::vector<ScheduleRun> Runs(const std::string& id, int limit) { return store_.ScheduleRuns(id, limit); }

  // The next cron slot after the last one handled (none when paused or never again).
  std::optional<int64_t> NextFireMs(const ScheduleRecord& schedule) const;
  // Per run, oldest first: slot, trigger, outcome, status and the summary's headline numbers
  // (per job: DLCC I, II, refined; min / max / mean of the headline DLCC).
  nlohmann::json Trend(const std::string& id);
  // Whether the run's sweep or job has not finished.
  bool Unfinished(const ScheduleRun& run);

 private:
  std::optional<ScheduleSpec> Decode(const ScheduleRecord& schedule) const;
  // Handles one slot: decides the outcome by the concurrency policy (unless `force`), prepares
  // the target and records it all in one transaction.
  std::optional<ScheduleRun> Fire(const ScheduleRecord& schedule, const ScheduleSpec& spec,
                                  int64_t slot_ms, const std::string& trigger, bool force);
  void Loop();

  JobService& service_;
  JobStore& store_;
  SchedulerOptions options_;
  std::mutex fire_mutex_;  // one slot handled at a time (tick thread and manual triggers)
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::atomic<int64_t> ticks_{0};
  std::thread thread_;
};

}  // namespace dlcc::jobs

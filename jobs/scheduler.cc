#include "jobs/scheduler.h"

#include <algorithm>
#include <chrono>

#include "jobs/time_text.h"

namespace dlcc::jobs {
namespace {

int64_t SystemMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Floor division to whole seconds (slots are whole minutes; instants may be negative in tests).
int64_t FloorSeconds(int64_t ms) { return ms >= 0 ? ms / 1000 : -((-ms + 999) / 1000); }

}  // namespace

Scheduler::Scheduler(JobService& service, SchedulerOptions options)
    : service_(service), store_(service.store()), options_(std::move(options)) {
  if (!options_.clock_ms) options_.clock_ms = SystemMs;
}

Scheduler::~Scheduler() { Stop(); }

int64_t Scheduler::Now() const { return options_.clock_ms(); }

void Scheduler::Start() {
  thread_ = std::thread([this] { Loop(); });
}

void Scheduler::Stop() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void Scheduler::Loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!wake_.wait_for(lock, std::chrono::milliseconds(options_.tick_ms), [this] { return stop_; })) {
    lock.unlock();
    try {
      Tick();
    } catch (const std::exception&) {
      // A store error: the slot was not handled and is handled at a later tick.
    }
    lock.lock();
  }
}

std::optional<ScheduleSpec> Scheduler::Decode(const ScheduleRecord& schedule) const {
  const nlohmann::json description = nlohmann::json::parse(schedule.description, nullptr, false);
  if (description.is_discarded()) return std::nullopt;
  // Limits are checked when the run is prepared; here only the schedule itself matters.
  ScheduleDecodeResult decoded = DecodeSchedule(description, service_.options().max_sweep_jobs);
  if (!decoded.schedule) return std::nullopt;
  return std::move(decoded.schedule);
}

std::optional<int64_t> Scheduler::NextFireMs(const ScheduleRecord& schedule) const {
  if (schedule.paused) return std::nullopt;
  std::optional<ScheduleSpec> spec = Decode(schedule);
  if (!spec) return std::nullopt;
  const int64_t after = std::max(schedule.baseline_ms, schedule.last_slot_ms.value_or(schedule.baseline_ms));
  std::optional<int64_t> next = spec->cron.NextFireUtc(FloorSeconds(after), *spec->time_zone);
  if (!next) return std::nullopt;
  return *next * 1000;
}

void Scheduler::Tick() {
  const int64_t now = Now();
  for (const ScheduleRecord& schedule : store_.ListSchedules(std::nullopt, 100000)) {
    if (schedule.paused) continue;
    std::optional<ScheduleSpec> spec = Decode(schedule);
    if (!spec) continue;
    const int64_t after = std::max(schedule.baseline_ms, schedule.last_slot_ms.value_or(schedule.baseline_ms));
    std::optional<int64_t> slot = spec->cron.NextFireUtc(FloorSeconds(after), *spec->time_zone);
    if (!slot || *slot * 1000 > now) continue;
    // The latest due slot; earlier ones (only after downtime) are folded into its handling.
    for (int k = 0; k < 1000000; ++k) {
      std::optional<int64_t> next = spec->cron.NextFireUtc(*slot, *spec->time_zone);
      if (!next || *next * 1000 > now) break;
      slot = next;
    }
    const int64_t slot_ms = *slot * 1000;
    if (now - slot_ms <= options_.grace_ms) {
      Fire(schedule, *spec, slot_ms, "cron", false);
    } else {
      Fire(schedule, *spec, slot_ms, "missed", false);
    }
  }
  ++ticks_;
}

bool Scheduler::Unfinished(const ScheduleRun& run) {
  if (!run.sweep_id.empty()) {
    std::optional<SweepRecord> sweep = store_.GetSweep(run.sweep_id);
    return sweep && !sweep->finished_ms;
  }
  if (!run.job_id.empty()) {
    std::optional<JobRecord> job = store_.Get(run.job_id);
    return job && !IsFinished(job->status);
  }
  return false;
}

std::optional<ScheduleRun> Scheduler::Fire(const ScheduleRecord& schedule, const ScheduleSpec& spec,
                                           int64_t slot_ms, const std::string& trigger, bool force) {
  const std::lock_guard<std::mutex> lock(fire_mutex_);
  FireRequest request;
  request.history_limit = spec.history_limit;
  ScheduleRun& run = request.run;
  run.schedule_id = schedule.id;
  run.slot_ms = slot_ms;
  run.trigger = trigger;
  run.fired_ms = Now();
  run.outcome = "started";
  if (trigger == "missed" && spec.missed == MissedPolicy::kSkip) {
    run.outcome = "missed";
    run.detail = "the daemon was not running at this slot; the missed-run policy is skip";
  }
  // The previous run that started something.
  std::optional<ScheduleRun> previous;
  for (const ScheduleRun& r : store_.ScheduleRuns(schedule.id, 1000)) {
    if (r.outcome == "started") {
      previous = r;
      break;
    }
  }
  if (run.outcome == "started" && !force && previous && Unfinished(*previous)) {
    const std::string what = !previous->sweep_id.empty() ? "sweep " + previous->sweep_id : "job " + previous->job_id;
    switch (spec.concurrency) {
      case ConcurrencyPolicy::kForbid:
        run.outcome = "skipped";
        run.detail = "the previous run (" + what + ") had not finished; the concurrency policy is forbid";
        break;
      case ConcurrencyPolicy::kReplace:
        if (!previous->sweep_id.empty()) {
          service_.CancelSweep(previous->sweep_id);
        } else {
          service_.Cancel(previous->job_id);
        }
        run.detail = "replaced the unfinished previous run (" + what + "), which was cancelled";
        break;
      case ConcurrencyPolicy::kAllow:
        run.detail = "the previous run (" + what + ") is still running; the concurrency policy is allow";
        break;
    }
  }
  if (run.outcome == "started") {
    PreparedSubmission prepared =
        spec.is_sweep ? service_.PrepareSweep(spec.target, 0, std::nullopt, "", schedule.id)
                      : service_.PrepareJob(spec.target, 0, std::nullopt, schedule.id);
    const int64_t queued = store_.CountByStatus()[JobStatus::kQueued];
    if (!prepared.problems.empty()) {
      run.outcome = "invalid";
      run.detail = SweepProblemsToJson(prepared.problems).dump();
    } else if (queued + static_cast<int64_t>(prepared.jobs.size()) > service_.options().max_queued) {
      run.outcome = "skipped";
      run.detail = "the queue is full (" + std::to_string(queued) + " jobs queued, at most " +
                   std::to_string(service_.options().max_queued) + ")";
    } else {
      if (prepared.sweep) {
        if (prepared.sweep->name.empty()) prepared.sweep->name = spec.name;
        prepared.sweep->name += " @ " + FormatTime(slot_ms);
      }
      if (prepared.sweep) {
        run.sweep_id = prepared.sweep->id;
      } else {
        run.job_id = prepared.jobs.front().id;
      }
      request.sweep = std::move(prepared.sweep);
      request.jobs = std::move(prepared.jobs);
    }
  }
  const FireOutcome outcome = store_.FireSchedule(request);
  if (outcome != FireOutcome::kFired) return std::nullopt;
  if (run.outcome == "started") service_.WakeWorkers();
  return run;
}

Scheduler::Change Scheduler::Create(std::string_view body, const std::string& idempotency_key) {
  Change out;
  ScheduleDecodeResult decoded =
      DecodeScheduleText(body, service_.options().max_sweep_jobs, service_.Limits());
  if (!decoded.schedule) {
    out.problems = std::move(decoded.problems);
    return out;
  }
  ScheduleRecord record;
  record.id = service_.NewId('c');
  record.name = decoded.schedule->name;
  record.description = decoded.schedule->description.dump();
  record.paused = decoded.schedule->paused;
  record.baseline_ms = Now();
  record.idempotency_key = idempotency_key;
  record.created_ms = record.baseline_ms;
  const InsertOutcome::Kind kind = store_.InsertSchedule(record, &out.schedule);
  out.kind = kind == InsertOutcome::Kind::kCreated    ? SubmitResult::Kind::kCreated
             : kind == InsertOutcome::Kind::kExisting ? SubmitResult::Kind::kExisting
                                                      : SubmitResult::Kind::kConflict;
  return out;
}

std::optional<Scheduler::Change> Scheduler::Patch(const std::string& id, std::string_view body) {
  std::optional<ScheduleRecord> current = store_.GetSchedule(id);
  if (!current) return std::nullopt;
  Change out;
  nlohmann::json patch = nlohmann::json::parse(body, nullptr, false);
  if (patch.is_discarded()) {
    out.problems.push_back({{"", "not_json", "the patch is not JSON"}, -1, nullptr});
    return out;
  }
  const nlohmann::json before = nlohmann::json::parse(current->description);
  ScheduleDecodeResult decoded =
      PatchSchedule(before, patch, service_.options().max_sweep_jobs, service_.Limits());
  if (!decoded.schedule) {
    out.problems = std::move(decoded.problems);
    return out;
  }
  ScheduleRecord updated = *current;
  updated.name = decoded.schedule->name;
  updated.description = decoded.schedule->description.dump();
  updated.paused = decoded.schedule->paused;
  updated.updated_ms = Now();
  // A new cron or zone, or a resume, counts slots from now: the slots it would have had before
  // are not due.
  const bool timing_changed = before.value("cron", "") != decoded.schedule->cron_text ||
                              before.value("time_zone", "") != decoded.schedule->time_zone_name ||
                              (current->paused && !updated.paused);
  store_.UpdateSchedule(updated, timing_changed ? std::optional<int64_t>(updated.updated_ms) : std::nullopt);
  out.kind = SubmitResult::Kind::kCreated;
  out.schedule = store_.GetSchedule(id).value_or(updated);
  return out;
}

bool Scheduler::Delete(const std::string& id) { return store_.DeleteSchedule(id); }

std::optional<ScheduleRun> Scheduler::Trigger(const std::string& id) {
  std::optional<ScheduleRecord> schedule = store_.GetSchedule(id);
  if (!schedule) return std::nullopt;
  std::optional<ScheduleSpec> spec = Decode(*schedule);
  if (!spec) return std::nullopt;
  // Manual runs are keyed by their time: two in the same millisecond take the next one.
  const int64_t now = Now();
  for (int64_t slot = now; slot < now + 1000; ++slot) {
    if (std::optional<ScheduleRun> run = Fire(*schedule, *spec, slot, "manual", true)) return run;
  }
  return std::nullopt;
}

nlohmann::json Scheduler::Trend(const std::string& id) {
  std::vector<ScheduleRun> runs = store_.ScheduleRuns(id, 10000);
  std::reverse(runs.begin(), runs.end());
  nlohmann::json out = nlohmann::json::array();
  for (const ScheduleRun& run : runs) {
    nlohmann::json entry = {{"slot_at", FormatTime(run.slot_ms)}, {"fired_at", FormatTime(run.fired_ms)},
                            {"trigger", run.trigger}, {"outcome", run.outcome},
                            {"sweep_id", run.sweep_id.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.sweep_id)},
                            {"job_id", run.job_id.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.job_id)},
                            {"status", nullptr}, {"rows", nlohmann::json::array()},
                            {"headline", {{"min_kg", nullptr}, {"max_kg", nullptr}, {"mean_kg", nullptr}}}};
    nlohmann::json rows = nlohmann::json::array();
    if (!run.sweep_id.empty()) {
      if (std::optional<SweepRecord> sweep = store_.GetSweep(run.sweep_id)) {
        const nlohmann::json summary = service_.SweepSummary(*sweep);
        rows = summary["rows"];
        entry["status"] = sweep->finished_ms ? "finished" : "unfinished";
      }
    } else if (!run.job_id.empty()) {
      if (std::optional<JobRecord> job = store_.Get(run.job_id)) {
        const nlohmann::json summary = job->summary.empty() ? nlohmann::json::object()
                                                            : nlohmann::json::parse(job->summary, nullptr, false);
        rows.push_back({{"job_index", 0}, {"job_id", job->id}, {"status", JobStatusName(job->status)},
                        {"values", nlohmann::json::object()},
                        {"dlcc_given_path_kg", summary.value("dlcc_given_path_kg", nlohmann::json(nullptr))},
                        {"dlcc_optimal_kg", summary.value("dlcc_optimal_kg", nlohmann::json(nullptr))},
                        {"dlcc_refined_kg", summary.value("dlcc_refined_kg", nlohmann::json(nullptr))},
                        {"headline_dlcc_kg", summary.value("headline_dlcc_kg", nlohmann::json(nullptr))}});
        entry["status"] = IsFinished(job->status) ? "finished" : "unfinished";
      }
    }
    double sum = 0, lo = 0, hi = 0;
    int n = 0;
    nlohmann::json compact = nlohmann::json::array();
    for (const auto& row : rows) {
      compact.push_back({{"job_index", row["job_index"]}, {"values", row["values"]}, {"status", row["status"]},
                         {"dlcc_given_path_kg", row["dlcc_given_path_kg"]},
                         {"dlcc_optimal_kg", row["dlcc_optimal_kg"]},
                         {"dlcc_refined_kg", row["dlcc_refined_kg"]},
                         {"headline_dlcc_kg", row["headline_dlcc_kg"]}});
      if (!row["headline_dlcc_kg"].is_number()) continue;
      const double v = row["headline_dlcc_kg"].get<double>();
      lo = n == 0 ? v : std::min(lo, v);
      hi = n == 0 ? v : std::max(hi, v);
      sum += v;
      ++n;
    }
    entry["rows"] = compact;
    if (n > 0) entry["headline"] = {{"min_kg", lo}, {"max_kg", hi}, {"mean_kg", sum / n}};
    out.push_back(std::move(entry));
  }
  return {{"schedule_id", id}, {"runs", out}};
}

}  // namespace dlcc::jobs

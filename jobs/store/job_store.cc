// What every store shares: status names and the record of a job just stored.
#include "jobs/store/job_store.h"

#include <nlohmann/json.hpp>

namespace dlcc::jobs {

const char* JobStatusName(JobStatus status) {
  switch (status) {
    case JobStatus::kQueued:
      return "queued";
    case JobStatus::kRunning:
      return "running";
    case JobStatus::kSucceeded:
      return "succeeded";
    case JobStatus::kFailed:
      return "failed";
    case JobStatus::kCancelled:
      return "cancelled";
  }
  return "failed";
}

std::optional<JobStatus> ParseJobStatus(std::string_view name) {
  for (JobStatus s : kAllJobStatuses) {
    if (name == JobStatusName(s)) return s;
  }
  return std::nullopt;
}

const char* FailureReasonName(FailureReason reason) {
  switch (reason) {
    case FailureReason::kCancelled:
      return "cancelled";
    case FailureReason::kTimeLimit:
      return "time_limit";
    case FailureReason::kUnsolvable:
      return "unsolvable";
    case FailureReason::kInvalid:
      return "invalid";
    case FailureReason::kInterrupted:
      return "interrupted";
    case FailureReason::kStorage:
      return "storage";
    case FailureReason::kInternal:
      return "internal";
  }
  return "internal";
}

std::string FailureJson(FailureReason reason, std::string_view message) {
  return nlohmann::json{{"code", FailureReasonName(reason)}, {"message", message}}.dump();
}

std::string CancelledWhileQueued() { return FailureJson(FailureReason::kCancelled, "cancelled while queued"); }

std::string SweepCancelledWhileQueued() {
  return FailureJson(FailureReason::kCancelled, "its sweep was cancelled while it was queued");
}

std::string CancelledWhenItsProcessStopped() {
  return FailureJson(FailureReason::kCancelled, "cancelled; the process running it stopped before the job did");
}

std::string InterruptedOnItsLastAttempt(int attempts, int max_attempts) {
  return FailureJson(FailureReason::kInterrupted, "the process running it stopped, " + std::to_string(attempts) +
                                                      " of " + std::to_string(max_attempts) + " attempts");
}

RecoveryAction RecoveryFor(int attempts, int max_attempts, bool cancel_requested) {
  RecoveryAction action;
  if (attempts < max_attempts && !cancel_requested) {
    action.requeue = true;
  } else if (cancel_requested) {
    action.status = JobStatus::kCancelled;
    action.error = CancelledWhenItsProcessStopped();
  } else {
    action.status = JobStatus::kFailed;
    action.error = InterruptedOnItsLastAttempt(attempts, max_attempts);
  }
  return action;
}

std::map<JobStatus, int64_t> ZeroStatusCounts() {
  std::map<JobStatus, int64_t> counts;
  for (JobStatus s : kAllJobStatuses) counts[s] = 0;
  return counts;
}

JobRecord NewJobRecord(const NewJob& job, int64_t seq, std::string_view sweep_id) {
  JobRecord record;
  record.seq = seq;
  record.id = job.id;
  record.name = job.name;
  record.sweep_id = std::string(sweep_id);
  record.schedule_id = job.schedule_id;
  record.priority = job.priority;
  record.max_attempts = job.max_attempts;
  record.time_limit_s = job.time_limit_s;
  record.idempotency_key = job.idempotency_key;
  record.description = job.description;
  record.created_ms = job.created_ms;
  record.sweep_index = job.sweep_index;
  record.sweep_values = job.sweep_values;
  return record;
}

SweepRecord NewSweepRecord(const NewSweep& sweep, int64_t seq, int job_count) {
  SweepRecord record;
  record.seq = seq;
  record.id = sweep.id;
  record.name = sweep.name;
  record.description = sweep.description;
  record.idempotency_key = sweep.idempotency_key;
  record.schedule_id = sweep.schedule_id;
  record.job_count = job_count;
  record.created_ms = sweep.created_ms;
  return record;
}

}  // namespace dlcc::jobs

// The rule every store applies when something is submitted (a job, a sweep with its jobs, a
// schedule), written once for both backends. Each backend runs it inside its own write
// transaction and supplies the three steps in its own SQL:
//
//   1. a reused idempotency key gives back what was stored under it: kExisting when the
//      description is the same (a retry), kConflict when it is another;
//   2. a queue that cannot take `adding` more queued jobs (queued + adding > max_queued) takes
//      none: kQueueFull, nothing stored (schedules queue nothing and skip this);
//   3. otherwise the record is inserted: kCreated.
//
// Nothing is written unless the outcome is kCreated, so a backend may commit either way.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "jobs/store/job_store.h"

namespace dlcc::jobs::store_internal {

template <class Record>
struct SubmissionSteps {
  // What is stored under the submission's idempotency key (called only for a non-empty key).
  std::function<std::optional<Record>()> stored_under_key;
  // How many jobs are queued now; empty when no queue limit applies.
  std::function<int64_t()> queued;
  // Inserts the submission and returns its stored record.
  std::function<Record()> insert;
};

template <class Record>
InsertOutcome::Kind ApplySubmissionRule(const std::string& idempotency_key, const std::string& description,
                                        int64_t adding, int64_t max_queued,
                                        const SubmissionSteps<Record>& steps, Record* record) {
  if (!idempotency_key.empty()) {
    if (std::optional<Record> existing = steps.stored_under_key()) {
      const bool same = existing->description == description;
      *record = std::move(*existing);
      return same ? InsertOutcome::Kind::kExisting : InsertOutcome::Kind::kConflict;
    }
  }
  if (steps.queued && steps.queued() + adding > max_queued) return InsertOutcome::Kind::kQueueFull;
  *record = steps.insert();
  return InsertOutcome::Kind::kCreated;
}

}  // namespace dlcc::jobs::store_internal

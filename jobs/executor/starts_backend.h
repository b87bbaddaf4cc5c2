// Where a job's optimal-study starts run, as JobService sees it: on this daemon's worker pool
// (LocalStarts) or elsewhere (SlurmExecutor, slurm_executor.h: one Slurm array task per start).
// JobService names only this interface; the daemon's configuration picks the backend.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "engine/study/optimal_study.h"

namespace dlcc::jobs {

// What a backend knows of the job whose starts it runs.
struct StartsContext {
  std::string job_id;
  nlohmann::json description;  // the job as submitted
  int max_tries = 3;           // per start
  // Asked on a stop: true leaves the starts running for a later run of the job to re-attach to
  // (shutdown); false cancels them (cancel, time limit).
  std::function<bool()> keep_tasks_on_stop;
  std::function<void(std::string_view level, std::string_view message)> log;
};

class StartsBackend {
 public:
  virtual ~StartsBackend() = default;
  // "local" or "slurm": what GET /v1/capabilities reports.
  virtual const char* name() const = 0;
  // The starts of one job, for RunJob: empty (engine::RemoteStarts{}) runs them on the worker
  // pool. May throw std::runtime_error when the backend refuses the job.
  virtual engine::RemoteStarts StartsFor(StartsContext context) const = 0;
};

// The starts run here, as tasks of the job's worker pool.
class LocalStarts final : public StartsBackend {
 public:
  const char* name() const override { return "local"; }
  engine::RemoteStarts StartsFor(StartsContext) const override { return {}; }
};

}  // namespace dlcc::jobs

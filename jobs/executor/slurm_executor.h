// Hands a job's optimal-study starts to a Slurm cluster: one job array per job, one array task
// per start, each running `dlcc worker` (worker.h) on the job's spec in a shared directory. The
// daemon keeps everything else (given path, agreement, verification, refinement, Ipopt), so the
// result equals the local executor's.
//
// Spool layout, <shared_dir>/<job id>/:
//   spec.json        the worker spec (job + m_l guess), written before anything is submitted
//   start.sh         the batch script: exec WORKER worker --spec ... --start $SLURM_ARRAY_TASK_ID
//   tasks.json       per start: the Slurm job it runs as (array id, index) and its tries so far
//   start-K.json     start K's outcome, written atomically by the worker
//   start-K.progress.json  its latest ILP iteration while it runs (live progress)
//   slurm-A_K.out    the task's log
// State comes from squeue (`-t all`, so finished tasks are seen until MinJobAge purges them;
// sacct needs slurmdbd). A task that ends without its file (failed, cancelled by someone else,
// node failure, time limit, or purged from squeue) is submitted again on its own, up to the
// job's attempt limit. A stop for cancel or a time limit scancels the job's arrays; a stop for a
// shutdown leaves them running, and the next run of the job (after a restart, on any instance)
// finds spec.json and tasks.json and re-attaches instead of submitting again.
// Every command is run with an argument vector; job ids are ours, the rest is configuration.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/study/optimal_study.h"
#include "jobs/executor/starts_backend.h"

namespace dlcc::jobs {

struct SlurmOptions {
  std::filesystem::path shared_dir;  // the same path on this host and on every compute node
  std::string worker_command;        // the dlcc program on the compute nodes
  std::string partition;             // empty: the cluster's default
  double poll_s = 2;                 // squeue interval
  std::vector<std::string> sbatch_args;  // more sbatch options, e.g. "--account=lab"
};

class SlurmExecutor final : public StartsBackend {
 public:
  explicit SlurmExecutor(SlurmOptions options);

  // Why Slurm cannot be used (no squeue on PATH, no controller, no shared directory), or none.
  std::optional<std::string> Check() const;

  const char* name() const override { return "slurm"; }
  // The starts of one job, for RunJob (engine::RemoteStarts). Throws std::runtime_error when
  // Slurm refuses the submission.
  engine::RemoteStarts StartsFor(StartsContext context) const override;

  const SlurmOptions& options() const { return options_; }

 private:
  SlurmOptions options_;
};

}  // namespace dlcc::jobs

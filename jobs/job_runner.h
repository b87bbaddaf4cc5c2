// Running one decoded job from start to end: the given-path DLCC, then (when asked) the optimal
// study with its verification, refinement and Ipopt cross-check, and the documents a user reads
// (result.json and the CSV series). The one place that knows the order of a job's stages; both
// `dlcc solve` and the daemon's workers call it, so they give the same result for the same job.
// Thread-safe: no shared state; the Job is read only. Runs on the calling thread, with the
// optimal study's starts on the executor given.
#pragma once

#include <functional>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/ilp/ilp.h"
#include "engine/study/optimal_study.h"
#include "jobs/job.h"
#include "jobs/problems.h"

namespace dlcc::jobs {

// A file of a job's results beside result.json, e.g. "given_path_series.csv".
struct JobFile {
  std::string name;
  std::string content;
};

struct JobRun {
  enum class Outcome {
    kSucceeded,  // result and files are set
    kInvalid,    // the job is well formed but cannot be solved as given (problems say why,
                 // e.g. the path is out of the robot's reach)
    kCancelled,  // a stop was requested; nothing is kept
  };
  Outcome outcome = Outcome::kSucceeded;
  std::vector<Problem> problems;
  nlohmann::json result;
  std::vector<JobFile> files;
};

// Live progress of a job. Callbacks may come from several threads at once; either may be empty.
struct JobObserver {
  // "given_path", then the study's phases ("starts", "verification", "refinement", "crosscheck").
  std::function<void(std::string_view)> phase;
  // (start index or engine::kRefinementStart, the ILP's iteration record).
  std::function<void(int, const engine::IlpIteration&)> iteration;
};

// The optimal study's starts run on `executor`, or by `backends.starts` when it is set (a batch
// system; jobs/executor/slurm_executor.h); its Ipopt solves here, or by `backends.crosscheck`
// (a child process each; jobs/executor/crosscheck_process.h).
JobRun RunJob(const Job& job, const engine::Executor& executor, std::stop_token stop = {},
              const JobObserver& observer = {}, const engine::StudyBackends& backends = {});

}  // namespace dlcc::jobs

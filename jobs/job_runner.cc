#include "jobs/job_runner.h"

#include <chrono>
#include <cmath>
#include <optional>

#include "engine/given_path/given_path.h"
#include "jobs/result_json.h"

namespace dlcc::jobs {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

JobRun RunJob(const Job& job, const engine::Executor& executor, std::stop_token stop,
              const JobObserver& observer, const engine::StudyBackends& backends) {
  JobRun run;
  if (observer.phase) observer.phase("given_path");
  const auto start = std::chrono::steady_clock::now();
  const engine::GivenPathResult given =
      engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  Timings timings;
  timings.given_path_s = SecondsSince(start);
  if (given.status == engine::GivenPathResult::Status::kPathFailed) {
    run.outcome = JobRun::Outcome::kInvalid;
    run.problems.push_back({"/task/path", "unreachable", given.message});
    return run;
  }
  if (stop.stop_requested()) {
    run.outcome = JobRun::Outcome::kCancelled;
    return run;
  }
  std::optional<engine::OptimalStudyResult> optimal;
  if (job.optimal_enabled) {
    const auto optimal_start = std::chrono::steady_clock::now();
    const double guess = std::isfinite(given.dlcc_kg) ? given.dlcc_kg : 0.0;
    engine::StudyObserver study_observer;
    if (observer.phase) {
      study_observer.phase = [&observer](engine::StudyPhase phase) {
        observer.phase(engine::StudyPhaseName(phase));
      };
    }
    study_observer.iteration = observer.iteration;
    optimal = engine::RunOptimalStudy(job.model, job.task, job.constraints, job.optimal, guess,
                                      executor, stop, study_observer, backends);
    timings.optimal_s = SecondsSince(optimal_start);
    // A stopped study holds only what had finished: not a result anyone asked for.
    if (stop.stop_requested()) {
      run.outcome = JobRun::Outcome::kCancelled;
      return run;
    }
  }
  const engine::OptimalStudyResult* study = optimal ? &*optimal : nullptr;
  const auto documents_start = std::chrono::steady_clock::now();
  run.result = ResultToJson(job, given, study, timings);
  run.files.push_back({"given_path_series.csv", GivenPathSeriesCsv(job, given)});
  if (study != nullptr) {
    if (study->best >= 0) {
      run.files.push_back({"optimal_trajectory.csv", TrajectoryCsv(job, study->starts[study->best].result.trajectory)});
    }
    if (study->refined) run.files.push_back({"refined_trajectory.csv", TrajectoryCsv(job, study->refined->result.trajectory)});
    run.files.push_back({"optimal_history.csv", OptimalHistoryCsv(*study)});
  }
  // Known only now, so set after the fact: the result document, and every CSV file.
  run.result["timings"]["documents_s"] = SecondsSince(documents_start);
  run.result["timings"]["total_s"] = SecondsSince(start);
  return run;
}

}  // namespace dlcc::jobs

// The files a remote start passes between dlccd and `dlcc worker` (jobs/executor/slurm.h):
//   spec   "dlcc.worker-spec/1": the job as submitted and the study's m_l guess; one per job.
//   start  "dlcc.start/1": one start's outcome, everything SolveStudyStart returns, numbers
//          written so they read back bit for bit (the aggregate equals a local run's).
//   progress  "dlcc.start-progress/1": the start's latest ILP iteration, rewritten as it runs,
//          so the daemon can show live progress of a start running elsewhere.
// Files are written atomically (a temporary beside it, then rename), so a reader never sees
// half a file, even when the writer's node dies.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/study/optimal_study.h"

namespace dlcc::jobs {

struct WorkerSpec {
  nlohmann::json job;     // the description as submitted (decoded again by the worker)
  double m_l_guess = 0.0;
};

nlohmann::json WorkerSpecToJson(const WorkerSpec& spec);
// None (and *error set) when the document is not a worker spec.
std::optional<WorkerSpec> WorkerSpecFromJson(const nlohmann::json& value, std::string* error);

// A number that reads back bit for bit: finite ones as JSON numbers, the others as "nan",
// "inf", "-inf". ReadExactNumber throws on anything else.
nlohmann::json ExactNumber(double x);
double ReadExactNumber(const nlohmann::json& value);
// {duration_s, m_l, q, qd, tau}, every number exact. TrajectoryFromJson throws on a malformed one.
nlohmann::json TrajectoryToJson(const engine::DiscreteTrajectory& trajectory);
engine::DiscreteTrajectory TrajectoryFromJson(const nlohmann::json& value);

nlohmann::json StartOutcomeToJson(const engine::StartOutcome& outcome);
// The start's spec is not in the file (it is the job's); the caller sets it.
std::optional<engine::StartOutcome> StartOutcomeFromJson(const nlohmann::json& value,
                                                         std::string* error);

nlohmann::json IterationToJson(const engine::IlpIteration& iteration);
std::optional<engine::IlpIteration> IterationFromJson(const nlohmann::json& value);

// Writes `text` to `path` atomically; false (and *error) when it cannot.
bool WriteFileAtomically(const std::filesystem::path& path, const std::string& text,
                         std::string* error);
// The JSON in `path`, none when missing or unreadable (*error says which).
std::optional<nlohmann::json> ReadJsonFile(const std::filesystem::path& path, std::string* error);

}  // namespace dlcc::jobs

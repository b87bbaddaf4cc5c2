#include "jobs/executor/worker.h"

#include "jobs/executor/start_file.h"
#include "jobs/job.h"

namespace dlcc::jobs {

int RunWorkerStart(const std::filesystem::path& spec_path, int index,
                   const std::filesystem::path& out, std::ostream& log) {
  std::string error;
  const std::optional<nlohmann::json> document = ReadJsonFile(spec_path, &error);
  std::optional<WorkerSpec> spec;
  if (document) spec = WorkerSpecFromJson(*document, &error);
  if (!spec) {
    log << "dlcc worker: " << error << "\n";
    return 2;
  }
  const DecodeResult decoded = DecodeJob(spec->job);
  if (!decoded.job) {
    log << "dlcc worker: the job in " << spec_path.string() << " does not decode: "
        << ProblemsToJson(decoded.problems).dump() << "\n";
    return 2;
  }
  const Job& job = *decoded.job;
  if (index < 0 || static_cast<size_t>(index) >= job.optimal.starts.size()) {
    log << "dlcc worker: --start " << index << " is not a start of this job (it has "
        << job.optimal.starts.size() << ")\n";
    return 2;
  }
  // Live progress for the daemon: the latest iteration, beside the outcome file.
  std::filesystem::path progress_path = out;
  progress_path.replace_extension(".progress.json");
  auto progress = [&progress_path](const engine::IlpIteration& it) {
    std::string ignored;
    WriteFileAtomically(progress_path, IterationToJson(it).dump() + "\n", &ignored);
  };
  const engine::StartOutcome outcome =
      engine::SolveStudyStart(job.model, job.task, job.constraints, job.optimal, spec->m_l_guess,
                              static_cast<size_t>(index), {}, progress);
  if (!WriteFileAtomically(out, StartOutcomeToJson(outcome).dump() + "\n", &error)) {
    log << "dlcc worker: " << error << "\n";
    return 1;
  }
  log << "dlcc worker: start " << index << " (" << outcome.spec.label << ") "
      << engine::ToString(outcome.result.status) << " after " << outcome.result.iterations
      << " iterations, m_l " << outcome.result.trajectory.m_l << " kg\n";
  return 0;
}

}  // namespace dlcc::jobs

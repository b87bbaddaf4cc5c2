// `dlcc worker`: one start of a job's optimal study, on whatever machine runs it (a Slurm
// compute node). Reads the job's worker spec, solves start `index` exactly as a local run would
// (engine::SolveStudyStart), writes its outcome file atomically (start_file.h).
#pragma once

#include <filesystem>
#include <ostream>

namespace dlcc::jobs {

// Exit codes: 0 written; 2 the spec is unreadable or `index` is not one of its starts (retrying
// cannot help); 1 the outcome could not be written.
int RunWorkerStart(const std::filesystem::path& spec, int index, const std::filesystem::path& out,
                   std::ostream& log);

}  // namespace dlcc::jobs

#include "clients/cli/solve_command.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "engine/study/optimal_study.h"
#include "jobs/job.h"
#include "jobs/job_runner.h"

namespace dlcc::cli {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitInternal = 1;
constexpr int kExitInvalid = 2;

void PrintProblems(const std::vector<jobs::Problem>& problems) {
  // The same problem type as dlccd's 4xx answers (server/views.cc).
  nlohmann::json report = {{"type", "https://dlcc.dev/problems/invalid-job"},
                           {"title", "the job description is invalid"},
                           {"problems", jobs::ProblemsToJson(problems)}};
  // A message may quote the job's own bytes (a parse error at invalid UTF-8): replaced by U+FFFD,
  // as dlccd does, rather than failing to print the problem.
  std::cerr << report.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
}

bool WriteFile(const std::filesystem::path& path, const std::string& text) {
  // Write to a temporary name, then rename, so a reader never sees half a file.
  const std::filesystem::path temporary = path.string() + ".tmp";
  {
    std::ofstream file(temporary, std::ios::binary);
    file << text;
    if (!file.good()) return false;
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  return !error;
}

}  // namespace

int RunSolve(const SolveOptions& options) {
  std::string text;
  if (options.job_path == "-") {
    std::ostringstream buffer;
    buffer << std::cin.rdbuf();
    text = buffer.str();
  } else {
    std::ifstream file(options.job_path, std::ios::binary);
    if (!file) {
      std::cerr << "dlcc solve: cannot open " << options.job_path << "\n";
      return kExitInvalid;
    }
    std::ostringstream buffer;
    buffer << file.rdbuf();
    text = buffer.str();
  }
  jobs::DecodeResult decoded = jobs::DecodeJobText(text);
  if (!decoded.job) {
    PrintProblems(decoded.problems);
    return kExitInvalid;
  }
  const jobs::Job& job = *decoded.job;
  jobs::JobRun run = jobs::RunJob(job, engine::ThreadExecutor(job.threads));
  if (run.outcome == jobs::JobRun::Outcome::kInvalid) {
    PrintProblems(run.problems);
    return kExitInvalid;
  }
  nlohmann::json& result = run.result;
  if (options.out_dir) {
    const std::filesystem::path dir(*options.out_dir);
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    bool written = !error && WriteFile(dir / "result.json", result.dump(2) + "\n");
    for (const jobs::JobFile& file : run.files) {
      written = written && WriteFile(dir / file.name, file.content);
    }
    if (!written) {
      std::cerr << "dlcc solve: cannot write into " << dir << "\n";
      return kExitInternal;
    }
  }
  if (!options.with_series) {
    result["given_path"].erase("series");
    if (result.contains("optimal")) result["optimal"].erase("trajectory");
    if (result.contains("refined")) result["refined"].erase("trajectory");
  }
  std::cout << result.dump(2) << "\n";
  return kExitOk;
}

}  // namespace dlcc::cli

// `dlcc solve`: decode a job file, run it locally, print or write the result.
// Exit codes: 0 solved, 2 the job is invalid (problem list as JSON on stderr), 1 internal error.
#pragma once

#include <optional>
#include <string>

namespace dlcc::cli {

struct SolveOptions {
  std::string job_path;                  // "-" reads standard input
  std::optional<std::string> out_dir;    // writes result.json and CSV series there
  bool with_series = true;               // false: leave given_path.series out of stdout
};

int RunSolve(const SolveOptions& options);

}  // namespace dlcc::cli

// How a solver's call ended, in one shape on every solver's result: a termination code from that
// solver's own status enum and a sentence for people.
//
//   struct IlpResult : Outcome<IlpStatus, IlpStatus::kLpFailure> { ... };
//   if (result.status != IlpStatus::kConverged) std::cerr << ToString(result.status) << ": " << result.message;
//
// The results that use it: LpSolution (LpStatus), IkResult (IkStatus), GivenPathResult
// (GivenPathStatus), IlpResult (IlpStatus), VerifyResult (VerifyStatus) and IpoptResult
// (IpoptStatus). Each status enum has a `const char* ToString(Status)` next to it, giving the word
// results and the HTTP API print ("converged", "iteration_limit", ...); a status that crosses a
// process boundary (the Slurm start files, the Ipopt cross-check's child process) crosses as that
// word and is read back by ParseStatus. `kInitial` is what a result says before its solver
// filled it in: always a failure, so that a path that forgets to set the status cannot report
// success.
//
// `message` is one or more whole sentences ending with a full stop, or empty where a solver owes
// none (an LP or an inverse kinematics solve that succeeded: they run thousands of times per job,
// and only a failure is ever shown).
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace dlcc::engine {

template <typename Status, Status kInitial>
struct Outcome {
  Status status = kInitial;
  std::string message;
};

// The status whose ToString is `word`, nullopt when none is. Every status enum here runs from 0
// without gaps, and its ToString gives "?" for a value past its last enumerator.
template <typename Status>
std::optional<Status> ParseStatus(std::string_view word) {
  for (int k = 0;; ++k) {
    const std::string_view name = ToString(static_cast<Status>(k));
    if (name == "?") return std::nullopt;
    if (name == word) return static_cast<Status>(k);
  }
}

}  // namespace dlcc::engine

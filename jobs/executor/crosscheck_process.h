// The Ipopt cross-check in a child process: each solve (cold, warm) of a daemon's job runs in a
// process of its own, so that two workers' cross-checks run at the same time (Ipopt 3.11 with
// MUMPS is not thread-safe: in one process every solve waits for one lock) and a crash inside
// Ipopt or MUMPS ends that solve, reported as a failed cross-check, not the daemon.
//
// The child is the daemon's own program started as `dlccd --crosscheck-child`, once per study
// (the cold and the warm solve share it and its start-up). It reads one request on standard
// input, "dlcc.crosscheck-request/1": {job: the description as submitted, starts: the initial
// trajectories, every number exact}; decodes the job exactly as the daemon did; solves
// engine::SolveStudyCrosscheck from each start in turn; writes "dlcc.crosscheck/1", {solves:
// [{result: the IpoptResult, trajectory included, every number exact; wall_s}]}, on standard
// output and exits 0. So the results are bit for bit the ones in-process solves give
// (tests/server: every shipped example equals `dlcc solve`). Exit 2: the request is not one
// (nothing can be retried).
#pragma once

#include <istream>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/nlp/ipopt_crosscheck.h"
#include "engine/study/optimal_study.h"

namespace dlcc::jobs {

// The flag that makes the daemon's program a cross-check child.
inline constexpr const char* kCrosscheckChildFlag = "--crosscheck-child";

// One solve's result {status, converged, dlcc_kg, iterations, time_s, trajectory, message}.
nlohmann::json IpoptResultToJson(const engine::IpoptResult& result);
// None (and *error) when `value` is not one.
std::optional<engine::IpoptResult> IpoptResultFromJson(const nlohmann::json& value, std::string* error);
// The child's answer, "dlcc.crosscheck/1"; none (and *error) when `value` is not one.
nlohmann::json AnswerToJson(const std::vector<engine::RemoteSolve>& solves);
std::optional<std::vector<engine::RemoteSolve>> AnswerFromJson(const nlohmann::json& value, std::string* error);

// The daemon's side: a RemoteCrosscheck that starts `program` (an absolute path; the daemon
// passes its own, /proc/self/exe) with kCrosscheckChildFlag for each study's solves. A stop
// request kills the child (SIGKILL) within about 50 ms and gives every solve status
// "cancelled"; a child that outlives `wall_limit_s` likewise, status "time_limit". A child that
// dies or answers nonsense gives every solve status "failed" with a message saying how (the
// signal, the exit code, its last words).
engine::RemoteCrosscheck CrosscheckInChildProcess(std::string program, nlohmann::json job_description,
                                                  double wall_limit_s);

// The child's side, what `dlccd --crosscheck-child` runs. Returns the exit code.
int RunCrosscheckChild(std::istream& in, std::ostream& out, std::ostream& log);

}  // namespace dlcc::jobs

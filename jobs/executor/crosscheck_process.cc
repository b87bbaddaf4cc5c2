#include "jobs/executor/crosscheck_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <iterator>
#include <sstream>
#include <utility>

#include "jobs/executor/start_file.h"
#include "jobs/job.h"

extern char** environ;

namespace dlcc::jobs {
namespace {

constexpr const char* kRequestSchema = "dlcc.crosscheck-request/1";
constexpr const char* kCrosscheckSchema = "dlcc.crosscheck/1";
constexpr int kPollMs = 50;             // how often a waiting parent looks at the stop token
constexpr size_t kLastWordsBytes = 2000;  // of a failed child's standard error, in its message

engine::IpoptResult Failed(engine::IpoptStatus status, std::string message) {
  engine::IpoptResult result;
  result.status = status;
  result.message = std::move(message);
  return result;
}

// What a child process's wait status says, as a clause: "exited with code 3", "was killed by
// signal 11 (Segmentation fault)".
std::string HowItEnded(int wait_status) {
  if (WIFEXITED(wait_status)) return "exited with code " + std::to_string(WEXITSTATUS(wait_status));
  if (WIFSIGNALED(wait_status)) {
    const int signal = WTERMSIG(wait_status);
    return "was killed by signal " + std::to_string(signal) + " (" + strsignal(signal) + ")";
  }
  return "ended with wait status " + std::to_string(wait_status);
}

std::string Tail(const std::string& text) {
  return text.size() <= kLastWordsBytes ? text : "..." + text.substr(text.size() - kLastWordsBytes);
}

// One child: started, fed the request, read to its end, reaped. Every descriptor closed on every
// path.
class ChildSolve {
 public:
  ChildSolve(const std::string& program, std::string request) : request_(std::move(request)) {
    int in[2] = {-1, -1}, out[2] = {-1, -1}, err[2] = {-1, -1};
    if (pipe2(in, O_CLOEXEC) != 0 || pipe2(out, O_CLOEXEC) != 0 || pipe2(err, O_CLOEXEC) != 0) {
      start_error_ = std::string("pipe: ") + std::strerror(errno);
      for (int fd : {in[0], in[1], out[0], out[1], err[0], err[1]}) {
        if (fd >= 0) close(fd);
      }
      return;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, in[0], 0);
    posix_spawn_file_actions_adddup2(&actions, out[1], 1);
    posix_spawn_file_actions_adddup2(&actions, err[1], 2);
    std::string flag = kCrosscheckChildFlag;
    std::string path = program;
    char* argv[] = {path.data(), flag.data(), nullptr};
    const int spawned = posix_spawn(&pid_, path.c_str(), &actions, nullptr, argv, environ);
    posix_spawn_file_actions_destroy(&actions);
    close(in[0]);
    close(out[1]);
    close(err[1]);
    to_child_ = in[1];
    from_child_ = out[0];
    child_errors_ = err[0];
    fcntl(to_child_, F_SETFL, O_NONBLOCK);
    if (spawned != 0) {
      pid_ = -1;
      start_error_ = program + ": " + std::strerror(spawned);
    }
  }

  ~ChildSolve() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      Reap();
    }
    for (int fd : {to_child_, from_child_, child_errors_}) {
      if (fd >= 0) close(fd);
    }
  }
  ChildSolve(const ChildSolve&) = delete;
  ChildSolve& operator=(const ChildSolve&) = delete;

  // Every solve's result, in order; when the child gives none (or the wrong number), every
  // solve gets the one failure that says why.
  std::vector<engine::RemoteSolve> Run(std::stop_token stop, double wall_limit_s, size_t solves) {
    engine::IpoptResult failure;
    std::optional<std::vector<engine::RemoteSolve>> answer = RunOnce(stop, wall_limit_s, &failure);
    if (answer && answer->size() == solves) return *answer;
    if (answer) {
      failure = Failed(engine::IpoptStatus::kFailed, "The Ipopt cross-check process answered " + std::to_string(answer->size()) +
                                     " solves, not " + std::to_string(solves) + ".");
    }
    return std::vector<engine::RemoteSolve>(solves, engine::RemoteSolve{failure, 0.0});
  }

 private:
  // The child's answer, or none with *failure set.
  std::optional<std::vector<engine::RemoteSolve>> RunOnce(std::stop_token stop, double wall_limit_s,
                                                          engine::IpoptResult* failure) {
    if (!start_error_.empty()) {
      *failure = Failed(engine::IpoptStatus::kFailed, "The Ipopt cross-check process could not start: " + start_error_ + ".");
      return std::nullopt;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wall_limit_s);
    size_t written = 0;
    while (from_child_ >= 0 || child_errors_ >= 0) {
      if (stop.stop_requested()) {
        *failure = Failed(engine::IpoptStatus::kCancelled, "Ipopt was stopped: the solve was cancelled.");
        return std::nullopt;
      }
      if (std::chrono::steady_clock::now() > deadline) {
        std::ostringstream message;
        message << "The Ipopt cross-check process ran longer than " << wall_limit_s << " s and was stopped.";
        *failure = Failed(engine::IpoptStatus::kTimeLimit, message.str());
        return std::nullopt;
      }
      pollfd fds[3] = {{from_child_, POLLIN, 0}, {child_errors_, POLLIN, 0}, {to_child_, POLLOUT, 0}};
      if (poll(fds, 3, kPollMs) < 0 && errno != EINTR) break;
      if (to_child_ >= 0 && (fds[2].revents & (POLLOUT | POLLERR | POLLHUP)) != 0) {
        const ssize_t n = write(to_child_, request_.data() + written, request_.size() - written);
        if (n > 0) written += static_cast<size_t>(n);
        if ((n < 0 && errno != EAGAIN && errno != EINTR) || written == request_.size()) {
          close(to_child_);  // end of the request (or a child that stopped reading)
          to_child_ = -1;
        }
      }
      Drain(fds[0], &from_child_, &answer_);
      Drain(fds[1], &child_errors_, &errors_);
    }
    const int status = Reap();
    const nlohmann::json document = nlohmann::json::parse(answer_, nullptr, false);
    std::string why;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && !document.is_discarded()) {
      if (std::optional<std::vector<engine::RemoteSolve>> solves = AnswerFromJson(document, &why)) return solves;
    }
    std::string message = "The Ipopt cross-check process " + HowItEnded(status) + " without a result";
    if (!why.empty()) message += " (" + why + ")";
    message += "; the cross-check is missing, the ILP's result stands.";
    if (!errors_.empty()) message += " Its last output: " + Tail(errors_);
    *failure = Failed(engine::IpoptStatus::kFailed, message);
    return std::nullopt;
  }

  static void Drain(const pollfd& fd, int* descriptor, std::string* sink) {
    if (*descriptor < 0 || (fd.revents & (POLLIN | POLLHUP | POLLERR)) == 0) return;
    char buffer[65536];
    const ssize_t n = read(*descriptor, buffer, sizeof buffer);
    if (n > 0) {
      sink->append(buffer, static_cast<size_t>(n));
    } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
      close(*descriptor);
      *descriptor = -1;
    }
  }

  int Reap() {
    int status = 0;
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    return status;
  }

  std::string request_;
  std::string start_error_;
  pid_t pid_ = -1;
  int to_child_ = -1, from_child_ = -1, child_errors_ = -1;
  std::string answer_, errors_;
};

}  // namespace

nlohmann::json IpoptResultToJson(const engine::IpoptResult& r) {
  return {{"status", engine::ToString(r.status)},
          {"converged", r.converged()},          {"dlcc_kg", ExactNumber(r.dlcc_kg)},
          {"iterations", r.iterations},        {"time_s", ExactNumber(r.time_s)},
          {"trajectory", TrajectoryToJson(r.trajectory)}, {"message", r.message}};
}

std::optional<engine::IpoptResult> IpoptResultFromJson(const nlohmann::json& value, std::string* error) {
  try {
    engine::IpoptResult r;
    const std::string status = value.at("status").get<std::string>();
    const std::optional<engine::IpoptStatus> parsed = engine::ParseStatus<engine::IpoptStatus>(status);
    if (!parsed) {
      *error = "malformed Ipopt result: unknown status \"" + status + "\"";
      return std::nullopt;
    }
    r.status = *parsed;
    r.dlcc_kg = ReadExactNumber(value.at("dlcc_kg"));
    r.iterations = value.at("iterations").get<int>();
    r.time_s = ReadExactNumber(value.at("time_s"));
    r.trajectory = TrajectoryFromJson(value.at("trajectory"));
    r.message = value.at("message").get<std::string>();
    return r;
  } catch (const std::exception& e) {
    *error = std::string("malformed Ipopt result: ") + e.what();
    return std::nullopt;
  }
}

nlohmann::json AnswerToJson(const std::vector<engine::RemoteSolve>& solves) {
  nlohmann::json list = nlohmann::json::array();
  for (const engine::RemoteSolve& s : solves) list.push_back({{"result", IpoptResultToJson(s.result)}, {"wall_s", ExactNumber(s.wall_s)}});
  return {{"schema", kCrosscheckSchema}, {"solves", list}};
}

std::optional<std::vector<engine::RemoteSolve>> AnswerFromJson(const nlohmann::json& value, std::string* error) {
  if (!value.is_object() || value.value("schema", "") != kCrosscheckSchema || !value.contains("solves") ||
      !value["solves"].is_array()) {
    *error = std::string("not a ") + kCrosscheckSchema + " document";
    return std::nullopt;
  }
  std::vector<engine::RemoteSolve> out;
  for (const nlohmann::json& solve : value["solves"]) {
    if (!solve.is_object() || !solve.contains("result") || !solve.contains("wall_s")) {
      *error = std::string("malformed ") + kCrosscheckSchema + " document: a solve without result and wall_s";
      return std::nullopt;
    }
    std::optional<engine::IpoptResult> result = IpoptResultFromJson(solve["result"], error);
    if (!result) return std::nullopt;
    try {
      out.push_back({std::move(*result), ReadExactNumber(solve["wall_s"])});
    } catch (const std::exception& e) {
      *error = std::string("malformed ") + kCrosscheckSchema + " document: " + e.what();
      return std::nullopt;
    }
  }
  return out;
}

engine::RemoteCrosscheck CrosscheckInChildProcess(std::string program, nlohmann::json job_description,
                                                  double wall_limit_s) {
  return [program = std::move(program), job = std::move(job_description), wall_limit_s](
             const std::vector<engine::DiscreteTrajectory>& starts, std::stop_token stop) {
    nlohmann::json request = {{"schema", kRequestSchema}, {"job", job}, {"starts", nlohmann::json::array()}};
    for (const engine::DiscreteTrajectory& start : starts) request["starts"].push_back(TrajectoryToJson(start));
    ChildSolve child(program, request.dump());
    return child.Run(stop, wall_limit_s, starts.size());
  };
}

int RunCrosscheckChild(std::istream& in, std::ostream& out, std::ostream& log) {
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const nlohmann::json request = nlohmann::json::parse(text, nullptr, false);
  if (!request.is_object() || request.value("schema", "") != kRequestSchema || !request.contains("job") ||
      !request.contains("starts") || !request["starts"].is_array()) {
    log << "dlccd " << kCrosscheckChildFlag << ": standard input is not a " << kRequestSchema << " document\n";
    return 2;
  }
  const DecodeResult decoded = DecodeJob(request["job"]);
  if (!decoded.job) {
    log << "dlccd " << kCrosscheckChildFlag << ": the job does not decode: " << ProblemsToJson(decoded.problems).dump()
        << "\n";
    return 2;
  }
  std::vector<engine::DiscreteTrajectory> starts;
  try {
    for (const nlohmann::json& start : request["starts"]) starts.push_back(TrajectoryFromJson(start));
  } catch (const std::exception& e) {
    log << "dlccd " << kCrosscheckChildFlag << ": malformed start: " << e.what() << "\n";
    return 2;
  }
  const Job& job = *decoded.job;
  std::vector<engine::RemoteSolve> solves;
  for (const engine::DiscreteTrajectory& start : starts) {
    const auto began = std::chrono::steady_clock::now();
    engine::RemoteSolve solve;
    solve.result = engine::SolveStudyCrosscheck(job.model, job.task, job.constraints, job.optimal, start);
    solve.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    solves.push_back(std::move(solve));
  }
  out << AnswerToJson(solves).dump() << "\n";
  out.flush();
  return out ? 0 : 1;
}

}  // namespace dlcc::jobs

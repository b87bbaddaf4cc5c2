// The Ipopt cross-check in a child process (crosscheck_process.h): the real dlccd as the child
// gives, bit for bit, what the same solve gives in this process; a child that crashes, hangs or
// is cancelled is reported as such and leaves no process behind.
#include "jobs/executor/crosscheck_process.h"

#include <signal.h>
#include <sys/stat.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "engine/study/optimal_study.h"
#include "engine/ilp/starts.h"
#include "tests/support/example_jobs.h"

namespace dlcc::jobs {
namespace {

nlohmann::json ExampleDescription(const std::string& name) {
  std::ifstream file(std::filesystem::path(DLCC_EXAMPLES_DIR) / "valid" / name);
  return nlohmann::json::parse(file);
}

// The first start's initial trajectory: what the cold cross-check starts from.
engine::DiscreteTrajectory FirstStart(const Job& job) {
  engine::DiscreteTrajectory start;
  EXPECT_FALSE(engine::MakeStart(job.model, job.task, job.optimal.starts.front(), job.optimal.intervals, 1.0, &start));
  return start;
}

// A stand-in child: a shell script with the given body, in a temporary folder.
class ScriptChild {
 public:
  explicit ScriptChild(const std::string& body)
      : folder_(std::filesystem::temp_directory_path() /
                ("dlcc-crosscheck-test-" + std::to_string(getpid()) + "-" + std::to_string(++count_))) {
    std::filesystem::create_directories(folder_);
    std::ofstream(path()) << "#!/bin/sh\n" << body << "\n";
    chmod(path().c_str(), 0755);
  }
  ~ScriptChild() { std::filesystem::remove_all(folder_); }
  std::string path() const { return (folder_ / "child.sh").string(); }
  std::filesystem::path folder() const { return folder_; }

 private:
  static inline int count_ = 0;
  std::filesystem::path folder_;
};

bool ProcessExists(pid_t pid) { return kill(pid, 0) == 0 || errno != ESRCH; }

pid_t ReadPid(const std::filesystem::path& file) {
  for (int i = 0; i < 400 && !std::filesystem::exists(file); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::ifstream in(file);
  pid_t pid = -1;
  in >> pid;
  return pid;
}

TEST(CrosscheckProcess, TheDaemonAsChildGivesTheInProcessSolveBitForBit) {
  const Job job = testing_support::LoadExample("arm2-line.json");
  const engine::DiscreteTrajectory start = FirstStart(job);
  const engine::IpoptResult here =
      engine::SolveStudyCrosscheck(job.model, job.task, job.constraints, job.optimal, start);
  const std::vector<engine::RemoteSolve> solves =
      CrosscheckInChildProcess(DLCCD_PATH, ExampleDescription("arm2-line.json"), 600)({start, here.trajectory}, {});
  ASSERT_EQ(solves.size(), 2u);
  const engine::IpoptResult& there = solves[0].result;
  EXPECT_GT(solves[0].wall_s, 0.0);
  // The second solve starts from the first one's optimum: Ipopt stays there.
  EXPECT_EQ(solves[1].result.status, engine::IpoptStatus::kConverged) << solves[1].result.message;
  EXPECT_NEAR(solves[1].result.dlcc_kg, here.dlcc_kg, 1e-9 * here.dlcc_kg);
  ASSERT_TRUE(here.converged()) << here.message;
  EXPECT_EQ(there.status, here.status) << there.message;
  EXPECT_EQ(there.converged(), here.converged());
  EXPECT_EQ(there.dlcc_kg, here.dlcc_kg);  // exactly: the same solve, numbers passed exactly
  EXPECT_EQ(there.iterations, here.iterations);
  EXPECT_EQ(there.message, here.message);
  ASSERT_EQ(there.trajectory.q.size(), here.trajectory.q.size());
  for (size_t j = 0; j < here.trajectory.q.size(); ++j) {
    EXPECT_EQ(there.trajectory.q[j], here.trajectory.q[j]) << j;
    EXPECT_EQ(there.trajectory.qd[j], here.trajectory.qd[j]) << j;
  }
  ASSERT_EQ(there.trajectory.tau.size(), here.trajectory.tau.size());
  for (size_t j = 0; j < here.trajectory.tau.size(); ++j) EXPECT_EQ(there.trajectory.tau[j], here.trajectory.tau[j]) << j;
}

TEST(CrosscheckProcess, TheResultDocumentReadsBackExactly) {
  engine::IpoptResult r;
  r.status = engine::IpoptStatus::kConverged;
  r.dlcc_kg = 0.1 + 0.2;  // not a short decimal
  r.iterations = 17;
  r.time_s = 1.0 / 3.0;
  r.trajectory.duration_s = 1.0;
  r.trajectory.m_l = r.dlcc_kg;
  r.trajectory.q = {Eigen::Vector2d(1.0 / 7.0, -2.0), Eigen::Vector2d(std::nextafter(1.0, 2.0), 0.0)};
  r.trajectory.qd = r.trajectory.q;
  r.trajectory.tau = {Eigen::Vector2d(3.0, std::numeric_limits<double>::infinity())};
  r.message = "Ipopt ended converged";
  std::string error;
  const std::optional<engine::IpoptResult> back = IpoptResultFromJson(nlohmann::json::parse(IpoptResultToJson(r).dump()), &error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(back->status, r.status);
  EXPECT_TRUE(back->converged());
  EXPECT_EQ(back->message, r.message);
  EXPECT_EQ(back->dlcc_kg, r.dlcc_kg);
  EXPECT_EQ(back->time_s, r.time_s);
  EXPECT_EQ(back->trajectory.q[1], r.trajectory.q[1]);
  EXPECT_EQ(back->trajectory.tau[0], r.trajectory.tau[0]);
  EXPECT_FALSE(IpoptResultFromJson(nlohmann::json::object(), &error));
  EXPECT_NE(error.find("malformed"), std::string::npos) << error;
  // Every status crosses as its word and comes back as itself; a word no status has is refused.
  for (int k = 0; k <= static_cast<int>(engine::IpoptStatus::kFailed); ++k) {
    r.status = static_cast<engine::IpoptStatus>(k);
    const std::optional<engine::IpoptResult> again =
        IpoptResultFromJson(nlohmann::json::parse(IpoptResultToJson(r).dump()), &error);
    ASSERT_TRUE(again) << error;
    EXPECT_EQ(again->status, r.status) << engine::ToString(r.status);
    EXPECT_EQ(again->converged(), k == 0);
  }
  nlohmann::json unknown = IpoptResultToJson(r);
  unknown["status"] = "solved";
  EXPECT_FALSE(IpoptResultFromJson(unknown, &error));
  EXPECT_NE(error.find("unknown status \"solved\""), std::string::npos) << error;
  r.status = engine::IpoptStatus::kConverged;
  // The child's whole answer.
  const std::optional<std::vector<engine::RemoteSolve>> answer =
      AnswerFromJson(nlohmann::json::parse(AnswerToJson({{r, 0.25}, {r, 1.0 / 3.0}}).dump()), &error);
  ASSERT_TRUE(answer) << error;
  ASSERT_EQ(answer->size(), 2u);
  EXPECT_EQ((*answer)[1].wall_s, 1.0 / 3.0);
  EXPECT_EQ((*answer)[1].result.dlcc_kg, r.dlcc_kg);
  EXPECT_FALSE(AnswerFromJson(nlohmann::json{{"schema", "dlcc.crosscheck/1"}}, &error));
}

TEST(CrosscheckProcess, AChildThatCrashesIsAFailedCrosscheckSayingHow) {
  ScriptChild child("cat > /dev/null; echo 'MUMPS went wrong' >&2; kill -SEGV $$");
  const Job job = testing_support::LoadExample("arm2-line.json");
  const std::vector<engine::RemoteSolve> solves =
      CrosscheckInChildProcess(child.path(), ExampleDescription("arm2-line.json"), 600)({FirstStart(job), FirstStart(job)}, {});
  ASSERT_EQ(solves.size(), 2u);  // both solves of the study fail with it
  EXPECT_EQ(solves[1].result.status, engine::IpoptStatus::kFailed);
  const engine::IpoptResult& r = solves[0].result;
  EXPECT_EQ(r.status, engine::IpoptStatus::kFailed);
  EXPECT_FALSE(r.converged());
  EXPECT_NE(r.message.find("killed by signal 11"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("MUMPS went wrong"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("the ILP's result stands"), std::string::npos) << r.message;
}

TEST(CrosscheckProcess, AChildThatAnswersNonsenseIsAFailedCrosscheck) {
  ScriptChild child("cat > /dev/null; echo '{\"schema\": \"something else\"}'");
  const Job job = testing_support::LoadExample("arm2-line.json");
  const engine::IpoptResult r =
      CrosscheckInChildProcess(child.path(), ExampleDescription("arm2-line.json"), 600)({FirstStart(job)}, {}).front().result;
  EXPECT_EQ(r.status, engine::IpoptStatus::kFailed);
  EXPECT_NE(r.message.find("exited with code 0 without a result (not a dlcc.crosscheck/1 document)"), std::string::npos)
      << r.message;
}

TEST(CrosscheckProcess, AStopKillsTheChildAndLeavesNoProcess) {
  ScriptChild child("echo $$ > \"$(dirname \"$0\")/pid\"; exec sleep 300");
  const Job job = testing_support::LoadExample("arm2-line.json");
  std::stop_source stop;
  std::thread canceller([&] {
    ReadPid(child.folder() / "pid");  // the child is up
    stop.request_stop();
  });
  const engine::IpoptResult r = CrosscheckInChildProcess(child.path(), ExampleDescription("arm2-line.json"), 600)(
      {FirstStart(job)}, stop.get_token()).front().result;
  canceller.join();
  EXPECT_EQ(r.status, engine::IpoptStatus::kCancelled) << r.message;
  const pid_t pid = ReadPid(child.folder() / "pid");
  ASSERT_GT(pid, 0);
  EXPECT_FALSE(ProcessExists(pid)) << "the child " << pid << " is still there";
}

TEST(CrosscheckProcess, AChildPastItsWallLimitIsStopped) {
  ScriptChild child("echo $$ > \"$(dirname \"$0\")/pid\"; exec sleep 300");
  const Job job = testing_support::LoadExample("arm2-line.json");
  const engine::IpoptResult r =
      CrosscheckInChildProcess(child.path(), ExampleDescription("arm2-line.json"), 0.2)({FirstStart(job)}, {}).front().result;
  EXPECT_EQ(r.status, engine::IpoptStatus::kTimeLimit) << r.message;
  EXPECT_NE(r.message.find("longer than 0.2 s"), std::string::npos) << r.message;
  const pid_t pid = ReadPid(child.folder() / "pid");
  ASSERT_GT(pid, 0);
  EXPECT_FALSE(ProcessExists(pid));
}

TEST(CrosscheckProcess, AProgramThatIsNotThereIsAFailedCrosscheck) {
  const Job job = testing_support::LoadExample("arm2-line.json");
  const engine::IpoptResult r =
      CrosscheckInChildProcess("/nonexistent/dlccd", ExampleDescription("arm2-line.json"), 600)({FirstStart(job)}, {}).front().result;
  EXPECT_EQ(r.status, engine::IpoptStatus::kFailed);
  EXPECT_NE(r.message.find("could not start"), std::string::npos) << r.message;
}

TEST(CrosscheckProcess, TheChildRefusesARequestThatIsNotOne) {
  std::istringstream in("{\"schema\": \"dlcc.job/1\"}");
  std::ostringstream out, log;
  EXPECT_EQ(RunCrosscheckChild(in, out, log), 2);
  EXPECT_TRUE(out.str().empty());
  EXPECT_NE(log.str().find("not a dlcc.crosscheck-request/1 document"), std::string::npos) << log.str();
}

}  // namespace
}  // namespace dlcc::jobs

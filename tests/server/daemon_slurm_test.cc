// dlccd with the Slurm executor on a real single-node cluster (tests/services/slurm.sh; SLURM_CONF
// must name it, deploy/test.sh sets it): a job's starts run as one array, one task per start; the
// result equals the local executor's; cancel leaves nothing in Slurm; a task killed with scancel
// is retried; a restart re-attaches to the running array instead of submitting again.
#include <fstream>
#include <regex>

#include "jobs/executor/command.h"
#include "tests/server/daemon_process.h"
#include "tests/support/required_service.h"

namespace dlcc {
namespace {

using testing_support::DaemonProcess;
using testing_support::ExampleText;
using testing_support::ParseBody;
using testing_support::SlowJob;
using testing_support::SubmitJob;
using testing_support::WaitFinished;
using testing_support::WaitRunning;
using testing_support::WithoutWallClock;

#define REQUIRE_SLURM()                                                                       \
  if (std::getenv("SLURM_CONF") == nullptr) {                                                 \
    DLCC_SKIP_OR_FAIL("SLURM_CONF is not set: no Slurm cluster (tests/services/slurm.sh start " \
                      "DIR starts one)");                                                      \
  }                                                                                           \
  if (DaemonProcess::OnSlurm()) {                                                             \
    GTEST_SKIP() << "runs in the local-executor suites (it chooses Slurm itself)";            \
  }

// A daemon whose starts run on Slurm, one worker thread.
class SlurmDaemon : public DaemonProcess {
 public:
  SlurmDaemon() : DaemonProcess({"--workers", "1"}) { UseSlurm(); }
};


// The Slurm array ids the daemon's log says it submitted for `job`.
std::vector<std::string> SubmittedArrays(const DaemonProcess& daemon, const std::string& job) {
  const std::regex line("job=" + job + " submitted as Slurm array ([0-9]+)");
  const std::string log = daemon.Log();
  std::vector<std::string> arrays;
  for (std::sregex_iterator it(log.begin(), log.end(), line), end; it != end; ++it) {
    arrays.push_back((*it)[1]);
  }
  return arrays;
}

// Waits until the daemon has submitted an array for `job` and its tasks run; returns its id.
std::string WaitForRunningArray(DaemonProcess& daemon, const std::string& job) {
  for (int i = 0; i < 600; ++i) {
    const std::vector<std::string> arrays = SubmittedArrays(daemon, job);
    if (!arrays.empty()) {
      const jobs::CommandResult q = jobs::RunCommand({"squeue", "-h", "-r", "-o", "%i %T", "-j", arrays.back()});
      if (q.out.find("RUNNING") != std::string::npos) return arrays.back();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ADD_FAILURE() << "no running array for " << job << "; log:\n" << daemon.Log();
  return "";
}

// "ARRAY_K STATE" lines of every task of `array` Slurm still has a record of.
std::string ArrayTasks(const std::string& array) {
  return jobs::RunCommand({"squeue", "-h", "-r", "-t", "all", "-o", "%i %T", "-j", array}).out;
}

TEST(SlurmExecutor, FourStartsRunAsAFourTaskArrayAndEqualTheLocalExecutor) {
  REQUIRE_SLURM();
  DaemonProcess local({"--workers", "1"});
  SlurmDaemon slurm;
  ASSERT_TRUE(local.Start());
  ASSERT_TRUE(slurm.Start());
  const std::string body = ExampleText("arm2-line");
  ASSERT_EQ(nlohmann::json::parse(body).value("solver", nlohmann::json::object()).value("starts", nlohmann::json::array()).size(), 0u)
      << "the example should use the 4 default starts";
  auto client_local = local.Client();
  auto client_slurm = slurm.Client();
  const std::string on_local = SubmitJob(*client_local, body);
  const std::string on_slurm = SubmitJob(*client_slurm, body);
  ASSERT_EQ(WaitFinished(*client_local, on_local)["status"], "succeeded");
  const nlohmann::json job = WaitFinished(*client_slurm, on_slurm);
  ASSERT_EQ(job["status"], "succeeded") << job.dump() << slurm.Log();

  const std::vector<std::string> arrays = SubmittedArrays(slurm, on_slurm);
  ASSERT_EQ(arrays.size(), 1u) << slurm.Log();
  // One array of four tasks, all completed (Slurm keeps the records for MinJobAge).
  const std::string tasks = ArrayTasks(arrays[0]);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NE(tasks.find(arrays[0] + "_" + std::to_string(k) + " COMPLETED"), std::string::npos) << tasks;
  }
  EXPECT_EQ(tasks.find(arrays[0] + "_4"), std::string::npos) << tasks;

  const nlohmann::json a = WithoutWallClock(ParseBody(client_local->Get("/v1/jobs/" + on_local + "/result")));
  const nlohmann::json b = WithoutWallClock(ParseBody(client_slurm->Get("/v1/jobs/" + on_slurm + "/result")));
  ASSERT_TRUE(a.contains("optimal"));
  EXPECT_EQ(a, b) << "the Slurm executor's result differs from the local one";
  // The spool is cleaned up once the result is in.
  EXPECT_FALSE(std::filesystem::exists(slurm.spool_dir() / on_slurm));
}

TEST(SlurmExecutor, CancelLeavesNoSlurmJobBehind) {
  REQUIRE_SLURM();
  SlurmDaemon daemon;
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  nlohmann::json job = nlohmann::json::parse(ExampleText("biped10-line"));
  job["discretization"] = {{"set_points", 400}};
  const std::string id = SubmitJob(*client, job.dump());
  const std::string array = WaitForRunningArray(daemon, id);
  ASSERT_FALSE(array.empty());
  httplib::Result cancel = client->Post("/v1/jobs/" + id + "/cancel");
  ASSERT_TRUE(cancel);
  EXPECT_EQ(WaitFinished(*client, id, std::chrono::seconds(60))["status"], "cancelled");
  std::string left;
  for (int i = 0; i < 100; ++i) {
    left = jobs::RunCommand({"squeue", "-h", "-r", "-o", "%i %T", "-j", array}).out;
    if (left.empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(left, "") << "Slurm still has tasks of the cancelled job";
  EXPECT_NE(ArrayTasks(array).find("CANCELLED"), std::string::npos) << ArrayTasks(array);
}

TEST(SlurmExecutor, ATaskKilledWithScancelIsRetried) {
  REQUIRE_SLURM();
  SlurmDaemon daemon;
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  // Starts of a few seconds each, so one can be killed while it runs.
  nlohmann::json slower = nlohmann::json::parse(ExampleText("biped10-line"));
  slower["discretization"] = {{"set_points", 300}};
  const std::string id = SubmitJob(*client, slower.dump());
  const std::string array = WaitForRunningArray(daemon, id);
  ASSERT_FALSE(array.empty());
  // A task that runs and is far from done (no outcome, fewest iterations so far), killed with
  // scancel. Should it have finished in the moment between the look and the signal, the next
  // one is taken: the test needs a task that died without its outcome.
  const std::filesystem::path spool = daemon.spool_dir() / id;
  auto iterations_of = [&](int k) {
    std::ifstream in(spool / ("start-" + std::to_string(k) + ".progress.json"));
    nlohmann::json progress = nlohmann::json::parse(in, nullptr, false);
    return progress.is_array() && !progress.empty() ? progress[0].get<int>() : 0;
  };
  std::string victim;
  for (int round = 0; round < 4 && victim.empty(); ++round) {
    // A task that runs without its outcome yet; the array's tasks may still be pending when the
    // array first shows as running, so this waits for one (by polling Slurm, up to 60 s).
    std::string states;
    int chosen = -1;
    for (int poll = 0; poll < 600 && chosen < 0; ++poll) {
      if (poll > 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      states = jobs::RunCommand({"squeue", "-h", "-r", "-o", "%i %T", "-j", array}).out;
      bool any_left = false;
      for (int k = 0; k < 4; ++k) {
        if (std::filesystem::exists(spool / ("start-" + std::to_string(k) + ".json"))) continue;
        any_left = true;
        if (states.find(array + "_" + std::to_string(k) + " RUNNING") == std::string::npos) continue;
        if (chosen < 0 || iterations_of(k) < iterations_of(chosen)) chosen = k;
      }
      if (!any_left) break;  // every task has its outcome: none is left to kill
    }
    ASSERT_GE(chosen, 0) << "no running task left to kill: " << states;
    const std::string ref = array + "_" + std::to_string(chosen);
    ASSERT_TRUE(jobs::RunCommand({"scancel", ref}).ok());
    // Wait until Slurm has ended the task (a loaded machine can keep it COMPLETING for a while):
    // CANCELLED without its outcome is the victim; COMPLETED, or an outcome written in the moment
    // before the signal, means it finished first and another one is taken.
    bool cancelled = false;
    for (int wait = 0; wait < 300; ++wait) {
      const std::string tasks = ArrayTasks(array);
      if (tasks.find(ref + " COMPLETED") != std::string::npos) break;
      if (tasks.find(ref + " CANCELLED") != std::string::npos) {
        cancelled = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (cancelled && !std::filesystem::exists(spool / ("start-" + std::to_string(chosen) + ".json"))) {
      victim = ref;
    }
  }
  ASSERT_FALSE(victim.empty()) << "every task finished before its scancel";
  EXPECT_NE(ArrayTasks(array).find(victim + " CANCELLED"), std::string::npos) << ArrayTasks(array);
  const nlohmann::json job = WaitFinished(*client, id);
  ASSERT_EQ(job["status"], "succeeded") << job.dump() << daemon.Log();
  EXPECT_NE(daemon.Log().find("submitting it again, try 2 of"), std::string::npos) << daemon.Log();
  const nlohmann::json result = ParseBody(client->Get("/v1/jobs/" + id + "/result"));
  ASSERT_EQ(result["optimal"]["starts"].size(), 4u);
  for (const nlohmann::json& start : result["optimal"]["starts"]) {
    EXPECT_EQ(start["status"], "converged") << start.dump();
  }
}

TEST(SlurmExecutor, ARestartReattachesToTheRunningArray) {
  REQUIRE_SLURM();
  SlurmDaemon daemon;
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const std::string id = SubmitJob(*client, SlowJob(120));
  const std::string array = WaitForRunningArray(daemon, id);
  ASSERT_FALSE(array.empty());
  EXPECT_EQ(daemon.Kill(SIGKILL), -SIGKILL);
  ASSERT_TRUE(daemon.Start());
  client = daemon.Client();
  const nlohmann::json job = WaitFinished(*client, id);
  ASSERT_EQ(job["status"], "succeeded") << job.dump() << daemon.Log();
  EXPECT_EQ(job["attempts"], 2);
  const std::string log = daemon.Log();
  EXPECT_NE(log.find("re-attached to its Slurm tasks (" + array + "_0"), std::string::npos) << log;
  EXPECT_TRUE(SubmittedArrays(daemon, id).empty()) << "submitted again after the restart:\n" << log;
  // Exactly the four tasks of the first submission ran.
  const std::string tasks = ArrayTasks(array);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NE(tasks.find(array + "_" + std::to_string(k) + " COMPLETED"), std::string::npos) << tasks;
  }
}

}  // namespace
}  // namespace dlcc

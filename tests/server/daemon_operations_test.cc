// What docs/OPERATIONS.md promises an operator, on the real daemon over HTTP:
// * a job interrupted more often than `[workers] max_attempts` allows fails, saying so;
// * SIGTERM stops accepting, and every submission it acknowledged before is still there;
// * SQLite only (DaemonSqliteOperations): the documented backup (sqlite3 .backup, then the
//   results folder) restores into a new data directory whose daemon serves the same jobs and
//   results, the running job re-queued; a database written by a newer dlccd is refused (exit 1)
//   and left intact.
#include <atomic>
#include <cstdlib>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/server/daemon_process.h"

namespace dlcc::testing_support {
namespace {

std::string LongJob() { return SlowJob(400); }  // about a minute

std::string QuickJob(int samples) {
  nlohmann::json job = nlohmann::json::parse(ExampleText("arm2-line"));
  job["given_path"] = {{"samples", samples}};
  job["solver"] = {{"enabled", false}};
  return job.dump();
}

// A TOML configuration file in `dir` with `text`; returns its path.
std::string ConfigFile(const TempDir& dir, const std::string& text) {
  const std::filesystem::path path = dir.path() / "dlccd.toml";
  std::ofstream(path) << text;
  return path.string();
}

// Runs a shell command; its exit status.
int Shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Quoted(const std::filesystem::path& path) { return "'" + path.string() + "'"; }

// Polls until the job runs its attempt `attempt` (at most 60 s): on PostgreSQL a restarted
// instance sees the killed one's job "running" until its lease expires, and only then claims it.
nlohmann::json WaitAttempt(httplib::Client& client, const std::string& id, int attempt) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  nlohmann::json job;
  while (std::chrono::steady_clock::now() < deadline) {
    job = ParseBody(client.Get("/v1/jobs/" + id));
    if (job.is_object() && job["status"] == "running" && job["attempts"] == attempt) return job;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ADD_FAILURE() << "job " << id << " is not running attempt " << attempt << ": " << job.dump();
  return job;
}

TEST(DaemonOperations, AJobInterruptedMoreThanMaxAttemptsFailsSayingSo) {
  TempDir config_dir;
  DaemonProcess daemon({"--workers", "1", "--config", ConfigFile(config_dir, "[workers]\nmax_attempts = 2\n")});
  ASSERT_TRUE(daemon.Start());
  std::string id;
  {
    auto client = daemon.Client();
    id = SubmitJob(*client, LongJob());
    ASSERT_EQ(WaitAttempt(*client, id, 1)["max_attempts"], 2);
  }
  // Attempt 1 interrupted: back in the queue, and running again as attempt 2.
  ASSERT_EQ(daemon.Kill(SIGKILL), -SIGKILL);
  ASSERT_TRUE(daemon.Start());
  {
    auto client = daemon.Client();
    ASSERT_EQ(WaitAttempt(*client, id, 2)["status"], "running");
  }
  // Attempt 2 interrupted: none left, so the restart fails it instead of running it a third time.
  ASSERT_EQ(daemon.Kill(SIGKILL), -SIGKILL);
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const nlohmann::json failed = WaitFinished(*client, id);
  EXPECT_EQ(failed["status"], "failed") << failed.dump();
  EXPECT_EQ(failed["attempts"], 2) << failed.dump();
  EXPECT_EQ(failed["error"]["code"], "interrupted") << failed.dump();
  EXPECT_NE(failed["error"]["message"].get<std::string>().find("2 of 2 attempts"), std::string::npos)
      << failed.dump();
  // And the daemon goes on with other work.
  EXPECT_EQ(WaitFinished(*client, SubmitJob(*client, QuickJob(101)))["status"], "succeeded");
}

TEST(DaemonOperations, SigtermStopsAcceptingAndKeepsEverySubmissionItAcknowledged) {
  DaemonProcess daemon({"--workers", "1"});
  ASSERT_TRUE(daemon.Start());
  std::string running;
  {
    auto client = daemon.Client();
    running = SubmitJob(*client, LongJob());
    ASSERT_EQ(WaitRunning(*client, running)["status"], "running");
  }
  // A client submits as fast as it can; SIGTERM arrives after its third acknowledgement.
  std::vector<std::string> acknowledged;
  std::mutex mutex;
  std::atomic<int> acks{0}, refused{0};
  std::atomic<bool> exited{false};
  std::thread submitter([&] {
    auto client = daemon.Client();
    client->set_connection_timeout(1, 0);
    while (!exited.load()) {
      httplib::Result r = client->Post("/v1/jobs", QuickJob(11), "application/json");
      if (r && r->status == 201) {
        const std::lock_guard<std::mutex> lock(mutex);
        acknowledged.push_back(nlohmann::json::parse(r->body)["id"]);
        ++acks;
      } else if (!r) {
        ++refused;  // no answer: the daemon no longer accepts
      }
    }
  });
  while (acks.load() < 3) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(daemon.Kill(SIGTERM), 0) << daemon.Log();
  // Exited: from here on nothing can be accepted; one more try shows it.
  while (refused.load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  exited = true;
  submitter.join();
  EXPECT_NE(daemon.Log().find("stopped cleanly"), std::string::npos) << daemon.Log();
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  for (const std::string& id : acknowledged) {
    httplib::Result r = client->Get("/v1/jobs/" + id);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << "acknowledged before SIGTERM, lost after it: " << id;
  }
  // The running job went back to the queue without counting its attempt.
  EXPECT_LE(ParseBody(client->Get("/v1/jobs/" + running))["attempts"].get<int>(), 1);
  client->Post("/v1/jobs/" + running + "/cancel");
  EXPECT_EQ(WaitFinished(*client, running)["status"], "cancelled");
}

TEST(DaemonSqliteOperations, BackupWhileRunningRestoresIntoANewDataDirectory) {
  DaemonProcess original({"--workers", "1"});
  ASSERT_TRUE(original.Start());
  auto client = original.Client();
  std::vector<std::string> done;
  for (int samples : {101, 201, 301}) done.push_back(SubmitJob(*client, QuickJob(samples)));
  for (const std::string& id : done) ASSERT_EQ(WaitFinished(*client, id)["status"], "succeeded");
  const std::string running = SubmitJob(*client, LongJob());
  ASSERT_EQ(WaitRunning(*client, running)["status"], "running");

  // docs/OPERATIONS.md, "Backup and restore": the database first, then the results, while the
  // daemon runs; restored into an empty data directory.
  DaemonProcess restored({"--workers", "1"});
  std::filesystem::create_directories(restored.data_dir());
  ASSERT_EQ(Shell("sqlite3 " + Quoted(original.data_dir() / "dlcc.sqlite3") + " \".backup " +
                  (restored.data_dir() / "dlcc.sqlite3").string() + "\""), 0);
  ASSERT_EQ(Shell("cp -a " + Quoted(original.data_dir() / "results") + " " + Quoted(restored.data_dir())), 0);
  ASSERT_TRUE(restored.Start());
  auto copy = restored.Client();
  const nlohmann::json listed = ParseBody(copy->Get("/v1/jobs?limit=100"));
  EXPECT_EQ(listed["jobs"].size(), 4u) << listed.dump();
  for (const std::string& id : done) {
    httplib::Result before = client->Get("/v1/jobs/" + id + "/result");
    httplib::Result after = copy->Get("/v1/jobs/" + id + "/result");
    ASSERT_TRUE(before && after);
    ASSERT_EQ(after->status, 200) << after->body;
    EXPECT_EQ(after->body, before->body) << id;
  }
  // The job running at the copy is re-queued as after a crash: attempt 2.
  WaitAttempt(*copy, running, 2);
  for (auto* c : {client.get(), copy.get()}) {
    c->Post("/v1/jobs/" + running + "/cancel");
    EXPECT_EQ(WaitFinished(*c, running)["status"], "cancelled");
  }
}

TEST(DaemonSqliteOperations, ADatabaseFromANewerDlccdIsRefusedAndLeftIntact) {
  DaemonProcess daemon({"--workers", "1"});
  ASSERT_TRUE(daemon.Start());
  std::string id;
  {
    auto client = daemon.Client();
    id = SubmitJob(*client, QuickJob(101));
    ASSERT_EQ(WaitFinished(*client, id)["status"], "succeeded");
  }
  ASSERT_EQ(daemon.Kill(SIGTERM), 0);
  const std::string database = Quoted(daemon.data_dir() / "dlcc.sqlite3");
  ASSERT_EQ(Shell("sqlite3 " + database + " 'INSERT INTO schema_migrations (version, applied_ms) VALUES (99, 0)'"), 0);
  EXPECT_EQ(daemon.RunUntilExit(), 1) << daemon.Log();
  EXPECT_NE(daemon.Log().find("schema version 99, newer than this program's"), std::string::npos) << daemon.Log();
  // Intact: without the foreign version the same database opens with its job and result.
  ASSERT_EQ(Shell("sqlite3 " + database + " 'DELETE FROM schema_migrations WHERE version = 99'"), 0);
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  EXPECT_EQ(ParseBody(client->Get("/v1/jobs/" + id))["status"], "succeeded");
  EXPECT_EQ(client->Get("/v1/jobs/" + id + "/result")->status, 200);
}

}  // namespace
}  // namespace dlcc::testing_support

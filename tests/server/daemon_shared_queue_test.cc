// Several dlccd instances on one PostgreSQL store (DLCC_TEST_STORE=postgresql): they share one
// queue and one data directory, each job runs exactly once, and a job whose instance is killed
// with -9 is finished by another once its lease has expired. On SQLite these are skipped: an
// SQLite store belongs to one instance.
#include <map>
#include <set>

#include "tests/server/daemon_process.h"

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

// The given-path part of arm2's line task alone: a tenth of a second.
std::string QuickJob(int index) {
  nlohmann::json job = nlohmann::json::parse(ExampleText("arm2-line"));
  job["name"] = "quick " + std::to_string(index);
  job["solver"] = {{"enabled", false}};
  return job.dump();
}

#define REQUIRE_POSTGRES()                                                                   \
  if (!DaemonProcess::OnPostgres()) {                                                        \
    GTEST_SKIP() << "needs DLCC_TEST_STORE=postgresql (several instances share a PostgreSQL " \
                    "store only)";                                                           \
  }

TEST(SharedQueue, TwoInstancesRunEachOfFiftyJobsExactlyOnce) {
  REQUIRE_POSTGRES();
  DaemonProcess a({"--workers", "2"}), b({"--workers", "2"});
  b.ShareStoreOf(a);
  ASSERT_TRUE(a.Start());
  ASSERT_TRUE(b.Start());
  auto client_a = a.Client();
  auto client_b = b.Client();
  // Submitted half through each instance; both work the one queue.
  std::vector<std::string> ids;
  for (int i = 0; i < 50; ++i) ids.push_back(SubmitJob(i % 2 == 0 ? *client_a : *client_b, QuickJob(i)));
  std::map<std::string, int> by_instance;
  std::set<std::string> distinct(ids.begin(), ids.end());
  EXPECT_EQ(distinct.size(), 50u);
  nlohmann::json reference;
  for (const std::string& id : ids) {
    // Each job is seen the same through either instance.
    const nlohmann::json job = WaitFinished(*client_b, id);
    ASSERT_EQ(job["status"], "succeeded") << job.dump();
    EXPECT_EQ(job["attempts"], 1) << "ran more than once: " << job.dump();
    ASSERT_TRUE(job["instance"].is_string());
    ++by_instance[job["instance"]];
    httplib::Result result = client_a->Get("/v1/jobs/" + id + "/result");
    ASSERT_TRUE(result);
    ASSERT_EQ(result->status, 200) << "a result written by one instance is served by the other";
    nlohmann::json body = WithoutWallClock(nlohmann::json::parse(result->body));
    if (reference.is_null()) reference = body;
    EXPECT_EQ(body["given_path"], reference["given_path"]);
  }
  EXPECT_EQ(by_instance.size(), 2u) << "one instance did all the work";
  int total = 0;
  for (const auto& [instance, count] : by_instance) total += count;
  EXPECT_EQ(total, 50);
  // Both list the same 50, exactly once.
  for (httplib::Client* client : {client_a.get(), client_b.get()}) {
    const nlohmann::json page = ParseBody(client->Get("/v1/jobs?limit=100"));
    ASSERT_TRUE(page.contains("jobs"));
    std::multiset<std::string> listed;
    for (const nlohmann::json& job : page["jobs"]) listed.insert(job["id"].get<std::string>());
    EXPECT_EQ(listed.size(), 50u);
    EXPECT_EQ(std::set<std::string>(listed.begin(), listed.end()), distinct);
  }
}

TEST(SharedQueue, AJobOfAKilledInstanceIsFinishedByTheOtherAfterItsLease) {
  REQUIRE_POSTGRES();
  DaemonProcess a({"--workers", "1"}), b({"--workers", "1"});
  b.ShareStoreOf(a);
  ASSERT_TRUE(a.Start());
  auto client_a = a.Client();
  // A long job on A, B not yet started (so A takes it).
  const std::string id = SubmitJob(*client_a, SlowJob(120));
  nlohmann::json job = WaitRunning(*client_a, id);
  ASSERT_EQ(job["status"], "running");
  const std::string first_instance = job["instance"];
  ASSERT_TRUE(b.Start());
  auto client_b = b.Client();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(a.Kill(SIGKILL), -SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  // B takes it back once A's lease (3 s in tests) has run out, runs it, and records it.
  job = WaitFinished(*client_b, id);
  EXPECT_EQ(job["status"], "succeeded") << job.dump() << "\nB's log:\n" << b.Log();
  EXPECT_EQ(job["attempts"], 2);
  EXPECT_NE(job["instance"], first_instance);
  EXPECT_GE(std::chrono::steady_clock::now() - killed, std::chrono::seconds(2))
      << "taken over before the lease could have expired";
  EXPECT_NE(b.Log().find("stopped renewing its lease"), std::string::npos) << b.Log();
  httplib::Result result = client_b->Get("/v1/jobs/" + id + "/result");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 200);
}

TEST(SharedQueue, ACancelReachesTheJobThroughTheOtherInstance) {
  REQUIRE_POSTGRES();
  DaemonProcess a({"--workers", "1"}), b({"--workers", "1"});
  b.ShareStoreOf(a);
  ASSERT_TRUE(a.Start());
  auto client_a = a.Client();
  const std::string id = SubmitJob(*client_a, SlowJob(400));
  nlohmann::json job = WaitRunning(*client_a, id);
  ASSERT_EQ(job["status"], "running");
  ASSERT_TRUE(b.Start());
  auto client_b = b.Client();
  httplib::Result cancel = client_b->Post("/v1/jobs/" + id + "/cancel");
  ASSERT_TRUE(cancel);
  EXPECT_EQ(cancel->status, 202) << cancel->body;
  // A learns of it at its next heartbeat (0.5 s in tests) and stops the solve.
  job = WaitFinished(*client_b, id, std::chrono::seconds(60));
  EXPECT_EQ(job["status"], "cancelled") << job.dump();
  EXPECT_EQ(job["attempts"], 1);
}

}  // namespace
}  // namespace dlcc

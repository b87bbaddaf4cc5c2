// Integration tests of schedules over real HTTP against a real dlccd whose scheduler runs on a
// test clock (--clock-file): every-minute slots fire exactly once across a kill -9, `forbid`
// skips while a run is unfinished, `replace` cancels it and starts another, missed slots after
// downtime follow the missed-run policy, and the CRUD, trigger, runs and trend routes.
#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/server/daemon_process.h"

namespace dlcc::testing_support {
namespace {

constexpr int64_t kT0 = 1893456000;  // 2030-01-01T00:00:00Z

class TestClock {
 public:
  explicit TestClock(const std::filesystem::path& file) : file_(file) {}
  void Set(int64_t seconds) {
    const std::filesystem::path temporary = file_.string() + ".tmp";
    std::ofstream(temporary) << seconds << "\n";
    std::filesystem::rename(temporary, file_);
  }
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
};

nlohmann::json QuickJob() {
  nlohmann::json job = nlohmann::json::parse(ExampleText("arm2-line"));
  job["given_path"] = {{"samples", 101}};
  job["solver"] = {{"enabled", false}};
  return job;
}

nlohmann::json Schedule(const std::string& cron, const nlohmann::json& job, const std::string& concurrency,
                        const std::string& missed = "skip") {
  return {{"schema", "dlcc.schedule/1"}, {"name", "test " + cron}, {"cron", cron},
          {"time_zone", "UTC"},          {"job", job},             {"concurrency", concurrency},
          {"missed", missed}};
}

std::string Create(httplib::Client& client, const nlohmann::json& schedule) {
  httplib::Result r = client.Post("/v1/schedules", schedule.dump(), "application/json");
  EXPECT_TRUE(r);
  if (!r) return "";
  EXPECT_EQ(r->status, 201) << r->body;
  return nlohmann::json::parse(r->body).value("id", "");
}

nlohmann::json Runs(httplib::Client& client, const std::string& id) {
  return ParseBody(client.Get("/v1/schedules/" + id + "/runs"))["runs"];
}

// Waits until the schedule has `count` runs (or the timeout passes) and returns them.
nlohmann::json WaitRuns(httplib::Client& client, const std::string& id, size_t count) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  nlohmann::json runs;
  while (std::chrono::steady_clock::now() < deadline) {
    runs = Runs(client, id);
    if (runs.size() >= count) return runs;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ADD_FAILURE() << "schedule " << id << " has " << runs.size() << " runs, expected " << count << ": " << runs.dump();
  return runs;
}

// The scheduler's completed ticks (dlcc_scheduler_ticks_total in /metrics).
int64_t Ticks(httplib::Client& client) {
  httplib::Result r = client.Get("/metrics");
  if (!r) return -1;
  const std::string key = "\ndlcc_scheduler_ticks_total ";
  const size_t at = r->body.find(key);
  return at == std::string::npos ? -1 : std::stoll(r->body.substr(at + key.size()));
}

// Events, not clocks: returns once the scheduler has completed two more ticks. A tick under way
// now may have read the test clock before the test last moved it; the one after it starts later
// and sees the new time, so after two every due slot has been handled and "no extra run" is
// a fact, not a guess about how long a tick takes. (The deadline only ends a stuck scheduler.)
void WaitTwoTicks(httplib::Client& client) {
  const int64_t start = Ticks(client);
  ASSERT_GE(start, 0) << "no dlcc_scheduler_ticks_total in /metrics";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (Ticks(client) < start + 2) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "the scheduler stopped ticking";
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::vector<std::string> Flags(const TestClock& clock, const std::string& workers = "2") {
  return {"--clock-file", clock.file().string(), "--workers", workers};
}

TEST(DaemonSchedules, ABadCronOrZoneIs400AtTheField) {
  TempDir dir;
  TestClock clock(dir.path() / "clock");
  clock.Set(kT0);
  DaemonProcess daemon(Flags(clock));
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  nlohmann::json bad = Schedule("61 * * * *", QuickJob(), "allow");
  bad["time_zone"] = "Mars/Olympus";
  bad["job"]["task"]["duration_s"] = -1;
  const nlohmann::json p = ParseBody(client->Post("/v1/schedules", bad.dump(), "application/json"));
  std::map<std::string, std::string> by_pointer;
  for (const auto& problem : p["problems"]) by_pointer[problem["pointer"]] = problem["message"];
  EXPECT_EQ(by_pointer["/cron"], "minute field: 61 out of range 0-59") << p.dump();
  EXPECT_NE(by_pointer["/time_zone"].find("Mars/Olympus"), std::string::npos) << p.dump();
  EXPECT_TRUE(by_pointer.count("/job/task/duration_s")) << p.dump();
  EXPECT_TRUE(ParseBody(client->Get("/v1/schedules"))["schedules"].empty());
}

TEST(DaemonSchedules, EveryMinuteFiresExactlyOncePerSlotAcrossAKillNine) {
  TempDir dir;
  TestClock clock(dir.path() / "clock");
  clock.Set(kT0 + 30);
  DaemonProcess daemon(Flags(clock));
  ASSERT_TRUE(daemon.Start());
  std::string id;
  {
    auto client = daemon.Client();
    id = Create(*client, Schedule("* * * * *", QuickJob(), "allow"));
    const nlohmann::json schedule = ParseBody(client->Get("/v1/schedules/" + id));
    EXPECT_EQ(schedule["next_fire_at"], "2030-01-01T00:01:00.000Z") << schedule.dump();
    WaitTwoTicks(*client);
    EXPECT_TRUE(Runs(*client, id).empty()) << "fired before its slot";
    clock.Set(kT0 + 65);
    WaitRuns(*client, id, 1);
    clock.Set(kT0 + 125);
    WaitRuns(*client, id, 2);
  }
  EXPECT_EQ(daemon.Kill(SIGKILL), -SIGKILL);
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  // The same time after the restart: the slots already handled stay handled.
  WaitTwoTicks(*client);
  EXPECT_EQ(Runs(*client, id).size(), 2u);
  clock.Set(kT0 + 185);
  const nlohmann::json runs = WaitRuns(*client, id, 3);
  WaitTwoTicks(*client);
  ASSERT_EQ(Runs(*client, id).size(), 3u) << Runs(*client, id).dump();
  std::set<std::string> slots;
  for (const auto& run : runs) {
    EXPECT_EQ(run["trigger"], "cron");
    EXPECT_EQ(run["outcome"], "started");
    slots.insert(run["slot_at"]);
    EXPECT_EQ(WaitFinished(*client, run["job_id"])["status"], "succeeded");
  }
  EXPECT_EQ(slots, (std::set<std::string>{"2030-01-01T00:01:00.000Z", "2030-01-01T00:02:00.000Z",
                                          "2030-01-01T00:03:00.000Z"}));
}

// One worker on a test clock at 00:00:30, and an every-minute schedule of a job that runs about a
// minute (biped10's line task at 400 set points), under the given concurrency policy.
struct SlowEveryMinute {
  TempDir dir;
  TestClock clock{dir.path() / "clock"};
  DaemonProcess daemon{(clock.Set(kT0 + 30), Flags(clock, "1"))};
  std::unique_ptr<httplib::Client> client;
  std::string id;
  bool Start(const std::string& concurrency) {
    if (!daemon.Start()) return false;
    client = daemon.Client();
    id = Create(*client, Schedule("* * * * *", nlohmann::json::parse(SlowJob(400)), concurrency));
    return !id.empty();
  }
};

TEST(DaemonSchedules, ForbidSkipsASlotWhileThePreviousRunIsUnfinished) {
  SlowEveryMinute s;
  ASSERT_TRUE(s.Start("forbid"));
  auto& client = s.client;
  auto& clock = s.clock;
  const std::string& id = s.id;
  clock.Set(kT0 + 65);
  const nlohmann::json first = WaitRuns(*client, id, 1);
  ASSERT_EQ(first[0]["outcome"], "started");
  clock.Set(kT0 + 125);
  const nlohmann::json second = WaitRuns(*client, id, 2);
  EXPECT_EQ(second[0]["outcome"], "skipped") << second.dump();
  EXPECT_TRUE(second[0]["job_id"].is_null());
  EXPECT_NE(second[0]["detail"].get<std::string>().find("forbid"), std::string::npos);
  const std::string job = first[0]["job_id"];
  client->Post("/v1/jobs/" + job + "/cancel");
  EXPECT_EQ(WaitFinished(*client, job)["status"], "cancelled");
  // Finished now: the next slot starts a run again.
  clock.Set(kT0 + 185);
  const nlohmann::json third = WaitRuns(*client, id, 3);
  EXPECT_EQ(third[0]["outcome"], "started");
  client->Post("/v1/jobs/" + third[0]["job_id"].get<std::string>() + "/cancel");
}

TEST(DaemonSchedules, ReplaceCancelsTheUnfinishedPreviousRunAndStartsAnother) {
  SlowEveryMinute s;
  ASSERT_TRUE(s.Start("replace"));
  auto& client = s.client;
  auto& clock = s.clock;
  const std::string& id = s.id;
  clock.Set(kT0 + 65);
  const nlohmann::json first = WaitRuns(*client, id, 1);
  ASSERT_EQ(first[0]["outcome"], "started") << first.dump();
  const std::string replaced = first[0]["job_id"];
  WaitRunning(*client, replaced);
  clock.Set(kT0 + 125);
  const nlohmann::json second = WaitRuns(*client, id, 2);
  EXPECT_EQ(second[0]["outcome"], "started") << second.dump();
  EXPECT_NE(second[0]["detail"].get<std::string>().find("replaced"), std::string::npos) << second.dump();
  EXPECT_NE(second[0]["detail"].get<std::string>().find(replaced), std::string::npos) << second.dump();
  EXPECT_EQ(WaitFinished(*client, replaced)["status"], "cancelled");
  const std::string next = second[0]["job_id"];
  EXPECT_NE(next, replaced);
  WaitRunning(*client, next);  // the worker took the new run
  client->Post("/v1/jobs/" + next + "/cancel");
  EXPECT_EQ(WaitFinished(*client, next)["status"], "cancelled");
}

TEST(DaemonSchedules, MissedSlotsAfterDowntimeFollowTheMissedRunPolicy) {
  TempDir dir;
  TestClock clock(dir.path() / "clock");
  clock.Set(kT0 + 30);
  DaemonProcess daemon(Flags(clock));
  ASSERT_TRUE(daemon.Start());
  std::string skip, once;
  {
    auto client = daemon.Client();
    skip = Create(*client, Schedule("*/5 * * * *", QuickJob(), "allow", "skip"));
    once = Create(*client, Schedule("*/5 * * * *", QuickJob(), "allow", "run_once"));
  }
  EXPECT_EQ(daemon.Kill(SIGTERM), 0);
  // Down for over an hour: every slot up to 01:00 is missed (01:00 is older than the 60 s grace).
  clock.Set(kT0 + 3600 + 150);
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const nlohmann::json skipped = WaitRuns(*client, skip, 1);
  const nlohmann::json ran = WaitRuns(*client, once, 1);
  WaitTwoTicks(*client);
  ASSERT_EQ(Runs(*client, skip).size(), 1u);
  ASSERT_EQ(Runs(*client, once).size(), 1u);
  EXPECT_EQ(skipped[0]["outcome"], "missed");
  EXPECT_TRUE(skipped[0]["job_id"].is_null());
  EXPECT_EQ(ran[0]["trigger"], "missed");
  EXPECT_EQ(ran[0]["outcome"], "started");
  EXPECT_EQ(ran[0]["slot_at"], "2030-01-01T01:00:00.000Z");  // the latest missed slot
  EXPECT_EQ(WaitFinished(*client, ran[0]["job_id"])["status"], "succeeded");
  // The run's outcome stays what the scheduler did; its status follows the job to its end.
  const nlohmann::json after = Runs(*client, once);
  EXPECT_EQ(after[0]["outcome"], "started");
  EXPECT_EQ(after[0]["status"], "succeeded") << after.dump();
  EXPECT_TRUE(Runs(*client, skip)[0]["status"].is_null());  // a missed slot started nothing
  // Both go on normally from there.
  EXPECT_EQ(ParseBody(client->Get("/v1/schedules/" + skip))["next_fire_at"], "2030-01-01T01:05:00.000Z");
}

TEST(DaemonSchedules, TriggerPatchTrendAndDelete) {
  TempDir dir;
  TestClock clock(dir.path() / "clock");
  clock.Set(kT0 + 30);
  DaemonProcess daemon(Flags(clock));
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  nlohmann::json sweep = nlohmann::json::parse(
      ReadText(std::filesystem::path(DLCC_EXAMPLES_DIR) / "sweeps" / "planar-chain-grid.json"));
  sweep["parameters"][0] = {{"pointer", "/task/duration_s"}, {"values", {0.9, 1.1}}};
  sweep["parameters"].erase(1);
  sweep["template"]["solver"] = {{"enabled", false}};
  nlohmann::json schedule = {{"schema", "dlcc.schedule/1"}, {"name", "nightly"}, {"cron", "0 2 * * *"},
                             {"time_zone", "Europe/Berlin"}, {"sweep", sweep}};
  const std::string id = Create(*client, schedule);
  // 02:00 in Berlin (CET, +01:00) is 01:00 UTC.
  EXPECT_EQ(ParseBody(client->Get("/v1/schedules/" + id))["next_fire_at"], "2030-01-01T01:00:00.000Z");
  httplib::Result trigger = client->Post("/v1/schedules/" + id + "/trigger", "", "application/json");
  ASSERT_EQ(trigger->status, 201) << trigger->body;
  const nlohmann::json run = nlohmann::json::parse(trigger->body);
  EXPECT_EQ(run["trigger"], "manual");
  const std::string sweep_id = run["sweep_id"];
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (ParseBody(client->Get("/v1/sweeps/" + sweep_id))["finished_at"].is_null()) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(ParseBody(client->Get("/v1/sweeps/" + sweep_id))["schedule_id"], id);
  EXPECT_EQ(Runs(*client, id)[0]["status"], "succeeded") << Runs(*client, id).dump();
  EXPECT_EQ(ParseBody(client->Get("/v1/sweeps?schedule=" + id))["sweeps"].size(), 1u);
  // Its jobs say which schedule started them, and the jobs list filters by it.
  const nlohmann::json listed = ParseBody(client->Get("/v1/jobs?schedule=" + id));
  ASSERT_EQ(listed["jobs"].size(), 2u) << listed.dump();
  for (const nlohmann::json& job : listed["jobs"]) {
    EXPECT_EQ(job["schedule_id"], id);
    EXPECT_EQ(job["sweep_id"], sweep_id);
    EXPECT_EQ(ParseBody(client->Get("/v1/jobs/" + job["id"].get<std::string>()))["schedule_id"], id);
  }
  const nlohmann::json trend = ParseBody(client->Get("/v1/schedules/" + id + "/trend"));
  ASSERT_EQ(trend["runs"].size(), 1u) << trend.dump();
  EXPECT_EQ(trend["runs"][0]["rows"].size(), 2u);
  // The trend's headline statistics against each job's own result, fetched one by one.
  const nlohmann::json summary = ParseBody(client->Get("/v1/sweeps/" + sweep_id + "/summary"));
  ASSERT_EQ(summary["rows"].size(), 2u) << summary.dump();
  std::vector<double> headlines;
  for (const nlohmann::json& row : summary["rows"]) {
    const nlohmann::json result = ParseBody(client->Get("/v1/jobs/" + row["job_id"].get<std::string>() + "/result"));
    ASSERT_TRUE(result["summary"]["headline_dlcc_kg"].is_number()) << result["summary"].dump();
    headlines.push_back(result["summary"]["headline_dlcc_kg"].get<double>());
  }
  ASSERT_NE(headlines[0], headlines[1]);  // two durations, two capacities: min and max differ
  const nlohmann::json& headline = trend["runs"][0]["headline"];
  ASSERT_TRUE(headline["min_kg"].is_number()) << trend.dump();
  EXPECT_DOUBLE_EQ(headline["min_kg"].get<double>(), std::min(headlines[0], headlines[1]));
  EXPECT_DOUBLE_EQ(headline["max_kg"].get<double>(), std::max(headlines[0], headlines[1]));
  EXPECT_DOUBLE_EQ(headline["mean_kg"].get<double>(), 0.5 * (headlines[0] + headlines[1]));
  // Pause, a bad change, resume, delete.
  httplib::Result paused = client->Patch("/v1/schedules/" + id, R"({"paused": true})", "application/merge-patch+json");
  ASSERT_EQ(paused->status, 200) << paused->body;
  EXPECT_TRUE(nlohmann::json::parse(paused->body)["next_fire_at"].is_null());
  httplib::Result bad = client->Patch("/v1/schedules/" + id, R"({"cron": "0 25 * * *"})", "application/json");
  ASSERT_EQ(bad->status, 400);
  EXPECT_EQ(nlohmann::json::parse(bad->body)["problems"][0]["message"], "hour field: 25 out of range 0-23");
  httplib::Result immutable = client->Patch("/v1/schedules/" + id, R"({"schema": "x"})", "application/json");
  EXPECT_EQ(immutable->status, 400);
  httplib::Result resumed = client->Patch("/v1/schedules/" + id, R"({"paused": false, "cron": "30 3 * * MON-FRI"})", "application/json");
  ASSERT_EQ(resumed->status, 200) << resumed->body;
  // 2030-01-01 is a Tuesday: 03:30 CET = 02:30 UTC.
  EXPECT_EQ(nlohmann::json::parse(resumed->body)["next_fire_at"], "2030-01-01T02:30:00.000Z");
  EXPECT_EQ(client->Delete("/v1/schedules/" + id)->status, 204);
  EXPECT_EQ(client->Get("/v1/schedules/" + id)->status, 404);
  EXPECT_EQ(client->Post("/v1/schedules/" + id + "/trigger", "", "application/json")->status, 404);
}

}  // namespace
}  // namespace dlcc::testing_support

// Integration tests of dlccd's front door, over real HTTP against a real daemon process: every
// invalid example of schemas/ answered 400 with its declared pointers, hostile input of every
// kind answered 4xx (never 5xx) while the daemon keeps serving, auth and roles, limits,
// 200 concurrent submissions with idempotent retries, listing with filters and pages.
#include <atomic>
#include <filesystem>
#include <mutex>
#include <set>

#include <gtest/gtest.h>

#include "tests/server/daemon_process.h"

namespace dlcc::testing_support {
namespace {

// A job that finishes in milliseconds: the given path only, coarsely sampled.
std::string QuickJob(const std::string& name = "quick") {
  nlohmann::json job = nlohmann::json::parse(ExampleText("arm2-line"));
  job["name"] = name;
  job["given_path"] = {{"samples", 101}};
  job["solver"] = {{"enabled", false}};
  return job.dump();
}

nlohmann::json Post(httplib::Client& client, const std::string& body, int expected_status,
                    const std::string& type = "application/json") {
  httplib::Result r = client.Post("/v1/jobs", body, type);
  EXPECT_TRUE(r) << "no answer";
  if (!r) return nullptr;
  EXPECT_EQ(r->status, expected_status) << r->body.substr(0, 500);
  if (expected_status >= 400) {
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json");
  }
  return nlohmann::json::parse(r->body, nullptr, false);
}

void ExpectServing(const DaemonProcess& daemon) {
  auto client = daemon.Client();
  httplib::Result r = client->Get("/healthz");
  ASSERT_TRUE(r) << "the daemon stopped answering; log:\n" << daemon.Log();
  EXPECT_EQ(r->status, 200);
}

TEST(DaemonInput, EveryInvalidExampleGets400WithItsDeclaredPointers) {
  DaemonProcess daemon;
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  int checked = 0;
  std::vector<std::filesystem::path> files;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::filesystem::path(DLCC_EXAMPLES_DIR) / "invalid")) {
    files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const std::filesystem::path& file : files) {
    SCOPED_TRACE(file.filename().string());
    const nlohmann::json example = nlohmann::json::parse(ReadText(file));
    const nlohmann::json problem = Post(*client, example["job"].dump(), 400);
    ASSERT_TRUE(problem.is_object());
    EXPECT_EQ(problem["status"], 400);
    std::set<std::pair<std::string, std::string>> got;
    for (const auto& p : problem["problems"]) {
      got.insert({p["pointer"].get<std::string>(), p["code"].get<std::string>()});
    }
    for (const auto& expected : example["expect"]) {
      const std::pair<std::string, std::string> want = {expected["pointer"].get<std::string>(),
                                                        expected["code"].get<std::string>()};
      EXPECT_TRUE(got.count(want))
          << "missing " << expected.dump() << " in " << problem.dump();
    }
    ++checked;
  }
  EXPECT_GE(checked, 60);
  const nlohmann::json jobs = ParseBody(client->Get("/v1/jobs"));
  EXPECT_TRUE(jobs["jobs"].empty()) << "an invalid job was stored";
}

TEST(DaemonInput, HostileInputGets4xxNever5xxAndTheDaemonKeepsServing) {
  DaemonProcess daemon;
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  // Malformed JSON.
  for (const char* text : {"", "{", "{\"schema\": }", "[1, 2", "nul", "{\"a\":1}}", "\xff\xfe"}) {
    SCOPED_TRACE(text);
    const nlohmann::json p = Post(*client, text, 400);
    EXPECT_EQ(p["problems"][0]["code"], "not_json");
  }
  // Wrong types and huge numbers, each pointed at.
  nlohmann::json job = nlohmann::json::parse(QuickJob());
  job["task"]["duration_s"] = "one second";
  EXPECT_EQ(Post(*client, job.dump(), 400)["problems"][0]["pointer"], "/task/duration_s");
  std::string huge = QuickJob();
  huge.replace(huge.find("\"duration_s\":") + 13, 3, "1e400");
  Post(*client, huge, 400);
  job = nlohmann::json::parse(QuickJob());
  job["given_path"]["samples"] = 1e300;
  EXPECT_EQ(Post(*client, job.dump(), 400)["problems"][0]["pointer"], "/given_path/samples");
  job = nlohmann::json::parse(QuickJob());
  job["task"]["duration_s"] = -1e308;
  EXPECT_EQ(Post(*client, job.dump(), 400)["problems"][0]["pointer"], "/task/duration_s");
  // Deep nesting, both inside a value and as the whole body.
  Post(*client, std::string(100000, '[') + std::string(100000, ']'), 400);
  std::string deep = QuickJob();
  deep.insert(deep.size() - 1, ",\"x\":" + std::string(5000, '[') + std::string(5000, ']'));
  EXPECT_EQ(Post(*client, deep, 400)["problems"][0]["code"], "too_deep");
  // A 10 MB body.
  Post(*client, "{\"name\":\"" + std::string(10 << 20, 'a') + "\"}", 413);
  // Wrong content types.
  Post(*client, QuickJob(), 415, "text/plain");
  Post(*client, QuickJob(), 415, "application/x-www-form-urlencoded");
  // Bad query parameters and headers.
  EXPECT_EQ(client->Post("/v1/jobs?priority=high", QuickJob(), "application/json")->status, 400);
  EXPECT_EQ(client->Post("/v1/jobs?time_limit_s=-5", QuickJob(), "application/json")->status, 400);
  EXPECT_EQ(client->Post("/v1/jobs?colour=red", QuickJob(), "application/json")->status, 400);
  EXPECT_EQ(client->Get("/v1/jobs?status=done")->status, 400);
  EXPECT_EQ(client->Get("/v1/jobs?limit=0")->status, 400);
  EXPECT_EQ(client->Get("/v1/jobs?limit=99999999999999999999")->status, 400);
  EXPECT_EQ(client->Get("/v1/jobs?page_token=garbage")->status, 400);
  EXPECT_EQ(client->Get("/v1/jobs?created_after=yesterday")->status, 400);
  // Unknown routes, ids that cannot exist, traversal attempts, wrong methods.
  EXPECT_EQ(client->Get("/v2/jobs")->status, 404);
  EXPECT_EQ(client->Get("/v1/jobs/j0000/result")->status, 404);
  EXPECT_EQ(client->Get("/v1/jobs/..%2f..%2fetc%2fpasswd")->status, 404);
  EXPECT_EQ(client->Get("/v1/jobs/../../etc/passwd")->status, 404);
  EXPECT_EQ(client->Get("/v1/examples/..%2F..%2Fjob.schema")->status, 404);
  EXPECT_EQ(client->Delete("/v1/jobs")->status, 405);
  EXPECT_EQ(client->Put("/v1/jobs/abc", "{}", "application/json")->status, 405);
  ExpectServing(daemon);
  // The request log has no 5xx.
  const std::string metrics = client->Get("/metrics")->body;
  EXPECT_EQ(metrics.find("status=\"5"), std::string::npos) << metrics;
}

TEST(DaemonInput, TokensAndRolesGuardEveryRouteButHealth) {
  TempDir config_dir;
  const std::filesystem::path config = config_dir.path() / "dlccd.toml";
  std::ofstream(config) << "[[auth.tokens]]\nname = \"reader\"\ntoken = \"read-token-0123456789\"\n"
                           "role = \"read\"\n[[auth.tokens]]\nname = \"alice\"\n"
                           "token = \"submit-token-0123456789\"\nrole = \"submit\"\n";
  DaemonProcess daemon({"--config", config.string()});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  EXPECT_EQ(client->Get("/healthz")->status, 200);
  httplib::Result anonymous = client->Get("/v1/jobs");
  EXPECT_EQ(anonymous->status, 401);
  EXPECT_NE(anonymous->get_header_value("WWW-Authenticate").find("Bearer"), std::string::npos);
  EXPECT_EQ(client->Get("/metrics")->status, 401);
  EXPECT_EQ(client->Post("/v1/jobs", QuickJob(), "application/json")->status, 401);
  client->set_bearer_token_auth("wrong-token-0123456789");
  EXPECT_EQ(client->Get("/v1/jobs")->status, 401);
  client->set_bearer_token_auth("read-token-0123456789");
  EXPECT_EQ(client->Get("/v1/jobs")->status, 200);
  EXPECT_EQ(client->Post("/v1/jobs", QuickJob(), "application/json")->status, 403);
  client->set_bearer_token_auth("submit-token-0123456789");
  httplib::Result created = client->Post("/v1/jobs", QuickJob(), "application/json");
  ASSERT_EQ(created->status, 201) << created->body;
  const std::string id = nlohmann::json::parse(created->body)["id"];
  client->set_bearer_token_auth("read-token-0123456789");
  EXPECT_EQ(client->Post("/v1/jobs/" + id + "/cancel")->status, 403);
  EXPECT_EQ(WaitFinished(*client, id)["status"], "succeeded");
}

TEST(DaemonInput, WithoutTokensTheDaemonRefusesANonLoopbackAddress) {
  TempDir dir;
  const std::string command = std::string(DLCCD_PATH) + " --data-dir " + dir.path().string() +
                              " --listen 0.0.0.0:0 2> " + (dir.path() / "err").string();
  const int status = std::system(command.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(ReadText(dir.path() / "err").find("without auth tokens"), std::string::npos);
}

TEST(DaemonInput, TheExampleConfigParsesAndABadOneNamesEveryProblem) {
  TempDir dir;
  const std::string example = std::string(DLCC_SOURCE_DIR) + "/deploy/dlccd.example.toml";
  const std::string ok = std::string(DLCCD_PATH) + " --config " + example + " --print-routes > " +
                         (dir.path() / "routes").string();
  EXPECT_EQ(std::system(ok.c_str()), 0);
  EXPECT_NE(ReadText(dir.path() / "routes").find("POST /v1/jobs submit"), std::string::npos);
  const std::filesystem::path bad = dir.path() / "bad.toml";
  std::ofstream(bad) << "[limits]\nmax_starts = 0\ncolour = 1\n[server]\nlisten = \"nowhere\"\n[bar]\n"
                         "[workers]\ncrosscheck = \"thread\"\n";
  const std::string command = std::string(DLCCD_PATH) + " --config " + bad.string() + " 2> " +
                              (dir.path() / "err").string();
  EXPECT_EQ(WEXITSTATUS(std::system(command.c_str())), 2);
  const std::string err = ReadText(dir.path() / "err");
  for (const char* expected : {"[limits] max_starts must be in [1, 64], got 0",
                               "[limits] colour is not a known key", "[bar] unknown table",
                               "[server] listen must be HOST:PORT",
                               "[workers] crosscheck must be \"process\" or \"in_process\", got \"thread\""}) {
    EXPECT_NE(err.find(expected), std::string::npos) << expected << " not in:\n" << err;
  }
}

TEST(DaemonInput, AFullQueueAnswers429WithRetryAfter) {
  DaemonProcess daemon({"--workers", "1", "--max-queued", "2"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  nlohmann::json slow = nlohmann::json::parse(ExampleText("biped10-line"));
  slow["discretization"] = {{"set_points", 400}};
  std::vector<std::string> ids;
  int full = 0;
  for (int k = 0; k < 6; ++k) {
    httplib::Result r = client->Post("/v1/jobs", slow.dump(), "application/json");
    ASSERT_TRUE(r);
    if (r->status == 429) {
      ++full;
      EXPECT_FALSE(r->get_header_value("Retry-After").empty());
    } else {
      ASSERT_EQ(r->status, 201) << r->body;
      ids.push_back(nlohmann::json::parse(r->body)["id"]);
    }
  }
  EXPECT_GE(full, 3);
  for (const std::string& id : ids) client->Post("/v1/jobs/" + id + "/cancel");
  for (const std::string& id : ids) EXPECT_EQ(WaitFinished(*client, id)["status"], "cancelled");
}

TEST(DaemonInput, LimitsOnSetPointsAndStartsPointAtTheField) {
  DaemonProcess daemon;
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  nlohmann::json job = nlohmann::json::parse(ExampleText("arm2-line"));
  // Above the engine's own 5000 as between 2000 and 5000, one problem names the server's limit.
  for (const int set_points : {4000, 6000}) {
    job["discretization"] = {{"set_points", set_points}};
    const nlohmann::json p = Post(*client, job.dump(), 400);
    ASSERT_EQ(p["problems"].size(), 1u) << p.dump();
    EXPECT_EQ(p["problems"][0]["pointer"], "/discretization/set_points");
    EXPECT_EQ(p["problems"][0]["code"], "over_limit");
    EXPECT_EQ(p["problems"][0]["message"], "at most 2000 set points are allowed here (max_set_points), got " +
                                               std::to_string(set_points));
  }
  job["discretization"] = {{"set_points", 40}};
  job["solver"] = {{"starts", nlohmann::json::array()}};
  for (int i = 0; i < 17; ++i) job["solver"]["starts"].push_back({{"type", "perturbed"}, {"seed", i}});
  const nlohmann::json p = Post(*client, job.dump(), 400);
  EXPECT_EQ(p["problems"][0]["pointer"], "/solver/starts");
  EXPECT_EQ(p["problems"][0]["code"], "over_limit");
  EXPECT_EQ(p["problems"][0]["message"], "at most 16 starts are allowed here (max_starts), got 17");
}

TEST(DaemonInput, TwoHundredConcurrentSubmissionsAreEachStoredOnceAndRetriesCreateNothing) {
  DaemonProcess daemon({"--workers", "2"});
  ASSERT_TRUE(daemon.Start());
  constexpr int kThreads = 8, kPerThread = 25;
  std::mutex mutex;
  std::set<std::string> ids;
  std::map<std::string, std::string> id_of_key;
  std::atomic<int> created{0}, failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      auto client = daemon.Client();
      for (int k = 0; k < kPerThread; ++k) {
        const std::string key = "key-" + std::to_string(t) + "-" + std::to_string(k);
        const std::string body = QuickJob("concurrent " + key);
        httplib::Headers headers = {{"Idempotency-Key", key}};
        httplib::Result r = client->Post("/v1/jobs", headers, body, "application/json");
        if (!r || r->status != 201) {
          ++failures;
          continue;
        }
        ++created;
        const std::string id = nlohmann::json::parse(r->body)["id"];
        // The retry a client makes when it did not see the answer: the same job comes back.
        httplib::Result again = client->Post("/v1/jobs", headers, body, "application/json");
        const std::lock_guard<std::mutex> lock(mutex);
        EXPECT_TRUE(ids.insert(id).second) << "duplicate id " << id;
        id_of_key[key] = id;
        if (!again || again->status != 201 ||
            nlohmann::json::parse(again->body)["id"] != id ||
            again->get_header_value("Idempotent-Replayed") != "true") {
          ADD_FAILURE() << "the retry of " << key << " did not return the original job";
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(created.load(), kThreads * kPerThread);
  auto client = daemon.Client();
  // Same key, different body: 409.
  httplib::Result conflict = client->Post("/v1/jobs", {{"Idempotency-Key", "key-0-0"}},
                                          QuickJob("something else"), "application/json");
  EXPECT_EQ(conflict->status, 409);
  // Every 201 is a stored job, exactly once: walk every page.
  std::set<std::string> listed;
  std::string token;
  int pages = 0;
  do {
    const std::string path = "/v1/jobs?limit=37" + (token.empty() ? "" : "&page_token=" + token);
    const nlohmann::json page = ParseBody(client->Get(path));
    for (const auto& job : page["jobs"]) EXPECT_TRUE(listed.insert(job["id"]).second);
    token = page["next_page_token"].is_string() ? page["next_page_token"].get<std::string>() : "";
    ++pages;
  } while (!token.empty() && pages < 100);
  EXPECT_EQ(listed, ids);
  EXPECT_EQ(pages, (kThreads * kPerThread + 36) / 37);
  // Filters: by name, by status once all have run, by creation time.
  const nlohmann::json by_name = ParseBody(client->Get("/v1/jobs?name=concurrent%20key-3-7"));
  ASSERT_EQ(by_name["jobs"].size(), 1u);
  EXPECT_EQ(by_name["jobs"][0]["id"], id_of_key["key-3-7"]);
  for (const std::string& id : ids) WaitFinished(*client, id);
  const nlohmann::json succeeded = ParseBody(client->Get("/v1/jobs?status=succeeded&limit=500"));
  EXPECT_EQ(succeeded["jobs"].size(), ids.size());
  EXPECT_TRUE(ParseBody(client->Get("/v1/jobs?created_after=2999-01-01T00:00:00Z"))["jobs"].empty());
  EXPECT_EQ(ParseBody(client->Get("/v1/jobs?created_before=2999-01-01T00:00:00%2B01:00&limit=500"))["jobs"].size(),
            ids.size());
}

TEST(DaemonInput, CapabilitiesPresetsAndExamplesDescribeTheServer) {
  DaemonProcess daemon;
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const nlohmann::json capabilities = ParseBody(client->Get("/v1/capabilities"));
  EXPECT_EQ(capabilities["lp_backends"], nlohmann::json({"clp", "glpk"}));
  EXPECT_EQ(capabilities["limits"]["max_set_points"], 2000);
  // What this daemon really runs on (this suite runs on SQLite, PostgreSQL and Slurm).
  EXPECT_EQ(capabilities["store"], DaemonProcess::OnPostgres() ? "postgresql" : "sqlite") << capabilities.dump();
  EXPECT_EQ(capabilities["executor"], DaemonProcess::OnSlurm() ? "slurm" : "local") << capabilities.dump();
  const nlohmann::json presets = ParseBody(client->Get("/v1/presets"));
  std::set<std::string> names;
  for (const auto& p : presets["presets"]) names.insert(p["name"]);
  EXPECT_TRUE(names.count("biped10") && names.count("arm2"));
  const nlohmann::json examples = ParseBody(client->Get("/v1/examples"));
  // Every file of schemas/examples/valid is served, and nothing else.
  std::set<std::string> served, shipped;
  for (const auto& e : examples["examples"]) served.insert(e["name"].get<std::string>());
  for (const auto& entry :
       std::filesystem::directory_iterator(std::filesystem::path(DLCC_EXAMPLES_DIR) / "valid")) {
    if (entry.path().extension() == ".json") shipped.insert(entry.path().stem().string());
  }
  EXPECT_EQ(served, shipped) << examples.dump();
  httplib::Result example = client->Get("/v1/examples/biped10-line");
  ASSERT_EQ(example->status, 200);
  EXPECT_EQ(nlohmann::json::parse(example->body), nlohmann::json::parse(ExampleText("biped10-line")));
  EXPECT_EQ(client->Get("/readyz")->status, 200);
  const std::string metrics = client->Get("/metrics")->body;
  for (const char* name : {"dlcc_jobs{status=\"queued\"}", "dlcc_queue_depth", "dlcc_workers_busy",
                           "dlcc_http_request_seconds_bucket", "dlcc_ilp_iterations_total", "dlcc_result_store_seconds_total",
                           "dlcc_data_dir_bytes", "dlcc_worker_utilisation"}) {
    EXPECT_NE(metrics.find(name), std::string::npos) << name;
  }
}

}  // namespace
}  // namespace dlcc::testing_support

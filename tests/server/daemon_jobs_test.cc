// Integration tests of dlccd running jobs, over real HTTP against a real daemon process: every
// shipped example from submission to archive (compared with `dlcc solve`), live progress as
// Server-Sent Events, cancellation of a running job, and kill -9 in the middle of jobs.
#include <signal.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/server/daemon_process.h"

namespace dlcc::testing_support {
namespace {

// `dlcc solve JOB --out DIR` for the same job text: the reference result.
nlohmann::json SolveLocally(const std::string& job_text, const TempDir& scratch,
                            const std::string& tag) {
  const std::filesystem::path job = scratch.path() / (tag + ".json");
  const std::filesystem::path out = scratch.path() / (tag + "-out");
  std::ofstream(job) << job_text;
  const std::string command = std::string(DLCC_CLI_PATH) + " solve " + job.string() + " --out " +
                              out.string() + " > /dev/null";
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  return nlohmann::json::parse(ReadText(out / "result.json"));
}

std::string Submit(httplib::Client& client, const std::string& body) {
  httplib::Result r = client.Post("/v1/jobs", body, "application/json");
  EXPECT_TRUE(r);
  if (!r) return "";
  EXPECT_EQ(r->status, 201) << r->body;
  EXPECT_EQ(r->get_header_value("Location").rfind("/v1/jobs/", 0), 0u);
  return nlohmann::json::parse(r->body).value("id", "");
}

// A job that runs long enough to be seen running and cancelled (about a minute).
std::string LongJob() { return SlowJob(400); }

TEST(DaemonJobs, EveryShippedExampleFromSubmissionToArchiveMatchesDlccSolve) {
  DaemonProcess daemon({"--workers", "2"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const std::vector<std::string> examples = {
      "arm2-circle",    "arm2-line",          "arm2-line-explicit-start", "arm2-line-solver-options",
      "biped10-circle", "biped10-line",       "joint-path",               "planar-chain-arm",
      "planar-chain-waypoints", "urdf-arm6-line"};
  std::map<std::string, std::string> ids;
  for (const std::string& name : examples) ids[name] = Submit(*client, ExampleText(name));
  TempDir scratch;
  for (const std::string& name : examples) {
    SCOPED_TRACE(name);
    const std::string& id = ids[name];
    const nlohmann::json job = WaitFinished(*client, id);
    ASSERT_EQ(job["status"], "succeeded") << job.dump(2) << daemon.Log();
    EXPECT_EQ(job["attempts"], 1);
    EXPECT_TRUE(job["summary"].contains("headline_dlcc_kg")) << job.dump();

    httplib::Result result = client->Get("/v1/jobs/" + id + "/result");
    ASSERT_TRUE(result);
    ASSERT_EQ(result->status, 200);
    const nlohmann::json served = nlohmann::json::parse(result->body);
    const nlohmann::json local = SolveLocally(ExampleText(name), scratch, name);
    EXPECT_EQ(WithoutWallClock(served), WithoutWallClock(local))
        << "the daemon's result differs from dlcc solve's";
    // The job's view: the result's summary, and its timings beside them.
    nlohmann::json view_summary = job["summary"];
    EXPECT_EQ(view_summary["timings"], served["timings"]);
    view_summary.erase("timings");
    EXPECT_EQ(view_summary, served["summary"]);

    // The archive, unpacked by tar (an independent reader).
    httplib::Result archive = client->Get("/v1/jobs/" + id + "/archive");
    ASSERT_TRUE(archive);
    ASSERT_EQ(archive->status, 200);
    EXPECT_EQ(archive->get_header_value("Content-Type"), "application/gzip");
    const std::filesystem::path tgz = scratch.path() / (name + ".tar.gz");
    std::ofstream(tgz, std::ios::binary) << archive->body;
    const std::filesystem::path unpacked = scratch.path() / (name + "-unpacked");
    std::filesystem::create_directories(unpacked);
    const std::string tar = "tar -xzf " + tgz.string() + " -C " + unpacked.string();
    ASSERT_EQ(std::system(tar.c_str()), 0);
    const std::filesystem::path folder = unpacked / ("dlcc-" + id);
    std::set<std::string> files;
    for (const auto& entry : std::filesystem::directory_iterator(folder)) {
      files.insert(entry.path().filename().string());
    }
    for (const char* expected : {"job.json", "result.json", "given_path_series.csv",
                                 "optimal_trajectory.csv", "refined_trajectory.csv", "optimal_history.csv",
                                 "README.txt", "report.html"}) {
      EXPECT_TRUE(files.count(expected)) << expected << " missing from the archive";
    }
    EXPECT_EQ(nlohmann::json::parse(ReadText(folder / "job.json")),
              nlohmann::json::parse(ExampleText(name)));
    EXPECT_EQ(nlohmann::json::parse(ReadText(folder / "result.json")), served);
    const std::string readme = ReadText(folder / "README.txt");
    for (const std::string& file : files) EXPECT_NE(readme.find(file), std::string::npos) << file;
    // The offline report carries the result inline (every '<' escaped), not the placeholder.
    const std::string report = ReadText(folder / "report.html");
    EXPECT_EQ(report.find("@DLCC_DATA@"), std::string::npos);
    EXPECT_NE(report.find("\"headline_dlcc_kg\""), std::string::npos);
    const std::string series = ReadText(folder / "given_path_series.csv");
    EXPECT_EQ(series.rfind("t_s,", 0), 0u) << series.substr(0, 80);
    // The trajectory CSVs hold what README.txt says they hold, and the same numbers as result.json:
    // a row per node, the first row's q the trajectory's first node.
    for (const auto& [file, key] : {std::pair<std::string, std::string>{"optimal_trajectory.csv", "optimal"},
                                    {"refined_trajectory.csv", "refined"}}) {
      std::istringstream lines(ReadText(folder / file));
      std::string header, first;
      std::getline(lines, header);
      std::getline(lines, first);
      for (const char* column : {"tau_lower_", "tau_upper_", "qddd_", "ee_x_m"}) {
        EXPECT_NE(header.find(column), std::string::npos) << file << " has no " << column << " column";
      }
      const nlohmann::json& trajectory = served[key]["trajectory"];
      EXPECT_EQ(header.find("zmp_x_m") != std::string::npos, trajectory.contains("zmp_x_m")) << file;
      int rows = 1;
      for (std::string row; std::getline(lines, row);) rows += row.empty() ? 0 : 1;
      EXPECT_EQ(rows, static_cast<int>(trajectory["t_s"].size())) << file;
      std::istringstream cells(first);
      std::string t, q0;
      std::getline(cells, t, ',');
      std::getline(cells, q0, ',');
      EXPECT_NEAR(std::stod(q0), trajectory["q_rad"][0][0].get<double>(), 1e-11) << file;
    }

    httplib::Result csv = client->Get("/v1/jobs/" + id + "/files/optimal_history.csv");
    ASSERT_TRUE(csv);
    EXPECT_EQ(csv->status, 200);
    EXPECT_EQ(csv->body, ReadText(folder / "optimal_history.csv"));
  }
}

// Honest answers (docs/METHOD.md section 7): an optimum whose continuous integration breaks a
// stated limit is never called verified or converged and never becomes the headline; the
// summary puts the user's path first and names the failing constraint. The job
// (tests/jobs/arm3-jerk80-unverified.json) breaks its jerk limit by orders of magnitude.
TEST(DaemonJobs, AnOptimumThatIsNotVerifiedIsNeverTheHeadline) {
  DaemonProcess daemon({"--workers", "1"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const std::string text =
      ReadText(std::filesystem::path(DLCC_EXAMPLES_DIR) / ".." / ".." / "tests" / "jobs" / "arm3-jerk80-unverified.json");
  const std::string id = Submit(*client, text);
  const nlohmann::json job = WaitFinished(*client, id);
  ASSERT_EQ(job["status"], "succeeded") << job.dump(2) << daemon.Log();
  httplib::Result got = client->Get("/v1/jobs/" + id + "/result");
  ASSERT_TRUE(got);
  ASSERT_EQ(got->status, 200);
  const nlohmann::json result = nlohmann::json::parse(got->body);
  const nlohmann::json& s = result["summary"];
  EXPECT_EQ(s["headline_kind"], "given_path") << s.dump(2);
  EXPECT_EQ(s["headline_dlcc_kg"], result["given_path"]["dlcc_kg"]);
  EXPECT_EQ(s["optimal_verified"], false);
  EXPECT_NE(s["refined_verified"], true);
  ASSERT_TRUE(s["optimum_failure"].is_object()) << s.dump(2);
  EXPECT_EQ(s["optimum_failure"]["constraint"], "jerk");
  EXPECT_GT(s["optimum_failure"]["value"].get<double>(), 80.0);
  const std::string sentence = s["text"];
  EXPECT_EQ(sentence.rfind("On your path: ", 0), 0u) << sentence;
  EXPECT_NE(sentence.find("NOT verified: jerk"), std::string::npos) << sentence;
  EXPECT_NE(sentence.find("The headline is therefore given path"), std::string::npos) << sentence;
  // Both verifications fail, each listing its failures; the refinement is not "converged".
  for (const nlohmann::json* v : {&result["optimal"]["verification"], &result["refined"]["verification"]}) {
    EXPECT_EQ((*v)["verified"], false) << v->dump(2);
    EXPECT_EQ((*v)["integrated"], true);
    ASSERT_FALSE((*v)["failures"].empty());
    EXPECT_EQ((*v)["message"].get<std::string>().rfind("Not verified", 0), 0u);
    bool jerk = false, end = false;
    for (const nlohmann::json& f : (*v)["failures"]) {
      jerk = jerk || f["constraint"] == "jerk";
      end = end || f["constraint"] == "final_state";
      EXPECT_FALSE(f["description"].get<std::string>().empty());
    }
    EXPECT_TRUE(jerk && end) << (*v)["failures"].dump(2);
  }
  EXPECT_NE(result["refined"]["status"], "converged");
  ASSERT_TRUE(result["refined"]["worst_constraint"].is_object());
  EXPECT_EQ(result["refined"]["worst_constraint"]["constraint"], "jerk");
  // The jobs list carries the same verdict.
  EXPECT_EQ(job["summary"]["headline_kind"], "given_path");
}

TEST(DaemonJobs, EventStreamShowsLiveProgressUntilTheEnd) {
  DaemonProcess daemon({"--workers", "1"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  // The job waits behind a blocker until its stream is open, so every phase is seen however
  // loaded the machine is.
  const std::string blocker = Submit(*client, LongJob());
  const std::string id = Submit(*client, ExampleText("biped10-line"));
  std::thread unblock([&daemon, blocker] {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    daemon.Client()->Post("/v1/jobs/" + blocker + "/cancel");
  });
  std::string stream;
  httplib::Result r = client->Get("/v1/jobs/" + id + "/events",
                                  [&](const char* data, size_t length) {
                                    stream.append(data, length);
                                    return true;
                                  });
  unblock.join();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/event-stream");
  // Parse the events: "event: NAME\ndata: JSON\n\n".
  std::vector<std::pair<std::string, nlohmann::json>> events;
  std::istringstream lines(stream);
  std::string line, event;
  while (std::getline(lines, line)) {
    if (line.rfind("event: ", 0) == 0) event = line.substr(7);
    if (line.rfind("data: ", 0) == 0) events.emplace_back(event, nlohmann::json::parse(line.substr(6)));
  }
  ASSERT_GE(events.size(), 3u) << stream;
  EXPECT_EQ(events.back().first, "end");
  EXPECT_EQ(events.back().second["status"], "succeeded");
  // Brief phases may be coalesced into the next event on a loaded machine (a stream sends the
  // latest state), but the phases come in order and the long ones are seen.
  const std::vector<std::string> order = {"queued", "given_path", "starts", "verification",
                                          "refinement", "crosscheck"};
  int progress_events = 0, max_iteration = 0;
  size_t last_phase = 0;
  std::set<std::string> phases;
  for (const auto& [name, data] : events) {
    if (name != "progress") continue;
    ++progress_events;
    const std::string phase = data["progress"]["phase"].get<std::string>();
    phases.insert(phase);
    const size_t at = std::find(order.begin(), order.end(), phase) - order.begin();
    EXPECT_LT(at, order.size()) << phase;
    EXPECT_GE(at, last_phase) << "phase " << phase << " after " << order[last_phase];
    last_phase = std::max(last_phase, at);
    for (const auto& start : data["progress"]["starts"]) {
      max_iteration = std::max(max_iteration, start["iteration"].get<int>());
      if (start["iteration"].get<int>() > 0) EXPECT_TRUE(start["dlcc_kg"].is_number());
    }
  }
  EXPECT_GT(progress_events, 4);
  EXPECT_GE(max_iteration, 2);
  EXPECT_TRUE(phases.count("refinement")) << nlohmann::json(phases).dump();
  // The cross-check runs beside the verification and the refinement; "crosscheck" is the wait
  // for what is left of it after the refinement, which may be nothing (then the phase can be
  // coalesced away). That it ran, the result says.
  const nlohmann::json result = ParseBody(client->Get("/v1/jobs/" + id + "/result"));
  EXPECT_EQ(result["crosscheck"]["ipopt"]["cold"]["status"], "converged") << result["crosscheck"].dump();
  EXPECT_EQ(result["crosscheck"]["ipopt"]["status"], "converged") << result["crosscheck"].dump();
  // After the end the stored job keeps the last progress.
  const nlohmann::json job = ParseBody(client->Get("/v1/jobs/" + id));
  EXPECT_EQ(job["progress"]["phase"], "succeeded");
}

// The promise is a check of the stop request at every ILP iteration: bounded in iterations, not
// in seconds (a wall-clock bound failed on a loaded machine: 1.38 s and 1.87 s against 1 s).
TEST(DaemonJobs, CancelStopsARunningJobWithinAnIterationAndTheWorkerTakesTheNext) {
  DaemonProcess daemon({"--workers", "1"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const std::string long_id = Submit(*client, LongJob());
  const std::string next_id = Submit(*client, ExampleText("arm2-line"));
  // Wait until the long job is into its ILP iterations.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::vector<int> at_cancel;  // each start's iteration when the cancel is sent
  for (;;) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "the long job never started iterating";
    const nlohmann::json job = ParseBody(client->Get("/v1/jobs/" + long_id));
    if (job["status"] == "running" && job["progress"].is_object() &&
        job["progress"]["starts"][0]["iteration"].get<int>() >= 1) {
      for (const nlohmann::json& start : job["progress"]["starts"]) at_cancel.push_back(start.value("iteration", 0));
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const auto cancelled_at = std::chrono::steady_clock::now();
  httplib::Result cancel = client->Post("/v1/jobs/" + long_id + "/cancel");
  ASSERT_TRUE(cancel);
  EXPECT_TRUE(cancel->status == 202 || cancel->status == 200) << cancel->body;
  nlohmann::json job;
  for (;;) {
    job = ParseBody(client->Get("/v1/jobs/" + long_id));
    if (job["status"] != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - cancelled_at).count();
  std::printf("cancel of a running biped10 job (400 set points) took %.3f s\n", seconds);
  EXPECT_EQ(job["status"], "cancelled") << job.dump();
  EXPECT_EQ(job["error"]["code"], "cancelled");
  // Each start ran at most the iteration in flight and one more (the progress read before the
  // cancel may lag the solver by one) after the request: the stop token is checked every
  // iteration. The saved progress of a cancelled job keeps each start's last iteration.
  ASSERT_TRUE(job["progress"].is_object()) << job.dump();
  const nlohmann::json& starts = job["progress"]["starts"];
  ASSERT_EQ(starts.size(), at_cancel.size());
  for (size_t k = 0; k < at_cancel.size(); ++k) {
    EXPECT_LE(starts[k].value("iteration", 0), at_cancel[k] + 2) << "start " << k << ": " << job["progress"].dump();
  }
  const nlohmann::json next = WaitFinished(*client, next_id);
  EXPECT_EQ(next["status"], "succeeded") << next.dump();
  // A cancelled job has no result.
  EXPECT_EQ(client->Get("/v1/jobs/" + long_id + "/result")->status, 409);
}

// The pid of a child of `parent` whose command line holds `flag`, or -1.
pid_t ChildWithFlag(pid_t parent, const std::string& flag) {
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator("/proc", error)) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    std::getline(stat, line);
    const size_t close = line.rfind(')');  // the name may hold spaces; the fields follow it
    if (close == std::string::npos) continue;
    std::istringstream fields(line.substr(close + 2));
    char state = 0;
    pid_t ppid = -1;
    fields >> state >> ppid;
    if (ppid != parent) continue;
    std::ifstream cmdline(entry.path() / "cmdline");
    const std::string args((std::istreambuf_iterator<char>(cmdline)), std::istreambuf_iterator<char>());
    if (args.find(flag) != std::string::npos) return static_cast<pid_t>(std::stoi(name));
  }
  return -1;
}

// Each Ipopt solve runs in a child process of dlccd (jobs/executor/crosscheck_process.h): one
// killed with SIGKILL fails that cross-check, which says how, and the job still succeeds with
// its ILP and refined results.
TEST(DaemonJobs, AKilledCrosscheckProcessFailsOnlyThatCrosscheck) {
  DaemonProcess daemon({"--workers", "1"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const std::string id = Submit(*client, SlowJob(120));
  pid_t killed = -1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  while (killed < 0 && std::chrono::steady_clock::now() < deadline) {
    const pid_t child = ChildWithFlag(daemon.pid(), "--crosscheck-child");
    if (child > 0 && ::kill(child, SIGKILL) == 0) {
      killed = child;
      break;
    }
    if (ParseBody(client->Get("/v1/jobs/" + id))["status"] != "running" &&
        ParseBody(client->Get("/v1/jobs/" + id))["status"] != "queued") {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_GT(killed, 0) << "no cross-check process was seen while the job ran";
  const nlohmann::json job = WaitFinished(*client, id);
  ASSERT_EQ(job["status"], "succeeded") << job.dump() << daemon.Log();
  const nlohmann::json result = ParseBody(client->Get("/v1/jobs/" + id + "/result"));
  const nlohmann::json& ipopt = result["crosscheck"]["ipopt"];
  // The first solve is the cold one; the one killed is that, or (had it ended first) the warm one.
  const nlohmann::json& failed = ipopt["cold"]["status"] == "failed" ? ipopt["cold"] : ipopt;
  EXPECT_EQ(failed["status"], "failed") << ipopt.dump();
  EXPECT_FALSE(failed["converged"].get<bool>());
  EXPECT_NE(failed["message"].get<std::string>().find("killed by signal 9"), std::string::npos) << failed.dump();
  EXPECT_TRUE(result["optimal"]["dlcc_kg"].is_number()) << result["optimal"].dump();
  EXPECT_TRUE(result["refined"]["dlcc_kg"].is_number()) << result["refined"].dump();
  EXPECT_EQ(ChildWithFlag(daemon.pid(), "--crosscheck-child"), -1) << "a cross-check process is left";
}

// `--crosscheck in_process` (one Ipopt at a time, no child process) gives the same result as
// the default child processes, to the bit.
TEST(DaemonJobs, TheCrosscheckInProcessEqualsTheCrosscheckInAChildProcess) {
  DaemonProcess in_process({"--workers", "1", "--crosscheck", "in_process"});
  ASSERT_TRUE(in_process.Start());
  DaemonProcess child({"--workers", "1"});
  ASSERT_TRUE(child.Start());
  auto a = in_process.Client();
  auto b = child.Client();
  const std::string id_a = Submit(*a, ExampleText("biped10-circle"));
  const std::string id_b = Submit(*b, ExampleText("biped10-circle"));
  ASSERT_EQ(WaitFinished(*a, id_a)["status"], "succeeded");
  ASSERT_EQ(WaitFinished(*b, id_b)["status"], "succeeded");
  const nlohmann::json ra = ParseBody(a->Get("/v1/jobs/" + id_a + "/result"));
  const nlohmann::json rb = ParseBody(b->Get("/v1/jobs/" + id_b + "/result"));
  EXPECT_EQ(ra["crosscheck"]["ipopt"]["status"], "converged") << ra["crosscheck"].dump();
  EXPECT_EQ(WithoutWallClock(ra), WithoutWallClock(rb));
  EXPECT_EQ(ChildWithFlag(in_process.pid(), "--crosscheck-child"), -1);
}

TEST(DaemonJobs, CancellingAQueuedJobIsImmediate) {
  DaemonProcess daemon({"--workers", "1"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const std::string running = Submit(*client, LongJob());
  const std::string queued = Submit(*client, ExampleText("arm2-line"));
  httplib::Result cancel = client->Post("/v1/jobs/" + queued + "/cancel");
  ASSERT_TRUE(cancel);
  EXPECT_EQ(cancel->status, 200) << cancel->body;
  EXPECT_EQ(nlohmann::json::parse(cancel->body)["status"], "cancelled");
  EXPECT_EQ(ParseBody(client->Get("/v1/jobs/" + queued))["attempts"], 0);
  client->Post("/v1/jobs/" + running + "/cancel");
  EXPECT_EQ(WaitFinished(*client, running)["status"], "cancelled");
}

TEST(DaemonJobs, KillNineWhileJobsRunLosesNothingAndResultsMatchAnUninterruptedRun) {
  DaemonProcess daemon({"--workers", "2"});
  ASSERT_TRUE(daemon.Start());
  std::vector<std::string> bodies;
  for (double duration : {0.9, 1.0, 1.1, 1.2, 1.3, 1.4}) {
    nlohmann::json job = nlohmann::json::parse(ExampleText("arm2-line"));
    job["task"]["duration_s"] = duration;
    job["name"] = "arm2 line in " + std::to_string(duration) + " s";
    bodies.push_back(job.dump());
  }
  std::vector<std::string> ids;
  {
    auto client = daemon.Client();
    for (const std::string& body : bodies) ids.push_back(Submit(*client, body));
    // Kill once two jobs are running and none has finished.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    for (;;) {
      ASSERT_LT(std::chrono::steady_clock::now(), deadline);
      const nlohmann::json running = ParseBody(client->Get("/v1/jobs?status=running"));
      if (running["jobs"].size() == 2) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  EXPECT_EQ(daemon.Kill(SIGKILL), -SIGKILL);
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  TempDir scratch;
  int retried = 0;
  for (size_t k = 0; k < ids.size(); ++k) {
    const nlohmann::json job = WaitFinished(*client, ids[k]);
    ASSERT_EQ(job["status"], "succeeded") << job.dump() << daemon.Log();
    retried += job["attempts"].get<int>() > 1 ? 1 : 0;
    const nlohmann::json served = ParseBody(client->Get("/v1/jobs/" + ids[k] + "/result"));
    const nlohmann::json local = SolveLocally(bodies[k], scratch, "job" + std::to_string(k));
    EXPECT_EQ(WithoutWallClock(served), WithoutWallClock(local)) << "job " << k;
  }
  // The two jobs that were running were run again; nothing else was.
  EXPECT_GE(retried, 1);
  EXPECT_LE(retried, 2);
  const nlohmann::json all = ParseBody(client->Get("/v1/jobs?limit=100"));
  EXPECT_EQ(all["jobs"].size(), ids.size()) << "a job was lost or duplicated";
  EXPECT_NE(daemon.Log().find("recovered"), std::string::npos);
}

TEST(DaemonJobs, SigtermPutsRunningJobsBackWithoutCountingTheAttempt) {
  DaemonProcess daemon({"--workers", "1"});
  ASSERT_TRUE(daemon.Start());
  std::string id;
  {
    auto client = daemon.Client();
    id = Submit(*client, LongJob());
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (ParseBody(client->Get("/v1/jobs/" + id))["status"] != "running") {
      ASSERT_LT(std::chrono::steady_clock::now(), deadline);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  EXPECT_EQ(daemon.Kill(SIGTERM), 0) << daemon.Log();
  EXPECT_NE(daemon.Log().find("stopped cleanly"), std::string::npos) << daemon.Log();
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const nlohmann::json job = ParseBody(client->Get("/v1/jobs/" + id));
  // Running again (or queued): its first attempt was given back, so this is attempt 1.
  EXPECT_TRUE(job["status"] == "running" || job["status"] == "queued") << job.dump();
  EXPECT_EQ(job["attempts"].get<int>() <= 1, true) << job.dump();
  client->Post("/v1/jobs/" + id + "/cancel");
  EXPECT_EQ(WaitFinished(*client, id)["status"], "cancelled");
}

TEST(DaemonJobs, HigherPriorityRunsFirst) {
  DaemonProcess daemon({"--workers", "1"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const std::string blocker = Submit(*client, LongJob());
  httplib::Result low = client->Post("/v1/jobs?priority=-5", ExampleText("arm2-line"), "application/json");
  httplib::Result high = client->Post("/v1/jobs?priority=7", ExampleText("arm2-circle"), "application/json");
  ASSERT_EQ(low->status, 201);
  ASSERT_EQ(high->status, 201);
  const std::string low_id = nlohmann::json::parse(low->body)["id"];
  const std::string high_id = nlohmann::json::parse(high->body)["id"];
  EXPECT_EQ(nlohmann::json::parse(high->body)["priority"], 7);
  client->Post("/v1/jobs/" + blocker + "/cancel");
  const nlohmann::json a = WaitFinished(*client, low_id);
  const nlohmann::json b = WaitFinished(*client, high_id);
  ASSERT_EQ(a["status"], "succeeded");
  ASSERT_EQ(b["status"], "succeeded");
  // RFC 3339 UTC with milliseconds compares as text.
  EXPECT_LT(b["finished_at"].get<std::string>(), a["started_at"].get<std::string>())
      << "the later, higher-priority job should have run first";
}

TEST(DaemonJobs, AJobOverItsTimeLimitFailsSayingSo) {
  DaemonProcess daemon({"--workers", "1"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  httplib::Result r = client->Post("/v1/jobs?time_limit_s=1.5", LongJob(), "application/json");
  ASSERT_EQ(r->status, 201) << r->body;
  const std::string id = nlohmann::json::parse(r->body)["id"];
  const nlohmann::json job = WaitFinished(*client, id);
  EXPECT_EQ(job["status"], "failed");
  EXPECT_EQ(job["error"]["code"], "time_limit") << job.dump();
  EXPECT_EQ(job["time_limit_s"], 1.5);
  EXPECT_GE(job["run_s"].get<double>(), 1.5);
}

TEST(DaemonJobs, RetentionRemovesFinishedJobsAndTheirFiles) {
  // 2e-5 days = 1.7 s.
  DaemonProcess daemon({"--workers", "1", "--retention-days", "0.00002"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  nlohmann::json quick = nlohmann::json::parse(ExampleText("arm2-line"));
  quick["solver"] = {{"enabled", false}};
  const std::string id = Submit(*client, quick.dump());
  ASSERT_EQ(WaitFinished(*client, id)["status"], "succeeded");
  EXPECT_TRUE(std::filesystem::exists(daemon.data_dir() / "results" / id));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (client->Get("/v1/jobs/" + id)->status != 404) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "the job was never removed";
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_FALSE(std::filesystem::exists(daemon.data_dir() / "results" / id));
  EXPECT_NE(daemon.Log().find("removed by the retention policy"), std::string::npos);
}

}  // namespace
}  // namespace dlcc::testing_support

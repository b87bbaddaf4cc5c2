// Integration tests of sweeps over real HTTP against a real dlccd: a 3x4 grid whose summary
// equals single-job runs of the same parameters and whose archive holds every job's archive; a
// sweep with one bad generated job rejected whole; cancellation; fair sharing with single jobs.
#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include "tests/server/daemon_process.h"

namespace dlcc::testing_support {
namespace {

std::string SweepText(const std::string& name) {
  return ReadText(std::filesystem::path(DLCC_EXAMPLES_DIR) / "sweeps" / (name + ".json"));
}

nlohmann::json WaitSweepFinished(httplib::Client& client, const std::string& id) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  nlohmann::json sweep;
  while (std::chrono::steady_clock::now() < deadline) {
    sweep = ParseBody(client.Get("/v1/sweeps/" + id));
    if (sweep.is_object() && !sweep["finished_at"].is_null()) return sweep;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ADD_FAILURE() << "sweep " << id << " did not finish: " << sweep.dump();
  return sweep;
}

std::string Submit(httplib::Client& client, const std::string& path, const std::string& body) {
  httplib::Result r = client.Post(path, body, "application/json");
  EXPECT_TRUE(r);
  if (!r) return "";
  EXPECT_EQ(r->status, 201) << r->body.substr(0, 2000);
  return nlohmann::json::parse(r->body).value("id", "");
}

TEST(DaemonSweeps, AGridSweepEqualsSingleJobsAndArchivesEveryJob) {
  DaemonProcess daemon({"--workers", "2"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  const nlohmann::json sweep_description = nlohmann::json::parse(SweepText("planar-chain-grid"));
  const std::string id = Submit(*client, "/v1/sweeps", sweep_description.dump());
  ASSERT_FALSE(id.empty());
  // The same parameters as single jobs, built here independently of the daemon's expansion.
  std::vector<std::pair<nlohmann::json, std::string>> singles;  // (values, job id)
  for (double duration : {0.9, 1.0, 1.1, 1.2}) {
    for (double stall : {15.0, 17.0, 19.0}) {
      nlohmann::json job = sweep_description["template"];
      job["task"]["duration_s"] = duration;
      job["robot"]["planar_chain"]["links"][1]["motor"]["stall_torque_Nm"] = stall;
      singles.push_back({{{"/task/duration_s", duration},
                          {"/robot/planar_chain/links/1/motor/stall_torque_Nm", stall}},
                         Submit(*client, "/v1/jobs", job.dump())});
    }
  }
  const nlohmann::json sweep = WaitSweepFinished(*client, id);
  EXPECT_EQ(sweep["status"], "succeeded") << sweep.dump();
  EXPECT_EQ(sweep["job_count"], 12);
  EXPECT_EQ(sweep["counts"]["succeeded"], 12);
  const nlohmann::json summary = ParseBody(client->Get("/v1/sweeps/" + id + "/summary"));
  ASSERT_EQ(summary["rows"].size(), 12u) << summary.dump();
  std::set<std::string> distinct_refined;
  for (size_t k = 0; k < 12; ++k) {
    SCOPED_TRACE(k);
    const nlohmann::json& row = summary["rows"][k];
    EXPECT_EQ(row["job_index"], k);
    EXPECT_EQ(row["status"], "succeeded");
    // Range values come from start + (stop - start) k / (count - 1): compare as numbers.
    const auto& [values, single_id] = singles[k];
    EXPECT_NEAR(row["values"]["/task/duration_s"].get<double>(), values["/task/duration_s"].get<double>(), 1e-15);
    EXPECT_EQ(row["values"]["/robot/planar_chain/links/1/motor/stall_torque_Nm"],
              values["/robot/planar_chain/links/1/motor/stall_torque_Nm"]);
    const nlohmann::json single = WaitFinished(*client, single_id);
    ASSERT_EQ(single["status"], "succeeded");
    for (const char* key : {"dlcc_given_path_kg", "dlcc_optimal_kg", "dlcc_refined_kg", "headline_dlcc_kg"}) {
      EXPECT_EQ(row[key], single["summary"][key]) << key;
    }
    EXPECT_TRUE(row["dlcc_refined_kg"].is_number());
    // Where the job's time went, per phase: the result's own timings, also on the job's view.
    const nlohmann::json result = ParseBody(client->Get("/v1/jobs/" + row["job_id"].get<std::string>() + "/result"));
    EXPECT_EQ(row["timings"], result["timings"]);
    for (const char* phase : {"given_path_s", "starts_s", "verification_s", "refinement_s", "crosscheck_cold_s",
                              "crosscheck_warm_s", "documents_s", "total_s"}) {
      ASSERT_TRUE(row["timings"][phase].is_number()) << phase << ": " << row["timings"].dump();
      EXPECT_GT(row["timings"][phase].get<double>(), 0.0) << phase;  // every stage ran
    }
    // The starts, then the cross-check beside the verification and the refinement.
    auto t = [&](const char* phase) { return row["timings"][phase].get<double>(); };
    const double stages = t("starts_s") + std::max(t("verification_s") + t("refinement_s"),
                                                    t("crosscheck_cold_s") + t("crosscheck_warm_s"));
    EXPECT_LE(stages, t("optimal_s"));
    EXPECT_LE(row["timings"]["optimal_s"].get<double>() + row["timings"]["given_path_s"].get<double>(),
              row["timings"]["total_s"].get<double>());
    distinct_refined.insert(row["dlcc_refined_kg"].dump());
    // The sweep's job is an ordinary job too, filterable by sweep.
    const nlohmann::json job = ParseBody(client->Get("/v1/jobs/" + row["job_id"].get<std::string>()));
    EXPECT_EQ(job["sweep_id"], id);
    EXPECT_EQ(job["sweep_index"], k);
  }
  EXPECT_GT(distinct_refined.size(), 6u) << "the parameters should move the DLCC";
  EXPECT_EQ(ParseBody(client->Get("/v1/jobs?sweep=" + id + "&limit=100"))["jobs"].size(), 12u);

  httplib::Result csv = client->Get("/v1/sweeps/" + id + "/summary?format=csv");
  ASSERT_EQ(csv->status, 200);
  EXPECT_EQ(csv->get_header_value("Content-Type"), "text/csv");
  EXPECT_EQ(std::count(csv->body.begin(), csv->body.end(), '\n'), 13);
  EXPECT_EQ(csv->body.rfind("job_index,job_id,/task/duration_s,/robot/planar_chain/links/1/motor/stall_torque_Nm,status", 0), 0u)
      << csv->body.substr(0, 200);
  EXPECT_NE(csv->body.find(",run_s,given_path_s,starts_s,verification_s,refinement_s,crosscheck_cold_s,"
                           "crosscheck_warm_s,documents_s,error_code\n"),
            std::string::npos)
      << csv->body.substr(0, 400);

  httplib::Result archive = client->Get("/v1/sweeps/" + id + "/archive");
  ASSERT_TRUE(archive);
  ASSERT_EQ(archive->status, 200);
  TempDir scratch;
  std::ofstream(scratch.path() / "sweep.tar.gz", std::ios::binary) << archive->body;
  const std::string untar = "tar -xzf " + (scratch.path() / "sweep.tar.gz").string() + " -C " + scratch.path().string();
  ASSERT_EQ(std::system(untar.c_str()), 0);
  const std::filesystem::path folder = scratch.path() / ("dlcc-sweep-" + id);
  EXPECT_EQ(nlohmann::json::parse(ReadText(folder / "summary.json"))["rows"], summary["rows"]);
  EXPECT_EQ(ReadText(folder / "summary.csv"), csv->body);
  const std::string report = ReadText(folder / "report.html");
  // The sweep's own report: two plots (one per parameter), 12 jobs x 3 DLCCs as points in each.
  EXPECT_NE(report.find("<svg"), std::string::npos);
  size_t points = 0;
  for (size_t at = report.find("<circle"); at != std::string::npos; at = report.find("<circle", at + 1)) ++points;
  EXPECT_EQ(points, 2u * 12u * 3u);
  int job_archives = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder / "jobs")) {
    ++job_archives;
    const std::string list = "tar -tzf " + entry.path().string() + " > " + (scratch.path() / "list").string();
    ASSERT_EQ(std::system(list.c_str()), 0);
    EXPECT_NE(ReadText(scratch.path() / "list").find("/result.json"), std::string::npos);
  }
  EXPECT_EQ(job_archives, 12);
  EXPECT_EQ(ParseBody(client->Get("/v1/sweeps"))["sweeps"][0]["id"], id);
}

// A DLCC I of 0 kg because the path breaks a limit even unloaded is not a capacity: the summary
// row, its CSV and the CLI say why. arm2's line in 0.7 s breaks its torque-speed line unloaded.
TEST(DaemonSweeps, ASummarySaysWhyADlccIsZero) {
  DaemonProcess daemon;
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  nlohmann::json job = nlohmann::json::parse(ExampleText("arm2-line"));
  job["solver"] = {{"enabled", false}};
  const nlohmann::json sweep = {{"schema", "dlcc.sweep/1"},
                                {"name", "too fast"},
                                {"template", job},
                                {"parameters", {{{"pointer", "/task/duration_s"}, {"values", {0.7, 1.0}}}}}};
  httplib::Result r = client->Post("/v1/sweeps", sweep.dump(), "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  const std::string id = nlohmann::json::parse(r->body)["id"];
  EXPECT_EQ(WaitSweepFinished(*client, id)["status"], "succeeded");
  const nlohmann::json summary = ParseBody(client->Get("/v1/sweeps/" + id + "/summary"));
  ASSERT_EQ(summary["rows"].size(), 2u) << summary.dump();
  EXPECT_EQ(summary["rows"][0]["dlcc_given_path_kg"], 0.0);
  EXPECT_EQ(summary["rows"][0]["given_path_status"], "infeasible_without_payload");
  EXPECT_EQ(summary["rows"][1]["given_path_status"], "ok");
  EXPECT_GT(summary["rows"][1]["dlcc_given_path_kg"].get<double>(), 0.0);
  httplib::Result csv = client->Get("/v1/sweeps/" + id + "/summary?format=csv");
  ASSERT_TRUE(csv);
  EXPECT_NE(csv->body.find(",dlcc_given_path_kg,given_path_status,"), std::string::npos) << csv->body;
  EXPECT_NE(csv->body.find(",0.7,succeeded,0.0,infeasible_without_payload,"), std::string::npos) << csv->body;
}

TEST(DaemonSweeps, ASweepWithOneBadGeneratedJobIsRejectedWhole) {
  DaemonProcess daemon;
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  nlohmann::json sweep = nlohmann::json::parse(SweepText("planar-chain-grid"));
  sweep["parameters"][1]["values"] = {15, -3, 19};
  httplib::Result r = client->Post("/v1/sweeps", sweep.dump(), "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 400) << r->body;
  const nlohmann::json problem = nlohmann::json::parse(r->body);
  ASSERT_FALSE(problem["problems"].empty());
  std::set<int> bad_jobs;
  for (const auto& p : problem["problems"]) {
    EXPECT_EQ(p["pointer"], "/parameters/1/values/1") << p.dump();
    EXPECT_EQ(p["values"]["/robot/planar_chain/links/1/motor/stall_torque_Nm"], -3);
    bad_jobs.insert(p["job_index"].get<int>());
  }
  // Jobs 1, 4, 7, 10 of the grid have stall torque -3.
  EXPECT_EQ(bad_jobs, (std::set<int>{1, 4, 7, 10}));
  EXPECT_TRUE(ParseBody(client->Get("/v1/sweeps"))["sweeps"].empty());
  EXPECT_TRUE(ParseBody(client->Get("/v1/jobs"))["jobs"].empty());
  // Problems of the sweep itself point into it.
  nlohmann::json broken = nlohmann::json::parse(SweepText("planar-chain-grid"));
  broken["parameters"][0]["pointer"] = "/task/nowhere/duration_s";
  broken["parameters"][1].erase("values");
  broken["combine"] = "diagonal";
  const nlohmann::json p2 = ParseBody(client->Post("/v1/sweeps", broken.dump(), "application/json"));
  std::set<std::string> pointers;
  for (const auto& p : p2["problems"]) pointers.insert(p["pointer"]);
  EXPECT_TRUE(pointers.count("/combine") && pointers.count("/parameters/0/pointer") &&
              pointers.count("/parameters/1"))
      << p2.dump();
  // Too many jobs.
  nlohmann::json big = nlohmann::json::parse(SweepText("planar-chain-grid"));
  big["parameters"][0]["range"] = {{"start", 0.5}, {"stop", 2}, {"count", 400}};
  const nlohmann::json p3 = ParseBody(client->Post("/v1/sweeps", big.dump(), "application/json"));
  EXPECT_EQ(p3["problems"][0]["code"], "too_many_jobs") << p3.dump();
}

TEST(DaemonSweeps, CancelStopsWhatHasNotFinishedAndSinglesShareTheWorkersFairly) {
  DaemonProcess daemon({"--workers", "1"});
  ASSERT_TRUE(daemon.Start());
  auto client = daemon.Client();
  nlohmann::json sweep = nlohmann::json::parse(SweepText("planar-chain-grid"));
  const std::string id = Submit(*client, "/v1/sweeps", sweep.dump());
  // A single job submitted after a 12-job sweep runs second, not 13th.
  const std::string single = Submit(*client, "/v1/jobs", sweep["template"].dump());
  const nlohmann::json done = WaitFinished(*client, single);
  EXPECT_EQ(done["status"], "succeeded");
  const nlohmann::json progress = ParseBody(client->Get("/v1/sweeps/" + id));
  EXPECT_LE(progress["counts"]["succeeded"].get<int>(), 2) << progress.dump();
  httplib::Result cancel = client->Post("/v1/sweeps/" + id + "/cancel");
  ASSERT_TRUE(cancel);
  EXPECT_TRUE(cancel->status == 200 || cancel->status == 202) << cancel->body;
  const nlohmann::json finished = WaitSweepFinished(*client, id);
  EXPECT_EQ(finished["status"], "cancelled");
  EXPECT_GE(finished["counts"]["cancelled"].get<int>(), 9) << finished.dump();
  EXPECT_EQ(client->Post("/v1/sweeps/" + id + "/cancel")->status, 409);
  EXPECT_EQ(client->Get("/v1/sweeps/s000/summary")->status, 404);
}

}  // namespace
}  // namespace dlcc::testing_support

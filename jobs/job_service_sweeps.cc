// JobService: the sweep half (job_service.h). A sweep's jobs are ordinary jobs; what is here is
// submitting them together, cancelling them together, and reading them back as one table and
// one archive.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "jobs/archive.h"
#include "jobs/job_service.h"
#include "jobs/sweep_report.h"

namespace dlcc::jobs {
namespace {

// The phase times of a job's result (`timings`, docs/JOB_FORMAT.md) that the CSV summary has
// a column for, each in seconds.
constexpr const char* kSweepPhaseColumns[] = {"given_path_s",      "starts_s",          "verification_s",
                                              "refinement_s",      "crosscheck_cold_s", "crosscheck_warm_s",
                                              "documents_s"};

std::string CsvField(const nlohmann::json& value) {
  std::string text;
  if (value.is_null()) return "";
  if (value.is_string()) {
    text = value.get<std::string>();
  } else {
    text = value.dump();
  }
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

}  // namespace

PreparedSubmission JobService::PrepareSweep(const nlohmann::json& description, int priority,
                                            std::optional<double> time_limit_s,
                                            const std::string& idempotency_key,
                                            const std::string& schedule_id) {
  PreparedSubmission out;
  SweepDecodeResult decoded = DecodeSweep(description, options_.max_sweep_jobs, Limits());
  if (!decoded.sweep) {
    out.problems = std::move(decoded.problems);
    return out;
  }
  const SweepSpec& spec = *decoded.sweep;
  NewSweep sweep;
  sweep.id = NewId('s');
  sweep.name = spec.name;
  sweep.description = spec.description.dump();
  sweep.idempotency_key = idempotency_key;
  sweep.schedule_id = schedule_id;
  sweep.created_ms = NowMs();
  out.jobs.reserve(spec.members.size());
  for (const SweepMember& member : spec.members) {
    const std::string base = !spec.name.empty() ? spec.name : member.job.value("name", std::string("sweep"));
    NewJob job = MakeNewJob(base.substr(0, 180) + " #" + std::to_string(member.index),
                            member.job.dump(), priority, time_limit_s, sweep.created_ms);
    job.sweep_id = sweep.id;
    job.sweep_index = member.index;
    job.sweep_values = member.values.dump();
    job.schedule_id = schedule_id;
    out.jobs.push_back(std::move(job));
  }
  out.sweep = std::move(sweep);
  return out;
}

PreparedSubmission JobService::PrepareJob(const nlohmann::json& description, int priority,
                                          std::optional<double> time_limit_s,
                                          const std::string& schedule_id) {
  PreparedSubmission out;
  DecodeResult decoded = DecodeJob(description, Limits());
  if (!decoded.job) {
    for (Problem& p : decoded.problems) out.problems.push_back({std::move(p), -1, nullptr});
    return out;
  }
  out.jobs.push_back(MakeNewJob(decoded.job->name, description.dump(), priority, time_limit_s, NowMs()));
  out.jobs.back().schedule_id = schedule_id;
  return out;
}

SweepSubmitResult JobService::SubmitSweep(const SweepSubmitRequest& request) {
  SweepSubmitResult out;
  if (!accepting_) {
    out.kind = SubmitResult::Kind::kShuttingDown;
    return out;
  }
  for (Problem& p : CheckRequest(request.body, request.time_limit_s)) {
    out.problems.push_back({std::move(p), -1, nullptr});
  }
  if (!out.problems.empty()) return out;
  nlohmann::json description;
  try {
    description = nlohmann::json::parse(request.body);
  } catch (const nlohmann::json::exception& e) {
    out.problems.push_back({{"", "not_json", std::string("the sweep is not JSON: ") + e.what()}, -1, nullptr});
    return out;
  }
  PreparedSubmission prepared = PrepareSweep(description, request.priority, request.time_limit_s,
                                             request.idempotency_key, request.schedule_id);
  if (!prepared.sweep) {
    out.problems = std::move(prepared.problems);
    return out;
  }
  InsertSweepOutcome inserted = store_.InsertSweep(*prepared.sweep, prepared.jobs, options_.max_queued);
  out.sweep = std::move(inserted.sweep);
  out.kind = SubmitKind(inserted.kind);
  if (out.kind == SubmitResult::Kind::kCreated) {
    Log("info", "", "sweep " + out.sweep.id + " accepted with " + std::to_string(prepared.jobs.size()) + " jobs");
    if (pool_) pool_->Wake();
  }
  return out;
}

std::optional<SweepRecord> JobService::CancelSweep(const std::string& id) {
  std::optional<std::vector<std::string>> running = store_.CancelSweep(id, NowMs());
  if (!running) return std::nullopt;
  {
    const std::lock_guard<std::mutex> lock(running_mutex_);
    for (const std::string& job : *running) {
      if (auto it = running_.find(job); it != running_.end()) it->second->Stop(StopReason::kCancelled);
    }
  }
  Log("info", "", "sweep " + id + " cancelled");
  return store_.GetSweep(id);
}

nlohmann::json JobService::SweepSummary(const SweepRecord& sweep) {
  const nlohmann::json description = nlohmann::json::parse(sweep.description, nullptr, false);
  nlohmann::json pointers = nlohmann::json::array();
  if (description.is_object() && description.contains("parameters")) {
    for (const auto& p : description["parameters"]) pointers.push_back(p.value("pointer", ""));
  }
  nlohmann::json rows = nlohmann::json::array();
  for (const JobRecord& job : store_.SweepJobs(sweep.id)) {
    nlohmann::json summary = job.summary.empty() ? nlohmann::json::object()
                                                 : nlohmann::json::parse(job.summary, nullptr, false);
    if (!summary.is_object()) summary = nlohmann::json::object();
    nlohmann::json error = job.error.empty() ? nlohmann::json(nullptr)
                                             : nlohmann::json::parse(job.error, nullptr, false);
    nlohmann::json run_s = nullptr;
    if (job.started_ms && job.finished_ms) run_s = static_cast<double>(*job.finished_ms - *job.started_ms) * 1e-3;
    rows.push_back({{"job_index", job.sweep_index.value_or(-1)},
                    {"job_id", job.id},
                    {"values", job.sweep_values.empty() ? nlohmann::json::object()
                                                        : nlohmann::json::parse(job.sweep_values, nullptr, false)},
                    {"status", JobStatusName(job.status)},
                    {"dlcc_given_path_kg", summary.value("dlcc_given_path_kg", nlohmann::json(nullptr))},
                    // Why DLCC I is what it is: a 0 with infeasible_without_payload is not a capacity.
                    {"given_path_status", summary.value("given_path_status", nlohmann::json(nullptr))},
                    {"dlcc_optimal_kg", summary.value("dlcc_optimal_kg", nlohmann::json(nullptr))},
                    {"dlcc_refined_kg", summary.value("dlcc_refined_kg", nlohmann::json(nullptr))},
                    {"headline_dlcc_kg", summary.value("headline_dlcc_kg", nlohmann::json(nullptr))},
                    // Which kind of number the headline is (given_path, refined, optimal_euler):
                    // only verified values become headlines (engine/study/study_summary.h).
                    {"headline_kind", summary.value("headline_kind", nlohmann::json(nullptr))},
                    {"refined_verified", summary.value("refined_verified", nlohmann::json(nullptr))},
                    {"agreement", summary.value("agreement", nlohmann::json(nullptr))},
                    {"run_s", run_s},
                    {"timings", summary.value("timings", nlohmann::json(nullptr))},
                    {"error_code", error.is_object() ? error.value("code", nlohmann::json(nullptr)) : nlohmann::json(nullptr)}});
  }
  return {{"sweep_id", sweep.id}, {"name", sweep.name}, {"parameters", pointers}, {"rows", rows}};
}

std::string JobService::SweepSummaryCsv(const nlohmann::json& summary) {
  std::ostringstream csv;
  csv << "job_index,job_id";
  for (const auto& pointer : summary["parameters"]) csv << "," << CsvField(pointer);
  csv << ",status,dlcc_given_path_kg,given_path_status,dlcc_optimal_kg,dlcc_refined_kg,headline_dlcc_kg,headline_kind,"
         "refined_verified,agreement,run_s";
  for (const char* phase : kSweepPhaseColumns) csv << "," << phase;
  csv << ",error_code\n";
  csv.precision(17);
  for (const auto& row : summary["rows"]) {
    csv << row["job_index"] << "," << CsvField(row["job_id"]);
    for (const auto& pointer : summary["parameters"]) {
      const std::string p = pointer.get<std::string>();
      csv << "," << (row["values"].contains(p) ? CsvField(row["values"][p]) : "");
    }
    for (const char* key : {"status", "dlcc_given_path_kg", "given_path_status", "dlcc_optimal_kg", "dlcc_refined_kg",
                            "headline_dlcc_kg", "headline_kind", "refined_verified", "agreement", "run_s"}) {
      csv << "," << CsvField(row[key]);
    }
    for (const char* phase : kSweepPhaseColumns) {
      const nlohmann::json& t = row["timings"];
      csv << "," << (t.is_object() && t.contains(phase) ? CsvField(t[phase]) : "");
    }
    csv << "," << CsvField(row["error_code"]);
    csv << "\n";
  }
  return csv.str();
}

std::filesystem::path JobService::SweepArchivePath(const SweepRecord& sweep) {
  const std::filesystem::path folder = artifacts_.Resolve("results") / "sweeps";
  const std::filesystem::path path = folder / (sweep.id + ".tar.gz");
  std::error_code error;
  if (std::filesystem::exists(path, error)) return path;
  std::filesystem::create_directories(folder, error);
  if (error) throw ArtifactError("cannot create " + folder.string() + ": " + error.message());
  const nlohmann::json summary = SweepSummary(sweep);
  std::vector<JobFile> members;
  std::vector<std::string> names;
  std::ostringstream readme;
  readme << "dlcc sweep archive of " << sweep.id << (sweep.name.empty() ? "" : " (" + sweep.name + ")")
         << "\n\nsweep.json\n    the sweep as submitted (dlcc.sweep/1)\nsummary.json, summary.csv\n"
         << "    one row per job: its index, id, parameter values, status, DLCC I, DLCC II, refined "
            "DLCC, agreement, run time\njobs/INDEX-ID.tar.gz\n    each succeeded job's own "
            "archive (job.json, result.json, CSV series, report.html, README.txt)\nreport.html\n"
            "    open it in a browser (no network needed): DLCC against each swept parameter and "
            "the summary table\n";
  members.push_back({"sweep.json", nlohmann::json::parse(sweep.description).dump(2) + "\n"});
  members.push_back({"summary.json", summary.dump(2) + "\n"});
  members.push_back({"summary.csv", SweepSummaryCsv(summary)});
  const int64_t succeeded = sweep.counts.count(JobStatus::kSucceeded) ? sweep.counts.at(JobStatus::kSucceeded) : 0;
  const std::string status = succeeded == sweep.job_count ? "succeeded"
                             : sweep.cancel_requested    ? "cancelled"
                                                         : "failed";
  members.push_back({"report.html", SweepReportHtml(summary, status)});
  int without = 0;
  for (const JobRecord& job : store_.SweepJobs(sweep.id)) {
    if (job.status != JobStatus::kSucceeded || job.result_directory.empty()) {
      ++without;
      continue;
    }
    std::ifstream file(ArchivePath(job), std::ios::binary);
    std::ostringstream bytes;
    bytes << file.rdbuf();
    char index[16];
    std::snprintf(index, sizeof index, "%04d", job.sweep_index.value_or(0));
    members.push_back({"jobs/" + std::string(index) + "-" + job.id + ".tar.gz", bytes.str()});
  }
  if (without > 0) readme << "\n" << without << " job(s) did not succeed and have no archive here; summary.csv says why.\n";
  members.push_back({"README.txt", readme.str()});
  WriteTarGz(path, "dlcc-sweep-" + sweep.id, members, sweep.finished_ms.value_or(NowMs()) / 1000);
  return path;
}

}  // namespace dlcc::jobs

#include "server/views.h"

#include <cstdio>
#include <ctime>

namespace dlcc::server {
namespace {

constexpr std::string_view kTokenPrefix = "p1.";
constexpr const char* kProblemBase = "https://dlcc.dev/problems/";

}  // namespace

std::string EncodePageToken(int64_t before_seq) {
  return std::string(kTokenPrefix) + std::to_string(before_seq);
}

std::optional<int64_t> DecodePageToken(std::string_view token) {
  if (!token.starts_with(kTokenPrefix)) return std::nullopt;
  token.remove_prefix(kTokenPrefix.size());
  if (token.empty() || token.size() > 18) return std::nullopt;
  int64_t value = 0;
  for (const char c : token) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + (c - '0');
  }
  return value;
}

std::string SweepStatus(const jobs::SweepRecord& sweep) {
  auto count = [&sweep](jobs::JobStatus s) {
    auto it = sweep.counts.find(s);
    return it == sweep.counts.end() ? int64_t{0} : it->second;
  };
  if (sweep.finished_ms) {
    if (count(jobs::JobStatus::kSucceeded) == sweep.job_count) return "succeeded";
    return sweep.cancel_requested ? "cancelled" : "failed";
  }
  return count(jobs::JobStatus::kQueued) == sweep.job_count ? "queued" : "running";
}

nlohmann::json SweepToJson(const jobs::SweepRecord& sweep) {
  nlohmann::json counts = nlohmann::json::object();
  int64_t finished = 0;
  for (const auto& [status, n] : sweep.counts) {
    counts[jobs::JobStatusName(status)] = n;
    if (jobs::IsFinished(status)) finished += n;
  }
  const std::string self = "/v1/sweeps/" + sweep.id;
  return {{"id", sweep.id},
          {"name", sweep.name},
          {"status", SweepStatus(sweep)},
          {"job_count", sweep.job_count},
          {"counts", counts},
          {"progress", {{"finished", finished}, {"total", sweep.job_count},
                        {"fraction", sweep.job_count > 0 ? static_cast<double>(finished) / sweep.job_count : 1.0}}},
          {"cancel_requested", sweep.cancel_requested},
          {"schedule_id", sweep.schedule_id.empty() ? nlohmann::json(nullptr) : nlohmann::json(sweep.schedule_id)},
          {"created_at", FormatTime(sweep.created_ms)},
          {"finished_at", sweep.finished_ms ? nlohmann::json(FormatTime(*sweep.finished_ms)) : nlohmann::json(nullptr)},
          {"links", {{"self", self}, {"jobs", "/v1/jobs?sweep=" + sweep.id}, {"summary", self + "/summary"},
                     {"archive", self + "/archive"}, {"cancel", self + "/cancel"}}}};
}

nlohmann::json ScheduleToJson(const jobs::ScheduleRecord& schedule, std::optional<int64_t> next_fire_ms) {
  nlohmann::json description = nlohmann::json::parse(schedule.description, nullptr, false);
  if (!description.is_object()) description = nlohmann::json::object();
  const std::string self = "/v1/schedules/" + schedule.id;
  return {{"id", schedule.id},
          {"name", schedule.name},
          {"cron", description.value("cron", "")},
          {"time_zone", description.value("time_zone", "")},
          {"concurrency", description.value("concurrency", "forbid")},
          {"missed", description.value("missed", "skip")},
          {"history_limit", description.value("history_limit", 30)},
          {"paused", schedule.paused},
          {"target", description.contains("sweep") ? "sweep" : "job"},
          {"next_fire_at", next_fire_ms ? nlohmann::json(FormatTime(*next_fire_ms)) : nlohmann::json(nullptr)},
          {"last_slot_at", schedule.last_slot_ms ? nlohmann::json(FormatTime(*schedule.last_slot_ms)) : nlohmann::json(nullptr)},
          {"created_at", FormatTime(schedule.created_ms)},
          {"updated_at", FormatTime(schedule.updated_ms)},
          {"description", description},
          {"links", {{"self", self}, {"runs", self + "/runs"}, {"trend", self + "/trend"}, {"trigger", self + "/trigger"}}}};
}

nlohmann::json ScheduleRunToJson(const jobs::ScheduleRun& run, const std::optional<std::string>& status) {
  nlohmann::json detail = run.detail;
  if (!run.detail.empty() && (run.detail.front() == '[' || run.detail.front() == '{')) {
    detail = nlohmann::json::parse(run.detail, nullptr, false);
    if (detail.is_discarded()) detail = run.detail;
  }
  return {{"slot_at", FormatTime(run.slot_ms)},
          {"fired_at", FormatTime(run.fired_ms)},
          {"trigger", run.trigger},
          {"outcome", run.outcome},
          {"detail", detail},
          {"sweep_id", run.sweep_id.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.sweep_id)},
          {"job_id", run.job_id.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.job_id)},
          {"status", status ? nlohmann::json(*status) : nlohmann::json(nullptr)}};
}

nlohmann::json JobToJson(const jobs::JobRecord& job, const nlohmann::json* progress) {
  auto time = [](const std::optional<int64_t>& ms) {
    return ms ? nlohmann::json(FormatTime(*ms)) : nlohmann::json(nullptr);
  };
  const std::string self = "/v1/jobs/" + job.id;
  nlohmann::json out = {
      {"id", job.id},
      {"name", job.name},
      {"status", jobs::JobStatusName(job.status)},
      {"sweep_id", job.sweep_id.empty() ? nlohmann::json(nullptr) : nlohmann::json(job.sweep_id)},
      {"schedule_id", job.schedule_id.empty() ? nlohmann::json(nullptr) : nlohmann::json(job.schedule_id)},
      {"priority", job.priority},
      {"attempts", job.attempts},
      {"max_attempts", job.max_attempts},
      {"instance", job.lease_owner.empty() ? nlohmann::json(nullptr) : nlohmann::json(job.lease_owner)},
      {"time_limit_s", job.time_limit_s},
      {"cancel_requested", job.cancel_requested},
      {"created_at", FormatTime(job.created_ms)},
      {"started_at", time(job.started_ms)},
      {"finished_at", time(job.finished_ms)},
      {"error", nullptr},
      {"links",
       {{"self", self},
        {"events", self + "/events"},
        {"result", self + "/result"},
        {"archive", self + "/archive"},
        {"cancel", self + "/cancel"}}},
  };
  if (job.started_ms) {
    const int64_t end = job.finished_ms.value_or(*job.started_ms);
    out["run_s"] = job.finished_ms ? nlohmann::json(static_cast<double>(end - *job.started_ms) * 1e-3)
                                   : nlohmann::json(nullptr);
  }
  if (!job.error.empty()) {
    out["error"] = nlohmann::json::parse(job.error, nullptr, false);
    if (out["error"].is_discarded()) out["error"] = {{"code", "unknown"}, {"message", job.error}};
  }
  if (!job.summary.empty()) {
    nlohmann::json summary = nlohmann::json::parse(job.summary, nullptr, false);
    if (!summary.is_discarded()) out["summary"] = std::move(summary);
  }
  if (job.sweep_index) {
    out["sweep_index"] = *job.sweep_index;
    out["sweep_values"] = nlohmann::json::parse(job.sweep_values, nullptr, false);
    if (out["sweep_values"].is_discarded()) out["sweep_values"] = nullptr;
  }
  if (progress != nullptr) out["progress"] = *progress;
  return out;
}

std::string DumpForHttp(const nlohmann::json& value) {
  return value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

nlohmann::json ProblemToJson(const ProblemDocument& problem, std::string_view request_id) {
  nlohmann::json out = {{"type", kProblemBase + problem.type},
                        {"title", problem.title},
                        {"status", problem.status}};
  if (!problem.detail.empty()) out["detail"] = problem.detail;
  if (!problem.problems.empty()) out["problems"] = jobs::ProblemsToJson(problem.problems);
  if (!problem.problems_json.is_null()) out["problems"] = problem.problems_json;
  if (!problem.parameter.empty()) out["parameter"] = problem.parameter;
  if (!request_id.empty()) out["request_id"] = request_id;
  return out;
}

}  // namespace dlcc::server

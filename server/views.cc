#include "server/views.h"

#include <cstdio>
#include <ctime>

namespace dlcc::server {
namespace {

constexpr std::string_view kTokenPrefix = "p1.";
constexpr const char* kProblemBase = "https://dlcc.dev/problems/";

bool Digits(std::string_view text, size_t at, size_t count, int* out) {
  if (at + count > text.size()) return false;
  int value = 0;
  for (size_t k = 0; k < count; ++k) {
    const char c = text[at + k];
    if (c < '0' || c > '9') return false;
    value = value * 10 + (c - '0');
  }
  *out = value;
  return true;
}

}  // namespace

std::string FormatTime(int64_t ms) {
  const std::time_t seconds = static_cast<std::time_t>(ms / 1000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[64];
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<int>(ms % 1000));
  return text;
}

std::optional<int64_t> ParseTime(std::string_view text) {
  int year, month, day, hour, minute, second;
  if (!Digits(text, 0, 4, &year) || text.size() < 20 || text[4] != '-' || !Digits(text, 5, 2, &month) ||
      text[7] != '-' || !Digits(text, 8, 2, &day) || (text[10] != 'T' && text[10] != 't') ||
      !Digits(text, 11, 2, &hour) || text[13] != ':' || !Digits(text, 14, 2, &minute) ||
      text[16] != ':' || !Digits(text, 17, 2, &second)) {
    return std::nullopt;
  }
  if (month < 1 || month > 12 || day < 1 || day > 31 || hour > 23 || minute > 59 || second > 60) {
    return std::nullopt;
  }
  size_t at = 19;
  int millis = 0;
  if (at < text.size() && text[at] == '.') {
    ++at;
    int digits = 0;
    while (at < text.size() && text[at] >= '0' && text[at] <= '9') {
      if (digits < 3) millis = millis * 10 + (text[at] - '0');
      ++digits;
      ++at;
    }
    if (digits == 0) return std::nullopt;
    for (int d = digits; d < 3; ++d) millis *= 10;
  }
  int offset_minutes = 0;
  if (at < text.size() && (text[at] == 'Z' || text[at] == 'z')) {
    ++at;
  } else if (at < text.size() && (text[at] == '+' || text[at] == '-')) {
    int oh, om;
    if (!Digits(text, at + 1, 2, &oh) || at + 3 >= text.size() || text[at + 3] != ':' ||
        !Digits(text, at + 4, 2, &om) || oh > 23 || om > 59) {
      return std::nullopt;
    }
    offset_minutes = (text[at] == '+' ? 1 : -1) * (oh * 60 + om);
    at += 6;
  } else {
    return std::nullopt;
  }
  if (at != text.size()) return std::nullopt;
  std::tm utc{};
  utc.tm_year = year - 1900;
  utc.tm_mon = month - 1;
  utc.tm_mday = day;
  utc.tm_hour = hour;
  utc.tm_min = minute;
  utc.tm_sec = second;
  const int64_t seconds = static_cast<int64_t>(timegm(&utc)) - offset_minutes * 60;
  return seconds * 1000 + millis;
}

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
      {"priority", job.priority},
      {"attempts", job.attempts},
      {"max_attempts", job.max_attempts},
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

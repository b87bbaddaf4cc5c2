// What the HTTP API shows: jobs and sweeps as JSON, problem documents (RFC 9457) and opaque
// page tokens (timestamps: jobs/time_text.h). Pure functions; thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "jobs/job_service.h"
#include "jobs/problems.h"
#include "jobs/time_text.h"

namespace dlcc::server {

using jobs::FormatTime;
using jobs::ParseTime;


std::string EncodePageToken(int64_t before_seq);
std::optional<int64_t> DecodePageToken(std::string_view token);

// A job for GET /v1/jobs/{id} (with progress) or a listing (without).
nlohmann::json JobToJson(const jobs::JobRecord& job, const nlohmann::json* progress);

// An RFC 9457 problem document. `problems` (JSON pointer, code, message) for invalid input.
struct ProblemDocument {
  int status = 400;
  std::string type;    // short slug, e.g. "invalid-job"; expanded to a URI
  std::string title;
  std::string detail;
  std::vector<jobs::Problem> problems;
  std::string parameter;  // for a bad query parameter or header: its name
  nlohmann::json problems_json;  // when set, the "problems" array as is (sweeps add job_index, values)
};

// A sweep for GET /v1/sweeps/{id} and listings; its status derives from its jobs' statuses.
nlohmann::json SweepToJson(const jobs::SweepRecord& sweep);
// A schedule and its next fire time (none when paused or never again).
nlohmann::json ScheduleToJson(const jobs::ScheduleRecord& schedule, std::optional<int64_t> next_fire_ms);
// `status`: the current status of what the run started (its job's, or its sweep's as in
// SweepToJson), null when it started nothing or that is gone (retention).
nlohmann::json ScheduleRunToJson(const jobs::ScheduleRun& run, const std::optional<std::string>& status = std::nullopt);
std::string SweepStatus(const jobs::SweepRecord& sweep);
nlohmann::json ProblemToJson(const ProblemDocument& problem, std::string_view request_id);

// JSON text for a response: compact, and invalid UTF-8 (which a problem message may quote from
// the request) replaced by U+FFFD instead of failing.
std::string DumpForHttp(const nlohmann::json& value);

}  // namespace dlcc::server

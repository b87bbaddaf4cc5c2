// The sweep and schedule routes of the HTTP API.
#include "server/http_api.h"

#include <filesystem>
#include <sstream>

#include <httplib.h>
#include <spdlog/spdlog.h>

#include "server/internal/http_context.h"

namespace dlcc::server {

void HttpApi::SubmitSweep(Context& c) {
  jobs::SweepSubmitRequest submit;
  submit.body = c.request.body;
  if (!ReadSubmitParameters(c, &submit.priority, &submit.time_limit_s, &submit.idempotency_key)) return;
  const jobs::SweepSubmitResult result = service_.SubmitSweep(submit);
  using Kind = jobs::SubmitResult::Kind;
  switch (result.kind) {
    case Kind::kCreated:
    case Kind::kExisting:
      c.response.set_header("Location", "/v1/sweeps/" + result.sweep.id);
      if (result.kind == Kind::kExisting) c.response.set_header("Idempotent-Replayed", "true");
      c.Json(201, SweepToJson(result.sweep));
      return;
    case Kind::kInvalid: {
      ProblemDocument p;
      p.status = 400;
      p.type = "invalid-sweep";
      p.title = "the sweep is invalid; nothing was stored";
      p.detail = std::to_string(result.problems.size()) +
                 " problem(s); a problem of a generated job names its job_index, its parameter "
                 "values and the pointer into the sweep that produced it";
      p.problems_json = jobs::SweepProblemsToJson(result.problems);
      c.Problem(p);
      return;
    }
    case Kind::kConflict:
      c.Problem(409, "idempotency-conflict", "the Idempotency-Key was used before with a different sweep",
                "the original sweep is /v1/sweeps/" + result.sweep.id);
      return;
    case Kind::kQueueFull:
      c.response.set_header("Retry-After", "30");
      c.Problem(429, "queue-full", "the queue has no room for this sweep's jobs; try again later",
                "at most " + std::to_string(service_.options().max_queued) + " jobs may be queued");
      return;
    case Kind::kShuttingDown:
      c.response.set_header("Retry-After", "10");
      c.Problem(503, "shutting-down", "the daemon is shutting down; try again later");
      return;
  }
}

void HttpApi::ListSweeps(Context& c) {
  jobs::SweepFilter filter;
  filter.limit = std::min(50, config_.max_page_size);
  for (const auto& [key, value] : c.request.params) {
    if (key == "schedule") {
      filter.schedule_id = value;
    } else if (key == "limit") {
      auto limit = internal::ParseInteger(value, 1, config_.max_page_size);
      if (!limit) return c.BadParameter("limit", "must be an integer from 1 to " + std::to_string(config_.max_page_size));
      filter.limit = static_cast<int>(*limit);
    } else if (key == "page_token") {
      filter.before_seq = DecodePageToken(value);
      if (!filter.before_seq) return c.BadParameter("page_token", "is not a token this server gave out");
    } else {
      return c.BadParameter(key, "is not a parameter of GET /v1/sweeps (schedule, limit, page_token)");
    }
  }
  const jobs::SweepPage page = service_.ListSweeps(filter);
  nlohmann::json list = nlohmann::json::array();
  for (const jobs::SweepRecord& sweep : page.sweeps) list.push_back(SweepToJson(sweep));
  c.Json(200, {{"sweeps", list},
               {"next_page_token", page.next_before_seq ? nlohmann::json(EncodePageToken(*page.next_before_seq))
                                                        : nlohmann::json(nullptr)}});
}

void HttpApi::GetSweep(Context& c) {
  const std::optional<jobs::SweepRecord> sweep = service_.GetSweep(c.Param(1));
  if (!sweep) return c.Problem(404, "unknown-sweep", "there is no such sweep", c.Param(1));
  c.Json(200, SweepToJson(*sweep));
}

void HttpApi::CancelSweep(Context& c) {
  const std::optional<jobs::SweepRecord> before = service_.GetSweep(c.Param(1));
  if (!before) return c.Problem(404, "unknown-sweep", "there is no such sweep", c.Param(1));
  if (before->finished_ms) {
    return c.Problem(409, "already-finished", "the sweep has already finished",
                     "its status is " + SweepStatus(*before));
  }
  const std::optional<jobs::SweepRecord> after = service_.CancelSweep(c.Param(1));
  if (!after) return c.Problem(404, "unknown-sweep", "there is no such sweep", c.Param(1));
  c.Json(after->finished_ms ? 200 : 202, SweepToJson(*after));
}

void HttpApi::SweepSummary(Context& c) {
  const std::optional<jobs::SweepRecord> sweep = service_.GetSweep(c.Param(1));
  if (!sweep) return c.Problem(404, "unknown-sweep", "there is no such sweep", c.Param(1));
  std::string format = "json";
  for (const auto& [key, value] : c.request.params) {
    if (key != "format" || (value != "json" && value != "csv")) {
      return c.BadParameter(key, "the only parameter is format=json|csv");
    }
    format = value;
  }
  if (!c.request.has_param("format") && c.request.get_header_value("Accept").find("text/csv") != std::string::npos) {
    format = "csv";
  }
  const nlohmann::json summary = service_.SweepSummary(*sweep);
  if (format == "csv") {
    c.response.status = 200;
    c.response.set_content(jobs::JobService::SweepSummaryCsv(summary), "text/csv");
    return;
  }
  nlohmann::json out = summary;
  out["status"] = SweepStatus(*sweep);
  c.Json(200, out);
}

void HttpApi::SweepArchive(Context& c) {
  const std::optional<jobs::SweepRecord> sweep = service_.GetSweep(c.Param(1));
  if (!sweep) return c.Problem(404, "unknown-sweep", "there is no such sweep", c.Param(1));
  if (!sweep->finished_ms) {
    return c.Problem(409, "not-finished", "the sweep has not finished yet",
                     "its status is " + SweepStatus(*sweep));
  }
  std::filesystem::path path;
  try {
    path = service_.SweepArchivePath(*sweep);
  } catch (const std::exception& e) {
    log_->error("[{}] archive of sweep {}: {}", c.request_id, sweep->id, e.what());
    return c.Problem(507, "insufficient-storage", "the archive could not be written", e.what());
  }
  StreamFile(c, path, "dlcc-sweep-" + sweep->id + ".tar.gz");
}

void HttpApi::InvalidBody(Context& c, const std::string& what,
                          const std::vector<jobs::SweepProblem>& problems) {
  ProblemDocument p;
  p.status = 400;
  p.type = "invalid-" + what;
  p.title = "the " + what + " is invalid; nothing was stored";
  p.detail = std::to_string(problems.size()) + " problem(s); each names the JSON pointer of the offending value";
  p.problems_json = jobs::SweepProblemsToJson(problems);
  c.Problem(p);
}

void HttpApi::CreateSchedule(Context& c) {
  if (!c.request.params.empty()) {
    return c.BadParameter(c.request.params.begin()->first, "POST /v1/schedules takes no query parameters");
  }
  int priority = 0;
  std::optional<double> time_limit;
  std::string key;
  if (!ReadSubmitParameters(c, &priority, &time_limit, &key)) return;
  if (const int depth = jobs::JsonNestingDepth(c.request.body); depth > service_.options().max_nesting) {
    return InvalidBody(c, "schedule", {{{"", "too_deep", "JSON nesting is too deep: " + std::to_string(depth)}, -1, nullptr}});
  }
  const jobs::Scheduler::Change change = scheduler_.Create(c.request.body, key);
  using Kind = jobs::SubmitResult::Kind;
  if (change.kind == Kind::kInvalid) return InvalidBody(c, "schedule", change.problems);
  if (change.kind == Kind::kConflict) {
    return c.Problem(409, "idempotency-conflict", "the Idempotency-Key was used before with a different schedule",
                     "the original schedule is /v1/schedules/" + change.schedule.id);
  }
  c.response.set_header("Location", "/v1/schedules/" + change.schedule.id);
  if (change.kind == Kind::kExisting) c.response.set_header("Idempotent-Replayed", "true");
  c.Json(201, ScheduleToJson(change.schedule, scheduler_.NextFireMs(change.schedule)));
}

void HttpApi::ListSchedules(Context& c) {
  std::optional<int64_t> before;
  int limit = std::min(50, config_.max_page_size);
  for (const auto& [key, value] : c.request.params) {
    if (key == "limit") {
      auto l = internal::ParseInteger(value, 1, config_.max_page_size);
      if (!l) return c.BadParameter("limit", "must be an integer from 1 to " + std::to_string(config_.max_page_size));
      limit = static_cast<int>(*l);
    } else if (key == "page_token") {
      before = DecodePageToken(value);
      if (!before) return c.BadParameter("page_token", "is not a token this server gave out");
    } else {
      return c.BadParameter(key, "is not a parameter of GET /v1/schedules (limit, page_token)");
    }
  }
  std::vector<jobs::ScheduleRecord> page = scheduler_.List(before, limit + 1);
  nlohmann::json next = nullptr;
  if (static_cast<int>(page.size()) > limit) {
    page.pop_back();
    next = EncodePageToken(page.back().seq);
  }
  nlohmann::json list = nlohmann::json::array();
  for (const jobs::ScheduleRecord& s : page) list.push_back(ScheduleToJson(s, scheduler_.NextFireMs(s)));
  c.Json(200, {{"schedules", list}, {"next_page_token", next}});
}

void HttpApi::GetSchedule(Context& c) {
  const std::optional<jobs::ScheduleRecord> s = scheduler_.Get(c.Param(1));
  if (!s) return c.Problem(404, "unknown-schedule", "there is no such schedule", c.Param(1));
  c.Json(200, ScheduleToJson(*s, scheduler_.NextFireMs(*s)));
}

void HttpApi::PatchSchedule(Context& c) {
  const std::string type = c.request.get_header_value("Content-Type");
  const std::string media = type.substr(0, type.find(';'));
  if (media != "application/json" && media != "application/merge-patch+json") {
    return c.Problem(415, "unsupported-media-type",
                     "a PATCH must be sent as application/merge-patch+json or application/json",
                     type.empty() ? "no Content-Type given" : "got " + type);
  }
  if (jobs::JsonNestingDepth(c.request.body) > service_.options().max_nesting) {
    return InvalidBody(c, "schedule", {{{"", "too_deep", "JSON nesting is too deep"}, -1, nullptr}});
  }
  const std::optional<jobs::Scheduler::Change> change = scheduler_.Patch(c.Param(1), c.request.body);
  if (!change) return c.Problem(404, "unknown-schedule", "there is no such schedule", c.Param(1));
  if (change->kind == jobs::SubmitResult::Kind::kInvalid) return InvalidBody(c, "schedule", change->problems);
  c.Json(200, ScheduleToJson(change->schedule, scheduler_.NextFireMs(change->schedule)));
}

void HttpApi::DeleteSchedule(Context& c) {
  if (!scheduler_.Delete(c.Param(1))) return c.Problem(404, "unknown-schedule", "there is no such schedule", c.Param(1));
  c.response.status = 204;
}

void HttpApi::TriggerSchedule(Context& c) {
  const std::optional<jobs::ScheduleRecord> s = scheduler_.Get(c.Param(1));
  if (!s) return c.Problem(404, "unknown-schedule", "there is no such schedule", c.Param(1));
  const std::optional<jobs::ScheduleRun> run = scheduler_.Trigger(c.Param(1));
  if (!run) return c.Problem(409, "not-triggered", "the schedule could not be triggered now; try again");
  c.Json(run->outcome == "started" ? 201 : 200, ScheduleRunToJson(*run, RunStatus(*run)));
}

std::optional<std::string> HttpApi::RunStatus(const jobs::ScheduleRun& run) {
  if (!run.job_id.empty()) {
    if (const std::optional<jobs::JobView> job = service_.Get(run.job_id)) return jobs::JobStatusName(job->record.status);
  }
  if (!run.sweep_id.empty()) {
    if (const std::optional<jobs::SweepRecord> sweep = service_.GetSweep(run.sweep_id)) return SweepStatus(*sweep);
  }
  return std::nullopt;
}

void HttpApi::ScheduleRuns(Context& c) {
  const std::optional<jobs::ScheduleRecord> s = scheduler_.Get(c.Param(1));
  if (!s) return c.Problem(404, "unknown-schedule", "there is no such schedule", c.Param(1));
  int limit = 100;
  for (const auto& [key, value] : c.request.params) {
    auto l = key == "limit" ? internal::ParseInteger(value, 1, 10000) : std::nullopt;
    if (!l) return c.BadParameter(key, "the only parameter is limit (1 to 10000)");
    limit = static_cast<int>(*l);
  }
  nlohmann::json runs = nlohmann::json::array();
  for (const jobs::ScheduleRun& run : scheduler_.Runs(c.Param(1), limit)) runs.push_back(ScheduleRunToJson(run, RunStatus(run)));
  c.Json(200, {{"schedule_id", c.Param(1)}, {"runs", runs}});
}

void HttpApi::ScheduleTrend(Context& c) {
  const std::optional<jobs::ScheduleRecord> s = scheduler_.Get(c.Param(1));
  if (!s) return c.Problem(404, "unknown-schedule", "there is no such schedule", c.Param(1));
  if (!c.request.params.empty()) return c.BadParameter(c.request.params.begin()->first, "the trend takes no parameters");
  c.Json(200, scheduler_.Trend(c.Param(1)));
}

}  // namespace dlcc::server

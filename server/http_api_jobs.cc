// The job routes of the HTTP API: submit, list, get, cancel, results, files, archives, events.
#include "server/http_api.h"

#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>

#include <httplib.h>
#include <spdlog/spdlog.h>

#include "server/internal/http_context.h"

namespace dlcc::server {

bool HttpApi::ReadSubmitParameters(Context& c, int* priority, std::optional<double>* time_limit_s,
                                   std::string* idempotency_key) {
  const std::string type = c.request.get_header_value("Content-Type");
  const std::string media = type.substr(0, type.find(';'));
  if (media != "application/json") {
    c.Problem(415, "unsupported-media-type", "the body must be sent as application/json",
              type.empty() ? "no Content-Type given" : "got " + type);
    return false;
  }
  if (c.request.has_header("Idempotency-Key")) {
    *idempotency_key = c.request.get_header_value("Idempotency-Key");
    if (!internal::IsPrintable(*idempotency_key, 200)) {
      c.BadParameter("Idempotency-Key", "must be 1 to 200 printable ASCII characters");
      return false;
    }
  }
  for (const auto& [key, value] : c.request.params) {
    if (key == "priority") {
      auto p = internal::ParseInteger(value, -100, 100);
      if (!p) {
        c.BadParameter("priority", "must be an integer from -100 to 100, got \"" + value + "\"");
        return false;
      }
      *priority = static_cast<int>(*p);
    } else if (key == "time_limit_s") {
      char* end = nullptr;
      const double t = std::strtod(value.c_str(), &end);
      const double most = service_.options().max_time_limit_s;
      if (value.empty() || end != value.c_str() + value.size() || !(t > 0 && t <= most)) {
        std::ostringstream why;
        why << "must be a number of seconds > 0 and <= " << most << ", got \"" << value << "\"";
        c.BadParameter("time_limit_s", why.str());
        return false;
      }
      *time_limit_s = t;
    } else {
      c.BadParameter(key, "is not a parameter of " + c.route + " (priority, time_limit_s)");
      return false;
    }
  }
  return true;
}

void HttpApi::SubmitJob(Context& c) {
  jobs::SubmitRequest submit;
  submit.body = c.request.body;
  if (!ReadSubmitParameters(c, &submit.priority, &submit.time_limit_s, &submit.idempotency_key)) return;
  const jobs::SubmitResult result = service_.Submit(submit);
  using Kind = jobs::SubmitResult::Kind;
  switch (result.kind) {
    case Kind::kCreated:
    case Kind::kExisting:
      c.response.set_header("Location", "/v1/jobs/" + result.job.id);
      if (result.kind == Kind::kExisting) c.response.set_header("Idempotent-Replayed", "true");
      c.Json(201, JobToJson(result.job, nullptr));
      return;
    case Kind::kInvalid: {
      ProblemDocument p;
      p.status = 400;
      p.type = "invalid-job";
      p.title = "the job description is invalid";
      p.detail = std::to_string(result.problems.size()) + " problem(s); each names the JSON pointer of the offending value";
      p.problems = result.problems;
      c.Problem(p);
      return;
    }
    case Kind::kConflict:
      c.Problem(409, "idempotency-conflict",
                "the Idempotency-Key was used before with a different job",
                "the original job is /v1/jobs/" + result.job.id);
      return;
    case Kind::kQueueFull:
      c.response.set_header("Retry-After", "5");
      c.Problem(429, "queue-full", "the queue is full; try again later",
                std::to_string(service_.options().max_queued) + " jobs are queued");
      return;
    case Kind::kShuttingDown:
      c.response.set_header("Retry-After", "10");
      c.Problem(503, "shutting-down", "the daemon is shutting down; try again later");
      return;
  }
}

void HttpApi::ListJobs(Context& c) {
  jobs::JobFilter filter;
  filter.limit = std::min(50, config_.max_page_size);
  for (const auto& [key, value] : c.request.params) {
    if (key == "status") {
      filter.status = jobs::ParseJobStatus(value);
      if (!filter.status) {
        return c.BadParameter("status", "must be queued, running, succeeded, failed or cancelled, got \"" + value + "\"");
      }
    } else if (key == "name") {
      filter.name = value;
    } else if (key == "sweep") {
      filter.sweep_id = value;
    } else if (key == "schedule") {
      filter.schedule_id = value;
    } else if (key == "created_after" || key == "created_before") {
      const std::optional<int64_t> ms = ParseTime(value);
      if (!ms) return c.BadParameter(key, "must be an RFC 3339 date-time such as 2026-12-16T08:00:00Z, got \"" + value + "\"");
      (key == "created_after" ? filter.created_from_ms : filter.created_to_ms) = *ms;
    } else if (key == "limit") {
      auto limit = internal::ParseInteger(value, 1, config_.max_page_size);
      if (!limit) {
        return c.BadParameter("limit", "must be an integer from 1 to " + std::to_string(config_.max_page_size) + ", got \"" + value + "\"");
      }
      filter.limit = static_cast<int>(*limit);
    } else if (key == "page_token") {
      filter.before_seq = DecodePageToken(value);
      if (!filter.before_seq) return c.BadParameter("page_token", "is not a token this server gave out");
    } else {
      return c.BadParameter(key, "is not a parameter of GET /v1/jobs (status, name, sweep, created_after, created_before, limit, page_token)");
    }
  }
  const jobs::JobPage page = service_.List(filter);
  nlohmann::json list = nlohmann::json::array();
  for (const jobs::JobRecord& job : page.jobs) list.push_back(JobToJson(job, nullptr));
  c.Json(200, {{"jobs", list},
               {"next_page_token", page.next_before_seq ? nlohmann::json(EncodePageToken(*page.next_before_seq))
                                                        : nlohmann::json(nullptr)}});
}

void HttpApi::GetJob(Context& c) {
  const std::optional<jobs::JobView> view = service_.Get(c.Param(1));
  if (!view) return c.Problem(404, "unknown-job", "there is no such job", c.Param(1));
  c.Json(200, JobToJson(view->record, &view->progress));
}

void HttpApi::CancelJob(Context& c) {
  const std::string id = c.Param(1);
  const std::optional<jobs::JobView> before = service_.Get(id);
  if (!before) return c.Problem(404, "unknown-job", "there is no such job", id);
  if (before->record.status == jobs::JobStatus::kSucceeded || before->record.status == jobs::JobStatus::kFailed) {
    return c.Problem(409, "already-finished", "the job has already finished",
                     std::string("its status is ") + jobs::JobStatusName(before->record.status));
  }
  service_.Cancel(id);
  const std::optional<jobs::JobView> after = service_.Get(id);
  if (!after) return c.Problem(404, "unknown-job", "there is no such job", id);
  // 202: a running job stops at its next check; 200: it is cancelled now.
  c.Json(after->record.status == jobs::JobStatus::kCancelled ? 200 : 202,
         JobToJson(after->record, &after->progress));
}

std::optional<jobs::JobView> HttpApi::SucceededJob(Context& c) {
  std::optional<jobs::JobView> view = service_.Get(c.Param(1));
  if (!view) {
    c.Problem(404, "unknown-job", "there is no such job", c.Param(1));
    return std::nullopt;
  }
  if (view->record.status != jobs::JobStatus::kSucceeded) {
    const bool finished = jobs::IsFinished(view->record.status);
    c.Problem(409, finished ? "no-result" : "not-finished",
              finished ? "the job has no result" : "the job has not finished yet",
              std::string("its status is ") + jobs::JobStatusName(view->record.status));
    return std::nullopt;
  }
  return view;
}

void HttpApi::JobResult(Context& c) {
  const std::optional<jobs::JobView> view = SucceededJob(c);
  if (!view) return;
  std::optional<std::string> text = service_.ReadResultFile(view->record, "result.json");
  if (!text) return c.Problem(500, "missing-result", "the stored result file is missing");
  c.response.status = 200;
  c.response.set_content(std::move(*text), "application/json");
}

void HttpApi::JobFile(Context& c) {
  const std::optional<jobs::JobView> view = SucceededJob(c);
  if (!view) return;
  const std::string name = c.Param(2);
  // The name pattern has no '/'; names starting with '.' are temporary files, and the archive
  // has its own route.
  const bool servable = name.front() != '.' && (name.ends_with(".csv") || name.ends_with(".json"));
  std::optional<std::string> text = servable ? service_.ReadResultFile(view->record, name) : std::nullopt;
  if (!text) return c.Problem(404, "unknown-file", "the job has no such result file", name);
  const bool csv = name.ends_with(".csv");
  c.response.status = 200;
  c.response.set_content(std::move(*text), csv ? "text/csv" : "application/json");
}

void HttpApi::JobArchive(Context& c) {
  const std::optional<jobs::JobView> view = SucceededJob(c);
  if (!view) return;
  std::filesystem::path path;
  try {
    path = service_.ArchivePath(view->record);
  } catch (const std::exception& e) {
    log_->error("[{}] archive of {}: {}", c.request_id, view->record.id, e.what());
    return c.Problem(507, "insufficient-storage", "the archive could not be written", e.what());
  }
  StreamFile(c, path, "dlcc-" + view->record.id + ".tar.gz");
}

void HttpApi::StreamFile(Context& c, const std::filesystem::path& path, const std::string& download_name) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return c.Problem(500, "missing-archive", "the archive cannot be read");
  const off_t size = ::lseek(fd, 0, SEEK_END);
  auto shared_fd = std::make_shared<int>(fd);
  c.response.status = 200;
  c.response.set_header("Content-Disposition", "attachment; filename=\"" + download_name + "\"");
  c.response.set_content_provider(
      static_cast<size_t>(size), "application/gzip",
      [shared_fd](size_t offset, size_t length, httplib::DataSink& sink) {
        char buffer[1 << 16];
        const size_t want = std::min(length, sizeof buffer);
        const ssize_t n = ::pread(*shared_fd, buffer, want, static_cast<off_t>(offset));
        if (n <= 0) return false;
        return sink.write(buffer, static_cast<size_t>(n));
      },
      [shared_fd](bool) { ::close(*shared_fd); });
}

void HttpApi::JobEvents(Context& c) {
  const std::string id = c.Param(1);
  std::optional<jobs::JobView> view = service_.Get(id);
  if (!view) return c.Problem(404, "unknown-job", "there is no such job", id);
  if (sse_streams_.fetch_add(1) >= config_.max_sse_streams) {
    --sse_streams_;
    c.response.set_header("Retry-After", "5");
    return c.Problem(429, "too-many-streams", "too many event streams are open; try again later");
  }
  c.response.set_header("Cache-Control", "no-store");
  c.response.set_header("X-Accel-Buffering", "no");
  // State shared by the provider's calls: the last progress version and status sent.
  struct Stream {
    uint64_t seen = 0;
    std::string last_status;
    bool sent_first = false;
    std::chrono::steady_clock::time_point last_write = std::chrono::steady_clock::now();
  };
  auto stream = std::make_shared<Stream>();
  c.response.status = 200;
  c.response.set_chunked_content_provider(
      "text/event-stream",
      [this, id, stream](size_t, httplib::DataSink& sink) {
        auto send = [&](const char* event, const nlohmann::json& data) {
          const std::string text = std::string("event: ") + event + "\ndata: " + DumpForHttp(data) + "\n\n";
          stream->last_write = std::chrono::steady_clock::now();
          return sink.write(text.data(), text.size());
        };
        for (;;) {
          if (stopping_) {
            sink.done();
            return true;
          }
          // The job as it stands comes first, at once.
          if (!stream->sent_first) {
            std::optional<jobs::JobView> first = service_.Get(id);
            if (!first) {
              sink.done();
              return true;
            }
            stream->sent_first = true;
            stream->last_status = jobs::JobStatusName(first->record.status);
            if (!send("status", JobToJson(first->record, &first->progress))) return false;
            if (jobs::IsFinished(first->record.status)) {
              if (!send("end", {{"id", id}, {"status", stream->last_status}})) return false;
              sink.done();
            }
            return true;
          }
          std::optional<jobs::LiveProgress::Snapshot> live =
              service_.WaitForProgress(id, stream->seen, std::chrono::milliseconds(500));
          if (live && live->version != stream->seen) {
            stream->seen = live->version;
            if (!send("progress", {{"id", id}, {"status", "running"}, {"progress", live->progress}})) return false;
            return true;
          }
          std::optional<jobs::JobView> now = service_.Get(id);
          if (!now) {
            sink.done();
            return true;
          }
          const std::string status = jobs::JobStatusName(now->record.status);
          if (!stream->sent_first || status != stream->last_status) {
            stream->sent_first = true;
            stream->last_status = status;
            if (!send("status", JobToJson(now->record, &now->progress))) return false;
          }
          if (jobs::IsFinished(now->record.status)) {
            if (!send("end", {{"id", id}, {"status", status}})) return false;
            sink.done();
            return true;
          }
          if (std::chrono::steady_clock::now() - stream->last_write > std::chrono::seconds(15)) {
            const std::string ping = ": keep-alive\n\n";
            stream->last_write = std::chrono::steady_clock::now();
            if (!sink.write(ping.data(), ping.size())) return false;
            return true;
          }
        }
      },
      [this](bool) { --sse_streams_; });
}

}  // namespace dlcc::server

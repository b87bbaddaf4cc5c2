#include "server/http_api.h"

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <thread>

#include <httplib.h>
#include <spdlog/spdlog.h>

#include "engine/model/builders.h"
#include "jobs/store/sqlite_job_store.h"
#include "server/examples.h"
#include "server/views.h"

namespace dlcc::server {

namespace internal {
// clients/dashboard/dist/dashboard.html, compiled in (server/CMakeLists.txt).
extern const char* const kDashboardHtml;
}  // namespace internal

// One request as a handler sees it.
struct HttpApi::Context {
  const httplib::Request& request;
  httplib::Response& response;
  std::string request_id;
  std::string route;        // template of the matched route
  std::string token_name;   // who called, when auth is on
  std::string Param(size_t k) const { return request.matches[k]; }

  void Json(int status, const nlohmann::json& body) {
    response.status = status;
    response.set_content(DumpForHttp(body), "application/json");
  }
  void Problem(const ProblemDocument& problem) {
    response.status = problem.status;
    response.set_content(DumpForHttp(ProblemToJson(problem, request_id)), "application/problem+json");
  }
  void Problem(int status, std::string type, std::string title, std::string detail = {}) {
    ProblemDocument p;
    p.status = status;
    p.type = std::move(type);
    p.title = std::move(title);
    p.detail = std::move(detail);
    Problem(p);
  }
  void BadParameter(const std::string& name, const std::string& detail) {
    ProblemDocument p;
    p.status = 400;
    p.type = "invalid-parameter";
    p.title = "a query parameter or header is invalid";
    p.detail = detail;
    p.parameter = name;
    Problem(p);
  }
};

namespace {

constexpr const char* kIdPattern = "([a-z0-9]{1,64})";
constexpr const char* kNamePattern = "([A-Za-z0-9._-]{1,100})";

// Compares two strings in time independent of where they differ.
bool SecretEquals(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t k = 0; k < a.size(); ++k) diff |= static_cast<unsigned char>(a[k] ^ b[k]);
  return diff == 0;
}

bool IsPrintable(const std::string& text, size_t max) {
  if (text.empty() || text.size() > max) return false;
  for (const char c : text) {
    if (c < 0x21 || c > 0x7e) return false;
  }
  return true;
}

// Path template "/v1/jobs/{id}/files/{name}" -> regex with a group per parameter.
std::string TemplateToRegex(const std::string& path) {
  std::string out;
  for (size_t k = 0; k < path.size();) {
    if (path[k] == '{') {
      const size_t end = path.find('}', k);
      out += path.substr(k + 1, end - k - 1) == "name" ? kNamePattern : kIdPattern;
      k = end + 1;
    } else {
      if (path[k] == '.') out += '\\';
      out += path[k++];
    }
  }
  return out;
}

int64_t DirectoryBytes(const std::filesystem::path& root) {
  int64_t bytes = 0;
  std::error_code error;
  for (auto it = std::filesystem::recursive_directory_iterator(root, error);
       !error && it != std::filesystem::recursive_directory_iterator(); it.increment(error)) {
    std::error_code size_error;
    if (it->is_regular_file(size_error)) bytes += static_cast<int64_t>(it->file_size(size_error));
  }
  return bytes;
}

std::optional<long long> ParseInteger(const std::string& text, long long lo, long long hi) {
  if (text.empty() || text.size() > 19) return std::nullopt;
  size_t used = 0;
  long long value = 0;
  try {
    value = std::stoll(text, &used);
  } catch (...) {
    return std::nullopt;
  }
  if (used != text.size() || value < lo || value > hi) return std::nullopt;
  return value;
}

}  // namespace

// Every route: the dispatch table, the 404/405 answers, the roles and `dlccd --print-routes`.
const std::vector<HttpApi::RouteSpec>& HttpApi::Table() {
  using R = Role;
  static const std::vector<RouteSpec> table = {
      {"GET", "/", false, R::kRead, &HttpApi::Dashboard},
      {"GET", "/healthz", false, R::kRead, &HttpApi::Health},
      {"GET", "/readyz", false, R::kRead, &HttpApi::Ready},
      {"GET", "/metrics", true, R::kRead, &HttpApi::MetricsText},
      {"GET", "/v1/capabilities", true, R::kRead, &HttpApi::Capabilities},
      {"GET", "/v1/presets", true, R::kRead, &HttpApi::Presets},
      {"GET", "/v1/examples", true, R::kRead, &HttpApi::Examples},
      {"GET", "/v1/examples/{name}", true, R::kRead, &HttpApi::Example},
      {"POST", "/v1/jobs", true, R::kSubmit, &HttpApi::SubmitJob},
      {"GET", "/v1/jobs", true, R::kRead, &HttpApi::ListJobs},
      {"GET", "/v1/jobs/{id}", true, R::kRead, &HttpApi::GetJob},
      {"GET", "/v1/jobs/{id}/events", true, R::kRead, &HttpApi::JobEvents},
      {"GET", "/v1/jobs/{id}/result", true, R::kRead, &HttpApi::JobResult},
      {"GET", "/v1/jobs/{id}/files/{name}", true, R::kRead, &HttpApi::JobFile},
      {"GET", "/v1/jobs/{id}/archive", true, R::kRead, &HttpApi::JobArchive},
      {"POST", "/v1/jobs/{id}/cancel", true, R::kSubmit, &HttpApi::CancelJob},
      {"POST", "/v1/sweeps", true, R::kSubmit, &HttpApi::SubmitSweep},
      {"GET", "/v1/sweeps", true, R::kRead, &HttpApi::ListSweeps},
      {"GET", "/v1/sweeps/{id}", true, R::kRead, &HttpApi::GetSweep},
      {"POST", "/v1/sweeps/{id}/cancel", true, R::kSubmit, &HttpApi::CancelSweep},
      {"GET", "/v1/sweeps/{id}/summary", true, R::kRead, &HttpApi::SweepSummary},
      {"GET", "/v1/sweeps/{id}/archive", true, R::kRead, &HttpApi::SweepArchive},
      {"POST", "/v1/schedules", true, R::kSubmit, &HttpApi::CreateSchedule},
      {"GET", "/v1/schedules", true, R::kRead, &HttpApi::ListSchedules},
      {"GET", "/v1/schedules/{id}", true, R::kRead, &HttpApi::GetSchedule},
      {"PATCH", "/v1/schedules/{id}", true, R::kSubmit, &HttpApi::PatchSchedule},
      {"DELETE", "/v1/schedules/{id}", true, R::kSubmit, &HttpApi::DeleteSchedule},
      {"POST", "/v1/schedules/{id}/trigger", true, R::kSubmit, &HttpApi::TriggerSchedule},
      {"GET", "/v1/schedules/{id}/runs", true, R::kRead, &HttpApi::ScheduleRuns},
      {"GET", "/v1/schedules/{id}/trend", true, R::kRead, &HttpApi::ScheduleTrend},
  };
  return table;
}

std::vector<HttpApi::RouteInfo> HttpApi::RouteTable() {
  std::vector<RouteInfo> out;
  for (const RouteSpec& spec : Table()) out.push_back({spec.method, spec.path, spec.authenticated, spec.role});
  return out;
}

HttpApi::HttpApi(jobs::JobService& service, jobs::Scheduler& scheduler, const DaemonConfig& config,
                 Metrics& metrics, std::shared_ptr<spdlog::logger> log)
    : service_(service), scheduler_(scheduler), config_(config), metrics_(metrics), log_(std::move(log)) {
  for (const RouteSpec& spec : Table()) {
    Add(spec.method, spec.path, spec.authenticated, spec.role,
        [this, handler = spec.handler](Context& c) { (this->*handler)(c); });
  }
}

HttpApi::~HttpApi() = default;

void HttpApi::Add(const char* method, const char* path, bool authenticated, Role role,
                  Handler handler) {
  routes_.push_back({{method, path, authenticated, role}, std::regex(TemplateToRegex(path)),
                     std::move(handler)});
}

std::vector<HttpApi::RouteInfo> HttpApi::Routes() const {
  std::vector<RouteInfo> out;
  for (const Route& route : routes_) out.push_back(route.info);
  return out;
}

void HttpApi::Install(httplib::Server& server) {
  server.set_payload_max_length(static_cast<size_t>(config_.max_body_bytes));
  // Without it small responses wait for the peer's delayed ACK: 40 ms per request (measured).
  server.set_tcp_nodelay(true);
  server.set_read_timeout(config_.read_timeout_s, 0);
  server.set_write_timeout(config_.write_timeout_s, 0);
  server.set_keep_alive_timeout(config_.keep_alive_timeout_s);
  // (The connection threads and the whole-request deadline are the server's: server/http_front.h.)
  // Before cpp-httplib reads a body: refuse a Content-Encoding, which it would inflate without
  // any bound (max_body_bytes limits the bytes on the wire), and a Content-Length over the limit.
  server.set_pre_routing_handler([this](const httplib::Request& request, httplib::Response& response) {
    return RefuseBeforeBody(request, response) ? httplib::Server::HandlerResponse::Handled
                                               : httplib::Server::HandlerResponse::Unhandled;
  });
  auto dispatch = [this](const httplib::Request& request, httplib::Response& response) {
    Dispatch(request, response);
  };
  for (const char* pattern : {".*"}) {
    server.Get(pattern, dispatch);
    server.Post(pattern, dispatch);
    server.Put(pattern, dispatch);
    server.Patch(pattern, dispatch);
    server.Delete(pattern, dispatch);
    server.Options(pattern, dispatch);
  }
  // Errors cpp-httplib answers itself (413 over the body limit, 400 for a malformed request)
  // get a problem document too.
  server.set_error_handler([this](const httplib::Request&, httplib::Response& response) {
    if (!response.body.empty()) return;
    // Answered by cpp-httplib before routing (413, a malformed request): no id was made yet.
    const std::string request_id = "r" + std::to_string(++request_counter_) + "-early";
    response.set_header("X-Request-Id", request_id);
    ProblemDocument p;
    p.status = response.status;
    if (response.status == 413) {
      p.type = "body-too-large";
      p.title = "the request body is larger than this server accepts";
    } else {
      p.type = "bad-request";
      p.title = response.status == 400 ? "the request is malformed" : "the request failed";
    }
    response.set_content(DumpForHttp(ProblemToJson(p, request_id)), "application/problem+json");
  });
  server.set_exception_handler([this](const httplib::Request& request, httplib::Response& response,
                                      std::exception_ptr error) {
    std::string what = "unknown";
    try {
      std::rethrow_exception(error);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    log_->error("unhandled exception for {} {}: {}", request.method, request.path, what);
    ProblemDocument p;
    p.status = 500;
    p.type = "internal";
    p.title = "internal error; it is logged";
    response.status = 500;
    response.set_content(DumpForHttp(ProblemToJson(p, "")), "application/problem+json");
  });
}

std::string HttpApi::RequestId(const httplib::Request& request) {
  std::string request_id = request.get_header_value("X-Request-Id");
  if (!IsPrintable(request_id, 64)) {
    request_id = "r" + std::to_string(std::chrono::duration_cast<std::chrono::microseconds>(
                                          std::chrono::system_clock::now().time_since_epoch())
                                          .count()) +
                 "-" + std::to_string(++request_counter_);
  }
  return request_id;
}

bool HttpApi::RefuseBeforeBody(const httplib::Request& request, httplib::Response& response) {
  const std::string encoding = request.get_header_value("Content-Encoding");
  std::optional<long long> length;
  if (request.has_header("Content-Length")) {
    length = ParseInteger(request.get_header_value("Content-Length"), 0, 999999999999999999LL);
  }
  const bool encoded = request.has_header("Content-Encoding") && encoding != "identity";
  const bool too_long = length && *length > config_.max_body_bytes;
  if (!encoded && !too_long) return false;
  Context c{request, response, RequestId(request), "before-routing", ""};
  response.set_header("X-Request-Id", c.request_id);
  // The connection closes after this answer: the body is never read (server/http_front.h).
  if (encoded) {
    ProblemDocument p;
    p.status = 415;
    p.type = "unsupported-content-encoding";
    p.title = "request bodies must not be compressed (no Content-Encoding)";
    p.detail = "got Content-Encoding: " + encoding.substr(0, 100);
    p.parameter = "Content-Encoding";
    c.Problem(p);
  } else {
    c.Problem(413, "body-too-large", "the request body is larger than this server accepts",
              "Content-Length " + std::to_string(*length) + " is over max_body_bytes (" +
                  std::to_string(config_.max_body_bytes) + ")");
  }
  metrics_.ObserveRequest(c.route, request.method, response.status, 0);
  log_->debug("[{}] {} {} -> {} before reading the body", c.request_id, request.method,
              request.path, response.status);
  return true;
}

bool HttpApi::Authorize(Context& c, const Route& route) {
  if (!config_.auth_enabled() || !route.info.authenticated) return true;
  const std::string header = c.request.get_header_value("Authorization");
  constexpr std::string_view kBearer = "Bearer ";
  const Token* token = nullptr;
  if (header.size() > kBearer.size() && header.compare(0, kBearer.size(), kBearer) == 0) {
    const std::string secret = header.substr(kBearer.size());
    for (const Token& t : config_.tokens) {
      if (SecretEquals(t.secret, secret)) token = &t;
    }
  }
  if (token == nullptr) {
    c.response.set_header("WWW-Authenticate", "Bearer realm=\"dlcc\"");
    c.Problem(401, "unauthorized",
              header.empty() ? "this route needs a bearer token" : "the bearer token is not valid");
    return false;
  }
  c.token_name = token->name;
  if (static_cast<int>(token->role) < static_cast<int>(route.info.role)) {
    c.Problem(403, "forbidden", "this token may not do that",
              std::string("the route needs the role ") + RoleName(route.info.role) + ", the token has " +
                  RoleName(token->role));
    return false;
  }
  return true;
}

void HttpApi::Dispatch(const httplib::Request& request, httplib::Response& response) {
  const auto started = std::chrono::steady_clock::now();
  const std::string request_id = RequestId(request);
  Context c{request, response, request_id, "", ""};
  response.set_header("X-Request-Id", request_id);
  const Route* match = nullptr;
  std::vector<std::string> allowed;
  for (const Route& route : routes_) {
    std::smatch groups;
    if (!std::regex_match(request.path, groups, route.pattern)) continue;
    // HEAD is GET without the body (RFC 9110); cpp-httplib drops the body itself.
    const bool head_of_get = request.method == "HEAD" && route.info.method == "GET";
    if (route.info.method == request.method || head_of_get) {
      match = &route;
      // httplib matched ".*"; the route's own groups are what handlers read.
      const_cast<httplib::Request&>(request).matches = groups;
      break;
    }
    allowed.push_back(route.info.method);
  }
  if (match == nullptr) {
    c.route = "unmatched";
    if (allowed.empty()) {
      c.Problem(404, "unknown-route", "there is no such route", request.method + " " + request.path);
    } else {
      std::string allow;
      for (const std::string& m : allowed) allow += (allow.empty() ? "" : ", ") + m;
      response.set_header("Allow", allow);
      c.Problem(405, "method-not-allowed", "the route does not take this method",
                "allowed: " + allow);
    }
  } else {
    c.route = match->info.path;
    if (Authorize(c, *match)) {
      try {
        match->handler(c);
      } catch (const jobs::StoreBusy& e) {
        // The database's lock is held elsewhere past the busy timeout: nothing was written, the
        // same request may succeed in a moment.
        log_->warn("[{}] {} {}: {}", request_id, request.method, request.path, e.what());
        response.set_header("Retry-After", "5");
        c.Problem(503, "store-busy", "the job store is busy (its database is locked); try again later",
                  e.what());
      } catch (const std::exception& e) {
        log_->error("[{}] {} {}: {}", request_id, request.method, request.path, e.what());
        c.Problem(500, "internal", "internal error; it is logged with the request id");
      }
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  metrics_.ObserveRequest(c.route, request.method, response.status, seconds);
  log_->debug("[{}] {} {} -> {} in {:.2f} ms{}", request_id, request.method, request.path,
              response.status, seconds * 1e3, c.token_name.empty() ? "" : " by " + c.token_name);
}

void HttpApi::Dashboard(Context& c) {
  // A static page: its API calls carry the token the user types in.
  c.response.status = 200;
  c.response.set_header("Cache-Control", "no-cache");
  c.response.set_header("X-Content-Type-Options", "nosniff");
  c.response.set_header("X-Frame-Options", "DENY");
  c.response.set_content(internal::kDashboardHtml, "text/html; charset=utf-8");
}

void HttpApi::Health(Context& c) { c.Json(200, {{"status", "ok"}}); }

void HttpApi::Ready(Context& c) {
  if (!service_.accepting()) {
    c.response.set_header("Retry-After", "5");
    c.Problem(503, "not-ready", "the daemon is starting or shutting down");
    return;
  }
  try {
    service_.store().CountByStatus();
  } catch (const std::exception& e) {
    c.Problem(503, "not-ready", "the job store does not answer", e.what());
    return;
  }
  c.Json(200, {{"status", "ready"}});
}

void HttpApi::MetricsText(Context& c) {
  Metrics::Gauges g;
  for (const auto& [status, count] : service_.store().CountByStatus()) {
    g.jobs_by_status[jobs::JobStatusName(status)] = count;
  }
  g.workers = service_.workers();
  g.busy_workers = service_.busy_workers();
  g.busy_seconds = service_.busy_seconds();
  g.ilp_iterations = service_.ilp_iterations();
  g.result_bytes = service_.store().ResultBytes();
  g.data_dir_bytes = DirectoryBytes(service_.options().data_dir);
  g.sse_streams = sse_streams_.load();
  g.scheduler_ticks = scheduler_.ticks();
  g.uptime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  c.response.status = 200;
  c.response.set_content(metrics_.Render(g), "text/plain; version=0.0.4");
}

void HttpApi::Capabilities(Context& c) {
  const jobs::ServiceOptions& o = service_.options();
  c.Json(200, {{"api_version", "v1"},
               {"job_schema", "dlcc.job/1"},
               {"result_schema", "dlcc.result/1"},
               {"lp_backends", {"clp", "glpk"}},
               {"discrete_models", {"euler", "continuous"}},
               {"nlp_crosscheck", {{"ipopt", true}, {"linear_solver", "mumps"}, {"serialised", true}}},
               {"integrator", {{"sundials", "cvodes"}, {"methods", {"bdf", "adams"}}}},
               // What this daemon runs on, from its configuration (an empty or sqlite: URL is
               // SQLite; postgresql:// and postgres:// are PostgreSQL; jobs/store/open_store.h).
               {"store", config_.store.rfind("postgres", 0) == 0 ? "postgresql" : "sqlite"},
               {"executor", config_.executor},
               {"workers", service_.workers()},
               {"auth", config_.auth_enabled()},
               {"limits",
                {{"max_body_bytes", config_.max_body_bytes},
                 {"max_queued", o.max_queued},
                 {"max_set_points", o.max_set_points},
                 {"max_starts", o.max_starts},
                 {"max_sweep_jobs", o.max_sweep_jobs},
                 {"max_nesting", o.max_nesting},
                 {"max_sse_streams", config_.max_sse_streams},
                 {"max_page_size", config_.max_page_size},
                 {"default_time_limit_s", o.default_time_limit_s},
                 {"max_time_limit_s", o.max_time_limit_s}}}});
}

void HttpApi::Presets(Context& c) {
  nlohmann::json presets = nlohmann::json::array();
  for (const std::string& name : engine::PresetNames()) {
    const std::optional<engine::Model> model = engine::BuildPreset(name);
    if (!model) continue;
    presets.push_back({{"name", name},
                       {"model", model->name},
                       {"dof", model->active_joint_names.size()},
                       {"active_joints", model->active_joint_names},
                       {"bodies", model->bodies.size()},
                       {"has_support", model->support.has_value()},
                       {"urdf", !engine::PresetUrdf(name).empty()}});
  }
  c.Json(200, {{"presets", presets}});
}

void HttpApi::Examples(Context& c) {
  nlohmann::json examples = nlohmann::json::array();
  for (const ShippedExample& example : ShippedExamples()) {
    const nlohmann::json job = nlohmann::json::parse(example.text, nullptr, false);
    examples.push_back({{"name", example.name},
                        {"title", job.is_object() ? job.value("name", "") : ""},
                        {"href", "/v1/examples/" + example.name}});
  }
  c.Json(200, {{"examples", examples}});
}

void HttpApi::Example(Context& c) {
  for (const ShippedExample& example : ShippedExamples()) {
    if (example.name == c.Param(1)) {
      c.response.status = 200;
      c.response.set_content(example.text, "application/json");
      return;
    }
  }
  c.Problem(404, "unknown-example", "there is no such example", c.Param(1));
}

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
    if (!IsPrintable(*idempotency_key, 200)) {
      c.BadParameter("Idempotency-Key", "must be 1 to 200 printable ASCII characters");
      return false;
    }
  }
  for (const auto& [key, value] : c.request.params) {
    if (key == "priority") {
      auto p = ParseInteger(value, -100, 100);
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
    } else if (key == "created_after" || key == "created_before") {
      const std::optional<int64_t> ms = ParseTime(value);
      if (!ms) return c.BadParameter(key, "must be an RFC 3339 date-time such as 2026-12-16T08:00:00Z, got \"" + value + "\"");
      (key == "created_after" ? filter.created_from_ms : filter.created_to_ms) = *ms;
    } else if (key == "limit") {
      auto limit = ParseInteger(value, 1, config_.max_page_size);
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
      auto limit = ParseInteger(value, 1, config_.max_page_size);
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
      auto l = ParseInteger(value, 1, config_.max_page_size);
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
  c.Json(run->outcome == "started" ? 201 : 200, ScheduleRunToJson(*run));
}

void HttpApi::ScheduleRuns(Context& c) {
  const std::optional<jobs::ScheduleRecord> s = scheduler_.Get(c.Param(1));
  if (!s) return c.Problem(404, "unknown-schedule", "there is no such schedule", c.Param(1));
  int limit = 100;
  for (const auto& [key, value] : c.request.params) {
    auto l = key == "limit" ? ParseInteger(value, 1, 10000) : std::nullopt;
    if (!l) return c.BadParameter(key, "the only parameter is limit (1 to 10000)");
    limit = static_cast<int>(*l);
  }
  nlohmann::json runs = nlohmann::json::array();
  for (const jobs::ScheduleRun& run : scheduler_.Runs(c.Param(1), limit)) runs.push_back(ScheduleRunToJson(run));
  c.Json(200, {{"schedule_id", c.Param(1)}, {"runs", runs}});
}

void HttpApi::ScheduleTrend(Context& c) {
  const std::optional<jobs::ScheduleRecord> s = scheduler_.Get(c.Param(1));
  if (!s) return c.Problem(404, "unknown-schedule", "there is no such schedule", c.Param(1));
  if (!c.request.params.empty()) return c.BadParameter(c.request.params.begin()->first, "the trend takes no parameters");
  c.Json(200, scheduler_.Trend(c.Param(1)));
}

}  // namespace dlcc::server

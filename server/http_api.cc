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
#include "server/internal/http_context.h"
#include "server/views.h"

namespace dlcc::server {

namespace internal {
// clients/dashboard/dist/dashboard.html and schemas/openapi.yaml, compiled in (server/CMakeLists.txt).
extern const char* const kDashboardHtml;
extern const char* const kOpenApiYaml;
}  // namespace internal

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


}  // namespace

namespace internal {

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

bool IsPrintable(const std::string& text, size_t max) {
  if (text.empty() || text.size() > max) return false;
  for (const char c : text) {
    if (c < 0x21 || c > 0x7e) return false;
  }
  return true;
}

}  // namespace internal

// Every route: the dispatch table, the 404/405 answers, the roles and `dlccd --print-routes`.
const std::vector<HttpApi::RouteSpec>& HttpApi::Table() {
  using R = Role;
  static const std::vector<RouteSpec> table = {
      {"GET", "/", false, R::kRead, &HttpApi::Dashboard},
      {"GET", "/healthz", false, R::kRead, &HttpApi::Health},
      {"GET", "/readyz", false, R::kRead, &HttpApi::Ready},
      {"GET", "/openapi.yaml", false, R::kRead, &HttpApi::OpenApi},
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
  if (!internal::IsPrintable(request_id, 64)) {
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
    length = internal::ParseInteger(request.get_header_value("Content-Length"), 0, 999999999999999999LL);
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

void HttpApi::OpenApi(Context& c) {
  c.response.status = 200;
  c.response.set_content(internal::kOpenApiYaml, "application/yaml; charset=utf-8");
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
  g.result_store_seconds = service_.result_store_seconds();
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

}  // namespace dlcc::server

// The HTTP API v1 of dlccd (schemas/openapi.yaml): routes, authentication, limits, request ids,
// problem documents, request logs and metrics. One route table drives the dispatch, the 404/405
// answers, the auth roles and `dlccd --print-routes` (which the OpenAPI test compares with the
// document). Handlers only read and write the job service; no solve ever runs on an HTTP thread.
// Thread-safe: cpp-httplib calls handlers from its connection threads concurrently.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <optional>
#include <functional>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include "jobs/job_service.h"
#include "jobs/scheduler.h"
#include "server/config.h"
#include "server/metrics.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace spdlog {
class logger;
}

namespace dlcc::server {

class HttpApi {
 public:
  struct RouteInfo {
    std::string method;
    std::string path;  // template, e.g. "/v1/jobs/{id}"
    bool authenticated;
    Role role;         // the least role that may call it, when authenticated
  };

  HttpApi(jobs::JobService& service, jobs::Scheduler& scheduler, const DaemonConfig& config,
          Metrics& metrics, std::shared_ptr<spdlog::logger> log);
  ~HttpApi();
  HttpApi(const HttpApi&) = delete;
  HttpApi& operator=(const HttpApi&) = delete;

  // Sets limits, timeouts, error handling and the dispatcher on `server`.
  void Install(httplib::Server& server);
  // Every route, in table order.
  std::vector<RouteInfo> Routes() const;
  // The same without a daemon (no store, no service): `dlccd --print-routes`.
  static std::vector<RouteInfo> RouteTable();
  int sse_streams() const { return sse_streams_.load(); }
  // Event streams end within a second after this (shutdown).
  void StopStreams() { stopping_ = true; }

 private:
  struct Context;
  using Handler = std::function<void(Context&)>;
  struct Route {
    RouteInfo info;
    std::regex pattern;
    Handler handler;
  };
  struct RouteSpec {
    const char* method;
    const char* path;
    bool authenticated;
    Role role;
    void (HttpApi::*handler)(Context&);
  };
  static const std::vector<RouteSpec>& Table();
  void Add(const char* method, const char* path, bool authenticated, Role role, Handler handler);
  void Dispatch(const httplib::Request& request, httplib::Response& response);
  bool Authorize(Context& context, const Route& route);
  // The request's X-Request-Id when it is printable (1..64), else a new one.
  std::string RequestId(const httplib::Request& request);
  // 415 for a Content-Encoding, 413 for a Content-Length over max_body_bytes; true when it answered.
  bool RefuseBeforeBody(const httplib::Request& request, httplib::Response& response);

  // Handlers.
  void Dashboard(Context& c);
  void Health(Context& c);
  void OpenApi(Context& c);
  // What a schedule's run started, its status now (ScheduleRunToJson).
  std::optional<std::string> RunStatus(const jobs::ScheduleRun& run);
  void Ready(Context& c);
  void MetricsText(Context& c);
  void Capabilities(Context& c);
  void Presets(Context& c);
  void Examples(Context& c);
  void Example(Context& c);
  void SubmitJob(Context& c);
  void ListJobs(Context& c);
  void GetJob(Context& c);
  void JobEvents(Context& c);
  void JobResult(Context& c);
  void JobFile(Context& c);
  void JobArchive(Context& c);
  void CancelJob(Context& c);
  void SubmitSweep(Context& c);
  void ListSweeps(Context& c);
  void GetSweep(Context& c);
  void CancelSweep(Context& c);
  void SweepSummary(Context& c);
  void SweepArchive(Context& c);
  void CreateSchedule(Context& c);
  void ListSchedules(Context& c);
  void GetSchedule(Context& c);
  void PatchSchedule(Context& c);
  void DeleteSchedule(Context& c);
  void TriggerSchedule(Context& c);
  void ScheduleRuns(Context& c);
  void ScheduleTrend(Context& c);
  // 400 invalid-<what> listing `problems` (pointer, code, message; job_index, values for sweeps).
  void InvalidBody(Context& c, const std::string& what, const std::vector<jobs::SweepProblem>& problems);
  // Query parameters priority and time_limit_s of a submission; false when it answered 400.
  bool ReadSubmitParameters(Context& c, int* priority, std::optional<double>* time_limit_s,
                            std::string* idempotency_key);
  void StreamFile(Context& c, const std::filesystem::path& path, const std::string& download_name);
  // The finished job of the route's {id}, or an answer (404, 409) and none.
  std::optional<jobs::JobView> SucceededJob(Context& c);

  jobs::JobService& service_;
  jobs::Scheduler& scheduler_;
  const DaemonConfig& config_;
  Metrics& metrics_;
  std::shared_ptr<spdlog::logger> log_;
  std::vector<Route> routes_;
  std::atomic<int> sse_streams_{0};
  std::atomic<bool> stopping_{false};
  std::atomic<uint64_t> request_counter_{0};
  const std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

}  // namespace dlcc::server

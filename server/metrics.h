// Prometheus metrics of the daemon, rendered in the text exposition format (version 0.0.4) for
// GET /metrics: counters and histograms kept here, gauges read at render time from the job
// service and the store. Thread-safe; recording is a few atomic adds (no lock on the hot path).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace dlcc::server {

// A histogram with fixed upper bounds (seconds); +Inf is implicit.
class Histogram {
 public:
  explicit Histogram(std::vector<double> bounds);
  void Observe(double value);
  // Appends `name{labels,le="..."}` bucket lines, _sum and _count.
  void Render(std::string* out, std::string_view name, std::string_view labels) const;

 private:
  std::vector<double> bounds_;
  std::vector<std::atomic<uint64_t>> counts_;  // one per bound, plus +Inf
  std::atomic<uint64_t> total_{0};
  std::atomic<int64_t> sum_us_{0};
};

class Metrics {
 public:
  Metrics();
  // An HTTP request finished: route template (e.g. "/v1/jobs/{id}"), method, status, seconds.
  void ObserveRequest(std::string_view route, std::string_view method, int status, double seconds);
  // A job attempt ended ("succeeded", "failed", "cancelled", "requeued").
  void ObserveJob(std::string_view outcome, double seconds, int64_t ilp_iterations);

  struct Gauges {
    std::map<std::string, int64_t> jobs_by_status;
    int workers = 0, busy_workers = 0;
    double busy_seconds = 0;
    int64_t ilp_iterations = 0;
    double result_store_seconds = 0;
    int64_t result_bytes = 0, data_dir_bytes = 0;
    int sse_streams = 0;
    int64_t scheduler_ticks = 0;
    double uptime_s = 0;
  };
  std::string Render(const Gauges& gauges) const;

 private:
  mutable std::mutex mutex_;  // guards the maps' shapes only
  std::map<std::string, Histogram> http_latency_;                     // by route
  std::map<std::string, std::atomic<uint64_t>> http_requests_;        // by "method route status"
  std::map<std::string, std::atomic<uint64_t>> job_outcomes_;
  Histogram job_seconds_;
};

}  // namespace dlcc::server

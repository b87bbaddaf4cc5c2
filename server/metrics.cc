#include "server/metrics.h"

#include <sstream>

namespace dlcc::server {
namespace {

std::vector<double> LatencyBounds() {
  return {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.02, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10};
}

}  // namespace

Histogram::Histogram(std::vector<double> bounds)
    : bounds_(std::move(bounds)), counts_(bounds_.size() + 1) {}

void Histogram::Observe(double value) {
  size_t k = 0;
  while (k < bounds_.size() && value > bounds_[k]) ++k;
  ++counts_[k];
  ++total_;
  sum_us_ += static_cast<int64_t>(value * 1e6);
}

void Histogram::Render(std::string* out, std::string_view name, std::string_view labels) const {
  std::ostringstream text;
  text.precision(9);
  std::string prefix(labels);
  if (!prefix.empty()) prefix.push_back(',');
  uint64_t cumulative = 0;
  for (size_t k = 0; k <= bounds_.size(); ++k) {
    cumulative += counts_[k].load();
    text << name << "_bucket{" << prefix << "le=\"";
    if (k < bounds_.size()) {
      text << bounds_[k];
    } else {
      text << "+Inf";
    }
    text << "\"} " << cumulative << "\n";
  }
  std::string braces;
  if (!labels.empty()) {
    braces.push_back('{');
    braces.append(labels);
    braces.push_back('}');
  }
  text << name << "_sum" << braces << " " << static_cast<double>(sum_us_.load()) * 1e-6 << "\n";
  text << name << "_count" << braces << " " << total_.load() << "\n";
  *out += text.str();
}

Metrics::Metrics()
    : job_seconds_({0.1, 0.5, 1, 2, 5, 10, 30, 60, 120, 300, 600, 1800, 3600}) {}

void Metrics::ObserveRequest(std::string_view route, std::string_view method, int status,
                             double seconds) {
  const std::string key = std::string(method) + " " + std::string(route) + " " + std::to_string(status);
  const std::lock_guard<std::mutex> lock(mutex_);
  http_latency_.try_emplace(std::string(route), LatencyBounds()).first->second.Observe(seconds);
  ++http_requests_[key];
}

void Metrics::ObserveJob(std::string_view outcome, double seconds, int64_t) {
  job_seconds_.Observe(seconds);
  const std::lock_guard<std::mutex> lock(mutex_);
  ++job_outcomes_[std::string(outcome)];
}

std::string Metrics::Render(const Gauges& g) const {
  std::ostringstream out;
  out.precision(9);
  auto gauge = [&out](const char* name, const char* type, const char* help, auto value) {
    out << "# HELP " << name << " " << help << "\n# TYPE " << name << " " << type << "\n"
        << name << " " << value << "\n";
  };
  out << "# HELP dlcc_jobs Stored jobs by status.\n# TYPE dlcc_jobs gauge\n";
  for (const auto& [status, count] : g.jobs_by_status) {
    out << "dlcc_jobs{status=\"" << status << "\"} " << count << "\n";
  }
  auto queued = g.jobs_by_status.find("queued");
  gauge("dlcc_queue_depth", "gauge", "Jobs waiting for a worker.",
        queued == g.jobs_by_status.end() ? 0 : queued->second);
  gauge("dlcc_workers", "gauge", "Worker threads.", g.workers);
  gauge("dlcc_workers_busy", "gauge", "Workers running a job or a start now.", g.busy_workers);
  gauge("dlcc_worker_busy_seconds_total", "counter",
        "Worker time spent on jobs, summed over workers.", g.busy_seconds);
  const double capacity = g.uptime_s * g.workers;
  gauge("dlcc_worker_utilisation", "gauge",
        "Busy worker time over available worker time since start.",
        capacity > 0 ? g.busy_seconds / capacity : 0.0);
  gauge("dlcc_ilp_iterations_total", "counter", "ILP iterations done by all jobs.", g.ilp_iterations);
  gauge("dlcc_result_store_seconds_total", "counter",
        "Time spent storing succeeded jobs' results (their files, then their database row).",
        g.result_store_seconds);
  gauge("dlcc_result_bytes", "gauge", "Bytes of stored result files.", g.result_bytes);
  gauge("dlcc_data_dir_bytes", "gauge", "Bytes used by the data directory (database and results).",
        g.data_dir_bytes);
  gauge("dlcc_sse_streams", "gauge", "Open event streams.", g.sse_streams);
  gauge("dlcc_scheduler_ticks_total", "counter",
        "Scheduler ticks completed (each looks at every schedule's due slots).", g.scheduler_ticks);
  gauge("dlcc_uptime_seconds", "gauge", "Seconds since the daemon started.", g.uptime_s);
  std::string histograms;
  out << "# HELP dlcc_job_seconds Wall time of job attempts.\n# TYPE dlcc_job_seconds histogram\n";
  job_seconds_.Render(&histograms, "dlcc_job_seconds", "");
  out << histograms;
  const std::lock_guard<std::mutex> lock(mutex_);
  out << "# HELP dlcc_job_attempts_total Job attempts by outcome.\n"
         "# TYPE dlcc_job_attempts_total counter\n";
  for (const auto& [outcome, count] : job_outcomes_) {
    out << "dlcc_job_attempts_total{outcome=\"" << outcome << "\"} " << count.load() << "\n";
  }
  out << "# HELP dlcc_http_requests_total HTTP requests by method, route and status.\n"
         "# TYPE dlcc_http_requests_total counter\n";
  for (const auto& [key, count] : http_requests_) {
    const size_t a = key.find(' '), b = key.rfind(' ');
    out << "dlcc_http_requests_total{method=\"" << key.substr(0, a) << "\",route=\""
        << key.substr(a + 1, b - a - 1) << "\",status=\"" << key.substr(b + 1) << "\"} "
        << count.load() << "\n";
  }
  out << "# HELP dlcc_http_request_seconds HTTP request latency by route.\n"
         "# TYPE dlcc_http_request_seconds histogram\n";
  for (const auto& [route, histogram] : http_latency_) {
    std::string lines;
    histogram.Render(&lines, "dlcc_http_request_seconds", "route=\"" + route + "\"");
    out << lines;
  }
  return out.str();
}

}  // namespace dlcc::server

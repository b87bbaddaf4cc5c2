// dlccd: the dlcc job server. Reads its configuration (server/config.h), opens the job store,
// recovers interrupted jobs, starts the workers, and serves the HTTP API until SIGTERM or SIGINT;
// then it stops accepting, puts running jobs back in the queue and exits 0.
// Exit codes: 0 clean shutdown, 2 bad configuration, 1 cannot start (store, port).
#include <signal.h>

#include <cstdio>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "engine/util/allocator.h"
#include "jobs/artifacts.h"
#include "jobs/executor/crosscheck_process.h"
#include "jobs/executor/slurm_executor.h"
#include "jobs/job_service.h"
#include "jobs/store/open_store.h"
#include "server/config.h"
#include "server/http_api.h"
#include "server/http_front.h"
#include "server/metrics.h"

// After Eigen (through the engine headers): with OpenSSL support, httplib.h pulls in system
// headers whose macros break Eigen's templates when they come first.
#include <httplib.h>

namespace {

std::shared_ptr<spdlog::logger> MakeLogger(const dlcc::server::DaemonConfig& config) {
  std::shared_ptr<spdlog::logger> log;
  if (config.log_file.empty()) {
    log = std::make_shared<spdlog::logger>("dlccd", std::make_shared<spdlog::sinks::stderr_sink_mt>());
  } else {
    log = std::make_shared<spdlog::logger>(
        "dlccd", std::make_shared<spdlog::sinks::basic_file_sink_mt>(config.log_file));
  }
  log->set_pattern("%Y-%m-%dT%H:%M:%S.%e%z %l %v");
  log->set_level(spdlog::level::from_str(config.log_level));
  log->flush_on(spdlog::level::info);
  return log;
}


}  // namespace

int main(int argc, char** argv) {
  using namespace dlcc;
  engine::RetainFreedMemory();  // before any thread starts
  // One Ipopt cross-check solve for a running daemon (jobs/executor/crosscheck_process.h).
  if (argc == 2 && std::string_view(argv[1]) == jobs::kCrosscheckChildFlag) {
    return jobs::RunCrosscheckChild(std::cin, std::cout, std::cerr);
  }
  std::string message;
  bool exit_ok = false;
  const std::optional<server::DaemonConfig> parsed = server::ParseDaemonConfig(argc, argv, &message, &exit_ok);
  if (!parsed) {
    (exit_ok ? std::cout : std::cerr) << message;
    return exit_ok ? 0 : 2;
  }
  const server::DaemonConfig& config = *parsed;

  // Signals are taken by one thread with sigwait; every other thread inherits the block.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  if (config.print_routes) {
    // The route table alone: no store is opened, nothing is created.
    for (const auto& route : server::HttpApi::RouteTable()) {
      std::cout << route.method << " " << route.path << " "
                << (route.authenticated ? server::RoleName(route.role) : "public") << "\n";
    }
    return 0;
  }

  std::shared_ptr<spdlog::logger> log = MakeLogger(config);
  server::Metrics metrics;
  try {
    std::filesystem::create_directories(config.data_dir);
    jobs::StoreSettings store_settings;
    store_settings.url = config.store;
    store_settings.data_dir = config.data_dir;
    store_settings.synchronous_full = config.synchronous_full;
    const std::unique_ptr<jobs::JobStore> opened = jobs::OpenJobStore(store_settings);
    jobs::JobStore& store = *opened;

    jobs::ServiceOptions options;
    options.data_dir = config.data_dir;
    options.workers = config.workers;
    options.max_queued = config.max_queued;
    options.max_attempts = config.max_attempts;
    options.default_time_limit_s = config.default_time_limit_s;
    options.max_time_limit_s = config.max_time_limit_s;
    options.max_set_points = config.max_set_points;
    options.max_starts = config.max_starts;
    options.max_sweep_jobs = config.max_sweep_jobs;
    options.retention_days = config.retention_days;
    if (config.executor == "slurm") {
      jobs::SlurmOptions slurm;
      slurm.shared_dir = config.slurm_shared_dir;
      slurm.worker_command = config.slurm_worker_command;
      slurm.partition = config.slurm_partition;
      slurm.poll_s = config.slurm_poll_s;
      slurm.sbatch_args = config.slurm_sbatch_args;
      auto executor = std::make_shared<jobs::SlurmExecutor>(slurm);
      if (std::optional<std::string> problem = executor->Check()) {
        throw std::runtime_error("the Slurm executor cannot start: " + *problem);
      }
      options.starts = executor;
      log->info("executor slurm: spool {}, worker {}", slurm.shared_dir.string(), slurm.worker_command);
    }
    if (config.crosscheck == "process") {
      std::error_code error;
      const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
      if (error) throw std::runtime_error("cannot find this program's path for the cross-check processes: " + error.message());
      options.crosscheck_program = self.string();
    }
    options.lease_ms = static_cast<int64_t>(config.lease_s * 1000);
    options.heartbeat_ms = static_cast<int>(config.heartbeat_s * 1000);
    jobs::ServiceHooks hooks;
    hooks.log = [log](std::string_view level, std::string_view job, std::string_view text) {
      const spdlog::level::level_enum l = level == "error" ? spdlog::level::err
                                          : level == "warn" ? spdlog::level::warn
                                                            : spdlog::level::info;
      if (job.empty()) {
        log->log(l, "{}", text);
      } else {
        log->log(l, "job={} {}", job, text);
      }
    };
    hooks.job_finished = [&metrics](std::string_view outcome, double seconds, int64_t iterations) {
      metrics.ObserveJob(outcome, seconds, iterations);
    };
    jobs::JobService service(store, options, hooks);
    jobs::SchedulerOptions scheduler_options;
    if (!config.clock_file.empty()) {
      // A clock the tests move: the Unix seconds in the file; the system clock while unreadable.
      scheduler_options.clock_ms = [file = config.clock_file] {
        std::ifstream in(file);
        long long seconds = 0;
        if (in >> seconds) return static_cast<int64_t>(seconds) * 1000;
        return static_cast<int64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
      };
      scheduler_options.tick_ms = 100;
    }
    jobs::Scheduler scheduler(service, scheduler_options);
    server::HttpApi api(service, scheduler, config, metrics, log);

    const jobs::RecoveryReport recovered = service.Start();
    scheduler.Start();
    log->info("store {} (schema {}), data dir {}, {} workers; recovered {} job(s), failed {}",
              store.location(), store.schema_version(), config.data_dir, service.workers(),
              recovered.requeued.size(), recovered.failed.size());

    server::FrontLimits front;
    front.threads = config.http_threads;
    front.request_timeout_s = config.request_timeout_s;
    server::FrontServer http(front);
    api.Install(http);
    int port = config.listen_port;
    if (port == 0) {
      port = http.bind_to_any_port(config.listen_host);
      if (port < 0) throw std::runtime_error("cannot bind " + config.listen_host);
    } else if (!http.bind_to_port(config.listen_host, port)) {
      throw std::runtime_error("cannot bind " + config.listen_host + ":" + std::to_string(port));
    }
    if (!config.port_file.empty()) {
      jobs::WriteFileAtomically(config.port_file, std::to_string(port) + "\n");
    }
    log->info("listening on http://{}:{}{}", config.listen_host, port,
              config.auth_enabled() ? " (bearer tokens required)" : "");

    std::thread signal_thread([&] {
      int received = 0;
      sigwait(&signals, &received);
      log->info("signal {}: stopping; running jobs go back to the queue", received);
      api.StopStreams();
      http.stop();
    });
    http.listen_after_bind();
    if (!http.is_running() && signal_thread.joinable()) {
      // listen ended without a signal (socket error): wake the signal thread to leave.
      pthread_kill(signal_thread.native_handle(), SIGTERM);
    }
    signal_thread.join();
    scheduler.Stop();
    service.Shutdown();
    log->info("stopped cleanly");
    return 0;
  } catch (const std::exception& e) {
    log->critical("cannot run: {}", e.what());
    return 1;
  }
}

// The job service: what the daemon's HTTP routes call. It validates and stores submitted jobs,
// runs them on the worker pool (claiming them from the store, so nothing accepted is lost when
// the process dies), shows their live progress, cancels them, enforces time limits, keeps their
// result files, removes old ones, and shuts down in order.
//
// Ownership: the service owns its worker pool, live progress and artifact store; the job store is
// the caller's and must outlive it. Thread-safe: every public method may be called from any
// thread (the HTTP server's); none of them runs a solve.
//
// Start-up (Start): jobs left `running` by a crash are requeued with attempt + 1 while they have
// attempts left, else failed with the reason; half-written result folders are removed.
// Shutdown: no new jobs are claimed; running jobs are stopped at their next check and put back
// in the queue without counting the attempt; returns when every worker has let go.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <stop_token>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "jobs/artifacts.h"
#include "jobs/executor/starts_backend.h"
#include "jobs/live_progress.h"
#include "jobs/problems.h"
#include "jobs/store/job_store.h"
#include "jobs/sweep.h"
#include "jobs/worker_pool.h"

namespace dlcc::jobs {

struct ServiceOptions {
  std::filesystem::path data_dir;       // results/ goes here (the store's file may too)
  int workers = 2;                      // threads of the pool, >= 1
  int64_t max_queued = 10000;           // submissions beyond this many queued jobs are refused
  int max_attempts = 3;                 // runs of a job interrupted by crashes, at most
  double default_time_limit_s = 3600;   // per job, wall clock of one attempt
  double max_time_limit_s = 86400;      // the most a submission may ask for
  int max_set_points = 2000;            // discretization.set_points at most
  int max_starts = 16;                  // solver.starts at most
  int max_nesting = 64;                 // JSON nesting depth of a submitted job at most
  int max_sweep_jobs = 1000;            // jobs one sweep may generate
  double retention_days = 0;            // finished jobs older than this are removed; 0 keeps all
  int progress_interval_ms = 1000;      // how often live progress is written to the store
  int poll_interval_ms = 1000;          // idle workers look for jobs at least this often
  int worker_nice = 10;                 // workers' niceness: solves yield to HTTP threads
  // Leases on claimed jobs (job_store.h): how long one lasts, how often this instance renews
  // its own and looks for expired ones of others. A shared store needs lease_ms well above
  // heartbeat_ms plus the longest pause an instance may take.
  int64_t lease_ms = 30000;
  int heartbeat_ms = 2000;
  std::string instance;                 // this instance's name in leases; empty: host:pid:random
  // Where the optimal study's starts run (the rest of a job stays here): on the worker pool, or
  // e.g. as Slurm array tasks (SlurmExecutor).
  std::shared_ptr<const StartsBackend> starts = std::make_shared<LocalStarts>();
  // Each Ipopt cross-check solve in a child process of this program (an absolute path: the
  // daemon's own; jobs/executor/crosscheck_process.h), so that workers' cross-checks overlap and
  // an Ipopt crash fails only that solve. Empty: in this process, one solve at a time.
  std::string crosscheck_program;
};

// What the service tells the daemon about; every field may be empty.
struct ServiceHooks {
  // (level: "info", "warn", "error"; job id or ""; message)
  std::function<void(std::string_view, std::string_view, std::string_view)> log;
  // A job attempt ended: (final status or "requeued", seconds it ran, ILP iterations it did).
  std::function<void(std::string_view, double, int64_t)> job_finished;
};

struct SubmitRequest {
  std::string_view body;         // the job JSON as received
  std::string idempotency_key;   // empty: none
  int priority = 0;              // higher runs first
  std::optional<double> time_limit_s;
  std::string sweep_id;          // empty: a single job
};

struct SubmitResult {
  enum class Kind {
    kCreated,    // 201
    kExisting,   // the same idempotency key and body were submitted before: the original job
    kInvalid,    // problems lists every problem
    kConflict,   // the idempotency key was used with another body
    kQueueFull,  // try again later
    kShuttingDown,
  };
  Kind kind = Kind::kInvalid;
  JobRecord job;
  std::vector<Problem> problems;
};

struct SweepSubmitRequest {
  std::string_view body;
  std::string idempotency_key;
  int priority = 0;                  // of every job of the sweep
  std::optional<double> time_limit_s;
  std::string schedule_id;           // set by the scheduler
};

struct SweepSubmitResult {
  SubmitResult::Kind kind = SubmitResult::Kind::kInvalid;
  SweepRecord sweep;
  std::vector<SweepProblem> problems;
};

// A sweep or job validated and made ready to store, not yet stored (the scheduler stores it in
// the transaction that records its run).
struct PreparedSubmission {
  std::vector<SweepProblem> problems;  // none when ready
  std::optional<NewSweep> sweep;       // set for a sweep
  std::vector<NewJob> jobs;            // the sweep's jobs, or the one job
};

// A job as GET /v1/jobs/{id} shows it: the stored record and, while it runs here, its live
// progress (else the last stored snapshot, if any).
struct JobView {
  JobRecord record;
  nlohmann::json progress;  // null when none
};

class JobService {
 public:
  JobService(JobStore& store, ServiceOptions options, ServiceHooks hooks = {});
  ~JobService();  // Shutdown() if not done
  JobService(const JobService&) = delete;
  JobService& operator=(const JobService&) = delete;

  // Recovers interrupted jobs and starts the workers and the supervisor. Call once.
  RecoveryReport Start();
  // Stops accepting and running (see the header comment). Idempotent.
  void Shutdown();

  // Validates every part of the submission (JSON, nesting, the job, the limits) and stores it.
  SubmitResult Submit(const SubmitRequest& request);
  std::optional<JobView> Get(const std::string& id);
  JobPage List(const JobFilter& filter) { return store_.List(filter); }
  // Cancels a queued job at once, stops a running one at its next check. The status afterwards
  // (a running job stays `running` until its worker has stopped it); none for an unknown id.
  std::optional<JobStatus> Cancel(const std::string& id);
  // Waits up to `timeout` for the live progress of a running job to change from version `seen`;
  // none when the job does not run here (any longer).
  std::optional<LiveProgress::Snapshot> WaitForProgress(const std::string& id, uint64_t seen,
                                                        std::chrono::milliseconds timeout) {
    return live_.WaitForChange(id, seen, timeout);
  }
  // A result file of a succeeded job ("result.json", a CSV), none if missing.
  std::optional<std::string> ReadResultFile(const JobRecord& job, const std::string& name) const;
  // The job's tar.gz (built on first request, then kept beside its result). Throws
  // ArtifactError when it cannot be written.
  std::filesystem::path ArchivePath(const JobRecord& job);

  // Sweeps (jobs/sweep.h): validated whole, stored with all their jobs in one transaction.
  SweepSubmitResult SubmitSweep(const SweepSubmitRequest& request);
  std::optional<SweepRecord> GetSweep(const std::string& id) { return store_.GetSweep(id); }
  SweepPage ListSweeps(const SweepFilter& filter) { return store_.ListSweeps(filter); }
  // Cancels what has not finished; none for an unknown sweep.
  std::optional<SweepRecord> CancelSweep(const std::string& id);
  // One row per job: index, id, parameter values, status, DLCC I / II / refined, agreement, time.
  nlohmann::json SweepSummary(const SweepRecord& sweep);
  static std::string SweepSummaryCsv(const nlohmann::json& summary);
  // Every succeeded job's archive inside one tar.gz, with the summary (JSON and CSV) and a
  // README. Built once the sweep has finished, then kept. Throws ArtifactError.
  std::filesystem::path SweepArchivePath(const SweepRecord& sweep);

  // Validation and ids without storing (for the scheduler). `description` is a parsed sweep or
  // job; `schedule_id` marks the sweep as started by that schedule.
  PreparedSubmission PrepareSweep(const nlohmann::json& description, int priority,
                                  std::optional<double> time_limit_s, const std::string& idempotency_key,
                                  const std::string& schedule_id);
  PreparedSubmission PrepareJob(const nlohmann::json& description, int priority,
                                std::optional<double> time_limit_s, const std::string& schedule_id);
  // The server's limits a job is decoded against (max_set_points, max_starts).
  JobLimits Limits() const { return {options_.max_set_points, options_.max_starts}; }
  // A new random id: 'j' jobs, 's' sweeps, 'c' schedules.
  std::string NewId(char prefix = 'j');
  // Idle workers look for new jobs now (after something was stored behind the service's back).
  void WakeWorkers() {
    if (pool_) pool_->Wake();
  }

  const ServiceOptions& options() const { return options_; }
  const std::string& instance() const { return lease_.owner; }
  bool accepting() const { return accepting_.load(); }
  int workers() const { return pool_ ? pool_->size() : 0; }
  int busy_workers() const { return pool_ ? pool_->busy() : 0; }
  double busy_seconds() const { return pool_ ? pool_->busy_seconds() : 0.0; }
  int64_t ilp_iterations() const { return ilp_iterations_.load(); }
  // Seconds spent storing succeeded jobs' results: their files, then their database row.
  double result_store_seconds() const { return static_cast<double>(result_store_us_.load()) * 1e-6; }
  int running_here() const;
  JobStore& store() { return store_; }

 private:
  // kLeaseLost: another instance took the job over (this one paused past its lease); the
  // worker stops without touching the store.
  enum class StopReason { kNone, kCancelled, kTimeLimit, kShutdown, kLeaseLost };
  struct RunningJob {
    std::stop_source stop;
    std::atomic<StopReason> reason{StopReason::kNone};
    std::chrono::steady_clock::time_point deadline;
    bool claimed_before_heartbeat = false;  // guarded by running_mutex_
    // The final progress (phase = the outcome) is saved: the periodic saver must not write an
    // older snapshot over it. Guarded by progress_mutex_.
    bool final_progress_saved = false;
    void Stop(StopReason why) {
      StopReason none = StopReason::kNone;
      reason.compare_exchange_strong(none, why);
      stop.request_stop();
    }
  };

  std::optional<std::function<void()>> ClaimJob();
  void Execute(const JobRecord& record);
  void SupervisorLoop();
  void PersistProgress(std::map<std::string, uint64_t>* saved);
  void RemoveExpired();
  // Renews this instance's leases, stops jobs it lost or that were cancelled elsewhere, and
  // takes back jobs whose holder stopped renewing.
  void Heartbeat();
  // A queued job to store: a new id, the server's attempt limit, the time limit asked for or the
  // default. `description` is the job's canonical JSON text.
  NewJob MakeNewJob(std::string name, std::string description, int priority,
                    std::optional<double> time_limit_s, int64_t created_ms);
  static SubmitResult::Kind SubmitKind(InsertOutcome::Kind kind);
  // Validation before decoding: nesting depth and the time limit asked for.
  std::vector<Problem> CheckRequest(std::string_view body, const std::optional<double>& time_limit_s) const;
  void Log(std::string_view level, std::string_view job, std::string_view message) const;
  static int64_t NowMs();

  JobStore& store_;
  const ServiceOptions options_;
  const WorkerLease lease_;
  const ServiceHooks hooks_;
  ArtifactStore artifacts_;
  LiveProgress live_;
  std::atomic<bool> accepting_{false};
  std::atomic<bool> claiming_{false};
  std::atomic<int64_t> ilp_iterations_{0};
  std::atomic<int64_t> result_store_us_{0};

  mutable std::mutex running_mutex_;
  // Orders the periodic progress saves against a job's final one (lock after running_mutex_).
  std::mutex progress_mutex_;
  std::condition_variable running_changed_;
  std::map<std::string, std::shared_ptr<RunningJob>> running_;

  std::mutex id_mutex_;
  std::mt19937_64 id_random_;

  std::mutex supervisor_mutex_;
  std::condition_variable supervisor_wake_;
  bool supervisor_stop_ = false;
  std::thread supervisor_;
  std::unique_ptr<WorkerPool> pool_;
  bool shut_down_ = false;
};

// The deepest nesting of arrays and objects in a JSON text (strings are skipped), for refusing
// texts that would exhaust a recursive reader's stack before parsing them.
int JsonNestingDepth(std::string_view text);

}  // namespace dlcc::jobs

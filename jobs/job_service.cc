#include "jobs/job_service.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "jobs/archive.h"
#include "jobs/executor/crosscheck_process.h"
#include "jobs/job.h"
#include "jobs/job_runner.h"

namespace dlcc::jobs {
namespace {

constexpr const char* kArchiveName = "archive.tar.gz";

nlohmann::json ErrorJson(FailureReason reason, std::string_view message,
                         const std::vector<Problem>& problems = {}) {
  nlohmann::json error = nlohmann::json::parse(FailureJson(reason, message));
  if (!problems.empty()) error["problems"] = ProblemsToJson(problems);
  return error;
}

// host:pid:random, unique per process start, readable in logs and in GET /v1/jobs/{id}.
std::string MakeInstanceName() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = 0;
  std::ostringstream name;
  name << (host[0] != 0 ? host : "host") << ':' << getpid() << ':' << std::hex
       << (std::random_device{}() & 0xffffffu);
  return name.str();
}

}  // namespace

int JsonNestingDepth(std::string_view text) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

JobService::JobService(JobStore& store, ServiceOptions options, ServiceHooks hooks)
    : store_(store),
      options_(std::move(options)),
      lease_{options_.instance.empty() ? MakeInstanceName() : options_.instance, options_.lease_ms},
      hooks_(std::move(hooks)),
      artifacts_(options_.data_dir),
      id_random_(std::random_device{}()) {}

JobService::~JobService() { Shutdown(); }

int64_t JobService::NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void JobService::Log(std::string_view level, std::string_view job, std::string_view message) const {
  if (hooks_.log) hooks_.log(level, job, message);
}

std::string JobService::NewId(char prefix) {
  // 96 random bits: unguessable enough that ids need no authorisation of their own.
  const std::lock_guard<std::mutex> lock(id_mutex_);
  std::ostringstream id;
  id << prefix << std::hex << std::setfill('0') << std::setw(16) << id_random_() << std::setw(8)
     << (id_random_() & 0xffffffffu);
  return id.str();
}

RecoveryReport JobService::Start() {
  // Alone on its store, whatever still runs was interrupted; sharing it, only what nobody
  // renews (and only result folders nobody can still be writing).
  const bool shared = store_.shared();
  artifacts_.RemoveIncomplete(shared ? std::chrono::seconds(3600) : std::chrono::seconds(0));
  RecoveryReport report = store_.RecoverInterrupted(
      NowMs(), shared ? RecoveryScope::kExpiredLeases : RecoveryScope::kEveryRunningJob);
  for (const std::string& id : report.requeued) Log("warn", id, "requeued: the daemon stopped while it ran");
  for (const std::string& id : report.failed) Log("error", id, "failed: interrupted on its last attempt");
  supervisor_ = std::thread([this] { SupervisorLoop(); });
  // Workers may ask for jobs as soon as they exist; they get none until pool_ is set.
  pool_ = std::make_unique<WorkerPool>(
      options_.workers, [this] { return ClaimJob(); }, options_.poll_interval_ms,
      options_.worker_nice);
  claiming_ = true;
  accepting_ = true;
  pool_->Wake();
  return report;
}

void JobService::Shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  accepting_ = false;
  claiming_ = false;
  if (pool_) pool_->Stop();
  {
    std::unique_lock<std::mutex> lock(running_mutex_);
    for (auto& [id, job] : running_) job->Stop(StopReason::kShutdown);
    running_changed_.wait(lock, [this] { return running_.empty(); });
  }
  pool_.reset();  // joins the workers
  {
    const std::lock_guard<std::mutex> lock(supervisor_mutex_);
    supervisor_stop_ = true;
  }
  supervisor_wake_.notify_all();
  if (supervisor_.joinable()) supervisor_.join();
  live_.WakeAll();
}

SubmitResult JobService::Submit(const SubmitRequest& request) {
  SubmitResult out;
  if (!accepting_) {
    out.kind = SubmitResult::Kind::kShuttingDown;
    return out;
  }
  out.problems = CheckRequest(request.body, request.time_limit_s);
  if (!out.problems.empty()) return out;
  DecodeResult decoded = DecodeJobText(request.body, Limits());
  if (!decoded.job) {
    out.problems = std::move(decoded.problems);
    return out;
  }
  const Job& job = *decoded.job;

  // The canonical text (keys sorted, no spaces) is what idempotent retries are compared by.
  NewJob record = MakeNewJob(job.name, job.description.dump(), request.priority,
                             request.time_limit_s, NowMs());
  record.sweep_id = request.sweep_id;
  record.idempotency_key = request.idempotency_key;
  InsertOutcome inserted = store_.Insert(record, options_.max_queued);
  out.job = std::move(inserted.job);
  out.kind = SubmitKind(inserted.kind);
  if (out.kind == SubmitResult::Kind::kCreated) {
    Log("info", out.job.id, "accepted");
    if (pool_) pool_->Wake();
  }
  return out;
}

NewJob JobService::MakeNewJob(std::string name, std::string description, int priority,
                              std::optional<double> time_limit_s, int64_t created_ms) {
  NewJob job;
  job.id = NewId();
  job.name = std::move(name);
  job.priority = priority;
  job.max_attempts = options_.max_attempts;
  job.time_limit_s = time_limit_s.value_or(options_.default_time_limit_s);
  job.description = std::move(description);
  job.created_ms = created_ms;
  return job;
}

SubmitResult::Kind JobService::SubmitKind(InsertOutcome::Kind kind) {
  switch (kind) {
    case InsertOutcome::Kind::kCreated:
      return SubmitResult::Kind::kCreated;
    case InsertOutcome::Kind::kExisting:
      return SubmitResult::Kind::kExisting;
    case InsertOutcome::Kind::kConflict:
      return SubmitResult::Kind::kConflict;
    case InsertOutcome::Kind::kQueueFull:
      return SubmitResult::Kind::kQueueFull;
  }
  return SubmitResult::Kind::kInvalid;
}

std::vector<Problem> JobService::CheckRequest(std::string_view body,
                                              const std::optional<double>& time_limit_s) const {
  std::vector<Problem> problems;
  if (const int depth = JsonNestingDepth(body); depth > options_.max_nesting) {
    problems.push_back({"", "too_deep",
                        "JSON nesting must be at most " + std::to_string(options_.max_nesting) +
                            " levels, got " + std::to_string(depth)});
  }
  if (time_limit_s && !(*time_limit_s > 0 && *time_limit_s <= options_.max_time_limit_s)) {
    std::ostringstream message;
    message << "time_limit_s must be > 0 and <= " << options_.max_time_limit_s << ", got "
            << *time_limit_s;
    problems.push_back({"", "out_of_range", message.str()});
  }
  return problems;
}

std::optional<JobView> JobService::Get(const std::string& id) {
  std::optional<JobRecord> record = store_.Get(id);
  if (!record) return std::nullopt;
  JobView view;
  if (record->status == JobStatus::kRunning) {
    if (auto live = live_.Get(id)) view.progress = std::move(live->progress);
  }
  if (view.progress.is_null() && !record->progress.empty()) {
    view.progress = nlohmann::json::parse(record->progress, nullptr, false);
    if (view.progress.is_discarded()) view.progress = nullptr;
  }
  view.record = std::move(*record);
  return view;
}

std::optional<JobStatus> JobService::Cancel(const std::string& id) {
  std::optional<JobStatus> status = store_.Cancel(id, NowMs());
  if (status == JobStatus::kRunning) {
    const std::lock_guard<std::mutex> lock(running_mutex_);
    if (auto it = running_.find(id); it != running_.end()) it->second->Stop(StopReason::kCancelled);
  }
  if (status == JobStatus::kCancelled) Log("info", id, "cancelled");
  return status;
}

int JobService::running_here() const {
  const std::lock_guard<std::mutex> lock(running_mutex_);
  return static_cast<int>(running_.size());
}

std::optional<std::string> JobService::ReadResultFile(const JobRecord& job,
                                                      const std::string& name) const {
  if (job.result_directory.empty()) return std::nullopt;
  return artifacts_.Read(job.result_directory, name);
}

std::filesystem::path JobService::ArchivePath(const JobRecord& job) {
  const std::filesystem::path directory = artifacts_.Resolve(job.result_directory);
  const std::filesystem::path path = directory / kArchiveName;
  std::error_code error;
  if (std::filesystem::exists(path, error)) return path;
  std::vector<JobFile> members;
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(directory)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || name == kArchiveName || name.starts_with(".")) continue;
    names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  for (const std::string& name : names) {
    std::optional<std::string> content = artifacts_.Read(job.result_directory, name);
    if (content) members.push_back({name, std::move(*content)});
  }
  // The offline report: the job, its result and every start's iteration history inline.
  nlohmann::json report = {{"id", job.id}};
  for (const JobFile& member : members) {
    if (member.name == "result.json" || member.name == "job.json") {
      report[member.name == "job.json" ? "job" : "result"] =
          nlohmann::json::parse(member.content, nullptr, false);
    } else if (member.name == "optimal_history.csv") {
      report["optimal_history_csv"] = member.content;
    }
  }
  if (report.contains("result") && !report["result"].is_discarded()) {
    members.push_back({"report.html", JobReportHtml(report.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace))});
    names.push_back("report.html");
  }
  names.push_back("README.txt");
  members.push_back({"README.txt", JobArchiveReadme(job.id, names)});
  WriteTarGz(path, "dlcc-" + job.id, members, job.finished_ms.value_or(NowMs()) / 1000);
  return path;
}

std::optional<std::function<void()>> JobService::ClaimJob() {
  if (!claiming_) return std::nullopt;
  std::optional<JobRecord> record;
  try {
    record = store_.ClaimNext(NowMs(), lease_);
  } catch (const std::exception& e) {
    Log("error", "", std::string("cannot claim a job: ") + e.what());
    return std::nullopt;
  }
  if (!record) return std::nullopt;
  return [this, job = std::move(*record)] { Execute(job); };
}

void JobService::Execute(const JobRecord& record) {
  const auto started = std::chrono::steady_clock::now();
  auto running = std::make_shared<RunningJob>();
  running->deadline = started + std::chrono::milliseconds(
                                    static_cast<int64_t>(std::min(record.time_limit_s, 1e9) * 1e3));
  {
    const std::lock_guard<std::mutex> lock(running_mutex_);
    running_[record.id] = running;
    // Claimed while shutting down: give it straight back.
    if (!claiming_) running->Stop(StopReason::kShutdown);
  }
  const std::string& id = record.id;
  Log("info", id, "started, attempt " + std::to_string(record.attempts));
  std::atomic<int64_t> iterations{0};

  std::string final_status;
  auto finish = [&](JobStatus status, const nlohmann::json& error,
                    const std::optional<JobResultRef>& result) {
    try {
      // The last snapshot, so a finished job shows how far each start got. Under the progress
      // lock and marked final, so that a periodic save of an older snapshot cannot land after it.
      if (std::optional<LiveProgress::Snapshot> last = live_.Get(id)) {
        last->progress["phase"] = JobStatusName(status);
        const std::lock_guard<std::mutex> lock(progress_mutex_);
        running->final_progress_saved = true;
        store_.SaveProgress(id, last->progress.dump(), NowMs());
      }
      if (!store_.Finish(id, lease_.owner, status, error.is_null() ? std::string() : error.dump(),
                         result, NowMs())) {
        Log("warn", id, "outcome not recorded: this instance no longer holds the job's lease");
      }
    } catch (const std::exception& e) {
      // The job stays `running` in the store and is recovered at the next start-up.
      Log("error", id, std::string("cannot record the outcome: ") + e.what());
    }
    final_status = JobStatusName(status);
  };

  DecodeResult decoded = DecodeJobText(record.description);
  if (!decoded.job) {
    // Stored by an older version whose job format this one no longer reads.
    finish(JobStatus::kFailed,
           ErrorJson(FailureReason::kInvalid, "the stored job no longer decodes", decoded.problems), std::nullopt);
  } else {
    const Job& job = *decoded.job;
    std::vector<std::string> labels;
    if (job.optimal_enabled) {
      for (const engine::StartSpec& start : job.optimal.starts) labels.push_back(start.label);
    }
    live_.Begin(id, record.attempts, labels);
    // A cancel that reached the store between the claim and the registration above.
    if (std::optional<JobRecord> now = store_.Get(id); now && now->cancel_requested) {
      running->Stop(StopReason::kCancelled);
    }
    JobObserver observer = live_.MakeObserver(id);
    auto forward = observer.iteration;
    observer.iteration = [&, forward](int start, const engine::IlpIteration& it) {
      ++iterations;
      ++ilp_iterations_;
      forward(start, it);
    };
    try {
      engine::StudyBackends backends;
      {
        StartsContext context;
        context.job_id = id;
        context.description = job.description;
        context.max_tries = record.max_attempts;
        context.keep_tasks_on_stop = [running] {
          const StopReason why = running->reason.load();
          return why == StopReason::kShutdown || why == StopReason::kLeaseLost;
        };
        context.log = [this, id](std::string_view level, std::string_view message) {
          Log(level, id, message);
        };
        backends.starts = options_.starts->StartsFor(std::move(context));
      }
      if (!options_.crosscheck_program.empty()) {
        // Ipopt's own limit is CPU time; the wall-clock guard is for a child that hangs.
        backends.crosscheck = CrosscheckInChildProcess(options_.crosscheck_program, job.description,
                                                       4.0 * job.optimal.ipopt.time_limit_s + 60.0);
      }
      JobRun run = RunJob(job, pool_->executor(), running->stop.get_token(), observer, backends);
      if (run.outcome == JobRun::Outcome::kCancelled) {
        switch (running->reason.load()) {
          case StopReason::kShutdown:
            store_.Requeue(id, lease_.owner, /*count_attempt=*/false, NowMs());
            final_status = "requeued";
            break;
          case StopReason::kLeaseLost:
            final_status = "lease lost";
            break;
          case StopReason::kTimeLimit: {
            std::ostringstream message;
            message << "the job ran longer than its time limit of " << record.time_limit_s << " s";
            finish(JobStatus::kFailed, ErrorJson(FailureReason::kTimeLimit, message.str()), std::nullopt);
            break;
          }
          case StopReason::kCancelled:
          case StopReason::kNone:
            finish(JobStatus::kCancelled, ErrorJson(FailureReason::kCancelled, "cancelled while running"),
                   std::nullopt);
            break;
        }
      } else if (run.outcome == JobRun::Outcome::kInvalid) {
        finish(JobStatus::kFailed,
               ErrorJson(FailureReason::kUnsolvable, run.problems.empty() ? "" : run.problems.front().message,
                         run.problems),
               std::nullopt);
      } else {
        std::vector<JobFile> files;
        files.push_back({"job.json", job.description.dump(2) + "\n"});
        files.push_back({"result.json", run.result.dump(2) + "\n"});
        for (JobFile& file : run.files) files.push_back(std::move(file));
        JobResultRef result;
        const auto store_began = std::chrono::steady_clock::now();
        try {
          auto [directory, bytes] = artifacts_.Write(id, files);
          result.directory = directory;
          result.bytes = bytes;
          // The record keeps the result's summary and its phase timings (the sweep summary's
          // columns, without reading every result file).
          nlohmann::json summary = run.result.value("summary", nlohmann::json::object());
          summary["timings"] = run.result.value("timings", nlohmann::json::object());
          result.summary = summary.dump();
          finish(JobStatus::kSucceeded, nullptr, result);
          const double stored_in =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - store_began).count();
          result_store_us_ += static_cast<int64_t>(stored_in * 1e6);
        } catch (const ArtifactError& e) {
          finish(JobStatus::kFailed,
                 ErrorJson(FailureReason::kStorage, std::string("the result could not be stored: ") + e.what()),
                 std::nullopt);
        }
      }
    } catch (const std::exception& e) {
      finish(JobStatus::kFailed, ErrorJson(FailureReason::kInternal, std::string("the solve failed: ") + e.what()),
             std::nullopt);
    }
    live_.End(id);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  Log(final_status == "succeeded" ? "info" : "warn", id,
      final_status + " after " + std::to_string(seconds) + " s");
  if (hooks_.job_finished) hooks_.job_finished(final_status, seconds, iterations.load());
  {
    const std::lock_guard<std::mutex> lock(running_mutex_);
    running_.erase(id);
  }
  running_changed_.notify_all();
}

void JobService::PersistProgress(std::map<std::string, uint64_t>* saved) {
  std::map<std::string, uint64_t> now;
  for (auto& [id, snapshot] : live_.All()) {
    now[id] = snapshot.version;
    auto it = saved->find(id);
    if (it != saved->end() && it->second == snapshot.version) continue;
    std::shared_ptr<RunningJob> running;
    {
      const std::lock_guard<std::mutex> lock(running_mutex_);
      auto found = running_.find(id);
      if (found != running_.end()) running = found->second;
    }
    try {
      const std::lock_guard<std::mutex> lock(progress_mutex_);
      // A job no longer running, or whose final progress is saved, keeps what it has.
      if (running == nullptr || running->final_progress_saved) continue;
      store_.SaveProgress(id, snapshot.progress.dump(), NowMs());
    } catch (const std::exception& e) {
      Log("warn", id, std::string("cannot save progress: ") + e.what());
    }
  }
  *saved = std::move(now);
}

void JobService::RemoveExpired() {
  if (options_.retention_days <= 0) return;
  const int64_t before = NowMs() - static_cast<int64_t>(options_.retention_days * 86400e3);
  try {
    for (const JobRecord& job : store_.FinishedBefore(before, 500)) {
      artifacts_.Remove(job.result_directory);
      store_.Delete(job.id);
      Log("info", job.id, "removed by the retention policy");
    }
  } catch (const std::exception& e) {
    Log("warn", "", std::string("retention: ") + e.what());
  }
}

void JobService::Heartbeat() {
  LeaseRenewal renewal;
  try {
    renewal = store_.RenewLeases(lease_, NowMs());
  } catch (const std::exception& e) {
    // Not renewed this time; the lease outlasts several heartbeats.
    Log("warn", "", std::string("cannot renew leases: ") + e.what());
    return;
  }
  {
    const std::lock_guard<std::mutex> lock(running_mutex_);
    for (auto& [id, job] : running_) {
      // A job claimed after the renewal's snapshot is not in `held` yet: only a job that was
      // running here before the heartbeat began can have been lost.
      const bool held = std::find(renewal.held.begin(), renewal.held.end(), id) != renewal.held.end();
      if (!held && job->claimed_before_heartbeat) {
        Log("warn", id, "lease lost to another instance; stopping here without recording");
        job->Stop(StopReason::kLeaseLost);
      }
      job->claimed_before_heartbeat = true;
    }
    for (const std::string& id : renewal.cancel_requested) {
      if (auto it = running_.find(id); it != running_.end()) it->second->Stop(StopReason::kCancelled);
    }
  }
  try {
    RecoveryReport report = store_.RecoverInterrupted(NowMs(), RecoveryScope::kExpiredLeases);
    for (const std::string& id : report.requeued) Log("warn", id, "requeued: its instance stopped renewing its lease");
    for (const std::string& id : report.failed) Log("error", id, "failed: its instance stopped renewing on its last attempt");
    if (!report.requeued.empty() && pool_) pool_->Wake();
  } catch (const std::exception& e) {
    Log("warn", "", std::string("cannot recover expired leases: ") + e.what());
  }
}

void JobService::SupervisorLoop() {
  using Clock = std::chrono::steady_clock;
  std::map<std::string, uint64_t> saved;
  Clock::time_point next_heartbeat = Clock::now();
  Clock::time_point next_persist = Clock::now();
  Clock::time_point next_retention = Clock::now();
  std::unique_lock<std::mutex> lock(supervisor_mutex_);
  while (!supervisor_stop_) {
    supervisor_wake_.wait_for(lock, std::chrono::milliseconds(100));
    if (supervisor_stop_) break;
    lock.unlock();
    const Clock::time_point now = Clock::now();
    {
      const std::lock_guard<std::mutex> running_lock(running_mutex_);
      for (auto& [id, job] : running_) {
        if (now >= job->deadline) job->Stop(StopReason::kTimeLimit);
      }
    }
    if (now >= next_heartbeat) {
      Heartbeat();
      next_heartbeat = now + std::chrono::milliseconds(options_.heartbeat_ms);
    }
    if (now >= next_persist) {
      PersistProgress(&saved);
      next_persist = now + std::chrono::milliseconds(options_.progress_interval_ms);
    }
    if (now >= next_retention) {
      RemoveExpired();
      // Every 10 minutes, or a tenth of the retention age when that is shorter.
      const double interval_s = std::clamp(options_.retention_days * 8640.0, 0.1, 600.0);
      next_retention = now + std::chrono::milliseconds(static_cast<int64_t>(interval_s * 1e3));
    }
    lock.lock();
  }
}

}  // namespace dlcc::jobs

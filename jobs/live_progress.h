// Live progress of the jobs running in this process, for GET /v1/jobs/{id} and its event stream:
// per job the phase and, per start, the ILP's latest iteration (DLCC, step, defect, LP status).
// Writers are the solver threads (through the callbacks of MakeObserver); readers wait for a
// change with WaitForChange. Snapshots are JSON objects:
//   {"phase", "attempt", "elapsed_s", "starts": [{"index", "label", "iteration", "dlcc_kg",
//    "step", "defect", "trust_radius", "lp_status", "accepted"}], "refinement": {...} | null}
// Thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "jobs/job_runner.h"

namespace dlcc::jobs {

class LiveProgress {
 public:
  struct Snapshot {
    uint64_t version = 0;  // grows with every change; 0: the job is not running here
    nlohmann::json progress;
  };

  // A job starts running here with the given start labels.
  void Begin(const std::string& id, int attempt, const std::vector<std::string>& start_labels);
  // The job stopped running here (finished, requeued); waiters wake up.
  void End(const std::string& id);
  // Callbacks for RunJob that update this job's entry.
  JobObserver MakeObserver(const std::string& id);

  std::optional<Snapshot> Get(const std::string& id) const;
  // Every running job's snapshot (for persisting them).
  std::vector<std::pair<std::string, Snapshot>> All() const;
  // Waits until the job's version differs from `seen`, it ends, or `timeout` passes; with
  // `seen` 0 (nothing seen yet) also until it begins. Returns the current snapshot, or none when
  // the job is not (any longer, or yet) running here.
  std::optional<Snapshot> WaitForChange(const std::string& id, uint64_t seen,
                                        std::chrono::milliseconds timeout) const;
  // Wakes every waiter (shutdown).
  void WakeAll();

 private:
  struct Entry {
    uint64_t version = 1;
    std::chrono::steady_clock::time_point started;
    nlohmann::json progress;
  };
  void Update(const std::string& id, const std::function<void(nlohmann::json&)>& change);

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::map<std::string, Entry> entries_;
  uint64_t next_version_ = 1;
};

}  // namespace dlcc::jobs

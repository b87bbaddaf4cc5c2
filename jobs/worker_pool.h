// The daemon's fixed pool of worker threads, shared by every job. A worker with nothing to do
// asks the job source for a job and runs it on its own thread; the job's parallel parts (the
// optimal study's starts) become tasks on the same pool, so one job can use every worker while
// several running jobs share them. Tasks go before new jobs: a worker first helps jobs already
// running, and only claims a new one when no task waits.
// The thread running a job takes part in its own tasks (it never just blocks), so the pool cannot
// deadlock however many jobs run. Thread-safe.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "engine/study/optimal_study.h"

namespace dlcc::jobs {

class WorkerPool {
 public:
  // Called by an idle worker: the next job to run (a function that runs it to the end), or none.
  // Exceptions thrown by the source are the source's to avoid; the pool aborts on one.
  using JobSource = std::function<std::optional<std::function<void()>>()>;

  // `threads` >= 1. `poll_interval_ms`: how often idle workers ask the source even without
  // Wake() (jobs may appear from elsewhere, e.g. another daemon on a shared store). `nice`:
  // the workers' scheduling niceness (0 to 19; Linux applies it per thread), so that solves
  // give way to the HTTP threads when the cores are full.
  WorkerPool(int threads, JobSource source, int poll_interval_ms = 1000, int nice = 0);
  ~WorkerPool();  // Stop() and join
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Idle workers ask the source again now (a job was submitted).
  void Wake();
  // Runs every task, the calling thread taking part, and returns when all have finished. Called
  // from a worker (a running job) or any other thread.
  void RunTasks(std::vector<std::function<void()>>& tasks);
  // RunTasks as an engine executor.
  engine::Executor executor();
  // Workers stop claiming jobs; tasks still run. Returns at once; the destructor joins.
  void Stop();

  int size() const { return static_cast<int>(threads_.size()); }
  int busy() const { return busy_.load(); }          // workers running a job or a task
  double busy_seconds() const;                       // summed over workers since start

 private:
  struct Group;
  struct Task {
    std::shared_ptr<Group> group;
    std::function<void()>* work;
  };
  void WorkerLoop();
  static void RunTask(const Task& task);
  void AddBusy(double seconds);

  JobSource source_;
  const int poll_interval_ms_;
  const int nice_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Task> tasks_;
  bool stopping_ = false;
  bool woken_ = false;
  std::atomic<int> busy_{0};
  std::atomic<int64_t> busy_us_{0};
  std::vector<std::thread> threads_;
};

}  // namespace dlcc::jobs

#include "jobs/worker_pool.h"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>

#include "engine/util/demand.h"

namespace dlcc::jobs {

// The tasks of one RunTasks call: how many have not finished.
struct WorkerPool::Group {
  std::mutex mutex;
  std::condition_variable done;
  int remaining = 0;
};

namespace {

// Counts a worker as busy for the lifetime of the guard.
class BusyGuard {
 public:
  BusyGuard(std::atomic<int>& busy, std::function<void(double)> add)
      : busy_(busy), add_(std::move(add)), start_(std::chrono::steady_clock::now()) {
    ++busy_;
  }
  ~BusyGuard() {
    --busy_;
    add_(std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
  }
  BusyGuard(const BusyGuard&) = delete;
  BusyGuard& operator=(const BusyGuard&) = delete;

 private:
  std::atomic<int>& busy_;
  std::function<void(double)> add_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

WorkerPool::WorkerPool(int threads, JobSource source, int poll_interval_ms, int nice)
    : source_(std::move(source)), poll_interval_ms_(poll_interval_ms), nice_(nice) {
  DLCC_DEMAND(threads >= 1);
  threads_.reserve(threads);
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { WorkerLoop(); });
}

WorkerPool::~WorkerPool() {
  Stop();
  {
    // Workers leave once stopping and no task waits; a task still queued here would belong to a
    // RunTasks call on a thread outside the pool, which finishes it itself.
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void WorkerPool::Wake() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    woken_ = true;
  }
  wake_.notify_all();
}

void WorkerPool::Stop() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
}

double WorkerPool::busy_seconds() const { return static_cast<double>(busy_us_.load()) * 1e-6; }

void WorkerPool::AddBusy(double seconds) { busy_us_ += static_cast<int64_t>(seconds * 1e6); }

void WorkerPool::RunTask(const Task& task) {
  (*task.work)();
  const std::lock_guard<std::mutex> lock(task.group->mutex);
  if (--task.group->remaining == 0) task.group->done.notify_all();
}

void WorkerPool::RunTasks(std::vector<std::function<void()>>& tasks) {
  if (tasks.empty()) return;
  auto group = std::make_shared<Group>();
  group->remaining = static_cast<int>(tasks.size());
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    // The first task is kept for the calling thread; the rest wait for any worker.
    for (size_t k = 1; k < tasks.size(); ++k) tasks_.push_back({group, &tasks[k]});
  }
  wake_.notify_all();
  RunTask({group, &tasks[0]});
  // Take part until none of this group's tasks is left in the queue, then wait for the ones
  // other workers are running.
  for (;;) {
    std::optional<Task> mine;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      for (auto it = tasks_.begin(); it != tasks_.end(); ++it) {
        if (it->group == group) {
          mine = *it;
          tasks_.erase(it);
          break;
        }
      }
    }
    if (!mine) break;
    RunTask(*mine);
  }
  std::unique_lock<std::mutex> lock(group->mutex);
  group->done.wait(lock, [&] { return group->remaining == 0; });
}

engine::Executor WorkerPool::executor() {
  return [this](std::vector<std::function<void()>>& tasks) { RunTasks(tasks); };
}

void WorkerPool::WorkerLoop() {
  if (nice_ != 0) {
    // Best effort: without the right to change it the worker runs at the process's niceness.
    setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), nice_);
  }
  auto add = [this](double seconds) { AddBusy(seconds); };
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    if (!tasks_.empty()) {
      const Task task = tasks_.front();
      tasks_.pop_front();
      lock.unlock();
      {
        const BusyGuard busy(busy_, add);
        RunTask(task);
      }
      lock.lock();
      continue;
    }
    if (stopping_) return;
    woken_ = false;
    lock.unlock();
    std::optional<std::function<void()>> job = source_();
    if (job) {
      const BusyGuard busy(busy_, add);
      (*job)();
      lock.lock();
      continue;
    }
    lock.lock();
    wake_.wait_for(lock, std::chrono::milliseconds(poll_interval_ms_),
                   [this] { return woken_ || stopping_ || !tasks_.empty(); });
  }
}

}  // namespace dlcc::jobs

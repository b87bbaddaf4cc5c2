#include "jobs/live_progress.h"

#include "engine/lp/lp.h"

namespace dlcc::jobs {
namespace {

nlohmann::json IterationJson(const engine::IlpIteration& it) {
  return {{"iteration", it.iteration},   {"dlcc_kg", it.m_l},
          {"step", it.step},             {"defect", it.defect},
          {"trust_radius", it.trust_radius}, {"lp_status", engine::ToString(it.lp_status)},
          {"accepted", it.accepted}};
}

}  // namespace

void LiveProgress::Begin(const std::string& id, int attempt,
                         const std::vector<std::string>& start_labels) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    Entry entry;
    entry.version = ++next_version_;
    entry.started = std::chrono::steady_clock::now();
    nlohmann::json starts = nlohmann::json::array();
    for (size_t k = 0; k < start_labels.size(); ++k) {
      starts.push_back({{"index", k}, {"label", start_labels[k]}, {"iteration", 0},
                        {"dlcc_kg", nullptr}, {"step", nullptr}, {"defect", nullptr},
                        {"trust_radius", nullptr}, {"lp_status", nullptr}, {"accepted", nullptr}});
    }
    entry.progress = {{"phase", "queued"}, {"attempt", attempt}, {"elapsed_s", 0.0},
                      {"starts", starts}, {"refinement", nullptr}};
    entries_[id] = std::move(entry);
  }
  changed_.notify_all();
}

void LiveProgress::End(const std::string& id) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    entries_.erase(id);
  }
  changed_.notify_all();
}

void LiveProgress::Update(const std::string& id,
                          const std::function<void(nlohmann::json&)>& change) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(id);
    if (it == entries_.end()) return;
    Entry& entry = it->second;
    change(entry.progress);
    entry.progress["elapsed_s"] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - entry.started).count();
    entry.version = ++next_version_;
  }
  changed_.notify_all();
}

JobObserver LiveProgress::MakeObserver(const std::string& id) {
  JobObserver observer;
  observer.phase = [this, id](std::string_view phase) {
    Update(id, [phase](nlohmann::json& p) { p["phase"] = std::string(phase); });
  };
  observer.iteration = [this, id](int start, const engine::IlpIteration& it) {
    Update(id, [start, &it](nlohmann::json& p) {
      nlohmann::json record = IterationJson(it);
      if (start == engine::kRefinementStart) {
        p["refinement"] = std::move(record);
      } else if (start >= 0 && start < static_cast<int>(p["starts"].size())) {
        for (auto& [key, value] : record.items()) p["starts"][start][key] = value;
      }
    });
  };
  return observer;
}

std::optional<LiveProgress::Snapshot> LiveProgress::Get(const std::string& id) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  auto it = entries_.find(id);
  if (it == entries_.end()) return std::nullopt;
  return Snapshot{it->second.version, it->second.progress};
}

std::vector<std::pair<std::string, LiveProgress::Snapshot>> LiveProgress::All() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::pair<std::string, Snapshot>> all;
  for (const auto& [id, entry] : entries_) all.push_back({id, {entry.version, entry.progress}});
  return all;
}

std::optional<LiveProgress::Snapshot> LiveProgress::WaitForChange(
    const std::string& id, uint64_t seen, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait_for(lock, timeout, [&] {
    auto it = entries_.find(id);
    // Not running yet (seen == 0): wait for it to begin; running: for a change or its end.
    if (it == entries_.end()) return seen != 0;
    return it->second.version != seen;
  });
  auto it = entries_.find(id);
  if (it == entries_.end()) return std::nullopt;
  return Snapshot{it->second.version, it->second.progress};
}

void LiveProgress::WakeAll() { changed_.notify_all(); }

}  // namespace dlcc::jobs

#include "jobs/executor/slurm_executor.h"

#include <chrono>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "jobs/executor/command.h"
#include "jobs/executor/start_file.h"

namespace dlcc::jobs {
namespace {

constexpr const char* kBatchScript =
    "#!/bin/sh\n"
    "# Written by dlccd (jobs/executor/slurm_executor.h): one start of a job's optimal study.\n"
    "# Arguments: SPEC DIR WORKER. The outcome goes to DIR/start-$SLURM_ARRAY_TASK_ID.json.\n"
    "exec \"$3\" worker --spec \"$1\" --start \"$SLURM_ARRAY_TASK_ID\" --out "
    "\"$2/start-$SLURM_ARRAY_TASK_ID.json\"\n";

// Slurm job states in which a task may still write its file.
bool StillGoing(const std::string& state) {
  static const std::set<std::string> going = {
      "PENDING",   "RUNNING",     "CONFIGURING", "COMPLETING", "REQUEUED", "REQUEUE_HOLD",
      "REQUEUE_FED", "RESIZING",  "SUSPENDED",   "SIGNALING",  "STAGE_OUT", "STOPPED"};
  return going.count(state) > 0;
}

struct TaskRef {
  std::string array;  // the Slurm job id of the array it was submitted in
  int index = 0;
  int tries = 0;
  std::string ref() const { return array + "_" + std::to_string(index); }
};

std::string Trim(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ' || text.back() == '\r')) text.pop_back();
  return text;
}

class ArrayRun {
 public:
  ArrayRun(const SlurmOptions& options, StartsContext context, size_t starts)
      : options_(options),
        context_(std::move(context)),
        dir_(options.shared_dir / context_.job_id),
        starts_(starts) {}

  std::vector<engine::StartOutcome> Run(double m_l_guess, std::stop_token stop,
                                        const engine::StartIteration& iteration) {
    Prepare(m_l_guess);
    std::vector<int> reported(starts_, -1);  // the last iteration passed on, per start
    std::vector<std::optional<engine::StartOutcome>> outcomes(starts_);
    std::vector<int> unexplained(starts_, 0);  // polls a task was gone without its file
    for (;;) {
      std::map<std::string, std::string> states = States();
      size_t done = 0;
      for (size_t k = 0; k < starts_; ++k) {
        if (outcomes[k]) {
          ++done;
          continue;
        }
        if (std::optional<engine::StartOutcome> outcome = ReadOutcome(k)) {
          // The iterations the progress file did not show (a task faster than a poll).
          for (const engine::IlpIteration& it : outcome->result.history) {
            if (iteration && it.iteration > reported[k]) {
              reported[k] = it.iteration;
              iteration(static_cast<int>(k), it);
            }
          }
          outcomes[k] = std::move(outcome);
          ++done;
          continue;
        }
        const auto state = states.find(tasks_[k].ref());
        if (state != states.end() && StillGoing(state->second)) {
          unexplained[k] = 0;
          if (iteration) ReportProgress(k, iteration, &reported[k]);
          continue;
        }
        // Ended without its file (or not listed): wait one more poll for a file that is still
        // on its way over a network file system, then count a failed try.
        const std::string seen = state == states.end() ? "gone from squeue" : state->second;
        if (++unexplained[k] < 2) continue;
        unexplained[k] = 0;
        if (tasks_[k].tries < context_.max_tries) {
          Log("warn", "start " + std::to_string(k) + " (Slurm " + tasks_[k].ref() + ") " + seen +
                          " without a result; submitting it again, try " +
                          std::to_string(tasks_[k].tries + 1) + " of " +
                          std::to_string(context_.max_tries));
          Submit(std::to_string(k), {k}, tasks_[k].tries + 1);
        } else {
          engine::StartOutcome failed;
          failed.error = "its Slurm task ended " + seen + " without a result, " +
                         std::to_string(tasks_[k].tries) + " of " +
                         std::to_string(context_.max_tries) + " tries (log: " +
                         (dir_ / ("slurm-" + tasks_[k].array + "_" + std::to_string(k) + ".out")).string() +
                         ")";
          outcomes[k] = std::move(failed);
          ++done;
        }
      }
      if (done == starts_) break;
      if (WaitOrStop(stop)) {
        const bool keep = context_.keep_tasks_on_stop && context_.keep_tasks_on_stop();
        if (!keep) CancelAll();
        Log("info", keep ? "stopped; its Slurm tasks keep running for the next run to re-attach to"
                         : "stopped; its Slurm tasks were cancelled");
        if (!keep) Remove();
        return {};
      }
    }
    std::vector<engine::StartOutcome> out;
    for (auto& outcome : outcomes) out.push_back(std::move(*outcome));
    Remove();
    return out;
  }

 private:
  void Log(std::string_view level, const std::string& message) const {
    if (context_.log) context_.log(level, message);
  }

  // Writes the spec and script, or re-attaches to what a previous run of this job submitted.
  void Prepare(double m_l_guess) {
    std::error_code failed;
    std::filesystem::create_directories(dir_, failed);
    if (failed) throw std::runtime_error("cannot create " + dir_.string() + ": " + failed.message());
    const std::string spec = WorkerSpecToJson({context_.description, m_l_guess}).dump() + "\n";
    std::string error;
    const std::optional<nlohmann::json> previous_spec = ReadJsonFile(dir_ / "spec.json", &error);
    const std::optional<nlohmann::json> previous_tasks = ReadJsonFile(dir_ / "tasks.json", &error);
    if (previous_spec && previous_spec->dump() + "\n" == spec && previous_tasks &&
        LoadTasks(*previous_tasks)) {
      Log("info", "re-attached to its Slurm tasks (" + TaskList() + ")");
      return;
    }
    // A fresh start: nothing of an earlier, different submission may be read as ours.
    for (const auto& entry : std::filesystem::directory_iterator(dir_, failed)) {
      std::filesystem::remove_all(entry.path(), failed);
    }
    if (!WriteFileAtomically(dir_ / "spec.json", spec, &error) ||
        !WriteFileAtomically(dir_ / "start.sh", kBatchScript, &error)) {
      throw std::runtime_error(error);
    }
    tasks_.assign(starts_, TaskRef{});
    std::vector<size_t> all;
    for (size_t k = 0; k < starts_; ++k) all.push_back(k);
    Submit("0-" + std::to_string(starts_ - 1), all, 1);
    Log("info", "submitted as Slurm array " + tasks_.front().array + " with " +
                    std::to_string(starts_) + " tasks");
  }

  bool LoadTasks(const nlohmann::json& value) {
    if (!value.is_object() || !value.contains("tasks") || value["tasks"].size() != starts_) return false;
    tasks_.clear();
    for (const nlohmann::json& t : value["tasks"]) {
      tasks_.push_back({t.value("array", ""), t.value("index", 0), t.value("tries", 0)});
      if (tasks_.back().array.empty()) return false;
    }
    return true;
  }

  std::string TaskList() const {
    std::string list;
    for (const TaskRef& t : tasks_) list += (list.empty() ? "" : ", ") + t.ref();
    return list;
  }

  void SaveTasks() {
    nlohmann::json tasks = nlohmann::json::array();
    for (const TaskRef& t : tasks_) tasks.push_back({{"array", t.array}, {"index", t.index}, {"tries", t.tries}});
    std::string error;
    if (!WriteFileAtomically(dir_ / "tasks.json", nlohmann::json{{"tasks", tasks}}.dump(2) + "\n", &error)) {
      throw std::runtime_error(error);
    }
  }

  void Submit(const std::string& array_spec, const std::vector<size_t>& indexes, int tries) {
    std::vector<std::string> argv = {"sbatch", "--parsable", "--array=" + array_spec,
                                     "--job-name=dlcc-" + context_.job_id,
                                     "--output=" + (dir_ / "slurm-%A_%a.out").string(),
                                     "--chdir=" + dir_.string(), "--cpus-per-task=1",
                                     "--no-requeue"};
    if (!options_.partition.empty()) argv.push_back("--partition=" + options_.partition);
    argv.insert(argv.end(), options_.sbatch_args.begin(), options_.sbatch_args.end());
    argv.insert(argv.end(), {(dir_ / "start.sh").string(), (dir_ / "spec.json").string(),
                             dir_.string(), options_.worker_command});
    const CommandResult submitted = RunCommand(argv);
    // --parsable prints "id" or "id;cluster".
    std::string id = Trim(submitted.out);
    id = id.substr(0, id.find(';'));
    if (!submitted.ok() || id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
      throw std::runtime_error("sbatch refused the job's starts: " + Trim(submitted.err + submitted.out));
    }
    for (size_t k : indexes) tasks_[k] = {id, static_cast<int>(k), tries};
    SaveTasks();
  }

  // Slurm state of every task this job has submitted ("ARRAY_INDEX" -> "RUNNING", ...).
  std::map<std::string, std::string> States() const {
    std::set<std::string> arrays;
    for (const TaskRef& t : tasks_) arrays.insert(t.array);
    std::string list;
    for (const std::string& a : arrays) list += (list.empty() ? "" : ",") + a;
    const CommandResult listed = RunCommand({"squeue", "-h", "-r", "-t", "all", "-o", "%i %T", "-j", list});
    std::map<std::string, std::string> states;
    std::istringstream lines(listed.out);
    std::string ref, state;
    while (lines >> ref >> state) states[ref] = state;
    return states;
  }

  std::optional<engine::StartOutcome> ReadOutcome(size_t k) const {
    const std::filesystem::path path = dir_ / ("start-" + std::to_string(k) + ".json");
    std::error_code missing;
    if (!std::filesystem::exists(path, missing)) return std::nullopt;
    std::string error;
    std::optional<nlohmann::json> document = ReadJsonFile(path, &error);
    std::optional<engine::StartOutcome> outcome;
    if (document) outcome = StartOutcomeFromJson(*document, &error);
    if (!outcome) {
      // Atomic writes make this a foreign or damaged file: drop it, so the task is retried.
      Log("warn", "start " + std::to_string(k) + ": " + error + "; discarded");
      std::filesystem::remove(path, missing);
    }
    return outcome;
  }

  // Passes on the start's latest iteration (written by the worker) when it is new.
  void ReportProgress(size_t k, const engine::StartIteration& iteration, int* reported) const {
    std::string error;
    const std::optional<nlohmann::json> document =
        ReadJsonFile(dir_ / ("start-" + std::to_string(k) + ".progress.json"), &error);
    if (!document) return;
    const std::optional<engine::IlpIteration> it = IterationFromJson(*document);
    if (!it || it->iteration <= *reported) return;
    *reported = it->iteration;
    iteration(static_cast<int>(k), *it);
  }

  // Sleeps one poll interval; true when a stop came.
  bool WaitOrStop(const std::stop_token& stop) const {
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::milliseconds(static_cast<int64_t>(options_.poll_s * 1000));
    while (std::chrono::steady_clock::now() < until) {
      if (stop.stop_requested()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return stop.stop_requested();
  }

  void CancelAll() const {
    std::set<std::string> arrays;
    for (const TaskRef& t : tasks_) arrays.insert(t.array);
    std::vector<std::string> argv = {"scancel"};
    argv.insert(argv.end(), arrays.begin(), arrays.end());
    const CommandResult cancelled = RunCommand(argv);
    if (!cancelled.ok()) Log("warn", "scancel: " + Trim(cancelled.err));
  }

  void Remove() const {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }

  const SlurmOptions& options_;
  StartsContext context_;
  std::filesystem::path dir_;
  size_t starts_;
  std::vector<TaskRef> tasks_;
};

}  // namespace

SlurmExecutor::SlurmExecutor(SlurmOptions options) : options_(std::move(options)) {}

std::optional<std::string> SlurmExecutor::Check() const {
  std::error_code failed;
  std::filesystem::create_directories(options_.shared_dir, failed);
  if (failed) return "cannot create the shared directory " + options_.shared_dir.string() + ": " + failed.message();
  const CommandResult ping = RunCommand({"squeue", "-h", "-o", "%i", "-j", "0"});
  if (ping.exit_code < 0 && ping.out.empty()) {
    return "cannot run squeue (" + Trim(ping.err) + "); install the Slurm client commands";
  }
  const CommandResult info = RunCommand({"sinfo", "-h", "-o", "%T"});
  if (!info.ok()) return "Slurm does not answer: " + Trim(info.err);
  return std::nullopt;
}

engine::RemoteStarts SlurmExecutor::StartsFor(StartsContext context) const {
  return [this, context = std::move(context)](double m_l_guess, size_t starts, std::stop_token stop,
                                              const engine::StartIteration& iteration) {
    if (starts == 0) return std::vector<engine::StartOutcome>{};
    ArrayRun run(options_, context, starts);
    return run.Run(m_l_guess, stop, iteration);
  };
}

}  // namespace dlcc::jobs

// Test support: a real dlccd process on 127.0.0.1 port 0 with its own temporary data directory,
// and an HTTP client for it. Start, kill (any signal, -9 included), restart on the same data
// directory. The daemon's log goes to <data dir>/../dlccd-N.log and is printed when a test fails.
// Tests define DLCCD_PATH (tests/CMakeLists.txt).
//
// The store: SQLite in the data directory, or, with DLCC_TEST_STORE=postgresql, a fresh
// PostgreSQL database per daemon (tests/support/postgres_database.h) with short leases (3 s),
// so the same tests run on both stores. ShareStoreOf makes a second instance of the same
// service: the other's store and data directory.
//
// The executor: local threads, or, with DLCC_TEST_EXECUTOR=slurm, the Slurm cluster SLURM_CONF
// names (tests/services/slurm.sh), with a spool in the daemon's temporary folder and
// DLCC_CLI_PATH as the worker.
#pragma once

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "tests/support/postgres_database.h"

extern char** environ;

namespace dlcc::testing_support {

inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// A temporary folder removed on destruction.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "dlcc-test-XXXXXX").string();
    path_ = ::mkdtemp(pattern.data());
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

class DaemonProcess {
 public:
  // `extra` flags are appended to every start (e.g. {"--workers", "1"}).
  explicit DaemonProcess(std::vector<std::string> extra = {}) : extra_(std::move(extra)) {}
  ~DaemonProcess() { Kill(SIGKILL); }
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  static bool OnSlurm() {
    const char* executor = std::getenv("DLCC_TEST_EXECUTOR");
    return executor != nullptr && std::string(executor) == "slurm";
  }
  std::filesystem::path spool_dir() const { return data_dir() / "slurm-spool"; }
  // Before Start: run the starts on Slurm whatever DLCC_TEST_EXECUTOR says.
  void UseSlurm() { slurm_ = true; }

  static bool OnPostgres() {
    const char* store = std::getenv("DLCC_TEST_STORE");
    return store != nullptr && std::string(store) == "postgresql";
  }

  // Before Start: work the same store and data directory as `other` (a second instance).
  void ShareStoreOf(DaemonProcess& other) {
    store_url_ = other.StoreUrl();
    shared_data_dir_ = other.data_dir();
  }
  // The --store URL this daemon runs on; empty for SQLite in its data directory.
  const std::string& StoreUrl() {
    if (store_url_.empty() && OnPostgres()) store_url_ = database_.Url();
    return store_url_;
  }

  std::filesystem::path data_dir() const {
    return shared_data_dir_.empty() ? root_.path() / "data" : shared_data_dir_;
  }
  std::filesystem::path root() const { return root_.path(); }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }

  // Starts dlccd and waits until it listens (at most 30 s). Returns false with the log printed
  // when it does not come up.
  bool Start() {
    const std::filesystem::path port_file = root_.path() / "port";
    if (!Spawn(port_file)) return false;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < deadline) {
      if (std::filesystem::exists(port_file)) {
        port_ = std::atoi(ReadText(port_file).c_str());
        if (port_ > 0) return true;
      }
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ADD_FAILURE() << "dlccd did not start; its log:\n" << Log();
    return false;
  }

  // Starts dlccd where it is expected to refuse to run, and waits for it to exit (at most 60 s,
  // then it is killed). Returns its exit status, or -1 when it was still running.
  int RunUntilExit() {
    if (!Spawn(root_.path() / "port")) return -1;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    Kill(SIGKILL);
    return -1;
  }

  // Sends `signal` and waits for the process to end; returns its exit status (or -signal).
  int Kill(int signal) {
    if (pid_ <= 0) return 0;
    ::kill(pid_, signal);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    return -WTERMSIG(status);
  }

  std::string Log() const { return ReadText(log_); }

  // A new client (cpp-httplib clients are not thread-safe: one per thread).
  std::unique_ptr<httplib::Client> Client() const {
    auto client = std::make_unique<httplib::Client>("127.0.0.1", port_);
    client->set_connection_timeout(5, 0);
    client->set_read_timeout(60, 0);
    client->set_write_timeout(60, 0);
    return client;
  }

 private:
  bool Spawn(const std::filesystem::path& port_file) {
    if ((OnSlurm() || slurm_) && std::getenv("SLURM_CONF") == nullptr) {
      std::cerr << "SLURM_CONF is not set: no Slurm cluster for a Slurm-executor daemon "
                   "(tests/services/slurm.sh start DIR starts one)\n";
      return false;
    }
    std::filesystem::remove(port_file);
    log_ = root_.path() / ("dlccd-" + std::to_string(++starts_) + ".log");
    std::vector<std::string> args = {DLCCD_PATH, "--data-dir", data_dir().string(), "--listen",
                                     "127.0.0.1:0", "--port-file", port_file.string(),
                                     "--log-file", log_.string()};
    if (!StoreUrl().empty()) {
      args.insert(args.end(), {"--store", StoreUrl(), "--lease-s", "3", "--heartbeat-s", "0.5"});
    }
#ifdef DLCC_CLI_PATH
    if (OnSlurm() || slurm_) {
      args.insert(args.end(), {"--executor", "slurm", "--slurm-shared-dir", spool_dir().string(),
                               "--slurm-worker", DLCC_CLI_PATH, "--slurm-poll-s", "0.3"});
    }
#endif
    args.insert(args.end(), extra_.begin(), extra_.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    return posix_spawn(&pid_, DLCCD_PATH, nullptr, nullptr, argv.data(), environ) == 0;
  }

  std::vector<std::string> extra_;
  TempDir root_;
  testing_support::TemporaryPostgresDatabase database_;  // dropped after the daemon is killed
  std::string store_url_;
  std::filesystem::path shared_data_dir_;
  bool slurm_ = false;
  std::filesystem::path log_;
  pid_t pid_ = -1;
  int port_ = 0;
  int starts_ = 0;
};

inline nlohmann::json ParseBody(const httplib::Result& result) {
  if (!result) return nullptr;
  return nlohmann::json::parse(result->body, nullptr, false);
}

inline std::string ExampleText(const std::string& name) {
  return ReadText(std::filesystem::path(DLCC_EXAMPLES_DIR) / "valid" / (name + ".json"));
}

// biped10's line task on a finer grid, long enough to be seen running, killed or cancelled: at
// 400 set points about a minute, at 120 a few seconds per start.
inline std::string SlowJob(int set_points = 400) {
  nlohmann::json job = nlohmann::json::parse(ExampleText("biped10-line"));
  job["discretization"] = {{"set_points", set_points}};
  return job.dump();
}

// POST /v1/jobs with `body`, expecting 201; the new job's id ("" on failure).
inline std::string SubmitJob(httplib::Client& client, const std::string& body) {
  httplib::Result r = client.Post("/v1/jobs", body, "application/json");
  EXPECT_TRUE(r);
  if (!r) return "";
  EXPECT_EQ(r->status, 201) << r->body;
  return nlohmann::json::parse(r->body).value("id", "");
}

// Polls GET /v1/jobs/{id} until the job runs (at most 12 s); returns the job as last seen.
inline nlohmann::json WaitRunning(httplib::Client& client, const std::string& id) {
  nlohmann::json job;
  for (int i = 0; i < 600; ++i) {
    httplib::Result r = client.Get("/v1/jobs/" + id);
    if (r && r->status == 200) {
      job = nlohmann::json::parse(r->body);
      if (job["status"] == "running") break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return job;
}

// Polls GET /v1/jobs/{id} until the job has finished or `timeout` passes; returns the job.
inline nlohmann::json WaitFinished(httplib::Client& client, const std::string& id,
                                   std::chrono::seconds timeout = std::chrono::seconds(300)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  nlohmann::json job;
  while (std::chrono::steady_clock::now() < deadline) {
    httplib::Result r = client.Get("/v1/jobs/" + id);
    if (r && r->status == 200) {
      job = nlohmann::json::parse(r->body);
      const std::string status = job["status"];
      if (status == "succeeded" || status == "failed" || status == "cancelled") return job;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ADD_FAILURE() << "job " << id << " did not finish; last seen " << job.dump();
  return job;
}

// The result without what depends on the wall clock (timings, elapsed and solve times), so two
// runs of the same job compare equal.
inline nlohmann::json WithoutWallClock(nlohmann::json value) {
  if (value.is_object()) {
    nlohmann::json out = nlohmann::json::object();
    for (auto& [key, child] : value.items()) {
      if (key == "timings" || key == "elapsed_s") continue;
      // "time_s" is a solve time next to "iterations" or "statistics"; elsewhere it is a time on
      // the trajectory and kept.
      if (key == "time_s" && (value.contains("iterations") || value.contains("steps") ||
                              value.contains("rhs_evaluations"))) {
        continue;
      }
      out[key] = WithoutWallClock(child);
    }
    return out;
  }
  if (value.is_array()) {
    nlohmann::json out = nlohmann::json::array();
    for (auto& child : value) out.push_back(WithoutWallClock(child));
    return out;
  }
  return value;
}

}  // namespace dlcc::testing_support

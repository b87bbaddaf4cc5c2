// dlccd's configuration: defaults, then a TOML file (--config), then command-line flags, each
// overriding the one before. Every key is documented in deploy/dlccd.example.toml.
// `dlccd --data-dir DIR --listen 127.0.0.1:8080` needs no file.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace dlcc::server {

enum class Role { kRead = 0, kSubmit = 1, kAdmin = 2 };  // each includes the ones before
const char* RoleName(Role role);

struct Token {
  std::string name;    // who it belongs to, for the logs
  std::string secret;  // the bearer token
  Role role = Role::kRead;
};

struct DaemonConfig {
  // [server]
  std::string listen_host = "127.0.0.1";
  int listen_port = 8080;                 // 0: any free port (see port_file)
  std::string port_file;                  // write the bound port here once listening
  int http_threads = 16;
  int read_timeout_s = 10, write_timeout_s = 10, keep_alive_timeout_s = 5;
  int request_timeout_s = 30;             // a whole request (headers and body), from its first byte
  std::string log_level = "info";         // trace, debug, info, warn, error
  std::string log_file;                   // empty: standard error
  // [store]
  std::string data_dir = "dlcc-data";
  std::string store;                      // empty: sqlite at <data_dir>/dlcc.sqlite3
  bool synchronous_full = false;
  double lease_s = 30;                    // a claimed job is taken back this long after its
  double heartbeat_s = 2;                 // instance's last renewal; renewals this often
  // [executor]
  std::string executor = "local";         // local: the [workers] threads; slurm: a cluster
  std::string slurm_shared_dir;           // spool on storage shared with the compute nodes
  std::string slurm_worker_command;       // dlcc on the compute nodes
  std::string slurm_partition;            // empty: the cluster's default
  double slurm_poll_s = 2;
  std::vector<std::string> slurm_sbatch_args;
  // [workers]
  int workers = 0;                        // 0: the number of cores
  int max_attempts = 3;
  double default_time_limit_s = 3600, max_time_limit_s = 86400;
  // Where a job's Ipopt cross-check runs: "process" (a child process per job: workers' solves
  // overlap, a crash fails only that cross-check) or "in_process" (one solve at a time, no
  // process start-up).
  std::string crosscheck = "process";
  // [limits]
  long long max_body_bytes = 4 << 20;
  long long max_queued = 10000;
  int max_set_points = 2000, max_starts = 16;
  int max_sweep_jobs = 1000;
  int max_sse_streams = 8;
  int max_page_size = 500;
  // [retention]
  double retention_days = 0;              // 0: keep finished jobs forever
  // [auth]
  std::vector<Token> tokens;              // none: no auth, loopback only

  // Command line only:
  bool print_routes = false;              // print the route table and exit
  std::string clock_file;                 // tests: the scheduler's clock is the epoch seconds in it

  bool auth_enabled() const { return !tokens.empty(); }
};

// Parses argv (and the TOML file it names). On a bad flag, file or value, returns none and sets
// `message` (e.g. "config.toml: [limits] max_starts must be >= 1, got 0"); `--help` returns
// none with `exit_ok` true and the help text in `message`.
std::optional<DaemonConfig> ParseDaemonConfig(int argc, char** argv, std::string* message,
                                              bool* exit_ok);

// Whether `host` is a loopback address (127.0.0.0/8, ::1, localhost).
bool IsLoopback(const std::string& host);

}  // namespace dlcc::server

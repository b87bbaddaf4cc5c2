#include "server/config.h"

#include <algorithm>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>
#include <toml++/toml.h>

#include "jobs/store/open_store.h"

namespace dlcc::server {
namespace {

// Reads one TOML file strictly: every key must be known, every value of the right type and
// range; problems are collected as "file: [table] key: what".
class TomlReader {
 public:
  TomlReader(std::string file, DaemonConfig* config) : file_(std::move(file)), config_(config) {}

  void Read(const toml::table& root) {
    for (auto&& [key, node] : root) {
      const std::string table(key.str());
      const toml::table* t = node.as_table();
      if (t == nullptr) {
        Problem(table, "", "must be a table ([" + table + "])");
        continue;
      }
      if (table == "server") {
        Server(*t);
      } else if (table == "store") {
        Store(*t);
      } else if (table == "workers") {
        Workers(*t);
      } else if (table == "executor") {
        Executor(*t);
      } else if (table == "limits") {
        Limits(*t);
      } else if (table == "retention") {
        Keys(*t, table, {"max_age_days"});
        Number(*t, table, "max_age_days", 0, 1e6, &config_->retention_days);
      } else if (table == "auth") {
        Auth(*t);
      } else {
        Problem(table, "", "unknown table (known: server, store, executor, workers, limits, retention, auth)");
      }
    }
  }
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  void Problem(const std::string& table, const std::string& key, const std::string& what) {
    problems_.push_back(file_ + ": [" + table + "]" + (key.empty() ? "" : " " + key) + " " + what);
  }
  void Keys(const toml::table& t, const std::string& table, std::initializer_list<const char*> known) {
    for (auto&& [key, node] : t) {
      bool ok = false;
      for (const char* k : known) ok = ok || key.str() == k;
      if (!ok) Problem(table, std::string(key.str()), "is not a known key");
    }
  }
  void Text(const toml::table& t, const std::string& table, const char* key, std::string* out) {
    const toml::node* node = t.get(key);
    if (node == nullptr) return;
    if (auto v = node->value<std::string>()) {
      *out = *v;
    } else {
      Problem(table, key, "must be a string");
    }
  }
  void Bool(const toml::table& t, const std::string& table, const char* key, bool* out) {
    const toml::node* node = t.get(key);
    if (node == nullptr) return;
    if (auto v = node->value_exact<bool>()) {
      *out = *v;
    } else {
      Problem(table, key, "must be true or false");
    }
  }
  template <class Int>
  void Integer(const toml::table& t, const std::string& table, const char* key, long long lo,
               long long hi, Int* out) {
    const toml::node* node = t.get(key);
    if (node == nullptr) return;
    auto v = node->value_exact<int64_t>();
    if (!v) {
      Problem(table, key, "must be an integer");
    } else if (*v < lo || *v > hi) {
      Problem(table, key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                              "], got " + std::to_string(*v));
    } else {
      *out = static_cast<Int>(*v);
    }
  }
  void Number(const toml::table& t, const std::string& table, const char* key, double lo,
              double hi, double* out) {
    const toml::node* node = t.get(key);
    if (node == nullptr) return;
    auto v = node->value<double>();
    if (!v || !node->is_number()) {
      Problem(table, key, "must be a number");
    } else if (!(*v >= lo && *v <= hi)) {
      std::ostringstream what;
      what << "must be in [" << lo << ", " << hi << "], got " << *v;
      Problem(table, key, what.str());
    } else {
      *out = *v;
    }
  }
  void Server(const toml::table& t) {
    const std::string s = "server";
    Keys(t, s, {"listen", "port_file", "http_threads", "read_timeout_s", "write_timeout_s",
                "keep_alive_timeout_s", "request_timeout_s", "log_level", "log_file"});
    if (const toml::node* node = t.get("listen")) {
      std::string listen;
      Text(t, s, "listen", &listen);
      std::string why;
      if (node->is_string() && !SplitListen(listen, &config_->listen_host, &config_->listen_port, &why)) {
        Problem(s, "listen", why);
      }
    }
    Text(t, s, "port_file", &config_->port_file);
    Integer(t, s, "http_threads", 2, 1024, &config_->http_threads);
    Integer(t, s, "read_timeout_s", 1, 3600, &config_->read_timeout_s);
    Integer(t, s, "write_timeout_s", 1, 3600, &config_->write_timeout_s);
    Integer(t, s, "keep_alive_timeout_s", 1, 3600, &config_->keep_alive_timeout_s);
    Integer(t, s, "request_timeout_s", 1, 3600, &config_->request_timeout_s);
    Text(t, s, "log_level", &config_->log_level);
    Text(t, s, "log_file", &config_->log_file);
  }
  void Store(const toml::table& t) {
    Keys(t, "store", {"data_dir", "url", "synchronous_full", "lease_s", "heartbeat_s"});
    Text(t, "store", "data_dir", &config_->data_dir);
    Text(t, "store", "url", &config_->store);
    Bool(t, "store", "synchronous_full", &config_->synchronous_full);
    Number(t, "store", "lease_s", 1, 86400, &config_->lease_s);
    Number(t, "store", "heartbeat_s", 0.1, 3600, &config_->heartbeat_s);
  }
  void Workers(const toml::table& t) {
    const std::string s = "workers";
    Keys(t, s, {"count", "max_attempts", "default_time_limit_s", "max_time_limit_s", "crosscheck"});
    Integer(t, s, "count", 0, 1024, &config_->workers);
    Text(t, s, "crosscheck", &config_->crosscheck);
    Integer(t, s, "max_attempts", 1, 100, &config_->max_attempts);
    Number(t, s, "default_time_limit_s", 1, 1e7, &config_->default_time_limit_s);
    Number(t, s, "max_time_limit_s", 1, 1e7, &config_->max_time_limit_s);
  }
  void Executor(const toml::table& t) {
    const std::string s = "executor";
    Keys(t, s, {"kind", "shared_dir", "worker_command", "partition", "poll_s", "sbatch_args"});
    Text(t, s, "kind", &config_->executor);
    Text(t, s, "shared_dir", &config_->slurm_shared_dir);
    Text(t, s, "worker_command", &config_->slurm_worker_command);
    Text(t, s, "partition", &config_->slurm_partition);
    Number(t, s, "poll_s", 0.1, 3600, &config_->slurm_poll_s);
    if (const toml::node* node = t.get("sbatch_args")) {
      const toml::array* list = node->as_array();
      bool ok = list != nullptr;
      if (ok) {
        for (const toml::node& item : *list) {
          if (auto v = item.value<std::string>()) {
            config_->slurm_sbatch_args.push_back(*v);
          } else {
            ok = false;
          }
        }
      }
      if (!ok) Problem(s, "sbatch_args", "must be an array of strings");
    }
  }
  void Limits(const toml::table& t) {
    const std::string s = "limits";
    Keys(t, s, {"max_body_bytes", "max_queued", "max_set_points", "max_starts", "max_sweep_jobs",
                "max_sse_streams", "max_page_size"});
    Integer(t, s, "max_body_bytes", 1024, 1LL << 30, &config_->max_body_bytes);
    Integer(t, s, "max_queued", 1, 100000000, &config_->max_queued);
    Integer(t, s, "max_set_points", 2, 5000, &config_->max_set_points);
    Integer(t, s, "max_starts", 1, 64, &config_->max_starts);
    Integer(t, s, "max_sweep_jobs", 1, 1000000, &config_->max_sweep_jobs);
    Integer(t, s, "max_sse_streams", 0, 10000, &config_->max_sse_streams);
    Integer(t, s, "max_page_size", 1, 10000, &config_->max_page_size);
  }
  void Auth(const toml::table& t) {
    Keys(t, "auth", {"tokens"});
    const toml::node* node = t.get("tokens");
    if (node == nullptr) return;
    const toml::array* tokens = node->as_array();
    if (tokens == nullptr) {
      Problem("auth", "tokens", "must be an array of tables ([[auth.tokens]])");
      return;
    }
    for (size_t k = 0; k < tokens->size(); ++k) {
      const std::string where = "auth.tokens." + std::to_string(k);
      const toml::table* entry = (*tokens)[k].as_table();
      if (entry == nullptr) {
        Problem(where, "", "must be a table with name, token and role");
        continue;
      }
      Keys(*entry, where, {"name", "token", "role"});
      Token token;
      std::string role = "read";
      Text(*entry, where, "name", &token.name);
      Text(*entry, where, "token", &token.secret);
      Text(*entry, where, "role", &role);
      if (token.secret.size() < 16) Problem(where, "token", "must be at least 16 characters");
      if (role == "read") {
        token.role = Role::kRead;
      } else if (role == "submit") {
        token.role = Role::kSubmit;
      } else if (role == "admin") {
        token.role = Role::kAdmin;
      } else {
        Problem(where, "role", "must be read, submit or admin, got \"" + role + "\"");
      }
      config_->tokens.push_back(token);
    }
  }

 public:
  static bool SplitListen(const std::string& listen, std::string* host, int* port, std::string* why) {
    const size_t colon = listen.rfind(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == listen.size()) {
      *why = "must be HOST:PORT, got \"" + listen + "\"";
      return false;
    }
    std::string h = listen.substr(0, colon);
    if (h.size() > 2 && h.front() == '[' && h.back() == ']') h = h.substr(1, h.size() - 2);
    const std::string p = listen.substr(colon + 1);
    if (p.find_first_not_of("0123456789") != std::string::npos || p.size() > 5 || std::stoi(p) > 65535) {
      *why = "port must be 0 to 65535, got \"" + p + "\"";
      return false;
    }
    *host = h;
    *port = std::stoi(p);
    return true;
  }

 private:
  std::string file_;
  DaemonConfig* config_;
  std::vector<std::string> problems_;
};

}  // namespace

const char* RoleName(Role role) {
  switch (role) {
    case Role::kRead:
      return "read";
    case Role::kSubmit:
      return "submit";
    case Role::kAdmin:
      return "admin";
  }
  return "read";
}

bool IsLoopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

std::optional<DaemonConfig> ParseDaemonConfig(int argc, char** argv, std::string* message,
                                              bool* exit_ok) {
  *exit_ok = false;
  CLI::App app{"dlccd: the dlcc job server (HTTP API v1, durable queue, worker pool)"};
  std::string config_file, listen, data_dir, store, port_file, log_level, log_file;
  std::optional<int> workers, http_threads;
  std::optional<long long> max_queued;
  std::optional<double> retention_days, lease_s, heartbeat_s, slurm_poll_s;
  std::optional<std::string> executor, slurm_shared_dir, slurm_worker, slurm_partition, crosscheck;
  app.add_option("--config", config_file, "TOML configuration file (see deploy/dlccd.example.toml)");
  app.add_option("--listen", listen, "HOST:PORT to listen on (port 0: any free port)");
  app.add_option("--data-dir", data_dir, "folder for the database and result files");
  app.add_option("--store", store, "store URL (default: SQLite in the data dir)");
  app.add_option("--port-file", port_file, "write the bound port into this file once listening");
  app.add_option("--workers", workers, "worker threads (0: one per core)");
  app.add_option("--http-threads", http_threads, "HTTP connection threads");
  app.add_option("--crosscheck", crosscheck,
                 "where each job's Ipopt cross-check runs: process (a child process per job, the default) or in_process");
  app.add_option("--max-queued", max_queued, "refuse submissions beyond this many queued jobs");
  app.add_option("--retention-days", retention_days, "remove finished jobs older than this (0: keep)");
  app.add_option("--lease-s", lease_s, "a claimed job's lease: taken back this long after its instance's last renewal");
  app.add_option("--heartbeat-s", heartbeat_s, "how often an instance renews its leases");
  app.add_option("--executor", executor, "where the optimal study's starts run: local or slurm");
  app.add_option("--slurm-shared-dir", slurm_shared_dir, "slurm: spool directory shared with the compute nodes");
  app.add_option("--slurm-worker", slurm_worker, "slurm: the dlcc program on the compute nodes");
  app.add_option("--slurm-partition", slurm_partition, "slurm: sbatch --partition");
  app.add_option("--slurm-poll-s", slurm_poll_s, "slurm: squeue interval");
  app.add_option("--log-level", log_level, "trace, debug, info, warn or error");
  app.add_option("--log-file", log_file, "log here instead of standard error");
  bool print_routes = false;
  app.add_flag("--print-routes", print_routes, "print every route (METHOD PATH ROLE) and exit");
  std::string clock_file;
  app.add_option("--clock-file", clock_file,
                 "for tests: the scheduler reads the time (Unix seconds) from this file");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    *exit_ok = true;
    *message = app.help();
    return std::nullopt;
  } catch (const CLI::ParseError& e) {
    *message = std::string("dlccd: ") + e.what() + "\n" + app.help();
    return std::nullopt;
  }

  DaemonConfig config;
  std::vector<std::string> problems;
  if (!config_file.empty()) {
    try {
      const toml::table root = toml::parse_file(config_file);
      TomlReader reader(config_file, &config);
      reader.Read(root);
      problems = reader.problems();
    } catch (const toml::parse_error& e) {
      std::ostringstream what;
      what << config_file << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
           << e.description();
      problems.push_back(what.str());
    }
  }
  if (!listen.empty()) {
    std::string why;
    if (!TomlReader::SplitListen(listen, &config.listen_host, &config.listen_port, &why)) {
      problems.push_back("--listen " + why);
    }
  }
  config.print_routes = print_routes;
  config.clock_file = clock_file;
  if (!data_dir.empty()) config.data_dir = data_dir;
  if (!store.empty()) config.store = store;
  if (!port_file.empty()) config.port_file = port_file;
  if (!log_level.empty()) config.log_level = log_level;
  if (!log_file.empty()) config.log_file = log_file;
  if (workers) config.workers = *workers;
  if (http_threads) config.http_threads = *http_threads;
  if (max_queued) config.max_queued = *max_queued;
  if (retention_days) config.retention_days = *retention_days;
  if (lease_s) config.lease_s = *lease_s;
  if (heartbeat_s) config.heartbeat_s = *heartbeat_s;
  if (executor) config.executor = *executor;
  if (crosscheck) config.crosscheck = *crosscheck;
  if (slurm_shared_dir) config.slurm_shared_dir = *slurm_shared_dir;
  if (slurm_worker) config.slurm_worker_command = *slurm_worker;
  if (slurm_partition) config.slurm_partition = *slurm_partition;
  if (slurm_poll_s) config.slurm_poll_s = *slurm_poll_s;

  if (config.workers < 0 || config.workers > 1024) problems.push_back("--workers must be 0 to 1024");
  if (config.http_threads < 2 || config.http_threads > 1024) problems.push_back("--http-threads must be 2 to 1024");
  if (config.max_queued < 1) problems.push_back("--max-queued must be >= 1");
  if (!(config.retention_days >= 0)) problems.push_back("--retention-days must be >= 0");
  if (config.default_time_limit_s > config.max_time_limit_s) {
    problems.push_back("[workers] default_time_limit_s must not exceed max_time_limit_s");
  }
  const std::vector<std::string> levels = {"trace", "debug", "info", "warn", "error"};
  if (std::find(levels.begin(), levels.end(), config.log_level) == levels.end()) {
    problems.push_back("log level must be trace, debug, info, warn or error, got \"" +
                       config.log_level + "\"");
  }
  if (std::optional<std::string> problem = jobs::CheckStoreUrl(config.store)) {
    problems.push_back(*problem);
  }
  if (!(config.lease_s >= 1 && config.lease_s <= 86400)) problems.push_back("--lease-s must be 1 to 86400");
  if (!(config.heartbeat_s >= 0.1 && config.heartbeat_s <= 3600)) {
    problems.push_back("--heartbeat-s must be 0.1 to 3600");
  }
  if (config.crosscheck != "process" && config.crosscheck != "in_process") {
    problems.push_back("[workers] crosscheck must be \"process\" or \"in_process\", got \"" + config.crosscheck + "\"");
  }
  if (config.executor != "local" && config.executor != "slurm") {
    problems.push_back("[executor] kind must be \"local\" or \"slurm\", got \"" + config.executor + "\"");
  }
  if (config.executor == "slurm") {
    if (config.slurm_shared_dir.empty()) problems.push_back("[executor] shared_dir is needed for kind = \"slurm\"");
    if (config.slurm_worker_command.empty()) {
      problems.push_back("[executor] worker_command (the dlcc program on the compute nodes) is needed for kind = \"slurm\"");
    }
    if (!(config.slurm_poll_s >= 0.1 && config.slurm_poll_s <= 3600)) problems.push_back("--slurm-poll-s must be 0.1 to 3600");
  }
  if (!(config.heartbeat_s * 3 <= config.lease_s)) {
    problems.push_back("[store] lease_s must be at least 3 times heartbeat_s, so a lease survives "
                       "a missed renewal");
  }
  if (!config.auth_enabled() && !IsLoopback(config.listen_host)) {
    problems.push_back("refusing to listen on " + config.listen_host +
                       " without auth tokens: configure [[auth.tokens]] or listen on 127.0.0.1");
  }
  if (config.workers == 0) config.workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (!problems.empty()) {
    std::string text;
    for (const std::string& p : problems) text += "dlccd: " + p + "\n";
    *message = text;
    return std::nullopt;
  }
  return config;
}

}  // namespace dlcc::server

#include "clients/cli/remote.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

// After the engine headers (none here) as everywhere: see server/main.cc.
#include <httplib.h>

namespace dlcc::cli {
namespace {

using Json = nlohmann::json;

constexpr int kOk = 0, kUnreachable = 1, kBadInput = 2, kNotFound = 3, kConflict = 4,
              kNotAllowed = 5, kEndedBadly = 6, kBusy = 7;

std::string ReadFile(const std::string& path, bool* ok) {
  std::ifstream file(path, std::ios::binary);
  *ok = static_cast<bool>(file);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// url / token: flag, environment, config file, default.
void Resolve(RemoteOptions* options) {
  std::string config_url, config_token;
  std::string config = std::getenv("DLCC_CONFIG") ? std::getenv("DLCC_CONFIG") : "";
  if (config.empty() && std::getenv("HOME")) config = std::string(std::getenv("HOME")) + "/.config/dlcc/client.toml";
  std::ifstream file(config);
  for (std::string line; std::getline(file, line);) {
    // `key = "value"` lines; comments and other keys are ignored.
    const size_t eq = line.find('=');
    if (eq == std::string::npos || line.rfind('#', 0) == 0) continue;
    std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    auto trim = [](std::string& s) {
      s.erase(0, s.find_first_not_of(" \t\""));
      s.erase(s.find_last_not_of(" \t\"\r") + 1);
    };
    trim(key);
    trim(value);
    if (key == "url") config_url = value;
    if (key == "token") config_token = value;
  }
  if (options->url.empty()) options->url = std::getenv("DLCC_URL") ? std::getenv("DLCC_URL") : config_url;
  if (options->url.empty()) options->url = "http://127.0.0.1:8080";
  if (options->token.empty()) options->token = std::getenv("DLCC_TOKEN") ? std::getenv("DLCC_TOKEN") : config_token;
  while (!options->url.empty() && options->url.back() == '/') options->url.pop_back();
}

class Remote {
 public:
  explicit Remote(RemoteOptions options) : options_(std::move(options)) {
    Resolve(&options_);
    client_ = std::make_unique<httplib::Client>(options_.url);
    client_->set_connection_timeout(10, 0);
    client_->set_read_timeout(120, 0);
    if (!options_.token.empty()) client_->set_bearer_token_auth(options_.token);
  }
  httplib::Client& http() { return *client_; }
  const std::string& url() const { return options_.url; }

  // The exit code and a readable message for an answer that is not what was asked for.
  int Fail(const httplib::Result& result) const {
    if (!result) {
      std::cerr << "dlcc: cannot reach " << options_.url << ": " << httplib::to_string(result.error()) << "\n";
      return kUnreachable;
    }
    const Json problem = Json::parse(result->body, nullptr, false);
    std::cerr << "dlcc: " << result->status;
    if (problem.is_object()) {
      std::cerr << " " << problem.value("title", "");
      if (problem.contains("detail")) std::cerr << " (" << problem.value("detail", "") << ")";
      if (problem.contains("parameter")) std::cerr << " [parameter " << problem.value("parameter", "") << "]";
      std::cerr << "\n";
      for (const auto& p : problem.value("problems", Json::array())) {
        std::cerr << "  " << (p.value("pointer", "").empty() ? "(the document)" : p.value("pointer", ""))
                  << ": " << p.value("message", "") << " (" << p.value("code", "") << ")";
        if (p.contains("job_index")) std::cerr << " [job " << p["job_index"] << " " << p["values"].dump() << "]";
        std::cerr << "\n";
      }
    } else {
      std::cerr << " " << result->body.substr(0, 300) << "\n";
    }
    switch (result->status) {
      case 400:
      case 413:
      case 415:
        return kBadInput;
      case 401:
      case 403:
        return kNotAllowed;
      case 404:
        return kNotFound;
      case 409:
        return kConflict;
      case 429:
      case 503:
        return kBusy;
      default:
        return kUnreachable;
    }
  }

  // GET returning JSON, or the exit code.
  std::optional<Json> GetJson(const std::string& path, int* code) {
    httplib::Result r = client_->Get(path);
    if (!r || r->status != 200) {
      *code = Fail(r);
      return std::nullopt;
    }
    return Json::parse(r->body, nullptr, false);
  }

 private:
  RemoteOptions options_;
  std::unique_ptr<httplib::Client> client_;
};

std::string Number(const Json& value, int precision = 4) {
  if (!value.is_number()) return "-";
  std::ostringstream text;
  text << std::fixed << std::setprecision(precision) << value.get<double>();
  return text.str();
}

// Where a finished job's time went, stage by stage (the result's `timings`; stages that ran).
void PrintTimings(const Json& t) {
  static const std::pair<const char*, const char*> kStages[] = {
      {"given_path_s", "given path"},   {"starts_s", "starts"},          {"verification_s", "verification"},
      {"refinement_s", "refinement"},   {"crosscheck_cold_s", "Ipopt cold"}, {"crosscheck_warm_s", "Ipopt warm"},
      {"mesh_study_s", "mesh study"},   {"documents_s", "documents"}};
  std::cout << "  time:";
  const char* separator = " ";
  for (const auto& [key, label] : kStages) {
    if (!t.contains(key) || !t[key].is_number() || t[key].get<double>() <= 0.0) continue;
    std::cout << separator << label << " " << Number(t[key], 3) << " s";
    separator = ", ";
  }
  if (t.contains("total_s")) std::cout << " (" << Number(t["total_s"], 3) << " s in all)";
  std::cout << "\n";
}

void PrintJob(const Json& job) {
  std::cout << job.value("id", "") << "  " << job.value("status", "") << "  " << job.value("name", "") << "\n";
  std::cout << "  created " << job.value("created_at", "") << ", attempts " << job.value("attempts", 0);
  if (job.contains("run_s") && job["run_s"].is_number()) std::cout << ", ran " << Number(job["run_s"], 2) << " s";
  std::cout << "\n";
  if (job.contains("summary")) {
    const Json& s = job["summary"];
    // The user's path first, then the optimum with its continuous-time verdict (summary.text).
    if (s.contains("text") && s["text"].is_string()) std::cout << "  " << s["text"].get<std::string>() << "\n";
    std::cout << "  DLCC I " << Number(s.value("dlcc_given_path_kg", Json())) << " kg, DLCC II "
              << Number(s.value("dlcc_optimal_kg", Json())) << " kg, refined "
              << Number(s.value("dlcc_refined_kg", Json())) << " kg; headline "
              << Number(s.value("headline_dlcc_kg", Json())) << " kg, " << s.value("headline", "") << "\n";
    if (s.contains("agreement")) std::cout << "  " << s.value("agreement", "") << "\n";
    if (s.contains("timings") && s["timings"].is_object()) PrintTimings(s["timings"]);
  }
  // A running job: its phase, how long it has run, each start's ILP iteration.
  if (job.value("status", "") == "running" && job.contains("progress") && job["progress"].is_object()) {
    const Json& p = job["progress"];
    std::cout << "  running: " << p.value("phase", "") << ", " << Number(p.value("elapsed_s", Json()), 1) << " s";
    if (p.contains("starts") && p["starts"].is_array() && !p["starts"].empty()) {
      std::cout << "; starts at iteration";
      for (const Json& start : p["starts"]) std::cout << " " << start.value("iteration", 0);
    }
    std::cout << "\n";
  }
  if (job.contains("error") && job["error"].is_object()) {
    std::cout << "  error " << job["error"].value("code", "") << ": " << job["error"].value("message", "") << "\n";
  }
}

// A sweep's summary as a table: a row per job with its parameter values, status, DLCC I, the
// Euler and refined DLCC II, the headline and its kind, and the starts' agreement.
void PrintSweepSummary(const Json& summary) {
  std::vector<std::string> header = {"#", "JOB", "STATUS"};
  for (const auto& pointer : summary.value("parameters", Json::array())) header.push_back(pointer.get<std::string>());
  for (const char* column : {"DLCC I kg", "DLCC II kg", "REFINED kg", "HEADLINE kg", "KIND", "AGREEMENT"}) {
    header.push_back(column);
  }
  std::vector<std::vector<std::string>> rows;
  auto cell = [](const Json& value) {
    if (value.is_null()) return std::string("-");
    if (value.is_number()) return Number(value);
    if (value.is_string()) return value.get<std::string>();
    return value.dump();
  };
  for (const auto& row : summary.value("rows", Json::array())) {
    std::vector<std::string> line = {std::to_string(row.value("job_index", -1)), row.value("job_id", ""),
                                     row.value("status", "")};
    for (const auto& pointer : summary.value("parameters", Json::array())) {
      const std::string p = pointer.get<std::string>();
      line.push_back(row["values"].contains(p) ? cell(row["values"][p]) : "-");
    }
    // DLCC I with why, when it is not a capacity (a 0 from infeasible_without_payload).
    const std::string given_status = row.value("given_path_status", Json()).is_string() ? row["given_path_status"].get<std::string>() : "ok";
    line.push_back(cell(row.value("dlcc_given_path_kg", Json())) + (given_status == "ok" ? "" : " (" + given_status + ")"));
    for (const char* key : {"dlcc_optimal_kg", "dlcc_refined_kg", "headline_dlcc_kg", "headline_kind", "agreement"}) {
      line.push_back(cell(row.value(key, Json())));
    }
    rows.push_back(std::move(line));
  }
  std::vector<size_t> width(header.size());
  for (size_t c = 0; c < header.size(); ++c) {
    width[c] = header[c].size();
    for (const auto& line : rows) width[c] = std::max(width[c], line[c].size());
  }
  auto print = [&](const std::vector<std::string>& line) {
    for (size_t c = 0; c < line.size(); ++c) {
      std::cout << std::left << std::setw(static_cast<int>(width[c])) << line[c] << (c + 1 < line.size() ? "  " : "\n");
    }
  };
  std::cout << summary.value("sweep_id", "") << "  " << summary.value("name", "") << "  " << rows.size() << " jobs\n";
  print(header);
  for (const auto& line : rows) print(line);
}

int ExitForStatus(const std::string& status) {
  return status == "succeeded" ? kOk : kEndedBadly;
}

// Follows GET /v1/jobs/{id}/events to the end, drawing one line per start on stderr (redrawn in
// place on a terminal), so that stdout holds only the id and the final status:
// `id=$(dlcc submit --wait job.json | head -1)` and pipes get no progress lines.
int Watch(Remote& remote, const std::string& id, bool quiet) {
  const bool tty = isatty(STDERR_FILENO) != 0;
  int drawn = 0;
  std::string buffer, event, final_status;
  auto handle = [&](const std::string& name, const Json& data) {
    if (name == "end") {
      final_status = data.value("status", "");
      return;
    }
    if (quiet || name != "progress") return;
    const Json& p = data["progress"];
    std::ostringstream lines;
    lines << id << "  " << p.value("phase", "") << "  " << Number(p.value("elapsed_s", Json()), 1) << " s\n";
    int count = 1;
    for (const auto& s : p.value("starts", Json::array())) {
      const int iteration = s.value("iteration", 0);
      const int filled = std::min(20, iteration * 2);
      lines << "  " << std::left << std::setw(34) << s.value("label", "").substr(0, 34) << " ["
            << std::string(filled, '#') << std::string(20 - filled, ' ') << "] it " << std::setw(3) << iteration
            << "  DLCC " << Number(s.value("dlcc_kg", Json())) << " kg  defect "
            << (s["defect"].is_number() ? [&] { std::ostringstream d; d << std::scientific << std::setprecision(1) << s["defect"].get<double>(); return d.str(); }() : "-")
            << "\n";
      ++count;
    }
    if (p.contains("refinement") && p["refinement"].is_object()) {
      lines << "  refinement it " << p["refinement"].value("iteration", 0) << "  DLCC "
            << Number(p["refinement"].value("dlcc_kg", Json())) << " kg\n";
      ++count;
    }
    if (tty && drawn > 0) std::cerr << "\033[" << drawn << "F\033[J";
    std::cerr << lines.str() << std::flush;
    drawn = tty ? count : 0;
  };
  httplib::Result r = remote.http().Get("/v1/jobs/" + id + "/events", [&](const char* data, size_t length) {
    buffer.append(data, length);
    for (size_t end; (end = buffer.find('\n')) != std::string::npos;) {
      const std::string line = buffer.substr(0, end);
      buffer.erase(0, end + 1);
      if (line.rfind("event: ", 0) == 0) event = line.substr(7);
      if (line.rfind("data: ", 0) == 0) {
        const Json payload = Json::parse(line.substr(6), nullptr, false);
        if (!payload.is_discarded()) handle(event, payload);
      }
    }
    return true;
  });
  if (!r || r->status != 200) return remote.Fail(r);
  int code = kOk;
  std::optional<Json> job = remote.GetJson("/v1/jobs/" + id, &code);
  if (!job) return code;
  PrintJob(*job);
  return ExitForStatus(job->value("status", final_status));
}

int Submit(Remote& remote, const std::string& path, const std::string& route, const std::string& file,
           int priority, const std::string& key, bool wait) {
  bool ok = false;
  const std::string body = file == "-" ? std::string(std::istreambuf_iterator<char>(std::cin), {}) : ReadFile(file, &ok);
  if (file != "-" && !ok) {
    std::cerr << "dlcc: cannot read " << file << "\n";
    return kBadInput;
  }
  httplib::Headers headers;
  if (!key.empty()) headers.emplace("Idempotency-Key", key);
  const std::string target = route + (priority != 0 ? "?priority=" + std::to_string(priority) : "");
  httplib::Result r = remote.http().Post(target, headers, body, "application/json");
  if (!r || r->status != 201) return remote.Fail(r);
  const Json created = Json::parse(r->body);
  const std::string id = created.value("id", "");
  std::cout << id << "\n";
  if (!wait) return kOk;
  if (path == "job") return Watch(remote, id, false);
  // A sweep: poll its counts.
  for (;;) {
    int code = kOk;
    std::optional<Json> sweep = remote.GetJson("/v1/sweeps/" + id, &code);
    if (!sweep) return code;
    std::cout << id << "  " << sweep->value("status", "") << "  " << (*sweep)["progress"].value("finished", 0)
              << "/" << sweep->value("job_count", 0) << " jobs finished\n" << std::flush;
    if (!(*sweep)["finished_at"].is_null()) return ExitForStatus(sweep->value("status", ""));
    std::this_thread::sleep_for(std::chrono::seconds(2));
  }
}

// Writes a GET's body to `out` atomically (temporary file, rename).
int Download(Remote& remote, const std::string& path, const std::string& out) {
  const std::string temporary = out + ".part";
  std::ofstream file(temporary, std::ios::binary);
  if (!file) {
    std::cerr << "dlcc: cannot write " << temporary << "\n";
    return kBadInput;
  }
  int status = 0;
  std::string error_body;
  httplib::Result r = remote.http().Get(
      path,
      [&](const httplib::Response& response) {
        status = response.status;
        return true;
      },
      [&](const char* data, size_t length) {
        if (status == 200) {
          file.write(data, static_cast<std::streamsize>(length));
        } else {
          error_body.append(data, length);
        }
        return true;
      });
  file.close();
  if (!r || status != 200) {
    std::filesystem::remove(temporary);
    if (r) r->body = error_body;
    return remote.Fail(r);
  }
  std::filesystem::rename(temporary, out);
  std::cout << out << "\n";
  return kOk;
}

int SimplePost(Remote& remote, const std::string& path, std::initializer_list<int> ok_statuses) {
  httplib::Result r = remote.http().Post(path, "", "application/json");
  if (!r) return remote.Fail(r);
  for (int s : ok_statuses) {
    if (r->status == s) {
      const Json body = Json::parse(r->body, nullptr, false);
      // A schedule's run: what the scheduler did, and the status of what it started; else the
      // job's or sweep's status.
      if (body.is_object() && body.contains("outcome")) {
        std::cout << body.value("outcome", "") << (body["status"].is_string() ? " (" + body["status"].get<std::string>() + ")" : "") << "\n";
      } else {
        std::cout << (body.is_object() ? body.value("status", "ok") : "ok") << "\n";
      }
      return kOk;
    }
  }
  return remote.Fail(r);
}

}  // namespace

void AddRemoteCommands(CLI::App& app, RemoteOptions& options, std::function<int()>* run) {
  app.add_option("--url", options.url, "dlccd address (else DLCC_URL, the config file, http://127.0.0.1:8080)");
  app.add_option("--token", options.token, "bearer token (else DLCC_TOKEN or the config file)");
  auto remote = [&options] { return Remote(options); };

  // Jobs.
  auto* submit = app.add_subcommand("submit", "Submit a job to dlccd; prints its id");
  auto file = std::make_shared<std::string>();
  auto wait = std::make_shared<bool>(false);
  auto priority = std::make_shared<int>(0);
  auto key = std::make_shared<std::string>();
  submit->add_option("job", *file, "job description (JSON file, - for stdin)")->required();
  submit->add_flag("--wait", *wait, "follow its progress until it ends; exit 6 unless it succeeded");
  submit->add_option("--priority", *priority, "higher runs first (-100 to 100)");
  submit->add_option("--idempotency-key", *key, "retrying with the same key never submits twice");
  submit->callback([=] { *run = [=] { Remote r = remote(); return Submit(r, "job", "/v1/jobs", *file, *priority, *key, *wait); }; });

  auto id = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto* status = app.add_subcommand("status", "Show a job: status, attempts, headline numbers");
  status->add_option("id", *id, "job id")->required();
  status->add_flag("--json", *json, "print the job as JSON");
  status->callback([=] {
    *run = [=] {
      Remote r = remote();
      int code = kOk;
      std::optional<Json> job = r.GetJson("/v1/jobs/" + *id, &code);
      if (!job) return code;
      if (*json) {
        std::cout << job->dump(2) << "\n";
      } else {
        PrintJob(*job);
      }
      return kOk;
    };
  });
  auto* watch = app.add_subcommand("watch", "Follow a job's live progress per start until it ends");
  watch->add_option("id", *id, "job id")->required();
  watch->callback([=] { *run = [=] { Remote r = remote(); return Watch(r, *id, false); }; });

  auto out = std::make_shared<std::string>();
  auto* result = app.add_subcommand("result", "Print (or save) a finished job's result.json");
  result->add_option("id", *id, "job id")->required();
  result->add_option("-o,--output", *out, "write it to this file instead");
  result->callback([=] {
    *run = [=] {
      Remote r = remote();
      if (!out->empty()) return Download(r, "/v1/jobs/" + *id + "/result", *out);
      httplib::Result answer = r.http().Get("/v1/jobs/" + *id + "/result");
      if (!answer || answer->status != 200) return r.Fail(answer);
      std::cout << answer->body << "\n";
      return kOk;
    };
  });
  auto* download = app.add_subcommand("download", "Download a job's archive (tar.gz)");
  download->add_option("id", *id, "job id")->required();
  download->add_option("-o,--output", *out, "file name (default dlcc-ID.tar.gz)");
  download->callback([=] {
    *run = [=] {
      Remote r = remote();
      return Download(r, "/v1/jobs/" + *id + "/archive", out->empty() ? "dlcc-" + *id + ".tar.gz" : *out);
    };
  });
  auto* cancel = app.add_subcommand("cancel", "Cancel a job (queued: at once; running: at its next iteration)");
  cancel->add_option("id", *id, "job id")->required();
  cancel->callback([=] { *run = [=] { Remote r = remote(); return SimplePost(r, "/v1/jobs/" + *id + "/cancel", {200, 202}); }; });

  auto filter_status = std::make_shared<std::string>();
  auto filter_sweep = std::make_shared<std::string>();
  auto filter_schedule = std::make_shared<std::string>();
  auto limit = std::make_shared<int>(20);
  auto* list = app.add_subcommand("jobs", "List jobs, newest first");
  list->add_option("--status", *filter_status, "queued, running, succeeded, failed or cancelled");
  list->add_option("--sweep", *filter_sweep, "only the jobs of this sweep");
  list->add_option("--schedule", *filter_schedule, "only the jobs this schedule started");
  list->add_option("--limit", *limit, "how many (default 20)");
  list->callback([=] {
    *run = [=] {
      Remote r = remote();
      std::string path = "/v1/jobs?limit=" + std::to_string(*limit);
      if (!filter_status->empty()) path += "&status=" + *filter_status;
      if (!filter_sweep->empty()) path += "&sweep=" + *filter_sweep;
      if (!filter_schedule->empty()) path += "&schedule=" + *filter_schedule;
      int code = kOk;
      std::optional<Json> page = r.GetJson(path, &code);
      if (!page) return code;
      std::cout << std::left << std::setw(26) << "ID" << std::setw(11) << "STATUS" << std::setw(25) << "CREATED"
                << std::setw(12) << "HEADLINE kg" << "NAME\n";
      for (const auto& job : (*page)["jobs"]) {
        const Json headline = job.contains("summary") ? job["summary"].value("headline_dlcc_kg", Json()) : Json();
        std::cout << std::setw(26) << job.value("id", "") << std::setw(11) << job.value("status", "")
                  << std::setw(25) << job.value("created_at", "") << std::setw(12) << Number(headline)
                  << job.value("name", "")
                  << (job["schedule_id"].is_string() ? "  (schedule " + job["schedule_id"].get<std::string>() + ")" : "")
                  << "\n";
      }
      return kOk;
    };
  });

  // Sweeps.
  auto* sweep = app.add_subcommand("sweep", "Sweeps: submit, status, summary, download, cancel");
  sweep->require_subcommand(1);
  auto* sweep_submit = sweep->add_subcommand("submit", "Submit a sweep; prints its id");
  sweep_submit->add_option("sweep", *file, "sweep description (JSON file, - for stdin)")->required();
  sweep_submit->add_flag("--wait", *wait, "wait until every job has finished");
  sweep_submit->add_option("--priority", *priority, "higher runs first");
  sweep_submit->add_option("--idempotency-key", *key, "retrying with the same key never submits twice");
  sweep_submit->callback([=] { *run = [=] { Remote r = remote(); return Submit(r, "sweep", "/v1/sweeps", *file, *priority, *key, *wait); }; });
  auto* sweep_status = sweep->add_subcommand("status", "Show a sweep's counts by state");
  sweep_status->add_option("id", *id, "sweep id")->required();
  sweep_status->callback([=] {
    *run = [=] {
      Remote r = remote();
      int code = kOk;
      std::optional<Json> s = r.GetJson("/v1/sweeps/" + *id, &code);
      if (!s) return code;
      std::cout << s->value("id", "") << "  " << s->value("status", "") << "  " << s->value("name", "") << "\n  "
                << (*s)["counts"].dump() << "\n";
      return kOk;
    };
  });
  auto csv = std::make_shared<bool>(false);
  auto summary_json = std::make_shared<bool>(false);
  auto* sweep_summary = sweep->add_subcommand("summary", "Print a sweep's summary table (--csv, --json for the raw forms)");
  sweep_summary->add_option("id", *id, "sweep id")->required();
  auto* csv_flag = sweep_summary->add_flag("--csv", *csv, "CSV instead of the table");
  sweep_summary->add_flag("--json", *summary_json, "the summary's JSON instead of the table")->excludes(csv_flag);
  sweep_summary->callback([=] {
    *run = [=] {
      Remote r = remote();
      httplib::Result answer = r.http().Get("/v1/sweeps/" + *id + "/summary?format=" + (*csv ? "csv" : "json"));
      if (!answer || answer->status != 200) return r.Fail(answer);
      if (*csv || *summary_json) {
        std::cout << answer->body << (*csv ? "" : "\n");
      } else {
        PrintSweepSummary(Json::parse(answer->body));
      }
      return kOk;
    };
  });
  auto* sweep_download = sweep->add_subcommand("download", "Download a finished sweep's archive");
  sweep_download->add_option("id", *id, "sweep id")->required();
  sweep_download->add_option("-o,--output", *out, "file name (default dlcc-sweep-ID.tar.gz)");
  sweep_download->callback([=] {
    *run = [=] {
      Remote r = remote();
      return Download(r, "/v1/sweeps/" + *id + "/archive", out->empty() ? "dlcc-sweep-" + *id + ".tar.gz" : *out);
    };
  });
  auto* sweep_cancel = sweep->add_subcommand("cancel", "Cancel what has not finished");
  sweep_cancel->add_option("id", *id, "sweep id")->required();
  sweep_cancel->callback([=] { *run = [=] { Remote r = remote(); return SimplePost(r, "/v1/sweeps/" + *id + "/cancel", {200, 202}); }; });

  // Schedules.
  auto* schedule = app.add_subcommand("schedule", "Schedules: add, list, pause, resume, trigger, runs, trend, rm");
  schedule->require_subcommand(1);
  auto* add = schedule->add_subcommand("add", "Add a schedule (JSON file, dlcc.schedule/1); prints its id");
  add->add_option("schedule", *file, "schedule description")->required();
  add->callback([=] { *run = [=] { Remote r = remote(); return Submit(r, "schedule", "/v1/schedules", *file, 0, *key, false); }; });
  auto* schedules = schedule->add_subcommand("list", "List schedules with their next fire times");
  schedules->callback([=] {
    *run = [=] {
      Remote r = remote();
      int code = kOk;
      std::optional<Json> page = r.GetJson("/v1/schedules", &code);
      if (!page) return code;
      std::cout << std::left << std::setw(26) << "ID" << std::setw(18) << "CRON" << std::setw(18) << "ZONE"
                << std::setw(26) << "NEXT" << "NAME\n";
      for (const auto& s : (*page)["schedules"]) {
        const std::string next = s["next_fire_at"].is_string() ? s["next_fire_at"].get<std::string>() : "(paused)";
        std::cout << std::setw(26) << s.value("id", "") << std::setw(18) << s.value("cron", "") << std::setw(18)
                  << s.value("time_zone", "") << std::setw(26) << next << s.value("name", "") << "\n";
      }
      return kOk;
    };
  });
  for (const auto& [name, paused] : {std::pair<const char*, bool>{"pause", true}, {"resume", false}}) {
    auto* command = schedule->add_subcommand(name, std::string(name) + " a schedule");
    command->add_option("id", *id, "schedule id")->required();
    const bool value = paused;
    command->callback([=] {
      *run = [=] {
        Remote r = remote();
        httplib::Result answer = r.http().Patch("/v1/schedules/" + *id, Json{{"paused", value}}.dump(),
                                                "application/merge-patch+json");
        if (!answer || answer->status != 200) return r.Fail(answer);
        const Json s = Json::parse(answer->body);
        std::cout << s.value("id", "") << (value ? " paused" : " resumed; next ")
                  << (value ? "" : s["next_fire_at"].is_string() ? s["next_fire_at"].get<std::string>() : "-") << "\n";
        return kOk;
      };
    });
  }
  auto* trigger = schedule->add_subcommand("trigger", "Run a schedule now");
  trigger->add_option("id", *id, "schedule id")->required();
  trigger->callback([=] { *run = [=] { Remote r = remote(); return SimplePost(r, "/v1/schedules/" + *id + "/trigger", {200, 201}); }; });
  auto* runs = schedule->add_subcommand("runs", "A schedule's runs, newest first");
  runs->add_option("id", *id, "schedule id")->required();
  runs->callback([=] {
    *run = [=] {
      Remote r = remote();
      int code = kOk;
      std::optional<Json> answer = r.GetJson("/v1/schedules/" + *id + "/runs", &code);
      if (!answer) return code;
      if ((*answer)["runs"].empty()) {
        std::cout << "no runs yet (next: " << r.GetJson("/v1/schedules/" + *id, &code).value_or(Json::object()).value("next_fire_at", "?")
                  << "; `dlcc schedule trigger " << *id << "` runs it now)\n";
        return kOk;
      }
      std::cout << std::left << std::setw(26) << "SLOT" << std::setw(9) << "TRIGGER" << std::setw(10) << "OUTCOME"
                << std::setw(11) << "STATUS" << "STARTED\n";
      for (const auto& item : (*answer)["runs"]) {
        std::cout << std::setw(26) << item.value("slot_at", "") << std::setw(9) << item.value("trigger", "")
                  << std::setw(10) << item.value("outcome", "")
                  << std::setw(11) << (item["status"].is_string() ? item["status"].get<std::string>() : "-")
                  << (item["sweep_id"].is_string() ? item["sweep_id"].get<std::string>()
                      : item["job_id"].is_string() ? item["job_id"].get<std::string>() : "") << "\n";
      }
      return kOk;
    };
  });
  auto* trend = schedule->add_subcommand("trend", "A schedule's runs, oldest first, with the smallest, mean and largest headline DLCC of each run's jobs");
  trend->add_option("id", *id, "schedule id")->required();
  trend->callback([=] {
    *run = [=] {
      Remote r = remote();
      int code = kOk;
      std::optional<Json> answer = r.GetJson("/v1/schedules/" + *id + "/trend", &code);
      if (!answer) return code;
      if ((*answer)["runs"].empty()) {
        std::cout << "no runs yet: nothing to show a trend of (`dlcc schedule trigger " << *id << "` runs it now)\n";
        return kOk;
      }
      std::cout << std::left << std::setw(26) << "FIRED" << std::setw(9) << "TRIGGER" << std::setw(12) << "STATUS"
                << std::setw(6) << "JOBS" << std::setw(12) << "MIN kg" << std::setw(12) << "MEAN kg" << "MAX kg\n";
      for (const auto& item : (*answer)["runs"]) {
        const Json& headline = item["headline"];
        std::cout << std::setw(26) << item.value("fired_at", "") << std::setw(9) << item.value("trigger", "")
                  << std::setw(12) << (item["status"].is_string() ? item["status"].get<std::string>() : item.value("outcome", ""))
                  << std::setw(6) << item["rows"].size() << std::setw(12) << Number(headline.value("min_kg", Json()))
                  << std::setw(12) << Number(headline.value("mean_kg", Json())) << Number(headline.value("max_kg", Json()))
                  << "\n";
      }
      return kOk;
    };
  });
  auto* rm = schedule->add_subcommand("rm", "Delete a schedule (its past runs' jobs stay)");
  rm->add_option("id", *id, "schedule id")->required();
  rm->callback([=] {
    *run = [=] {
      Remote r = remote();
      httplib::Result answer = r.http().Delete("/v1/schedules/" + *id);
      if (!answer || answer->status != 204) return r.Fail(answer);
      std::cout << "deleted\n";
      return kOk;
    };
  });
}

}  // namespace dlcc::cli

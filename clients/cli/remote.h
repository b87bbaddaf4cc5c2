// The remote side of `dlcc`: commands that talk to a dlccd over its HTTP API (schemas/openapi.yaml)
// — submit, status, watch, result, download, cancel, jobs, sweep ..., schedule ... .
// The server and token come from --url/--token, else DLCC_URL/DLCC_TOKEN, else the config file
// (DLCC_CONFIG, default ~/.config/dlcc/client.toml: `url = "..."`, `token = "..."`), else
// http://127.0.0.1:8080 without a token.
//
// Exit codes (also in `dlcc --help`):
//   0 done; 1 cannot reach the server or an unexpected answer; 2 bad input (a 400, a bad file,
//   bad flags); 3 not found (404); 4 conflict or not finished (409); 5 not allowed (401, 403);
//   6 the job or sweep ended failed or cancelled (--wait, watch); 7 the server is busy (429, 503).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace dlcc::cli {

struct RemoteOptions {
  std::string url;    // empty: from the environment or config
  std::string token;
};

// Adds every remote subcommand to `app`. `run` is set to the chosen command's action; the caller
// invokes it after parsing and returns its exit code.
void AddRemoteCommands(CLI::App& app, RemoteOptions& options, std::function<int()>* run);

}  // namespace dlcc::cli

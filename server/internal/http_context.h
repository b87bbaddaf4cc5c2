// What the HTTP API's handlers share (internal to server/): the request context a handler sees and
// the parsing helpers of query parameters and headers. http_api.cc holds the route table, the
// dispatch, authorisation and the service routes; http_api_jobs.cc the job routes;
// http_api_studies.cc the sweep and schedule routes.
#pragma once

#include <optional>
#include <string>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "server/http_api.h"
#include "server/views.h"

namespace dlcc::server {

// One request as a handler sees it.
struct HttpApi::Context {
  const httplib::Request& request;
  httplib::Response& response;
  std::string request_id;
  std::string route;        // template of the matched route
  std::string token_name;   // who called, when auth is on
  std::string Param(size_t k) const { return request.matches[k]; }

  void Json(int status, const nlohmann::json& body) {
    response.status = status;
    response.set_content(DumpForHttp(body), "application/json");
  }
  void Problem(const ProblemDocument& problem) {
    response.status = problem.status;
    response.set_content(DumpForHttp(ProblemToJson(problem, request_id)), "application/problem+json");
  }
  void Problem(int status, std::string type, std::string title, std::string detail = {}) {
    ProblemDocument p;
    p.status = status;
    p.type = std::move(type);
    p.title = std::move(title);
    p.detail = std::move(detail);
    Problem(p);
  }
  void BadParameter(const std::string& name, const std::string& detail) {
    ProblemDocument p;
    p.status = 400;
    p.type = "invalid-parameter";
    p.title = "a query parameter or header is invalid";
    p.detail = detail;
    p.parameter = name;
    Problem(p);
  }
};

namespace internal {
// A query parameter or header: 1 to max printable ASCII characters, no spaces.
bool IsPrintable(const std::string& text, size_t max);
// A decimal integer in [lo, hi], the whole text; nullopt otherwise.
std::optional<long long> ParseInteger(const std::string& text, long long lo, long long hi);
}  // namespace internal

}  // namespace dlcc::server

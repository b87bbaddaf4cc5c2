// Sweeps (schemas/sweep.schema.json, "dlcc.sweep/1"): a job template and parameters, each a JSON
// pointer into the template with a list of values or a numeric range, combined as a full grid
// (`product`, the last parameter varying fastest) or element-wise (`zip`, equal lengths). A
// sweep is decoded and every generated job validated before anything is stored; problems point
// into the sweep: at the parameter value that produced them when the offending value is a swept
// one, else into /template, with the generated job's index and parameter values beside them.
// Thread-safe: pure functions.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "jobs/job.h"
#include "jobs/problems.h"

namespace dlcc::jobs {

inline constexpr std::string_view kSweepSchema = "dlcc.sweep/1";

struct SweepParameter {
  std::string pointer;                // RFC 6901, into the template
  std::vector<nlohmann::json> values;  // the values, ranges expanded
  bool from_range = false;            // values came from "range"
};

// One job of a sweep: its position, the value of each parameter, and the job description.
struct SweepMember {
  int index = 0;
  nlohmann::json values;  // {pointer: value} in parameter order
  nlohmann::json job;     // the template with the values set
};

struct SweepSpec {
  std::string name;
  std::string combine = "product";
  std::vector<SweepParameter> parameters;
  nlohmann::json job_template;
  std::vector<SweepMember> members;
  nlohmann::json description;  // the sweep as submitted
};

// A problem of one generated job, mapped into the sweep.
struct SweepProblem {
  Problem problem;          // pointer into the sweep
  int job_index = -1;       // -1: a problem of the sweep itself
  nlohmann::json values;    // the generated job's parameter values (null for the sweep's own)
};

struct SweepDecodeResult {
  std::optional<SweepSpec> sweep;  // set exactly when problems is empty
  std::vector<SweepProblem> problems;
};

// Decodes and expands a sweep and validates every generated job with the job decoder.
// `max_jobs`: more generated jobs than this is a problem at /parameters. At most
// `max_reported_jobs` failing jobs are reported in full (the count says how many failed).
// Every generated job is decoded against `limits` (a server's, e.g.).
SweepDecodeResult DecodeSweep(const nlohmann::json& description, int max_jobs,
                              const JobLimits& limits = {}, int max_reported_jobs = 20);
SweepDecodeResult DecodeSweepText(std::string_view text, int max_jobs, const JobLimits& limits = {});

nlohmann::json SweepProblemsToJson(const std::vector<SweepProblem>& problems);

}  // namespace dlcc::jobs

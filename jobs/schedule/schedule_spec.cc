#include "jobs/schedule/schedule_spec.h"

#include "jobs/job.h"
#include "jobs/json_reader.h"

namespace dlcc::jobs {
namespace {

using internal::Json;
using internal::ObjectReader;

void Prefix(std::vector<SweepProblem>* into, std::vector<SweepProblem> from, const std::string& prefix) {
  for (SweepProblem& p : from) {
    p.problem.pointer = prefix + p.problem.pointer;
    into->push_back(std::move(p));
  }
}

}  // namespace

const char* ToString(ConcurrencyPolicy policy) {
  switch (policy) {
    case ConcurrencyPolicy::kForbid:
      return "forbid";
    case ConcurrencyPolicy::kAllow:
      return "allow";
    case ConcurrencyPolicy::kReplace:
      return "replace";
  }
  return "forbid";
}

const char* ToString(MissedPolicy policy) {
  return policy == MissedPolicy::kSkip ? "skip" : "run_once";
}

ScheduleDecodeResult DecodeSchedule(const nlohmann::json& description, int max_sweep_jobs,
                                    const JobLimits& limits) {
  Problems problems;
  ScheduleDecodeResult result;
  ScheduleSpec spec;
  spec.description = description;
  ObjectReader top(description, "", &problems);
  if (top.ok()) {
    top.Enum("schema", true, {std::string(kScheduleSchema)});
    if (auto name = top.String("name", false, 200)) spec.name = *name;
    if (auto cron = top.String("cron", true, 200)) {
      std::string why;
      if (auto parsed = CronExpression::Parse(*cron, &why)) {
        spec.cron = *parsed;
        spec.cron_text = *cron;
      } else {
        problems.Add("/cron", "bad_cron", why);
      }
    }
    if (auto zone = top.String("time_zone", true, 100)) {
      std::string why;
      spec.time_zone = TimeZone::Load(*zone, &why);
      if (!spec.time_zone) problems.Add("/time_zone", "bad_time_zone", why);
      spec.time_zone_name = *zone;
    }
    if (auto c = top.Enum("concurrency", false, {"forbid", "allow", "replace"})) {
      spec.concurrency = *c == "forbid" ? ConcurrencyPolicy::kForbid
                         : *c == "allow" ? ConcurrencyPolicy::kAllow
                                         : ConcurrencyPolicy::kReplace;
    }
    if (auto m = top.Enum("missed", false, {"skip", "run_once"})) {
      spec.missed = *m == "skip" ? MissedPolicy::kSkip : MissedPolicy::kRunOnce;
    }
    if (auto h = top.Integer("history_limit", false, 1, 10000)) spec.history_limit = *h;
    if (auto p = top.Bool("paused", false)) spec.paused = *p;
    const bool has_sweep = top.Has("sweep"), has_job = top.Has("job");
    if (has_sweep == has_job) {
      problems.Add(has_sweep ? "/job" : "/sweep", has_sweep ? "conflict" : "required",
                   "give exactly one of \"sweep\" and \"job\"");
    }
    const Json* sweep = top.Get("sweep", false);
    const Json* job = top.Get("job", false);
    top.Finish();
    for (const Problem& p : problems.list()) result.problems.push_back({p, -1, nullptr});
    if (sweep != nullptr && job == nullptr) {
      spec.is_sweep = true;
      spec.target = *sweep;
      SweepDecodeResult decoded = DecodeSweep(*sweep, max_sweep_jobs, limits);
      Prefix(&result.problems, std::move(decoded.problems), "/sweep");
    } else if (job != nullptr && sweep == nullptr) {
      spec.target = *job;
      DecodeResult decoded = DecodeJob(*job, limits);
      for (Problem& p : decoded.problems) {
        p.pointer = "/job" + p.pointer;
        result.problems.push_back({std::move(p), -1, nullptr});
      }
    }
  } else {
    for (const Problem& p : problems.list()) result.problems.push_back({p, -1, nullptr});
  }
  if (result.problems.empty()) result.schedule = std::move(spec);
  return result;
}

ScheduleDecodeResult DecodeScheduleText(std::string_view text, int max_sweep_jobs,
                                        const JobLimits& limits) {
  nlohmann::json description;
  try {
    description = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    ScheduleDecodeResult result;
    result.problems.push_back({{"", "not_json", std::string("the schedule is not JSON: ") + e.what()}, -1, nullptr});
    return result;
  }
  return DecodeSchedule(description, max_sweep_jobs, limits);
}

ScheduleDecodeResult PatchSchedule(const nlohmann::json& current, const nlohmann::json& patch,
                                   int max_sweep_jobs, const JobLimits& limits) {
  ScheduleDecodeResult result;
  if (!patch.is_object()) {
    result.problems.push_back({{"", "type", "a PATCH body must be a JSON object (a merge patch)"}, -1, nullptr});
    return result;
  }
  const std::vector<std::string> changeable = {"name", "cron", "time_zone", "concurrency", "missed",
                                               "history_limit", "paused", "sweep", "job"};
  for (const auto& [key, value] : patch.items()) {
    if (std::find(changeable.begin(), changeable.end(), key) == changeable.end()) {
      result.problems.push_back({{JoinPointer("", key), "not_changeable",
                                  "is not a key a PATCH may change (name, cron, time_zone, "
                                  "concurrency, missed, history_limit, paused, sweep, job)"},
                                 -1, nullptr});
    }
  }
  if (!result.problems.empty()) return result;
  nlohmann::json merged = current;
  // A new target replaces the old one whole.
  if (patch.contains("sweep") && !patch["sweep"].is_null()) merged.erase("job");
  if (patch.contains("job") && !patch["job"].is_null()) merged.erase("sweep");
  for (const auto& [key, value] : patch.items()) {
    if (value.is_null()) {
      merged.erase(key);
    } else {
      merged[key] = value;
    }
  }
  return DecodeSchedule(merged, max_sweep_jobs, limits);
}

}  // namespace dlcc::jobs

// Schedules (schemas/schedule.schema.json, "dlcc.schedule/1"): a sweep or a single job that runs
// whenever a cron expression fires in an IANA time zone, with a concurrency policy (forbid: skip
// a slot while the previous run is unfinished; allow; replace: cancel the previous run), a
// missed-run policy after downtime (skip, or run_once for the latest missed slot) and how many
// runs to keep in the history. Decoding collects every problem with its JSON pointer; a bad
// cron expression is a problem at /cron whose message names the field ("minute field: 61 out
// of range 0-59"). Thread-safe: pure functions.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "jobs/problems.h"
#include "jobs/schedule/cron.h"
#include "jobs/schedule/time_zone.h"
#include "jobs/sweep.h"

namespace dlcc::jobs {

inline constexpr std::string_view kScheduleSchema = "dlcc.schedule/1";

enum class ConcurrencyPolicy { kForbid, kAllow, kReplace };
enum class MissedPolicy { kSkip, kRunOnce };
const char* ToString(ConcurrencyPolicy policy);
const char* ToString(MissedPolicy policy);

struct ScheduleSpec {
  std::string name;
  std::string cron_text;
  CronExpression cron;
  std::string time_zone_name;
  std::optional<TimeZone> time_zone;
  ConcurrencyPolicy concurrency = ConcurrencyPolicy::kForbid;
  MissedPolicy missed = MissedPolicy::kSkip;
  int history_limit = 30;
  bool paused = false;
  bool is_sweep = false;        // target: "sweep" (else "job")
  nlohmann::json target;        // the sweep or job description
  nlohmann::json description;   // the schedule as it stands
};

struct ScheduleDecodeResult {
  std::optional<ScheduleSpec> schedule;  // set exactly when problems is empty
  std::vector<SweepProblem> problems;    // a sweep target's problems keep job_index and values
};

// `max_sweep_jobs` and `limits` as for DecodeSweep; problems of the target are prefixed
// with /sweep or /job.
ScheduleDecodeResult DecodeSchedule(const nlohmann::json& description, int max_sweep_jobs,
                                    const JobLimits& limits = {});
ScheduleDecodeResult DecodeScheduleText(std::string_view text, int max_sweep_jobs,
                                        const JobLimits& limits = {});
// PATCH: `patch` is merged into `current` (RFC 7386 merge patch: null removes a key) and the
// result decoded as a whole; only name, cron, time_zone, concurrency, missed, history_limit,
// paused, sweep and job may change.
ScheduleDecodeResult PatchSchedule(const nlohmann::json& current, const nlohmann::json& patch,
                                   int max_sweep_jobs, const JobLimits& limits = {});

}  // namespace dlcc::jobs

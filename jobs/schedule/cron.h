// Cron expressions for the job server's recurring schedules (nightly sweeps and the like): the
// standard five fields of Vixie cron, evaluated on local wall-clock time in an IANA time zone.
//
//   minute (0-59)  hour (0-23)  day-of-month (1-31)  month (1-12 or JAN-DEC)
//   day-of-week (0-7 or SUN-SAT; 0 and 7 are both Sunday)
//
// Each field is a comma-separated list of items; an item is `*`, a value `a`, or a range `a-b`,
// optionally followed by a step `/n`: `*/n` (every n-th from the field's minimum), `a-b/n`, and
// `a/n` (from a to the field's maximum; Saturday for day-of-week). Names are three letters, case-insensitive, and may form
// ranges (MON-FRI). No seconds field, no `?`, `L`, `W`, `#` or `@daily` macros.
//
// Days, as in Vixie cron: if the day-of-month field and the day-of-week field both are
// restricted (neither starts with `*`), a day matches when EITHER matches ("0 0 13 * FRI" fires
// on every 13th and on every Friday). If either starts with `*`, a day must match both, so with a
// plain `*` only the other field counts ("0 0 * * MON" fires on Mondays only).
//
// DST rules of NextFireUtc (local times are those of the zone's wall clock):
// * A matching local time that does not exist (it lies in a gap, the clocks jumped over it)
//   fires once, at the instant the gap ends: "30 2 * * *" in Europe/Berlin on 2026-03-29 fires
//   at 03:00 CEST. Several matching times in one gap still fire only once, at that instant.
// * A matching local time that occurs twice (the clocks went back) fires once, at its first
//   occurrence: on 2026-10-25 in Berlin "30 2 * * *" fires at 02:30 CEST only, and "*/15 * * *
//   *" fires at 02:00, 02:15, 02:30, 02:45 CEST and then not again until 03:00 CET; the second
//   02:00-02:59 (CET) fires nothing.
// * Every other matching local time fires exactly once.
//
// A CronExpression is a small immutable value: thread-safe, cheap to copy.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "jobs/schedule/time_zone.h"

namespace dlcc::jobs {

class CronExpression {
 public:
  // Parses five whitespace-separated fields. On bad input returns nullopt and, when `why` is not
  // null, sets it to one message naming the field and the problem, e.g.
  // "minute field: 61 out of range 0-59" or "expected 5 fields, got 6".
  static std::optional<CronExpression> Parse(std::string_view text, std::string* why);

  // The first fire instant strictly after `after_utc_seconds` (UTC seconds, Unix time), under
  // the DST rules above; nullopt when nothing fires within five years of it (as for
  // "0 0 30 2 *") or when it is outside years 1-9999. Cost: a few operations per day scanned
  // (months that cannot match are skipped whole) plus one zone lookup per matching minute tried;
  // measured at -O2: about 0.15 us for daily or hourly schedules, 4 us for the five-year search
  // that finds nothing.
  std::optional<int64_t> NextFireUtc(int64_t after_utc_seconds, const TimeZone& zone) const;

  // Whether a local wall-clock time (seconds ignored) matches the fields, with no regard to DST.
  bool Matches(const CivilTime& local) const;

  // Normalised text that parses back to an equal expression: numbers only, Sunday as 0, lists
  // sorted with runs as ranges, e.g. "*/15 9-17 * * 1-5" for "0-59/15 9-17 * * MON-FRI".
  std::string ToString() const;

  friend bool operator==(const CronExpression&, const CronExpression&) = default;

 private:
  bool DayMatches(int day_of_month, int day_of_week) const;

  uint64_t minutes_ = 0;        // bit m: minute m, 0-59
  uint32_t hours_ = 0;          // bit h: hour h, 0-23
  uint32_t days_of_month_ = 0;  // bit d: day d, 1-31
  uint32_t months_ = 0;         // bit m: month m, 1-12
  uint32_t days_of_week_ = 0;   // bit d: 0 = Sunday ... 6 = Saturday
  bool day_of_month_star_ = false;  // the field starts with '*'
  bool day_of_week_star_ = false;
};

}  // namespace dlcc::jobs

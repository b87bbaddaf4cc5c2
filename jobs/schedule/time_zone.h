// IANA time zones for the job server's schedules, read from the system's zoneinfo files (TZif,
// RFC 8536) because libstdc++ 12 has no std::chrono time-zone database. A TimeZone answers the UTC
// offset and abbreviation at an instant, turns an instant into local wall-clock time, and turns a
// wall-clock time back into instants, saying whether it is unique, falls in a gap (clocks went
// forward) or is repeated (clocks went back).
//
// Instants are int64 seconds since 1970-01-01T00:00:00Z, leap seconds not counted (Unix time).
// Offsets are seconds east of UTC (Berlin in winter: +3600). Civil times use the proleptic
// Gregorian calendar. Instants and civil times are meant to lie within years 1 to 9999; beyond
// +-10^13 s they are clamped, so answers there are not meaningful.
//
// A TimeZone owns its transition table and is immutable once made: every const method is
// thread-safe, and copies may be shared freely. Loading reads one file and does not cache.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dlcc::jobs {

// A wall-clock time. Month 1-12, day 1-31, hour 0-23, minute 0-59, second 0-59.
struct CivilTime {
  int year = 1970;
  int month = 1;
  int day = 1;
  int hour = 0;
  int minute = 0;
  int second = 0;

  friend bool operator==(const CivilTime&, const CivilTime&) = default;
};

// Calendar arithmetic, independent of any zone.
bool IsLeapYear(int64_t year);
int DaysInMonth(int64_t year, int month);  // month 1-12
// Days since 1970-01-01 of a date; out-of-range month or day carry over (month 13 = January of
// the next year, day 0 = the last day of the previous month).
int64_t DaysFromCivil(int64_t year, int month, int day);
// 0 = Sunday ... 6 = Saturday, for days since 1970-01-01.
int DayOfWeek(int64_t days);
// A count of seconds since 1970-01-01T00:00:00 read as a civil time, and back. The inverse
// normalises out-of-range fields by carrying, like mktime.
CivilTime CivilFromSeconds(int64_t seconds);
int64_t SecondsFromCivil(const CivilTime& civil);

// What a local wall-clock time is in a zone.
enum class LocalTimeKind {
  kUnique,    // happens once: first == second
  kGap,       // never happens (clocks jumped over it): first == second == the instant the gap
              // ends, i.e. the transition
  kRepeated,  // happens twice (clocks went back): first < second
};

struct LocalToUtcResult {
  LocalTimeKind kind = LocalTimeKind::kUnique;
  int64_t first = 0;   // UTC seconds
  int64_t second = 0;  // UTC seconds
};

class TimeZone {
 public:
  static constexpr std::string_view kDefaultRoot = "/usr/share/zoneinfo";

  // Reads `root`/`iana_name`, e.g. "Europe/Berlin", "UTC", "Etc/UTC". Refuses names that are not
  // IANA-like ([A-Za-z0-9_+-]+ parts joined by '/', at most 100 characters, so no "..", no
  // leading '/'), missing files and files that are not valid TZif. On failure returns nullopt
  // and, when `why` is not null, sets it to a message naming the rule and the value.
  static std::optional<TimeZone> Load(std::string_view iana_name, std::string* why,
                                      std::string_view root = kDefaultRoot);
  // The same from the bytes of a TZif file (v1, v2, v3 or v4); `name` is only kept for name().
  static std::optional<TimeZone> FromTzif(std::string_view name, std::string_view bytes,
                                          std::string* why);
  // A zone given only by a POSIX TZ string such as "CET-1CEST,M3.5.0,M10.5.0/3" (the form of a
  // TZif footer, including the RFC 8536 extensions: hours up to 167 and negative rule times).
  static std::optional<TimeZone> FromPosixTz(std::string_view tz, std::string* why);

  const std::string& name() const { return name_; }

  // Offset east of UTC, in seconds, in force at `utc_seconds`.
  int UtcOffsetSeconds(int64_t utc_seconds) const;
  // Abbreviation in force at `utc_seconds`, e.g. "CEST", "EST", "+1030".
  std::string Abbreviation(int64_t utc_seconds) const;
  bool IsDst(int64_t utc_seconds) const;
  // The local wall-clock time at `utc_seconds`.
  CivilTime ToCivil(int64_t utc_seconds) const;
  // The instants at which the wall clock shows `local` (fields out of range carry over, as in
  // SecondsFromCivil).
  LocalToUtcResult LocalToUtc(const CivilTime& local) const;

 private:
  struct LocalType {
    int32_t utc_offset = 0;  // seconds east
    bool is_dst = false;
    std::string abbreviation;
  };
  struct Transition {
    int64_t at = 0;  // UTC seconds; the type applies from here on
    int type = 0;    // index into types_
  };
  // A POSIX TZ rule date: day of the year in one of three forms, plus the local time of day
  // (seconds, may be negative or beyond a day) at which the change happens.
  struct RuleDate {
    enum class Form { kJulianNoLeap, kZeroBased, kMonthWeekDay };
    Form form = Form::kMonthWeekDay;
    int day = 0;      // Jn: 1-365; n: 0-365; M: day of week 0-6
    int month = 0;    // M form: 1-12
    int week = 0;     // M form: 1-5, 5 = last
    int time_s = 7200;
  };
  struct Footer {
    int std_type = -1;  // index into types_
    int dst_type = -1;  // -1: no daylight saving time
    RuleDate start;     // DST starts, in standard local time
    RuleDate end;       // DST ends, in daylight local time
  };

  static bool ParsePosixTz(std::string_view tz, std::vector<LocalType>* types, Footer* footer,
                           std::string* why);
  int TypeAt(int64_t utc_seconds) const;
  int FooterTypeAt(int64_t utc_seconds) const;
  // Footer transitions of the years first_year..last_year, ascending; returns how many.
  int FooterTransitions(int64_t first_year, int64_t last_year, Transition* out, int capacity) const;
  // Transitions in (from, to], ascending, at most `capacity`; returns how many were written.
  int TransitionsIn(int64_t from, int64_t to, Transition* out, int capacity) const;

  std::string name_;
  std::vector<LocalType> types_;          // never empty
  std::vector<Transition> transitions_;   // from the file, strictly ascending
  std::optional<Footer> footer_;          // rule for instants after the last transition
};

}  // namespace dlcc::jobs

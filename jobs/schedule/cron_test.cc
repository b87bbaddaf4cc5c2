// Tests of the cron expressions and the zoneinfo reader. The expected instants were worked out by
// hand and checked against the system's tzdata with Python's zoneinfo and an independent Python
// cron matcher (not against this code); the POSIX TZ cases against glibc (`TZ=... date`).
#include "jobs/schedule/cron.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "jobs/schedule/time_zone.h"

namespace dlcc::jobs {
namespace {

TimeZone MustLoad(std::string_view name) {
  std::string why;
  std::optional<TimeZone> zone = TimeZone::Load(name, &why);
  EXPECT_TRUE(zone.has_value()) << why;
  return zone ? *zone : *TimeZone::FromPosixTz("UTC0", nullptr);
}

// "2026-03-29T03:00:00+02:00" or "...Z" to UTC seconds; the test's own input, so it aborts the
// test on a typo.
int64_t ParseRfc3339(const std::string& text) {
  CivilTime c;
  char sign = 'Z';
  int oh = 0, om = 0;
  const int n = std::sscanf(text.c_str(), "%d-%d-%dT%d:%d:%d%c%d:%d", &c.year, &c.month, &c.day,
                            &c.hour, &c.minute, &c.second, &sign, &oh, &om);
  EXPECT_TRUE((n == 7 && sign == 'Z') || (n == 9 && (sign == '+' || sign == '-'))) << text;
  const int offset = (sign == '-' ? -1 : 1) * (oh * 3600 + om * 60);
  return SecondsFromCivil(c) - (sign == 'Z' ? 0 : offset);
}

std::string FormatRfc3339(int64_t utc, const TimeZone& zone) {
  const CivilTime c = zone.ToCivil(utc);
  const int offset = zone.UtcOffsetSeconds(utc);
  char out[64];
  std::snprintf(out, sizeof out, "%04d-%02d-%02dT%02d:%02d:%02d%c%02d:%02d (%s)", c.year, c.month,
                c.day, c.hour, c.minute, c.second, offset < 0 ? '-' : '+', std::abs(offset) / 3600,
                std::abs(offset) / 60 % 60, zone.Abbreviation(utc).c_str());
  return out;
}

struct FireCase {
  const char* expression;
  const char* zone;
  const char* after;
  const char* expected;  // "": nothing fires within five years
};

// clang-format off
const FireCase kFireCases[] = {
    // Syntax: *, numbers, ranges, lists, steps, names.
    {"* * * * *", "UTC", "2026-01-01T00:00:00Z", "2026-01-01T00:01:00Z"},
    {"* * * * *", "UTC", "2026-01-01T00:00:30Z", "2026-01-01T00:01:00Z"},
    {"5 * * * *", "UTC", "2026-05-10T10:05:00Z", "2026-05-10T11:05:00Z"},
    {"0 0 * * *", "Europe/Berlin", "2026-01-15T12:00:00+01:00", "2026-01-16T00:00:00+01:00"},
    {"10-12 8 * * *", "UTC", "2026-02-01T08:12:00Z", "2026-02-02T08:10:00Z"},
    {"0 6,12,18 * * *", "UTC", "2026-02-01T12:00:00Z", "2026-02-01T18:00:00Z"},
    {"*/20 * * * *", "UTC", "2026-02-01T10:41:00Z", "2026-02-01T11:00:00Z"},
    {"0 9-17/4 * * *", "UTC", "2026-02-01T13:00:00Z", "2026-02-01T17:00:00Z"},
    {"50/5 * * * *", "UTC", "2026-02-01T10:56:00Z", "2026-02-01T11:50:00Z"},
    {"0,30-32,*/45 * * * *", "UTC", "2026-02-01T10:32:00Z", "2026-02-01T10:45:00Z"},
    {"0 0 1 JAN,jul *", "UTC", "2026-02-01T00:00:00Z", "2026-07-01T00:00:00Z"},
    {"0 0 1 */3 *", "UTC", "2026-02-01T00:00:00Z", "2026-04-01T00:00:00Z"},
    {"0 0 1 Feb-Jun/2 *", "UTC", "2026-02-01T00:00:00Z", "2026-04-01T00:00:00Z"},
    {"0 9 * * MON-FRI", "Europe/Berlin", "2026-02-06T09:00:00+01:00", "2026-02-09T09:00:00+01:00"},
    {"0 12 * * 7", "UTC", "2026-02-01T12:00:00Z", "2026-02-08T12:00:00Z"},
    {"0 12 * * 0", "UTC", "2026-02-02T00:00:00Z", "2026-02-08T12:00:00Z"},
    {"0 0 * * sat", "UTC", "2026-02-01T00:00:00Z", "2026-02-07T00:00:00Z"},
    {"0 0 * * 5-7", "UTC", "2026-02-02T00:00:00Z", "2026-02-06T00:00:00Z"},
    {"0 8 * * 1/2", "UTC", "2026-02-03T08:00:00Z", "2026-02-04T08:00:00Z"},
    // Day-of-month OR day-of-week when both are restricted; AND when either starts with '*'.
    {"0 0 13 * FRI", "UTC", "2026-02-01T00:00:00Z", "2026-02-06T00:00:00Z"},
    {"0 0 13 * FRI", "UTC", "2026-02-06T00:00:00Z", "2026-02-13T00:00:00Z"},
    {"0 0 13 * FRI", "UTC", "2026-02-13T00:00:00Z", "2026-02-20T00:00:00Z"},
    {"0 0 1 * MON", "UTC", "2026-02-24T00:00:00Z", "2026-03-01T00:00:00Z"},
    {"0 0 15 * MON", "UTC", "2026-02-24T00:00:00Z", "2026-03-02T00:00:00Z"},
    {"0 0 * * MON", "UTC", "2026-02-24T00:00:00Z", "2026-03-02T00:00:00Z"},
    {"0 0 1 * *", "UTC", "2026-02-24T00:00:00Z", "2026-03-01T00:00:00Z"},
    {"0 0 */2 * MON", "UTC", "2026-02-01T00:00:00Z", "2026-02-09T00:00:00Z"},
    // Month ends, year ends, leap years, rare and impossible dates.
    {"0 0 31 * *", "UTC", "2026-04-01T00:00:00Z", "2026-05-31T00:00:00Z"},
    {"0 0 30 * *", "UTC", "2026-01-31T00:00:00Z", "2026-03-30T00:00:00Z"},
    {"59 23 31 12 *", "UTC", "2026-06-01T00:00:00Z", "2026-12-31T23:59:00Z"},
    {"0 0 1 * *", "Europe/Berlin", "2026-12-31T23:59:59+01:00", "2027-01-01T00:00:00+01:00"},
    {"0 0 29 2 *", "UTC", "2026-01-01T00:00:00Z", "2028-02-29T00:00:00Z"},
    {"0 0 29 2 *", "UTC", "2028-02-29T00:00:00Z", "2032-02-29T00:00:00Z"},
    {"0 0 29 2 *", "UTC", "2096-03-01T00:00:00Z", ""},  // 2100 is no leap year
    {"0 0 29 2 MON", "UTC", "2026-01-01T00:00:00Z", "2026-02-02T00:00:00Z"},
    {"0 0 30 2 *", "UTC", "2026-01-01T00:00:00Z", ""},
    {"0 0 31 4,6,9,11 *", "Europe/Berlin", "2026-01-01T00:00:00+01:00", ""},
    {"0 0 1 1 *", "Europe/Berlin", "2026-01-01T00:00:00+01:00", "2027-01-01T00:00:00+01:00"},
    {"15 14 1 * *", "America/New_York", "2026-03-01T14:15:00-05:00", "2026-04-01T14:15:00-04:00"},
    // Europe/Berlin: 2026-03-29 02:00 CET -> 03:00 CEST; 2026-10-25 03:00 CEST -> 02:00 CET.
    {"30 2 * * *", "Europe/Berlin", "2026-03-28T02:30:00+01:00", "2026-03-29T03:00:00+02:00"},
    {"30 2 * * *", "Europe/Berlin", "2026-03-29T03:00:00+02:00", "2026-03-30T02:30:00+02:00"},
    {"30 2 * * *", "Europe/Berlin", "2026-10-24T02:30:00+02:00", "2026-10-25T02:30:00+02:00"},
    {"30 2 * * *", "Europe/Berlin", "2026-10-25T02:30:00+02:00", "2026-10-26T02:30:00+01:00"},
    {"0 * * * *", "Europe/Berlin", "2026-03-29T01:00:00+01:00", "2026-03-29T03:00:00+02:00"},
    {"0 * * * *", "Europe/Berlin", "2026-03-29T03:00:00+02:00", "2026-03-29T04:00:00+02:00"},
    {"0 * * * *", "Europe/Berlin", "2026-10-25T01:00:00+02:00", "2026-10-25T02:00:00+02:00"},
    {"0 * * * *", "Europe/Berlin", "2026-10-25T02:00:00+02:00", "2026-10-25T03:00:00+01:00"},
    {"*/15 * * * *", "Europe/Berlin", "2026-03-29T01:45:00+01:00", "2026-03-29T03:00:00+02:00"},
    {"*/15 * * * *", "Europe/Berlin", "2026-03-29T03:00:00+02:00", "2026-03-29T03:15:00+02:00"},
    {"*/15 * * * *", "Europe/Berlin", "2026-10-25T02:45:00+02:00", "2026-10-25T03:00:00+01:00"},
    {"*/15 * * * *", "Europe/Berlin", "2026-10-25T02:10:00+01:00", "2026-10-25T03:00:00+01:00"},
    {"0 3 * * *", "Europe/Berlin", "2026-10-25T00:00:00+02:00", "2026-10-25T03:00:00+01:00"},
    {"30 2 * * *", "Europe/Berlin", "2090-03-25T02:30:00+01:00", "2090-03-26T03:00:00+02:00"},
    {"30 2 * * *", "Europe/Berlin", "2090-10-29T02:30:00+02:00", "2090-10-30T02:30:00+01:00"},
    // America/New_York: 2026-03-08 02:00 EST -> 03:00 EDT; 2026-11-01 02:00 EDT -> 01:00 EST.
    {"30 2 * * *", "America/New_York", "2026-03-07T02:30:00-05:00", "2026-03-08T03:00:00-04:00"},
    {"30 2 * * *", "America/New_York", "2026-03-08T03:00:00-04:00", "2026-03-09T02:30:00-04:00"},
    {"30 2 * * *", "America/New_York", "2026-10-31T02:30:00-04:00", "2026-11-01T02:30:00-05:00"},
    {"30 1 * * *", "America/New_York", "2026-10-31T01:30:00-04:00", "2026-11-01T01:30:00-04:00"},
    {"30 1 * * *", "America/New_York", "2026-11-01T01:30:00-04:00", "2026-11-02T01:30:00-05:00"},
    {"0 * * * *", "America/New_York", "2026-03-08T01:00:00-05:00", "2026-03-08T03:00:00-04:00"},
    {"0 * * * *", "America/New_York", "2026-11-01T00:00:00-04:00", "2026-11-01T01:00:00-04:00"},
    {"0 * * * *", "America/New_York", "2026-11-01T01:00:00-04:00", "2026-11-01T02:00:00-05:00"},
    {"*/15 * * * *", "America/New_York", "2026-11-01T01:45:00-04:00", "2026-11-01T02:00:00-05:00"},
    {"30 2 * * *", "America/New_York", "2090-03-11T02:30:00-05:00", "2090-03-12T03:00:00-04:00"},
    // Southern hemisphere. Lord Howe: 2026-10-04 02:00 -> 02:30 (+11); 2026-04-05 02:00 -> 01:30.
    {"15 2 * * *", "Australia/Lord_Howe", "2026-10-03T02:15:00+10:30", "2026-10-04T02:30:00+11:00"},
    {"45 1 * * *", "Australia/Lord_Howe", "2026-04-04T01:45:00+11:00", "2026-04-05T01:45:00+11:00"},
    {"45 1 * * *", "Australia/Lord_Howe", "2026-04-05T01:45:00+11:00", "2026-04-06T01:45:00+10:30"},
    {"0,30 * * * *", "Australia/Lord_Howe", "2026-04-05T01:30:00+11:00", "2026-04-05T02:00:00+10:30"},
    {"30 2 * * *", "Australia/Sydney", "2026-10-03T02:30:00+10:00", "2026-10-04T03:00:00+11:00"},
    {"30 2 * * *", "Australia/Sydney", "2026-04-04T02:30:00+11:00", "2026-04-05T02:30:00+11:00"},
};
// clang-format on

TEST(CronNextFire, Table) {
  for (const FireCase& c : kFireCases) {
    SCOPED_TRACE(std::string(c.expression) + " in " + c.zone + " after " + c.after);
    std::string why;
    const std::optional<CronExpression> cron = CronExpression::Parse(c.expression, &why);
    ASSERT_TRUE(cron.has_value()) << why;
    const TimeZone zone = MustLoad(c.zone);
    const std::optional<int64_t> next = cron->NextFireUtc(ParseRfc3339(c.after), zone);
    if (*c.expected == '\0') {
      EXPECT_FALSE(next.has_value()) << FormatRfc3339(*next, zone);
      continue;
    }
    ASSERT_TRUE(next.has_value());
    const int64_t expected = ParseRfc3339(c.expected);
    EXPECT_EQ(*next, expected) << "got " << FormatRfc3339(*next, zone) << ", expected "
                               << FormatRfc3339(expected, zone);
    // The table's offsets are the zone's: the wall-clock text is what the zone shows.
    const std::string text = c.expected;
    const int offset = text.back() == 'Z' ? 0 : ParseRfc3339(text.substr(0, 19) + "Z") - expected;
    EXPECT_EQ(zone.UtcOffsetSeconds(expected), offset);
  }
}

TEST(CronNextFire, EveryHourAcrossBothBerlinTransitionsFiresOncePerExistingHour) {
  const TimeZone berlin = MustLoad("Europe/Berlin");
  const CronExpression hourly = *CronExpression::Parse("0 * * * *", nullptr);
  for (const char* day : {"2026-03-28T23:30:00+01:00", "2026-10-24T23:30:00+02:00"}) {
    int64_t t = ParseRfc3339(day);
    std::vector<int> hours;
    for (int i = 0; i < 24; ++i) {
      const int64_t next = *hourly.NextFireUtc(t, berlin);
      EXPECT_GT(next, t);
      t = next;
      hours.push_back(berlin.ToCivil(t).hour);
    }
    // Spring: no 02:00 (it fires at 03:00 CEST, the end of the gap); autumn: 02:00 CEST only.
    const bool spring = day[5] == '0';
    std::vector<int> expected;
    for (int h = 0; h < 24; ++h) {
      if (h != 2 || !spring) expected.push_back(h);
    }
    if (spring) expected.push_back(0);
    EXPECT_EQ(hours, expected) << day;
  }
}

TEST(CronNextFire, OutOfRangeInstantsGiveNothing) {
  const CronExpression every = *CronExpression::Parse("* * * * *", nullptr);
  const TimeZone utc = MustLoad("UTC");
  EXPECT_FALSE(every.NextFireUtc(INT64_MAX, utc).has_value());
  EXPECT_FALSE(every.NextFireUtc(INT64_MIN, utc).has_value());
  EXPECT_EQ(every.NextFireUtc(-1, utc), 0);
}

struct ErrorCase {
  const char* expression;
  const char* message;
};

TEST(CronParse, ErrorMessagesNameTheFieldAndTheProblem) {
  const ErrorCase cases[] = {
      {"61 * * * *", "minute field: 61 out of range 0-59"},
      {"0 1,,2 * * *", "hour field: empty list item"},
      {"1, * * * *", "minute field: empty list item"},
      {"0 0 * * FUNDAY", "day-of-week field: unknown name \"FUNDAY\""},
      {"0 0 * * * *", "expected 5 fields, got 6"},
      {"* * * *", "expected 5 fields, got 4"},
      {"   ", "expected 5 fields, got 0"},
      {"0 0 1 */0 *", "month field: step must be >= 1, got 0"},
      {"*/61 * * * *", "minute field: step must be <= 60, got 61"},
      {"0 0 20-10 * *", "day-of-month field: range 20-10 is backwards"},
      {"0 0 * * FRI-MON", "day-of-week field: range FRI-MON is backwards"},
      {"0 24 * * *", "hour field: 24 out of range 0-23"},
      {"0 0 0 * *", "day-of-month field: 0 out of range 1-31"},
      {"0 0 32 * *", "day-of-month field: 32 out of range 1-31"},
      {"0 0 * 13 *", "month field: 13 out of range 1-12"},
      {"0 0 * * 8", "day-of-week field: 8 out of range 0-7"},
      // Regression (issue 9, found by fuzz_cron): "7/2" matched no day and printed back as an
      // empty field, which did not parse.
      {"0-59/7 * */3 */1 7/2", "day-of-week field: \"7/2\" matches no value (it starts after 6)"},
      {"0 0 * * SAT,7/3", "day-of-week field: \"7/3\" matches no value (it starts after 6)"},
      {"0 0 * JANUARY *", "month field: unknown name \"JANUARY\""},
      {"abc * * * *", "minute field: \"abc\" is not a number"},
      {"1-2-3 * * * *", "minute field: \"2-3\" is not a number"},
      {"*/x * * * *", "minute field: step \"x\" is not a number"},
      {"*/ * * * *", "minute field: missing step after \"/\" in \"*/\""},
      {"-5 * * * *", "minute field: missing value in \"-5\""},
      {"*-5 * * * *", "minute field: unexpected \"-5\" after \"*\""},
      {"99999999999 * * * *", "minute field: 99999999999 out of range 0-59"},
      {"0 0 ? * *", "day-of-month field: \"?\" is not a number"},
  };
  for (const ErrorCase& c : cases) {
    std::string why;
    EXPECT_FALSE(CronExpression::Parse(c.expression, &why).has_value()) << c.expression;
    EXPECT_EQ(why, c.message) << c.expression;
  }
  EXPECT_FALSE(CronExpression::Parse("nonsense", nullptr).has_value());
}

TEST(CronParse, ToStringNormalisesAndRoundTrips) {
  const std::pair<const char*, const char*> cases[] = {
      {"* * * * *", "* * * * *"},
      {"0-59/15 9-17 * * MON-FRI", "*/15 9-17 * * 1-5"},
      {"0,30 0 1,15 * *", "0,30 0 1,15 * *"},
      {"5/15 0 1 1 0-7", "5-50/15 0 1 1 0-6"},
      {"59 23 31 DEC sun", "59 23 31 12 0"},
      {"*/2,5 */6 */2,6 jan-mar,dec 1/2", "*/2,5 */6 */2,6 1-3,12 1-5/2"},
      {"  0\t0   */31 * *  ", "0 0 */31 * *"},
      {"0 0 1-31 * 1", "0 0 1-31 * 1"},
  };
  for (const auto& [text, normalised] : cases) {
    const std::optional<CronExpression> cron = CronExpression::Parse(text, nullptr);
    ASSERT_TRUE(cron.has_value()) << text;
    EXPECT_EQ(cron->ToString(), normalised) << text;
    const std::optional<CronExpression> again = CronExpression::Parse(cron->ToString(), nullptr);
    ASSERT_TRUE(again.has_value()) << normalised;
    EXPECT_EQ(*again, *cron) << text;
  }
}

TEST(Calendar, KnownDates) {
  EXPECT_EQ(DaysFromCivil(1970, 1, 1), 0);
  EXPECT_EQ(DaysFromCivil(2000, 3, 1), 11017);
  EXPECT_EQ(DaysFromCivil(2026, 13, 1), DaysFromCivil(2027, 1, 1));
  EXPECT_EQ(DaysFromCivil(2028, 3, 0), DaysFromCivil(2028, 2, 29));
  EXPECT_EQ(DayOfWeek(0), 4);                              // Thursday
  EXPECT_EQ(DayOfWeek(DaysFromCivil(2026, 3, 29)), 0);     // Sunday
  EXPECT_EQ(DayOfWeek(-1), 3);
  EXPECT_EQ(CivilFromSeconds(-1), (CivilTime{1969, 12, 31, 23, 59, 59}));
  EXPECT_EQ(CivilFromSeconds(951782400), (CivilTime{2000, 2, 29, 0, 0, 0}));
  EXPECT_EQ(SecondsFromCivil({2026, 1, 1, 24, 0, 0}), SecondsFromCivil({2026, 1, 2, 0, 0, 0}));
  EXPECT_TRUE(IsLeapYear(2000));
  EXPECT_FALSE(IsLeapYear(2100));
  EXPECT_EQ(DaysInMonth(2028, 2), 29);
}

struct OffsetCase {
  const char* zone;
  int64_t utc;
  int offset;
  const char* abbreviation;
};

TEST(TimeZone, OffsetsAndAbbreviationsAtKnownInstants) {
  // Instants from Python's zoneinfo over the same tzdata.
  const OffsetCase cases[] = {
      {"Europe/Berlin", 1768478400, 3600, "CET"},     // 2026-01-15T12:00Z
      {"Europe/Berlin", 1782907200, 7200, "CEST"},    // 2026-07-01T12:00Z
      {"Europe/Berlin", 1774745999, 3600, "CET"},     // a second before spring forward
      {"Europe/Berlin", 1774746000, 7200, "CEST"},
      {"Europe/Berlin", 1792889999, 7200, "CEST"},    // a second before fall back
      {"Europe/Berlin", 1792890000, 3600, "CET"},
      {"Europe/Berlin", -2524521600, 3208, "LMT"},    // 1890, before the first transition
      {"Europe/Berlin", 3794173199, 3600, "CET"},     // 2090, from the footer rule
      {"Europe/Berlin", 3794173200, 7200, "CEST"},
      {"Europe/Berlin", 3812921999, 7200, "CEST"},
      {"Europe/Berlin", 3812922000, 3600, "CET"},
      {"America/New_York", 0, -18000, "EST"},
      {"America/New_York", 1768478400, -18000, "EST"},
      {"America/New_York", 1782907200, -14400, "EDT"},
      {"America/New_York", 1772953199, -18000, "EST"},
      {"America/New_York", 1772953200, -14400, "EDT"},
      {"America/New_York", 1793512799, -14400, "EDT"},
      {"America/New_York", 1793512800, -18000, "EST"},
      {"America/New_York", 3792985200, -14400, "EDT"},  // 2090-03-12T07:00Z
      {"America/New_York", 3813544800, -18000, "EST"},  // 2090-11-05T06:00Z
      {"Australia/Lord_Howe", 1775314799, 39600, "+11"},
      {"Australia/Lord_Howe", 1775314800, 37800, "+1030"},
      {"Australia/Lord_Howe", 1791041400, 39600, "+11"},
      {"UTC", 1782907200, 0, "UTC"},
      {"UTC", 3794173200, 0, "UTC"},
      {"Etc/UTC", -2524521600, 0, "UTC"},
      {"Etc/UTC", 4102444800, 0, "UTC"},  // 2100-01-01
  };
  for (const OffsetCase& c : cases) {
    const TimeZone zone = MustLoad(c.zone);
    EXPECT_EQ(zone.UtcOffsetSeconds(c.utc), c.offset) << c.zone << " " << c.utc;
    EXPECT_EQ(zone.Abbreviation(c.utc), c.abbreviation) << c.zone << " " << c.utc;
  }
  const TimeZone berlin = MustLoad("Europe/Berlin");
  EXPECT_EQ(berlin.name(), "Europe/Berlin");
  EXPECT_TRUE(berlin.IsDst(1782907200));
  EXPECT_EQ(berlin.ToCivil(1792890000), (CivilTime{2026, 10, 25, 2, 0, 0}));
}

TEST(TimeZone, LocalToUtcTellsUniqueGapAndRepeated) {
  const TimeZone berlin = MustLoad("Europe/Berlin");
  LocalToUtcResult r = berlin.LocalToUtc({2026, 6, 1, 12, 0, 0});
  EXPECT_EQ(r.kind, LocalTimeKind::kUnique);
  EXPECT_EQ(r.first, ParseRfc3339("2026-06-01T10:00:00Z"));
  EXPECT_EQ(r.second, r.first);
  r = berlin.LocalToUtc({2026, 3, 29, 2, 30, 0});
  EXPECT_EQ(r.kind, LocalTimeKind::kGap);
  EXPECT_EQ(r.first, 1774746000);
  r = berlin.LocalToUtc({2026, 10, 25, 2, 30, 0});
  EXPECT_EQ(r.kind, LocalTimeKind::kRepeated);
  EXPECT_EQ(r.first, ParseRfc3339("2026-10-25T00:30:00Z"));
  EXPECT_EQ(r.second, ParseRfc3339("2026-10-25T01:30:00Z"));
  r = berlin.LocalToUtc({2090, 3, 26, 2, 0, 0});  // footer
  EXPECT_EQ(r.kind, LocalTimeKind::kGap);
  EXPECT_EQ(r.first, 3794173200);
  r = MustLoad("Australia/Lord_Howe").LocalToUtc({2026, 4, 5, 1, 45, 0});
  EXPECT_EQ(r.kind, LocalTimeKind::kRepeated);
  EXPECT_EQ(r.second - r.first, 1800);
}

TEST(TimeZone, RefusesNamesThatAreNotIanaLike) {
  for (const std::string& name : std::vector<std::string>{"../etc/passwd", "/etc/passwd", "Europe/../../etc/passwd", "Europe//Berlin", "Europe/",
        "Europe/Berlin ", "zone.tab", "", std::string(101, 'A')}) {
    std::string why;
    EXPECT_FALSE(TimeZone::Load(name, &why).has_value()) << name;
    EXPECT_NE(why.find("is not IANA-like"), std::string::npos) << why;
  }
  std::string why;
  TimeZone::Load("../etc/passwd", &why);
  EXPECT_EQ(why, "time zone name \"../etc/passwd\" is not IANA-like: must not contain \"..\"");
}

TEST(TimeZone, RefusesUnknownZonesDirectoriesAndNonTzifFiles) {
  std::string why;
  EXPECT_FALSE(TimeZone::Load("Mars/Olympus", &why).has_value());
  EXPECT_EQ(why, "unknown time zone \"Mars/Olympus\": no file /usr/share/zoneinfo/Mars/Olympus");
  EXPECT_FALSE(TimeZone::Load("America", &why).has_value());
  EXPECT_EQ(why, "unknown time zone \"America\": /usr/share/zoneinfo/America is not a file");

  const std::filesystem::path root = std::filesystem::path(testing::TempDir()) / "zoneinfo_test";
  std::filesystem::create_directories(root / "Fake");
  std::ofstream(root / "Fake" / "Text") << "not a zone file at all, though long enough to hold a "
                                           "TZif header";
  EXPECT_FALSE(TimeZone::Load("Fake/Text", &why, root.string()).has_value());
  EXPECT_NE(why.find("not a TZif file"), std::string::npos) << why;
  std::filesystem::copy_file("/usr/share/zoneinfo/Europe/Berlin", root / "Fake" / "Copy",
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_TRUE(TimeZone::Load("Fake/Copy", &why, root.string()).has_value()) << why;
  std::ifstream in("/usr/share/zoneinfo/Europe/Berlin", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_FALSE(TimeZone::FromTzif("cut", bytes.substr(0, 300), &why).has_value());
  EXPECT_NE(why.find("truncated"), std::string::npos) << why;
  std::filesystem::remove_all(root);
}

// Minimal TZif writer for version 1 and "slim" version 2 files.
void Put32(std::string* out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<char>(v >> shift));
}
void Put64(std::string* out, uint64_t v) {
  Put32(out, static_cast<uint32_t>(v >> 32));
  Put32(out, static_cast<uint32_t>(v));
}
std::string TzifHeader(char version, uint32_t timecnt, uint32_t typecnt, uint32_t charcnt) {
  std::string out = "TZif";
  out.push_back(version);
  out.append(15, '\0');
  for (uint32_t count : {0u, 0u, 0u, timecnt, typecnt, charcnt}) Put32(&out, count);
  return out;
}

TEST(TimeZone, ReadsVersion1AndSlimVersion2Files) {
  // v1: AAA (+1 h) until 1e9, BBB (+2 h, DST) until 2e9, then AAA; no footer.
  std::string v1 = TzifHeader(0, 2, 2, 8);
  Put32(&v1, 1000000000);
  Put32(&v1, 2000000000);
  v1 += std::string("\x01\x00", 2);
  Put32(&v1, 3600);
  v1 += std::string("\x00\x00", 2);
  Put32(&v1, 7200);
  v1 += std::string("\x01\x04", 2);
  v1 += std::string("AAA\0BBB\0", 8);
  std::string why;
  const std::optional<TimeZone> old = TimeZone::FromTzif("v1", v1, &why);
  ASSERT_TRUE(old.has_value()) << why;
  EXPECT_EQ(old->UtcOffsetSeconds(999999999), 3600);
  EXPECT_EQ(old->Abbreviation(1000000000), "BBB");
  EXPECT_EQ(old->UtcOffsetSeconds(2000000000), 3600);
  EXPECT_EQ(old->UtcOffsetSeconds(4000000000), 3600);

  // Slim v2: one transition to CET in 1980, then only the footer rule.
  std::string slim = TzifHeader('2', 0, 1, 1);
  slim += std::string("\0\0\0\0\0\0\0", 7);
  slim += TzifHeader('2', 1, 1, 4);
  Put64(&slim, 315532800);
  slim.push_back('\0');
  Put32(&slim, 3600);
  slim += std::string("\x00\x00", 2);
  slim += std::string("CET\0", 4);
  slim += "\nCET-1CEST,M3.5.0,M10.5.0/3\n";
  const std::optional<TimeZone> zone = TimeZone::FromTzif("slim", slim, &why);
  ASSERT_TRUE(zone.has_value()) << why;
  const TimeZone berlin = MustLoad("Europe/Berlin");
  for (int64_t t = ParseRfc3339("1997-01-01T00:00:00Z"); t < 4102444800; t += 3 * 3600 + 17) {
    ASSERT_EQ(zone->UtcOffsetSeconds(t), berlin.UtcOffsetSeconds(t)) << t;
    ASSERT_EQ(zone->Abbreviation(t), berlin.Abbreviation(t)) << t;
  }
}

TEST(TimeZone, FooterRulesAgreeWithTheFullFiles) {
  const std::pair<const char*, const char*> cases[] = {
      {"CET-1CEST,M3.5.0,M10.5.0/3", "Europe/Berlin"},
      {"EST5EDT,M3.2.0,M11.1.0", "America/New_York"},
      {"<+1030>-10:30<+11>-11,M10.1.0,M4.1.0", "Australia/Lord_Howe"},
      {"UTC0", "UTC"},
  };
  for (const auto& [tz, name] : cases) {
    std::string why;
    const std::optional<TimeZone> rule = TimeZone::FromPosixTz(tz, &why);
    ASSERT_TRUE(rule.has_value()) << why;
    const TimeZone file = MustLoad(name);
    for (int64_t t = ParseRfc3339("2009-01-01T00:00:00Z"); t < ParseRfc3339("2037-12-31T00:00:00Z");
         t += 3600 + 7) {
      ASSERT_EQ(rule->UtcOffsetSeconds(t), file.UtcOffsetSeconds(t)) << tz << " " << t;
      ASSERT_EQ(rule->Abbreviation(t), file.Abbreviation(t)) << tz << " " << t;
    }
  }
}

struct RuleCase {
  const char* tz;
  int64_t transition;  // UTC seconds, from glibc
  int before;          // offset a second earlier
  int after;
};

TEST(TimeZone, PosixRuleForms) {
  const RuleCase cases[] = {
      {"AAA0BBB-1,J60/0,J300/0", 1835481600, 0, 3600},   // J60 = March 1, even in 2028
      {"AAA0BBB-1,J60/0,J300/0", 1856214000, 3600, 0},
      {"AAA0BBB-1,59/0,300/0", 1835395200, 0, 3600},     // zero-based 59 = Feb 29 in 2028
      {"AAA0BBB-1,59/0,300/0", 1803859200, 0, 3600},     // and March 1 in 2027
      {"AAA0BBB-1,59/0,300/0", 1824678000, 3600, 0},
      {"AAA0BBB-1,M3.5.0/50,M10.5.0/-3", 1806372000, 0, 3600},
      {"AAA0BBB-1,M3.5.0/50,M10.5.0/-3", 1824926400, 3600, 0},
      {"AAA0BBB-1,M3.5.0/167,M10.5.0/-3", 1806793200, 0, 3600},
      {"<-02>2<-01>,M3.5.0/-1,M10.5.0/0", 1806195600, -7200, -3600},
      {"<-02>2<-01>,M3.5.0/-1,M10.5.0/0", 1824944400, -3600, -7200},
      {"IST-2IDT,M3.4.4/26,M10.5.0", 1837468800, 7200, 10800},
      {"IST-2IDT,M3.4.4/26,M10.5.0", 1856386800, 10800, 7200},
      {"EST5EDT", 1836457200, -18000, -14400},  // no rule: the US one
  };
  for (const RuleCase& c : cases) {
    std::string why;
    const std::optional<TimeZone> zone = TimeZone::FromPosixTz(c.tz, &why);
    ASSERT_TRUE(zone.has_value()) << c.tz << ": " << why;
    EXPECT_EQ(zone->UtcOffsetSeconds(c.transition - 1), c.before) << c.tz;
    EXPECT_EQ(zone->UtcOffsetSeconds(c.transition), c.after) << c.tz;
  }
  // DST all year (RFC 8536 3.3.1): never standard time, not even at the turn of a year.
  const TimeZone always = *TimeZone::FromPosixTz("EST5EDT,0/0,J365/25", nullptr);
  for (int year = 2020; year < 2100; year += 7) {
    const int64_t new_year = SecondsFromCivil({year, 1, 1, 5, 0, 0});
    for (int64_t t = new_year - 7200; t <= new_year + 7200; t += 600) {
      EXPECT_EQ(always.UtcOffsetSeconds(t), -14400) << t;
    }
  }
  EXPECT_EQ(TimeZone::FromPosixTz("<+0530>-5:30", nullptr)->UtcOffsetSeconds(0), 19800);
  for (const char* bad : {"", "U0", "CET", "CET-1CEST,M3.5.0", "CET-1CEST,M13.5.0,M10.5.0",
                          "CET-1CEST,M3.5.0,M10.5.0/168", "CET-25", "<+1>1"}) {
    std::string why;
    EXPECT_FALSE(TimeZone::FromPosixTz(bad, &why).has_value()) << bad;
    EXPECT_NE(why.find("TZ string"), std::string::npos) << why;
  }
}

// Brute-force oracle for NextFireUtc, using only UtcOffsetSeconds and Matches: the minute u
// fires iff some matching wall-clock minute lies after every wall time shown before u and at or
// before the wall time at u. That covers gaps (the skipped minutes fire at the gap's end) and
// repeats (minutes shown again fire nothing). Offsets here are whole minutes. `first`: the first
// minute after the instant searched from; `shown`: the latest wall time shown before `first`.
std::optional<int64_t> BruteNextFire(const CronExpression& cron, const TimeZone& zone,
                                     int64_t first, int64_t shown, int64_t window) {
  auto wall = [&](int64_t u) { return u + zone.UtcOffsetSeconds(u); };
  for (int64_t u = first; u <= first + window; u += 60) {
    const int64_t w = wall(u);
    for (int64_t m = std::max(shown + 60, w - 3 * 3600); m <= w; m += 60) {
      if (cron.Matches(CivilFromSeconds(m))) return u;
    }
    shown = std::max(shown, w);
  }
  return std::nullopt;
}

TEST(CronNextFire, PropertyAgreesWithBruteForce) {
  const TimeZone zones[] = {MustLoad("Europe/Berlin"), MustLoad("America/New_York"),
                            MustLoad("Australia/Lord_Howe")};
  const char* expressions[] = {"*/7 * * * *", "0 * * * *", "30 2 * * *", "*/20 1-3 * * *",
                               "45 1 * * 0", "0,30 2 1,15 * SUN"};
  // Transitions to crowd instants around (2026 and, from the footer rules, 2090).
  const int64_t transitions[] = {1774746000, 1792890000, 1772953200, 1793512800, 1775314800,
                                 1791041400, 3794173200, 3812922000, 3792985200, 3813544800};
  constexpr int64_t kWindow = 16 * 86400;
  std::mt19937_64 random(20260329);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    int64_t after;
    if (i % 2 == 0) {
      after = transitions[random() % std::size(transitions)] +
              static_cast<int64_t>(random() % (6 * 86400)) - 3 * 86400;
    } else {
      after = 946684800 + static_cast<int64_t>(random() % (100ull * 365 * 86400));
    }
    if (i % 3 == 0) after -= after % 60;  // on a minute boundary half as often
    const TimeZone& zone = zones[i % std::size(zones)];
    const int64_t first = (after / 60 + 1) * 60;
    int64_t shown = INT64_MIN;
    for (int64_t u = first - 2 * 86400; u < first; u += 60) {
      shown = std::max(shown, u + zone.UtcOffsetSeconds(u));
    }
    for (const char* text : expressions) {
      const CronExpression cron = *CronExpression::Parse(text, nullptr);
      const std::optional<int64_t> next = cron.NextFireUtc(after, zone);
      ASSERT_TRUE(next.has_value()) << text;
      ASSERT_GT(*next, after) << text;
      const std::optional<int64_t> brute = BruteNextFire(cron, zone, first, shown, kWindow);
      if (brute) {
        ASSERT_EQ(*next, *brute) << text << " in " << zone.name() << " after "
                                 << FormatRfc3339(after, zone) << ": got "
                                 << FormatRfc3339(*next, zone) << ", brute force "
                                 << FormatRfc3339(*brute, zone);
        ++checked;
      } else {
        ASSERT_GT(*next, after + kWindow) << text;
      }
    }
  }
  EXPECT_EQ(checked, 2000 * static_cast<int>(std::size(expressions)));
}

}  // namespace
}  // namespace dlcc::jobs

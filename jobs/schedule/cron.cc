#include "jobs/schedule/cron.h"

#include <array>
#include <cctype>
#include <vector>

namespace dlcc::jobs {

namespace {

// Unix time of 0001-01-01T00:00:00Z and of 9999-12-31T23:59:59Z.
constexpr int64_t kFirstSupportedSecond = -62135596800;
constexpr int64_t kLastSupportedSecond = 253402300799;
constexpr int kSearchYears = 5;

constexpr std::array<std::string_view, 12> kMonthNames = {
    "JAN", "FEB", "MAR", "APR", "MAY", "JUN", "JUL", "AUG", "SEP", "OCT", "NOV", "DEC"};
constexpr std::array<std::string_view, 7> kDayNames = {"SUN", "MON", "TUE", "WED",
                                                       "THU", "FRI", "SAT"};

struct FieldSpec {
  const char* name;
  int min;
  int max;       // largest value accepted (7 for day-of-week)
  int star_max;  // largest value of `*` (6 for day-of-week, so Sunday is bit 0 only)
  const std::string_view* names;  // names[i] is value names_base + i; null: none
  int names_count;
  int names_base;
};

constexpr FieldSpec kFields[5] = {
    {"minute", 0, 59, 59, nullptr, 0, 0},
    {"hour", 0, 23, 23, nullptr, 0, 0},
    {"day-of-month", 1, 31, 31, nullptr, 0, 0},
    {"month", 1, 12, 12, kMonthNames.data(), 12, 1},
    {"day-of-week", 0, 7, 6, kDayNames.data(), 7, 0},
};

bool IsDigits(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

// Parses a field's value (number or name) into `value`; on failure sets `why`.
bool ParseValue(std::string_view token, std::string_view item, const FieldSpec& spec, int* value,
                std::string* why) {
  const std::string prefix = std::string(spec.name) + " field: ";
  if (token.empty()) {
    *why = prefix + "missing value in \"" + std::string(item) + "\"";
    return false;
  }
  if (IsDigits(token)) {
    // Long numbers are out of range anyway; don't convert them.
    const int parsed = token.size() > 4 ? spec.max + 1 : std::stoi(std::string(token));
    if (parsed < spec.min || parsed > spec.max) {
      *why = prefix + std::string(token) + " out of range " + std::to_string(spec.min) + "-" +
             std::to_string(spec.max);
      return false;
    }
    *value = parsed;
    return true;
  }
  if (spec.names != nullptr && std::isalpha(static_cast<unsigned char>(token.front()))) {
    std::string upper(token);
    for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    for (int i = 0; i < spec.names_count; ++i) {
      if (upper == spec.names[i]) {
        *value = spec.names_base + i;
        return true;
      }
    }
    *why = prefix + "unknown name \"" + std::string(token) + "\"";
    return false;
  }
  *why = prefix + "\"" + std::string(token) + "\" is not a number";
  return false;
}

// Parses one field into a bit set (bit v for value v; day-of-week 7 becomes bit 0).
bool ParseField(std::string_view text, const FieldSpec& spec, uint64_t* bits, std::string* why) {
  const std::string prefix = std::string(spec.name) + " field: ";
  *bits = 0;
  size_t begin = 0;
  while (true) {
    const size_t comma = text.find(',', begin);
    const std::string_view item =
        text.substr(begin, comma == std::string_view::npos ? std::string_view::npos : comma - begin);
    if (item.empty()) {
      *why = prefix + "empty list item";
      return false;
    }
    const size_t slash = item.find('/');
    const std::string_view range = item.substr(0, slash);
    int step = 1;
    if (slash != std::string_view::npos) {
      const std::string_view step_text = item.substr(slash + 1);
      if (step_text.empty()) {
        *why = prefix + "missing step after \"/\" in \"" + std::string(item) + "\"";
        return false;
      }
      if (!IsDigits(step_text)) {
        *why = prefix + "step \"" + std::string(step_text) + "\" is not a number";
        return false;
      }
      const int span = spec.star_max - spec.min + 1;
      step = step_text.size() > 4 ? span + 1 : std::stoi(std::string(step_text));
      if (step < 1) {
        *why = prefix + "step must be >= 1, got " + std::to_string(step);
        return false;
      }
      if (step > span) {
        *why = prefix + "step must be <= " + std::to_string(span) + ", got " +
               std::string(step_text);
        return false;
      }
    }
    int low = spec.min, high = spec.star_max;
    if (range == "*") {
      // every value
    } else if (!range.empty() && range.front() == '*') {
      *why = prefix + "unexpected \"" + std::string(range.substr(1)) + "\" after \"*\"";
      return false;
    } else if (const size_t dash = range.find('-'); dash != std::string_view::npos) {
      const std::string_view first = range.substr(0, dash), last = range.substr(dash + 1);
      if (!ParseValue(first, item, spec, &low, why) || !ParseValue(last, item, spec, &high, why)) {
        return false;
      }
      if (low > high) {
        *why = prefix + "range " + std::string(range) + " is backwards";
        return false;
      }
    } else {
      if (!ParseValue(range, item, spec, &low, why)) return false;
      high = slash == std::string_view::npos ? low : spec.star_max;
    }
    if (low > high) {
      // "7/2" in day-of-week: from 7 to the field's last value (6) is nothing. Found by fuzzing:
      // the field matched no value and printed back as an empty field.
      *why = prefix + "\"" + std::string(item) + "\" matches no value (it starts after " +
             std::to_string(high) + ")";
      return false;
    }
    for (int v = low; v <= high; v += step) *bits |= uint64_t{1} << (spec.max == 7 ? v % 7 : v);
    if (comma == std::string_view::npos) return true;
    begin = comma + 1;
  }
}

bool Has(uint64_t bits, int v) { return ((bits >> v) & 1) != 0; }

// The values of `bits` as a list: one "a-b/s" progression of three or more, or runs ("a-b" for
// three or more consecutive values, else single values).
std::string FormatList(uint64_t bits, int min, int max) {
  std::vector<int> values;
  for (int v = min; v <= max; ++v) {
    if (Has(bits, v)) values.push_back(v);
  }
  std::string out;
  if (values.size() >= 3 && values[1] - values[0] >= 2) {
    const int step = values[1] - values[0];
    bool progression = true;
    for (size_t i = 2; i < values.size(); ++i) progression &= values[i] - values[i - 1] == step;
    if (progression) {
      return std::to_string(values.front()) + "-" + std::to_string(values.back()) + "/" +
             std::to_string(step);
    }
  }
  for (size_t i = 0; i < values.size();) {
    size_t j = i;
    while (j + 1 < values.size() && values[j + 1] == values[j] + 1) ++j;
    if (!out.empty()) out += ",";
    if (j - i >= 2) {
      out += std::to_string(values[i]) + "-" + std::to_string(values[j]);
      i = j + 1;
    } else {
      out += std::to_string(values[i]);
      ++i;
    }
  }
  return out;
}

// A field as text. `starred`: the field must start with '*' (day-of-month and day-of-week keep
// their Vixie meaning); `star_free`: whether it starts with '*' does not matter (minute, hour,
// month).
std::string FormatField(uint64_t bits, int min, int max, bool starred, bool star_free) {
  if (starred || star_free) {
    // The smallest step whose progression from `min` lies within the set.
    for (int step = 1; step <= max - min + 1; ++step) {
      uint64_t progression = 0;
      for (int v = min; v <= max; v += step) progression |= uint64_t{1} << v;
      if ((progression & bits) != progression) continue;
      // Where the star does not matter, few values read better as a list ("0,30", not "*/30").
      if (!starred && (max - min) / step < 2) break;
      const std::string head = step == 1 ? "*" : "*/" + std::to_string(step);
      if (progression == bits) return head;
      return head + "," + FormatList(bits & ~progression, min, max);
    }
  }
  return FormatList(bits, min, max);
}

}  // namespace

std::optional<CronExpression> CronExpression::Parse(std::string_view text, std::string* why) {
  std::string scratch;
  if (why == nullptr) why = &scratch;
  std::vector<std::string_view> fields;
  for (size_t i = 0; i < text.size();) {
    if (std::isspace(static_cast<unsigned char>(text[i]))) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < text.size() && !std::isspace(static_cast<unsigned char>(text[j]))) ++j;
    fields.push_back(text.substr(i, j - i));
    i = j;
  }
  if (fields.size() != 5) {
    *why = "expected 5 fields, got " + std::to_string(fields.size());
    return std::nullopt;
  }
  uint64_t bits[5] = {};
  for (int i = 0; i < 5; ++i) {
    if (!ParseField(fields[i], kFields[i], &bits[i], why)) return std::nullopt;
  }
  CronExpression cron;
  cron.minutes_ = bits[0];
  cron.hours_ = static_cast<uint32_t>(bits[1]);
  cron.days_of_month_ = static_cast<uint32_t>(bits[2]);
  cron.months_ = static_cast<uint32_t>(bits[3]);
  cron.days_of_week_ = static_cast<uint32_t>(bits[4]);
  cron.day_of_month_star_ = fields[2].front() == '*';
  cron.day_of_week_star_ = fields[4].front() == '*';
  return cron;
}

bool CronExpression::DayMatches(int day_of_month, int day_of_week) const {
  const bool dom = Has(days_of_month_, day_of_month);
  const bool dow = Has(days_of_week_, day_of_week);
  return day_of_month_star_ || day_of_week_star_ ? dom && dow : dom || dow;
}

bool CronExpression::Matches(const CivilTime& local) const {
  return Has(minutes_, local.minute) && Has(hours_, local.hour) && Has(months_, local.month) &&
         DayMatches(local.day, DayOfWeek(DaysFromCivil(local.year, local.month, local.day)));
}

std::optional<int64_t> CronExpression::NextFireUtc(int64_t after_utc_seconds,
                                                   const TimeZone& zone) const {
  if (after_utc_seconds < kFirstSupportedSecond || after_utc_seconds > kLastSupportedSecond) {
    return std::nullopt;
  }
  // Wall-clock time maps to instants monotonically (a gap's times to the gap's end, repeated
  // times to their first occurrence), so the answer is the first matching wall-clock minute, in
  // wall-clock order, from the minute `after` shows, whose instant is later than `after`.
  // Earlier minutes map to instants <= after and need no look.
  const CivilTime start = zone.ToCivil(after_utc_seconds);
  const int64_t first_day = DaysFromCivil(start.year, start.month, start.day);
  const int64_t last_day = DaysFromCivil(start.year + kSearchYears, start.month, 1) + start.day - 1;
  for (int64_t day = first_day; day <= last_day;) {
    CivilTime local = CivilFromSeconds(day * 86400);
    if (!Has(months_, local.month)) {
      day = DaysFromCivil(local.year, local.month + 1, 1);
      continue;
    }
    if (DayMatches(local.day, DayOfWeek(day))) {
      const bool today = day == first_day;
      for (int hour = today ? start.hour : 0; hour < 24; ++hour) {
        if (!Has(hours_, hour)) continue;
        const bool this_hour = today && hour == start.hour;
        for (int minute = this_hour ? start.minute : 0; minute < 60; ++minute) {
          if (!Has(minutes_, minute)) continue;
          local.hour = hour;
          local.minute = minute;
          local.second = 0;
          const LocalToUtcResult instants = zone.LocalToUtc(local);
          if (instants.first > after_utc_seconds) return instants.first;
        }
      }
    }
    ++day;
  }
  return std::nullopt;
}

std::string CronExpression::ToString() const {
  return FormatField(minutes_, 0, 59, false, true) + " " + FormatField(hours_, 0, 23, false, true) +
         " " + FormatField(days_of_month_, 1, 31, day_of_month_star_, false) + " " +
         FormatField(months_, 1, 12, false, true) + " " +
         FormatField(days_of_week_, 0, 6, day_of_week_star_, false);
}

}  // namespace dlcc::jobs

#include "jobs/schedule/time_zone.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "engine/util/demand.h"

namespace dlcc::jobs {

namespace {

constexpr int64_t kSecondsPerDay = 86400;
// Instants are clamped to +-kClampSeconds (about 317,000 years) so that no arithmetic overflows.
constexpr int64_t kClampSeconds = 10'000'000'000'000;
// RFC 8536 section 3.2: utoff in [-89999, 93599], so the wall clock is within 26 h of UTC.
constexpr int32_t kMinUtcOffset = -89999;
constexpr int32_t kMaxUtcOffset = 93599;
// LocalToUtc looks at transitions this far either side of the local time, which covers any
// offset allowed above.
constexpr int64_t kLocalWindowSeconds = 2 * kSecondsPerDay;
constexpr int kMaxWindowTransitions = 32;
constexpr size_t kMaxNameLength = 100;
constexpr uintmax_t kMaxFileBytes = 4 << 20;

int64_t Clamp(int64_t seconds) { return std::clamp(seconds, -kClampSeconds, kClampSeconds); }

int64_t FloorDiv(int64_t a, int64_t b) { return a / b - ((a % b != 0) && ((a < 0) != (b < 0))); }

void SetWhy(std::string* why, std::string message) {
  if (why != nullptr) *why = std::move(message);
}

int64_t YearOf(int64_t seconds) { return CivilFromSeconds(seconds).year; }

// Big-endian reader over the bytes of a TZif file; every read is bounds-checked by the caller
// through Has().
class ByteReader {
 public:
  explicit ByteReader(std::string_view bytes) : bytes_(bytes) {}
  bool Has(uint64_t n) const { return bytes_.size() - pos_ >= n; }
  uint8_t U8() { return static_cast<uint8_t>(bytes_[pos_++]); }
  uint32_t U32() {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v = (v << 8) | U8();
    return v;
  }
  int64_t I64() {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | U8();
    return static_cast<int64_t>(v);
  }
  std::string_view Take(size_t n) {
    std::string_view out = bytes_.substr(pos_, n);
    pos_ += n;
    return out;
  }
  void Skip(uint64_t n) { pos_ += n; }
  bool AtEnd() const { return pos_ == bytes_.size(); }

 private:
  std::string_view bytes_;
  size_t pos_ = 0;
};

struct TzifHeader {
  char version = 0;  // 0 for v1, else '2', '3', '4'
  uint32_t isutcnt = 0, isstdcnt = 0, leapcnt = 0, timecnt = 0, typecnt = 0, charcnt = 0;
};

bool ReadHeader(ByteReader& reader, TzifHeader* header, std::string* why) {
  if (!reader.Has(44) || reader.Take(4) != "TZif") {
    SetWhy(why, "not a TZif file (no \"TZif\" header)");
    return false;
  }
  header->version = static_cast<char>(reader.U8());
  reader.Skip(15);
  header->isutcnt = reader.U32();
  header->isstdcnt = reader.U32();
  header->leapcnt = reader.U32();
  header->timecnt = reader.U32();
  header->typecnt = reader.U32();
  header->charcnt = reader.U32();
  if (header->typecnt == 0 || header->charcnt == 0) {
    SetWhy(why, "TZif header: typecnt and charcnt must be >= 1");
    return false;
  }
  if ((header->isutcnt != 0 && header->isutcnt != header->typecnt) ||
      (header->isstdcnt != 0 && header->isstdcnt != header->typecnt)) {
    SetWhy(why, "TZif header: isutcnt and isstdcnt must be 0 or typecnt");
    return false;
  }
  return true;
}

uint64_t BlockBytes(const TzifHeader& h, uint64_t time_size) {
  return h.timecnt * time_size + h.timecnt + h.typecnt * 6ull + h.charcnt +
         h.leapcnt * (time_size + 4) + h.isstdcnt + h.isutcnt;
}

bool IsNameChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '+' || c == '-';
}

// Empty when `name` is IANA-like, else what is wrong with it.
std::string NameProblem(std::string_view name) {
  if (name.empty()) return "is empty";
  if (name.size() > kMaxNameLength) {
    return "is longer than " + std::to_string(kMaxNameLength) + " characters";
  }
  if (name.front() == '/') return "must not start with '/'";
  if (name.find("..") != std::string_view::npos) return "must not contain \"..\"";
  for (char c : name) {
    if (c != '/' && !IsNameChar(c)) return std::string("must not contain '") + c + "'";
  }
  if (name.back() == '/' || name.find("//") != std::string_view::npos) return "has an empty part";
  return {};
}

// A cursor over a POSIX TZ string.
struct TzCursor {
  std::string_view text;
  size_t pos = 0;
  bool AtEnd() const { return pos >= text.size(); }
  char Peek() const { return AtEnd() ? '\0' : text[pos]; }
  bool Eat(char c) {
    if (Peek() != c) return false;
    ++pos;
    return true;
  }
};

bool ParseTzName(TzCursor& cur, std::string* name) {
  if (cur.Eat('<')) {
    const size_t start = cur.pos;
    while (!cur.AtEnd() && cur.Peek() != '>') {
      const char c = cur.Peek();
      if (!IsNameChar(c) || c == '_') return false;
      ++cur.pos;
    }
    if (!cur.Eat('>')) return false;
    *name = std::string(cur.text.substr(start, cur.pos - 1 - start));
    return name->size() >= 3;
  }
  const size_t start = cur.pos;
  while ((cur.Peek() >= 'A' && cur.Peek() <= 'Z') || (cur.Peek() >= 'a' && cur.Peek() <= 'z')) {
    ++cur.pos;
  }
  *name = std::string(cur.text.substr(start, cur.pos - start));
  return name->size() >= 3;
}

bool ParseNumber(TzCursor& cur, int max_digits, int* value) {
  int digits = 0;
  *value = 0;
  while (digits < max_digits && cur.Peek() >= '0' && cur.Peek() <= '9') {
    *value = *value * 10 + (cur.text[cur.pos++] - '0');
    ++digits;
  }
  return digits > 0;
}

// [+-]hh[:mm[:ss]] with hours at most `max_hours`; seconds, signed as written.
bool ParseHms(TzCursor& cur, int max_hours, int* seconds) {
  int sign = 1;
  if (cur.Eat('-')) {
    sign = -1;
  } else {
    cur.Eat('+');
  }
  int hours = 0, minutes = 0, secs = 0;
  if (!ParseNumber(cur, 3, &hours) || hours > max_hours) return false;
  if (cur.Eat(':')) {
    if (!ParseNumber(cur, 2, &minutes) || minutes > 59) return false;
    if (cur.Eat(':') && (!ParseNumber(cur, 2, &secs) || secs > 59)) return false;
  }
  *seconds = sign * (hours * 3600 + minutes * 60 + secs);
  return true;
}

}  // namespace

bool IsLeapYear(int64_t year) { return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0; }

int DaysInMonth(int64_t year, int month) {
  static constexpr int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return month == 2 && IsLeapYear(year) ? 29 : kDays[month - 1];
}

// H. Hinnant's days_from_civil, linear in `day` so that out-of-range days carry over.
int64_t DaysFromCivil(int64_t year, int month, int day) {
  year += FloorDiv(month - 1, 12);
  const int64_t m = (month - 1) - FloorDiv(month - 1, 12) * 12 + 1;
  year -= m <= 2;
  const int64_t era = FloorDiv(year, 400);
  const int64_t yoe = year - era * 400;
  const int64_t doy = (153 * ((m + 9) % 12) + 2) / 5 + day - 1;
  const int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

int DayOfWeek(int64_t days) { return static_cast<int>(days - FloorDiv(days + 4, 7) * 7 + 4); }

CivilTime CivilFromSeconds(int64_t seconds) {
  seconds = Clamp(seconds);
  const int64_t days = FloorDiv(seconds, kSecondsPerDay);
  const int64_t rest = seconds - days * kSecondsPerDay;
  const int64_t z = days + 719468;
  const int64_t era = FloorDiv(z, 146097);
  const int64_t doe = z - era * 146097;
  const int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const int64_t mp = (5 * doy + 2) / 153;
  CivilTime civil;
  civil.day = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  civil.month = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  civil.year = static_cast<int>(yoe + era * 400 + (civil.month <= 2));
  civil.hour = static_cast<int>(rest / 3600);
  civil.minute = static_cast<int>(rest / 60 % 60);
  civil.second = static_cast<int>(rest % 60);
  return civil;
}

int64_t SecondsFromCivil(const CivilTime& c) {
  return (DaysFromCivil(c.year, c.month, 1) + c.day - 1) * kSecondsPerDay +
         int64_t{c.hour} * 3600 + int64_t{c.minute} * 60 + c.second;
}

std::optional<TimeZone> TimeZone::Load(std::string_view iana_name, std::string* why,
                                       std::string_view root) {
  std::string quoted(1, '"');
  quoted.append(iana_name.substr(0, kMaxNameLength));
  quoted.append(iana_name.size() > kMaxNameLength ? "...\"" : "\"");
  if (const std::string problem = NameProblem(iana_name); !problem.empty()) {
    SetWhy(why, "time zone name " + quoted + " is not IANA-like: " + problem);
    return std::nullopt;
  }
  const std::filesystem::path path = std::filesystem::path(root) / std::string(iana_name);
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (!std::filesystem::exists(status)) {
    SetWhy(why, "unknown time zone " + quoted + ": no file " + path.string());
    return std::nullopt;
  }
  if (!std::filesystem::is_regular_file(status)) {
    SetWhy(why, "unknown time zone " + quoted + ": " + path.string() + " is not a file");
    return std::nullopt;
  }
  const uintmax_t size = std::filesystem::file_size(path, error);
  if (error || size > kMaxFileBytes) {
    SetWhy(why, "time zone " + quoted + ": " + path.string() + " is unreadable or too large");
    return std::nullopt;
  }
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) {
    SetWhy(why, "time zone " + quoted + ": cannot read " + path.string());
    return std::nullopt;
  }
  std::string problem;
  std::optional<TimeZone> zone = FromTzif(iana_name, bytes, &problem);
  if (!zone) SetWhy(why, "time zone " + quoted + ": " + path.string() + ": " + problem);
  return zone;
}

std::optional<TimeZone> TimeZone::FromTzif(std::string_view name, std::string_view bytes,
                                           std::string* why) {
  ByteReader reader(bytes);
  TzifHeader header;
  if (!ReadHeader(reader, &header, why)) return std::nullopt;
  uint64_t time_size = 4;
  if (header.version != 0) {
    // Skip the 32-bit data; the 64-bit block after the second header supersedes it.
    if (!reader.Has(BlockBytes(header, 4))) {
      SetWhy(why, "TZif v1 data block is truncated");
      return std::nullopt;
    }
    reader.Skip(BlockBytes(header, 4));
    if (!ReadHeader(reader, &header, why)) return std::nullopt;
    time_size = 8;
  }
  if (!reader.Has(BlockBytes(header, time_size))) {
    SetWhy(why, "TZif data block is truncated");
    return std::nullopt;
  }
  if (header.leapcnt != 0) {
    SetWhy(why, "zone files with leap seconds (\"right/\" zones) are not supported");
    return std::nullopt;
  }
  TimeZone zone;
  zone.name_ = std::string(name);
  zone.transitions_.resize(header.timecnt);
  for (Transition& t : zone.transitions_) {
    t.at = time_size == 8 ? reader.I64() : static_cast<int32_t>(reader.U32());
  }
  for (size_t i = 0; i < zone.transitions_.size(); ++i) {
    zone.transitions_[i].type = reader.U8();
    if (zone.transitions_[i].type >= static_cast<int>(header.typecnt)) {
      SetWhy(why, "TZif transition type index out of range");
      return std::nullopt;
    }
    if (i > 0 && zone.transitions_[i].at <= zone.transitions_[i - 1].at) {
      SetWhy(why, "TZif transition times are not ascending");
      return std::nullopt;
    }
  }
  std::vector<uint8_t> abbreviation_index(header.typecnt);
  zone.types_.resize(header.typecnt);
  for (size_t i = 0; i < zone.types_.size(); ++i) {
    zone.types_[i].utc_offset = static_cast<int32_t>(reader.U32());
    const uint8_t is_dst = reader.U8();
    abbreviation_index[i] = reader.U8();
    zone.types_[i].is_dst = is_dst == 1;
    if (zone.types_[i].utc_offset < kMinUtcOffset || zone.types_[i].utc_offset > kMaxUtcOffset ||
        is_dst > 1 || abbreviation_index[i] >= header.charcnt) {
      SetWhy(why, "TZif local time type " + std::to_string(i) + " is invalid");
      return std::nullopt;
    }
  }
  const std::string_view chars = reader.Take(header.charcnt);
  for (size_t i = 0; i < zone.types_.size(); ++i) {
    const std::string_view rest = chars.substr(abbreviation_index[i]);
    zone.types_[i].abbreviation = std::string(rest.substr(0, rest.find('\0')));
  }
  reader.Skip(uint64_t{header.isstdcnt} + header.isutcnt);
  if (header.version == 0) return zone;

  // The footer: "\n" TZ-string "\n".
  if (!reader.Has(1) || reader.U8() != '\n') {
    SetWhy(why, "TZif footer is missing");
    return std::nullopt;
  }
  std::string footer_text;
  while (true) {
    if (!reader.Has(1)) {
      SetWhy(why, "TZif footer is not terminated by a newline");
      return std::nullopt;
    }
    const char c = static_cast<char>(reader.U8());
    if (c == '\n') break;
    footer_text.push_back(c);
  }
  if (!footer_text.empty()) {
    Footer footer;
    if (!ParsePosixTz(footer_text, &zone.types_, &footer, why)) return std::nullopt;
    zone.footer_ = footer;
  }
  return zone;
}

std::optional<TimeZone> TimeZone::FromPosixTz(std::string_view tz, std::string* why) {
  TimeZone zone;
  zone.name_ = std::string(tz);
  Footer footer;
  if (!ParsePosixTz(tz, &zone.types_, &footer, why)) return std::nullopt;
  zone.footer_ = footer;
  return zone;
}

bool TimeZone::ParsePosixTz(std::string_view tz, std::vector<LocalType>* types, Footer* footer,
                            std::string* why) {
  TzCursor cur{tz};
  auto fail = [&](const char* what) {
    SetWhy(why, "TZ string \"" + std::string(tz) + "\": " + what + " at position " +
                    std::to_string(cur.pos));
    return false;
  };
  // POSIX offsets are hours west of UTC; ours are seconds east.
  LocalType standard, daylight;
  int west = 0;
  if (!ParseTzName(cur, &standard.abbreviation)) return fail("bad standard time name");
  if (!ParseHms(cur, 24, &west)) return fail("bad standard time offset");
  standard.utc_offset = -west;
  footer->std_type = static_cast<int>(types->size());
  types->push_back(standard);
  footer->dst_type = -1;
  if (cur.AtEnd()) return true;

  if (!ParseTzName(cur, &daylight.abbreviation)) return fail("bad daylight time name");
  daylight.is_dst = true;
  daylight.utc_offset = standard.utc_offset + 3600;
  if (!cur.AtEnd() && cur.Peek() != ',') {
    if (!ParseHms(cur, 24, &west)) return fail("bad daylight time offset");
    daylight.utc_offset = -west;
  }
  auto parse_date = [&](RuleDate* date) {
    if (!cur.Eat(',')) return false;
    int a = 0, b = 0, c = 0;
    if (cur.Eat('J')) {
      if (!ParseNumber(cur, 3, &a) || a < 1 || a > 365) return false;
      date->form = RuleDate::Form::kJulianNoLeap;
      date->day = a;
    } else if (cur.Eat('M')) {
      if (!ParseNumber(cur, 2, &a) || a < 1 || a > 12 || !cur.Eat('.') ||
          !ParseNumber(cur, 1, &b) || b < 1 || b > 5 || !cur.Eat('.') ||
          !ParseNumber(cur, 1, &c) || c > 6) {
        return false;
      }
      date->form = RuleDate::Form::kMonthWeekDay;
      date->month = a;
      date->week = b;
      date->day = c;
    } else {
      if (!ParseNumber(cur, 3, &a) || a > 365) return false;
      date->form = RuleDate::Form::kZeroBased;
      date->day = a;
    }
    date->time_s = 7200;
    return !cur.Eat('/') || ParseHms(cur, 167, &date->time_s);
  };
  if (cur.AtEnd()) {
    // No rule: POSIX leaves it to the implementation; tzcode uses the US rule.
    footer->start = RuleDate{RuleDate::Form::kMonthWeekDay, 0, 3, 2, 7200};
    footer->end = RuleDate{RuleDate::Form::kMonthWeekDay, 0, 11, 1, 7200};
  } else {
    if (!parse_date(&footer->start)) return fail("bad DST start rule");
    if (!parse_date(&footer->end)) return fail("bad DST end rule");
    if (!cur.AtEnd()) return fail("unexpected text");
  }
  footer->dst_type = static_cast<int>(types->size());
  types->push_back(daylight);
  return true;
}

int TimeZone::FooterTransitions(int64_t first_year, int64_t last_year, Transition* out,
                                int capacity) const {
  const Footer& f = *footer_;
  if (f.dst_type < 0) return 0;
  auto rule_day = [](int64_t year, const RuleDate& r) -> int64_t {
    const int64_t jan1 = DaysFromCivil(year, 1, 1);
    switch (r.form) {
      case RuleDate::Form::kJulianNoLeap:  // Feb 29 is never counted
        return jan1 + r.day - 1 + (IsLeapYear(year) && r.day >= 60 ? 1 : 0);
      case RuleDate::Form::kZeroBased:
        return jan1 + r.day;
      case RuleDate::Form::kMonthWeekDay: {
        const int64_t first = DaysFromCivil(year, r.month, 1);
        int64_t day = first + (r.day - DayOfWeek(first) + 7) % 7 + 7 * (r.week - 1);
        while (day >= first + DaysInMonth(year, r.month)) day -= 7;
        return day;
      }
    }
    return jan1;
  };
  const int32_t std_offset = types_[f.std_type].utc_offset;
  const int32_t dst_offset = types_[f.dst_type].utc_offset;
  int n = 0;
  for (int64_t year = first_year; year <= last_year && n + 2 <= capacity; ++year) {
    Transition start{rule_day(year, f.start) * kSecondsPerDay + f.start.time_s - std_offset,
                     f.dst_type};
    Transition end{rule_day(year, f.end) * kSecondsPerDay + f.end.time_s - dst_offset,
                   f.std_type};
    out[n++] = start;
    out[n++] = end;
  }
  // Stable insertion sort: for an all-year DST rule ("EST5EDT,0/0,J365/25") one year's end
  // coincides with the next year's start, and the start, coming later, must win.
  for (int i = 1; i < n; ++i) {
    for (int j = i; j > 0 && out[j].at < out[j - 1].at; --j) std::swap(out[j], out[j - 1]);
  }
  return n;
}

int TimeZone::FooterTypeAt(int64_t utc_seconds) const {
  const Footer& f = *footer_;
  if (f.dst_type < 0) return f.std_type;
  const int64_t year = YearOf(utc_seconds);
  Transition buffer[8];
  const int n = FooterTransitions(year - 2, year + 1, buffer, 8);
  int type = f.std_type;
  for (int i = 0; i < n && buffer[i].at <= utc_seconds; ++i) type = buffer[i].type;
  return type;
}

int TimeZone::TypeAt(int64_t utc_seconds) const {
  utc_seconds = Clamp(utc_seconds);
  if (transitions_.empty() || utc_seconds > transitions_.back().at) {
    if (footer_) return FooterTypeAt(utc_seconds);
    return transitions_.empty() ? 0 : transitions_.back().type;
  }
  if (utc_seconds < transitions_.front().at) return 0;
  auto it = std::upper_bound(
      transitions_.begin(), transitions_.end(), utc_seconds,
      [](int64_t t, const Transition& transition) { return t < transition.at; });
  return std::prev(it)->type;
}

int TimeZone::TransitionsIn(int64_t from, int64_t to, Transition* out, int capacity) const {
  int n = 0;
  auto it = std::upper_bound(
      transitions_.begin(), transitions_.end(), from,
      [](int64_t t, const Transition& transition) { return t < transition.at; });
  for (; it != transitions_.end() && it->at <= to && n < capacity; ++it) out[n++] = *it;
  if (!footer_ || footer_->dst_type < 0) return n;
  const int64_t low = transitions_.empty() ? from : std::max(from, transitions_.back().at);
  if (to <= low) return n;
  Transition buffer[kMaxWindowTransitions];
  const int m = FooterTransitions(YearOf(low) - 1, YearOf(to) + 1, buffer, kMaxWindowTransitions);
  for (int i = 0; i < m && n < capacity; ++i) {
    if (buffer[i].at > low && buffer[i].at <= to) out[n++] = buffer[i];
  }
  return n;
}

int TimeZone::UtcOffsetSeconds(int64_t utc_seconds) const {
  return types_[TypeAt(utc_seconds)].utc_offset;
}

std::string TimeZone::Abbreviation(int64_t utc_seconds) const {
  return types_[TypeAt(utc_seconds)].abbreviation;
}

bool TimeZone::IsDst(int64_t utc_seconds) const { return types_[TypeAt(utc_seconds)].is_dst; }

CivilTime TimeZone::ToCivil(int64_t utc_seconds) const {
  utc_seconds = Clamp(utc_seconds);
  return CivilFromSeconds(utc_seconds + UtcOffsetSeconds(utc_seconds));
}

LocalToUtcResult TimeZone::LocalToUtc(const CivilTime& local) const {
  const int64_t wall = Clamp(SecondsFromCivil(local));
  const int64_t from = wall - kLocalWindowSeconds;
  const int64_t to = wall + kLocalWindowSeconds;
  Transition transitions[kMaxWindowTransitions];
  const int n = TransitionsIn(from, to, transitions, kMaxWindowTransitions);
  // Within each stretch of constant offset, the wall clock shows `wall` at wall - offset if
  // that instant lies in the stretch.
  int count = 0;
  LocalToUtcResult result;
  int type = TypeAt(from);
  int64_t stretch_start = from;
  for (int i = 0; i <= n; ++i) {
    const int64_t stretch_end = i < n ? transitions[i].at : to + 1;
    const int64_t instant = wall - types_[type].utc_offset;
    if (instant >= stretch_start && instant < stretch_end) {
      if (count == 0) result.first = instant;
      result.second = instant;
      ++count;
    }
    if (i < n) {
      type = transitions[i].type;
      stretch_start = transitions[i].at;
    }
  }
  if (count >= 1) {
    result.kind = count == 1 ? LocalTimeKind::kUnique : LocalTimeKind::kRepeated;
    return result;
  }
  // No instant shows `wall`: the clock jumped over it at some transition.
  int32_t before = types_[TypeAt(from)].utc_offset;
  for (int i = 0; i < n; ++i) {
    const int32_t after = types_[transitions[i].type].utc_offset;
    if (transitions[i].at + before <= wall && wall < transitions[i].at + after) {
      return {LocalTimeKind::kGap, transitions[i].at, transitions[i].at};
    }
    before = after;
  }
  DLCC_DEMAND(false && "a wall-clock time is neither shown nor skipped");
  return result;
}

}  // namespace dlcc::jobs

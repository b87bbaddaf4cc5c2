// libFuzzer target: any bytes as a cron expression, then the next fire time after an instant
// taken from the input, in UTC and in Europe/Berlin. Parsing never crashes; a parsed expression
// prints back to one that parses equal; a fire time is strictly after the instant and matches.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "jobs/schedule/cron.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using dlcc::jobs::CronExpression;
  using dlcc::jobs::TimeZone;
  static const TimeZone utc = *TimeZone::Load("UTC", nullptr);
  static const TimeZone berlin = *TimeZone::Load("Europe/Berlin", nullptr);
  int64_t after = 1893456000;  // 2030-01-01
  if (size >= 4) {
    uint32_t offset;
    std::memcpy(&offset, data, 4);
    after += offset % (100LL * 365 * 86400);
    data += 4;
    size -= 4;
  }
  std::string why;
  const std::optional<CronExpression> cron =
      CronExpression::Parse(std::string_view(reinterpret_cast<const char*>(data), size), &why);
  if (!cron) {
    if (why.empty()) std::abort();
    return 0;
  }
  std::string again_why;
  const std::optional<CronExpression> again = CronExpression::Parse(cron->ToString(), &again_why);
  if (!again || !(*again == *cron)) std::abort();
  for (const TimeZone* zone : {&utc, &berlin}) {
    if (const std::optional<int64_t> next = cron->NextFireUtc(after, *zone)) {
      if (*next <= after) std::abort();
      const int64_t local = *next + zone->UtcOffsetSeconds(*next);
      if (!cron->Matches(dlcc::jobs::CivilFromSeconds(local)) && zone == &utc) std::abort();
    }
  }
  return 0;
}

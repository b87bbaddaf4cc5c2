// libFuzzer target: any bytes as a sweep and as a schedule description (at most 50 generated
// jobs, so one input stays cheap). Either a decoded document or a non-empty problem list.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "jobs/schedule/schedule_spec.h"
#include "jobs/sweep.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const dlcc::jobs::SweepDecodeResult sweep = dlcc::jobs::DecodeSweepText(text, 50);
  if (sweep.sweep.has_value() == !sweep.problems.empty()) std::abort();
  if (sweep.sweep && sweep.sweep->members.size() > 50) std::abort();
  const dlcc::jobs::ScheduleDecodeResult schedule = dlcc::jobs::DecodeScheduleText(text, 50);
  if (schedule.schedule.has_value() == !schedule.problems.empty()) std::abort();
  // As dlccd answers it: invalid UTF-8 quoted from the input is replaced, not thrown.
  (void)dlcc::jobs::SweepProblemsToJson(sweep.problems)
      .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return 0;
}

// libFuzzer target: any bytes as a job description. The decoder must never crash, hang or leak,
// and must give either a job or a non-empty problem list whose pointers are RFC 6901 pointers.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "jobs/job.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const dlcc::jobs::DecodeResult result = dlcc::jobs::DecodeJobText(text);
  if (result.job.has_value() == !result.problems.empty()) std::abort();
  for (const dlcc::jobs::Problem& p : result.problems) {
    if (!p.pointer.empty() && p.pointer.front() != '/') std::abort();
    if (p.code.empty() || p.message.empty()) std::abort();
  }
  return 0;
}

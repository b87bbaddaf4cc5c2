// Timestamps as text: RFC 3339 in UTC with milliseconds ("2026-12-16T14:03:07.250Z"), as every
// document of the API shows them, and parsing RFC 3339 with any zone offset. Pure functions.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace dlcc::jobs {

std::string FormatTime(int64_t ms_since_epoch);
// RFC 3339 date-time with a zone ("Z" or "+01:00"), fractional seconds optional; none if invalid.
std::optional<int64_t> ParseTime(std::string_view text);

}  // namespace dlcc::jobs

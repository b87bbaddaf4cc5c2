// Problems found in a job description: each {pointer, code, message}, with an RFC 6901 JSON
// pointer to the offending value (for a missing key, where it belongs). Collected, never thrown:
// a decoder reports every problem it finds. The codes are listed in docs/JOB_FORMAT.md.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace dlcc::jobs {

struct Problem {
  std::string pointer;
  std::string code;
  std::string message;
};

class Problems {
 public:
  void Add(std::string pointer, std::string code, std::string message) {
    list_.push_back({std::move(pointer), std::move(code), std::move(message)});
  }
  bool empty() const { return list_.empty(); }
  size_t size() const { return list_.size(); }
  const std::vector<Problem>& list() const { return list_; }

 private:
  std::vector<Problem> list_;
};

// Appends one reference token to a pointer, escaping '~' and '/' (RFC 6901).
std::string JoinPointer(std::string_view pointer, std::string_view token);
std::string JoinPointer(std::string_view pointer, size_t index);

}  // namespace dlcc::jobs

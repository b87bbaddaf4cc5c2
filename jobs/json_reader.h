// Reading a JSON object field by field while collecting problems: every accessor marks its key
// as known, checks type and range, and reports what is wrong at the key's JSON pointer; Finish()
// reports every key nobody asked for as unknown_key. Used by the job decoder only.
#pragma once

#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "jobs/problems.h"

namespace dlcc::jobs::internal {

using Json = nlohmann::json;

// A numeric bound: value and whether it is exclusive (> rather than >=).
struct Bound {
  double value;
  bool exclusive = false;
};

// Checks that `value` is a number (integers accepted) and reports type problems.
std::optional<double> AsNumber(const Json& value, const std::string& pointer, Problems* problems);
// Range check with a message that states rule and value ("must be > 0, got -1.2").
bool InRange(double value, std::optional<Bound> lower, std::optional<Bound> upper,
             const std::string& pointer, Problems* problems);
// An array of numbers with min..max entries, each within the bounds.
std::optional<std::vector<double>> AsNumbers(const Json& value, const std::string& pointer,
                                             size_t min_size, size_t max_size,
                                             std::optional<Bound> lower,
                                             std::optional<Bound> upper, Problems* problems);
std::string TypeName(const Json& value);

class ObjectReader {
 public:
  // Reports a type problem when `value` is not an object (then every accessor returns nothing).
  ObjectReader(const Json& value, std::string pointer, Problems* problems);

  bool ok() const { return object_ != nullptr; }
  const std::string& pointer() const { return pointer_; }
  std::string PointerTo(std::string_view key) const { return JoinPointer(pointer_, key); }
  bool Has(std::string_view key) const;

  // The raw value, marked known; reports `required` when required and absent.
  const Json* Get(std::string_view key, bool required);
  std::optional<double> Number(std::string_view key, bool required,
                               std::optional<Bound> lower = std::nullopt,
                               std::optional<Bound> upper = std::nullopt);
  std::optional<int> Integer(std::string_view key, bool required, int min, int max);
  std::optional<bool> Bool(std::string_view key, bool required);
  std::optional<std::string> String(std::string_view key, bool required, size_t max_length);
  std::optional<std::string> Enum(std::string_view key, bool required,
                                  const std::vector<std::string>& allowed);
  std::optional<std::vector<double>> Numbers(std::string_view key, bool required, size_t min_size,
                                             size_t max_size,
                                             std::optional<Bound> lower = std::nullopt,
                                             std::optional<Bound> upper = std::nullopt);

  // Reports unknown keys. Call once, after every accessor.
  void Finish();

 private:
  const Json* object_ = nullptr;
  std::string pointer_;
  Problems* problems_;
  std::set<std::string, std::less<>> known_;
};

}  // namespace dlcc::jobs::internal

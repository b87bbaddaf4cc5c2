#include "jobs/json_reader.h"

#include <cmath>
#include <sstream>

namespace dlcc::jobs {

std::string JoinPointer(std::string_view pointer, std::string_view token) {
  std::string out(pointer);
  out += '/';
  for (char c : token) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

std::string JoinPointer(std::string_view pointer, size_t index) {
  return JoinPointer(pointer, std::to_string(index));
}

namespace internal {
namespace {

std::string Format(double value) {
  std::ostringstream text;
  text.precision(10);
  text << value;
  return text.str();
}

}  // namespace

std::string TypeName(const Json& value) {
  switch (value.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return "a number";
    default:
      return "an unsupported value";
  }
}

std::optional<double> AsNumber(const Json& value, const std::string& pointer, Problems* problems) {
  if (!value.is_number()) {
    problems->Add(pointer, "type", "must be a number, got " + TypeName(value));
    return std::nullopt;
  }
  const double number = value.get<double>();
  if (!std::isfinite(number)) {
    problems->Add(pointer, "out_of_range", "must be finite");
    return std::nullopt;
  }
  return number;
}

bool InRange(double value, std::optional<Bound> lower, std::optional<Bound> upper,
             const std::string& pointer, Problems* problems) {
  if (lower && (lower->exclusive ? !(value > lower->value) : !(value >= lower->value))) {
    problems->Add(pointer, "out_of_range",
                  std::string("must be ") + (lower->exclusive ? "> " : ">= ") +
                      Format(lower->value) + ", got " + Format(value));
    return false;
  }
  if (upper && (upper->exclusive ? !(value < upper->value) : !(value <= upper->value))) {
    problems->Add(pointer, "out_of_range",
                  std::string("must be ") + (upper->exclusive ? "< " : "<= ") +
                      Format(upper->value) + ", got " + Format(value));
    return false;
  }
  return true;
}

std::optional<std::vector<double>> AsNumbers(const Json& value, const std::string& pointer,
                                             size_t min_size, size_t max_size,
                                             std::optional<Bound> lower,
                                             std::optional<Bound> upper, Problems* problems) {
  if (!value.is_array()) {
    problems->Add(pointer, "type", "must be an array of numbers, got " + TypeName(value));
    return std::nullopt;
  }
  if (value.size() < min_size || value.size() > max_size) {
    const std::string expected = min_size == max_size
                                     ? std::to_string(min_size)
                                     : std::to_string(min_size) + " to " + std::to_string(max_size);
    problems->Add(pointer, "size",
                  "must have " + expected + " entries, got " + std::to_string(value.size()));
    return std::nullopt;
  }
  std::vector<double> out;
  bool good = true;
  for (size_t i = 0; i < value.size(); ++i) {
    const std::string item = JoinPointer(pointer, i);
    auto number = AsNumber(value[i], item, problems);
    if (!number || !InRange(*number, lower, upper, item, problems)) {
      good = false;
      continue;
    }
    out.push_back(*number);
  }
  if (!good) return std::nullopt;
  return out;
}

ObjectReader::ObjectReader(const Json& value, std::string pointer, Problems* problems)
    : pointer_(std::move(pointer)), problems_(problems) {
  if (value.is_object()) {
    object_ = &value;
  } else {
    problems_->Add(pointer_, "type", "must be an object, got " + TypeName(value));
  }
}

bool ObjectReader::Has(std::string_view key) const {
  return object_ != nullptr && object_->contains(key);
}

const Json* ObjectReader::Get(std::string_view key, bool required) {
  if (object_ == nullptr) return nullptr;
  known_.insert(std::string(key));
  auto it = object_->find(key);
  if (it == object_->end()) {
    if (required) problems_->Add(PointerTo(key), "required", "is required");
    return nullptr;
  }
  return &*it;
}

std::optional<double> ObjectReader::Number(std::string_view key, bool required,
                                           std::optional<Bound> lower,
                                           std::optional<Bound> upper) {
  const Json* value = Get(key, required);
  if (value == nullptr) return std::nullopt;
  const std::string pointer = PointerTo(key);
  auto number = AsNumber(*value, pointer, problems_);
  if (!number || !InRange(*number, lower, upper, pointer, problems_)) return std::nullopt;
  return number;
}

std::optional<int> ObjectReader::Integer(std::string_view key, bool required, int min, int max) {
  const Json* value = Get(key, required);
  if (value == nullptr) return std::nullopt;
  const std::string pointer = PointerTo(key);
  if (!value->is_number_integer() && !value->is_number_unsigned()) {
    problems_->Add(pointer, "type", "must be an integer, got " +
                                        (value->is_number() ? value->dump() : TypeName(*value)));
    return std::nullopt;
  }
  const double number = value->get<double>();
  if (!InRange(number, Bound{static_cast<double>(min)}, Bound{static_cast<double>(max)}, pointer,
               problems_)) {
    return std::nullopt;
  }
  return static_cast<int>(number);
}

std::optional<bool> ObjectReader::Bool(std::string_view key, bool required) {
  const Json* value = Get(key, required);
  if (value == nullptr) return std::nullopt;
  if (!value->is_boolean()) {
    problems_->Add(PointerTo(key), "type", "must be true or false, got " + TypeName(*value));
    return std::nullopt;
  }
  return value->get<bool>();
}

std::optional<std::string> ObjectReader::String(std::string_view key, bool required,
                                                size_t max_length) {
  const Json* value = Get(key, required);
  if (value == nullptr) return std::nullopt;
  if (!value->is_string()) {
    problems_->Add(PointerTo(key), "type", "must be a string, got " + TypeName(*value));
    return std::nullopt;
  }
  const std::string& text = value->get_ref<const std::string&>();
  if (text.empty() || text.size() > max_length) {
    problems_->Add(PointerTo(key), "size",
                   "must have 1 to " + std::to_string(max_length) + " characters, got " +
                       std::to_string(text.size()));
    return std::nullopt;
  }
  return text;
}

std::optional<std::string> ObjectReader::Enum(std::string_view key, bool required,
                                              const std::vector<std::string>& allowed) {
  const Json* value = Get(key, required);
  if (value == nullptr) return std::nullopt;
  std::string list;
  for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
  if (!value->is_string()) {
    problems_->Add(PointerTo(key), "type", "must be one of " + list + ", got " + TypeName(*value));
    return std::nullopt;
  }
  const std::string& text = value->get_ref<const std::string&>();
  for (const std::string& a : allowed) {
    if (a == text) return text;
  }
  problems_->Add(PointerTo(key), "enum", "must be one of " + list + ", got \"" + text + "\"");
  return std::nullopt;
}

std::optional<std::vector<double>> ObjectReader::Numbers(std::string_view key, bool required,
                                                         size_t min_size, size_t max_size,
                                                         std::optional<Bound> lower,
                                                         std::optional<Bound> upper) {
  const Json* value = Get(key, required);
  if (value == nullptr) return std::nullopt;
  return AsNumbers(*value, PointerTo(key), min_size, max_size, lower, upper, problems_);
}

void ObjectReader::Finish() {
  if (object_ == nullptr) return;
  for (auto it = object_->begin(); it != object_->end(); ++it) {
    if (known_.count(it.key()) == 0) {
      problems_->Add(PointerTo(it.key()), "unknown_key",
                     "is not a known key here; check its spelling (docs/JOB_FORMAT.md)");
    }
  }
}

}  // namespace internal
}  // namespace dlcc::jobs

// The checks every options struct's IsValid is built from, written once. Each check names the
// field and, for a number, the value it got: "rtol must be > 0, got -1". The first failing check
// is the one reported; later ones are skipped.
//
//   bool VerifyOptions::IsValid(std::string* why) const {
//     return OptionChecks(why).Positive("rtol", rtol).AtLeast("checks_per_interval", checks_per_interval, 0).ok();
//   }
//
// Options are checked by the engine as a programming contract (a solver given invalid options
// refuses with the reason); a user's input is validated, with pointers, in jobs/ before it gets here.
#pragma once

#include <cmath>
#include <sstream>
#include <string>

namespace dlcc::engine {

class OptionChecks {
 public:
  explicit OptionChecks(std::string* why) : why_(why) {}

  // value > 0 and finite.
  OptionChecks& Positive(const char* field, double value) {
    return Check(value > 0.0 && std::isfinite(value), field, "must be > 0", value);
  }
  // min <= value (finite).
  OptionChecks& AtLeast(const char* field, double value, double min) {
    return Check(value >= min && std::isfinite(value), field, "must be >= " + Text(min), value);
  }
  // lo <= value <= hi.
  OptionChecks& InRange(const char* field, double value, double lo, double hi) {
    return Check(value >= lo && value <= hi, field, "must be " + Text(lo) + " to " + Text(hi), value);
  }
  // A rule between fields, in words.
  OptionChecks& Rule(bool holds, const std::string& message) {
    if (ok_ && !holds) Fail(message);
    return *this;
  }
  // A nested options struct: its own IsValid, its reason prefixed with the field.
  template <class Options>
  OptionChecks& Nested(const char* field, const Options& options) {
    if (!ok_) return *this;
    std::string nested;
    if (!options.IsValid(&nested)) Fail(std::string(field) + ": " + nested);
    return *this;
  }
  bool ok() const { return ok_; }

 private:
  static std::string Text(double value) {
    std::ostringstream text;
    text << value;
    return text.str();
  }
  OptionChecks& Check(bool holds, const char* field, const std::string& rule, double value) {
    if (ok_ && !holds) Fail(std::string(field) + " " + rule + ", got " + Text(value));
    return *this;
  }
  void Fail(const std::string& message) {
    ok_ = false;
    if (why_ != nullptr) *why_ = message;
  }

  std::string* why_;
  bool ok_ = true;
};

}  // namespace dlcc::engine

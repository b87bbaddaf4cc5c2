#include "jobs/sweep.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "jobs/json_reader.h"

namespace dlcc::jobs {
namespace {

using internal::Bound;
using internal::Json;
using internal::ObjectReader;

constexpr size_t kMaxValues = 100000;

// The parent of `pointer` must exist in the template: a parameter replaces a value or adds a key
// to an existing object, it does not invent structure.
bool CanSet(const Json& document, const std::string& pointer, std::string* why) {
  Json::json_pointer p;
  try {
    p = Json::json_pointer(pointer);
  } catch (const Json::exception&) {
    *why = "is not a JSON pointer (RFC 6901), got \"" + pointer + "\"";
    return false;
  }
  if (p.empty()) {
    *why = "must point into the template, not replace it";
    return false;
  }
  const Json::json_pointer parent = p.parent_pointer();
  if (!document.contains(parent)) {
    *why = "points below " + parent.to_string() + ", which the template does not have";
    return false;
  }
  const Json& at = document.at(parent);
  if (at.is_array()) {
    const std::string& last = p.back();
    if (!document.contains(p)) {
      *why = "array index " + last + " is not in the template's array " + parent.to_string();
      return false;
    }
  } else if (!at.is_object()) {
    *why = "points below " + parent.to_string() + ", which is not an object or array";
    return false;
  }
  return true;
}

// A generated value as a person would have typed it: to 12 significant digits, so that 0.9 + 4 x
// 0.1 is the job's 1.3, not 1.3000000000000003 (which the jobs' names, the summary table and its
// CSV would otherwise carry).
double Tidy(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.12g", value);
  return std::strtod(text, nullptr);
}

// "range": {"start", "stop", "step" | "count"}: start, start + step, ... up to stop (inclusive,
// to a relative 1e-9), or `count` values evenly from start to stop inclusive, each Tidy.
std::optional<std::vector<Json>> ReadRange(const Json& value, const std::string& pointer,
                                           Problems* problems) {
  ObjectReader r(value, pointer, problems);
  auto start = r.Number("start", true);
  auto stop = r.Number("stop", true);
  const bool has_step = r.Has("step"), has_count = r.Has("count");
  std::optional<double> step;
  std::optional<int> count;
  if (has_step) step = r.Number("step", true, Bound{0, true});
  if (has_count) count = r.Integer("count", true, 1, static_cast<int>(kMaxValues));
  r.Finish();
  if (has_step == has_count) {
    problems->Add(pointer, has_step ? "conflict" : "required",
                  "give exactly one of \"step\" and \"count\"");
    return std::nullopt;
  }
  if (!start || !stop || (has_step && !step) || (has_count && !count)) return std::nullopt;
  std::vector<Json> values;
  if (count) {
    for (int k = 0; k < *count; ++k) {
      values.emplace_back(*count == 1 ? *start : Tidy(*start + (*stop - *start) * k / (*count - 1)));
    }
    return values;
  }
  if (*stop < *start) {
    problems->Add(JoinPointer(pointer, "stop"), "out_of_range",
                  "must be >= start with a step, got stop < start");
    return std::nullopt;
  }
  const double n = std::floor((*stop - *start) / *step * (1 + 1e-9) + 1e-9);
  if (n + 1 > static_cast<double>(kMaxValues)) {
    problems->Add(JoinPointer(pointer, "step"), "too_many",
                  "the range gives more than " + std::to_string(kMaxValues) + " values");
    return std::nullopt;
  }
  for (int k = 0; k <= static_cast<int>(n); ++k) values.emplace_back(Tidy(*start + k * *step));
  return values;
}

// The pointer into the sweep for a problem at `job_pointer` of a generated job.
std::string SweepPointer(const SweepSpec& sweep, const SweepMember& member,
                         const std::string& job_pointer) {
  for (size_t k = 0; k < sweep.parameters.size(); ++k) {
    const std::string& p = sweep.parameters[k].pointer;
    if (job_pointer == p || job_pointer.rfind(p + "/", 0) == 0) {
      const std::string parameter = "/parameters/" + std::to_string(k);
      if (sweep.parameters[k].from_range) return parameter + "/range";
      // The value's index in this parameter's list.
      const Json& value = member.values[p];
      for (size_t v = 0; v < sweep.parameters[k].values.size(); ++v) {
        if (sweep.parameters[k].values[v] == value) return parameter + "/values/" + std::to_string(v);
      }
      return parameter;
    }
  }
  return "/template" + job_pointer;
}

}  // namespace

SweepDecodeResult DecodeSweep(const nlohmann::json& description, int max_jobs,
                              const JobLimits& limits, int max_reported_jobs) {
  Problems problems;
  SweepDecodeResult result;
  auto finish_with_problems = [&] {
    for (const Problem& p : problems.list()) result.problems.push_back({p, -1, nullptr});
    return result;
  };
  ObjectReader top(description, "", &problems);
  if (!top.ok()) return finish_with_problems();
  SweepSpec sweep;
  sweep.description = description;
  top.Enum("schema", true, {std::string(kSweepSchema)});
  if (auto name = top.String("name", false, 200)) sweep.name = *name;
  if (auto combine = top.Enum("combine", false, {"product", "zip"})) sweep.combine = *combine;
  const Json* job_template = top.Get("template", true);
  if (job_template != nullptr && !job_template->is_object()) {
    problems.Add("/template", "type", "must be an object (a job description), got " + internal::TypeName(*job_template));
    job_template = nullptr;
  }
  if (job_template != nullptr) sweep.job_template = *job_template;
  const Json* parameters = top.Get("parameters", true);
  if (parameters != nullptr && (!parameters->is_array() || parameters->empty() || parameters->size() > 20)) {
    problems.Add("/parameters", "type", "must be an array of 1 to 20 parameters");
    parameters = nullptr;
  }
  top.Finish();
  if (parameters != nullptr) {
    for (size_t k = 0; k < parameters->size(); ++k) {
      const std::string at = "/parameters/" + std::to_string(k);
      ObjectReader p((*parameters)[k], at, &problems);
      if (!p.ok()) continue;
      SweepParameter parameter;
      auto pointer = p.String("pointer", true, 500);
      const bool has_values = p.Has("values"), has_range = p.Has("range");
      if (has_values == has_range) {
        problems.Add(at, has_values ? "conflict" : "required", "give exactly one of \"values\" and \"range\"");
      }
      if (const Json* values = p.Get("values", false)) {
        if (!values->is_array() || values->empty() || values->size() > kMaxValues) {
          problems.Add(at + "/values", "type", "must be a non-empty array of values");
        } else {
          parameter.values.assign(values->begin(), values->end());
        }
      }
      if (const Json* range = p.Get("range", false)) {
        if (auto values = ReadRange(*range, at + "/range", &problems)) {
          parameter.values = std::move(*values);
          parameter.from_range = true;
        }
      }
      p.Finish();
      if (pointer) {
        parameter.pointer = *pointer;
        std::string why;
        if (job_template != nullptr && !CanSet(*job_template, *pointer, &why)) {
          problems.Add(at + "/pointer", "bad_pointer", why);
        }
        for (const SweepParameter& other : sweep.parameters) {
          if (other.pointer == *pointer) problems.Add(at + "/pointer", "duplicate", "is swept twice: " + *pointer);
        }
      }
      sweep.parameters.push_back(std::move(parameter));
    }
  }
  if (!problems.empty()) return finish_with_problems();

  // Count, then expand.
  double total = sweep.combine == "product" ? 1 : static_cast<double>(sweep.parameters[0].values.size());
  for (size_t k = 0; k < sweep.parameters.size(); ++k) {
    const size_t n = sweep.parameters[k].values.size();
    if (sweep.combine == "product") {
      total *= static_cast<double>(n);
    } else if (n != sweep.parameters[0].values.size()) {
      problems.Add("/parameters/" + std::to_string(k), "length_mismatch",
                   "zip needs equal lengths: parameter 0 has " +
                       std::to_string(sweep.parameters[0].values.size()) + " values, this one " +
                       std::to_string(n));
    }
  }
  if (total > max_jobs) {
    std::ostringstream message;
    message << "the sweep would generate " << total << " jobs; this server allows at most " << max_jobs;
    problems.Add("/parameters", "too_many_jobs", message.str());
  }
  if (!problems.empty()) return finish_with_problems();
  const int count = static_cast<int>(total);
  int failed = 0;
  for (int index = 0; index < count; ++index) {
    SweepMember member;
    member.index = index;
    member.job = sweep.job_template;
    member.values = Json::object();
    int rest = index;
    for (int k = static_cast<int>(sweep.parameters.size()) - 1; k >= 0; --k) {
      const SweepParameter& parameter = sweep.parameters[k];
      const size_t n = parameter.values.size();
      const size_t choice = sweep.combine == "product" ? static_cast<size_t>(rest) % n : static_cast<size_t>(index);
      if (sweep.combine == "product") rest /= static_cast<int>(n);
      member.job[Json::json_pointer(parameter.pointer)] = parameter.values[choice];
    }
    for (const SweepParameter& parameter : sweep.parameters) {
      member.values[parameter.pointer] = member.job[Json::json_pointer(parameter.pointer)];
    }
    DecodeResult decoded = DecodeJob(member.job, limits);
    if (!decoded.job) {
      if (++failed <= max_reported_jobs) {
        for (Problem& p : decoded.problems) {
          p.message = "job " + std::to_string(index) + " (" + member.values.dump() + "): " + p.message;
          p.pointer = SweepPointer(sweep, member, p.pointer);
          result.problems.push_back({std::move(p), index, member.values});
        }
      }
      continue;
    }
    sweep.members.push_back(std::move(member));
  }
  if (failed > max_reported_jobs) {
    result.problems.push_back({{"/parameters", "more_invalid_jobs",
                                std::to_string(failed) + " generated jobs are invalid; the first " +
                                    std::to_string(max_reported_jobs) + " are listed"},
                               -1, nullptr});
  }
  if (result.problems.empty()) result.sweep = std::move(sweep);
  return result;
}

SweepDecodeResult DecodeSweepText(std::string_view text, int max_jobs,
                                  const JobLimits& limits) {
  nlohmann::json description;
  try {
    description = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    SweepDecodeResult result;
    result.problems.push_back({{"", "not_json", std::string("the sweep is not JSON: ") + e.what()}, -1, nullptr});
    return result;
  }
  return DecodeSweep(description, max_jobs, limits);
}

nlohmann::json SweepProblemsToJson(const std::vector<SweepProblem>& problems) {
  nlohmann::json out = nlohmann::json::array();
  for (const SweepProblem& p : problems) {
    nlohmann::json item = {{"pointer", p.problem.pointer}, {"code", p.problem.code}, {"message", p.problem.message}};
    if (p.job_index >= 0) {
      item["job_index"] = p.job_index;
      item["values"] = p.values;
    }
    out.push_back(std::move(item));
  }
  return out;
}

}  // namespace dlcc::jobs

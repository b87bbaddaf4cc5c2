// A job: a decoded, validated job description (docs/JOB_FORMAT.md) as plain engine structs.
// Decoding collects every problem (problems.h); a Job exists only when there are none.
// Thread-safe: DecodeJob has no shared state; a Job is immutable once made.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/given_path/given_path.h"
#include "engine/model/model.h"
#include "engine/path/path.h"
#include "engine/study/optimal_study.h"
#include "jobs/problems.h"

namespace dlcc::jobs {

inline constexpr std::string_view kJobSchema = "dlcc.job/1";
inline constexpr std::string_view kResultSchema = "dlcc.result/1";

struct Job {
  std::string name;          // may be empty
  std::string robot_label;   // preset name, "planar_chain" or "urdf"
  // Where each active joint's motor came from: "job", "urdf_limit" (<limit effort velocity>) or
  // "preset".
  std::vector<std::string> motor_sources;
  // A redundant arm's resolution, as the job named it: "posture" or "joint_limits" (empty when
  // the task is square); the posture and weights it stands for are in task.
  std::string redundancy_resolution;
  engine::Model model;
  engine::Task task;
  engine::ConstraintSet constraints;
  engine::GivenPathOptions given_path;
  // The optimal trajectory (DLCC II): run unless solver.enabled is false.
  bool optimal_enabled = true;
  engine::OptimalStudyOptions optimal;
  int threads = 2;  // parallel starts
  nlohmann::json description;  // the job as submitted
};

struct DecodeResult {
  std::optional<Job> job;          // set exactly when problems is empty
  std::vector<Problem> problems;
};

// The input limits a job is decoded against: the engine's own by default (`dlcc solve`); dlccd
// passes its configuration's, so that a value over the limit gets one problem that names the
// limit which applies (`over_limit`), not the engine's first and the server's after a retry.
struct JobLimits {
  int max_set_points = 5000;  // discretization.set_points and every refine.mesh_study entry
  int max_starts = 16;        // solver.starts
};

DecodeResult DecodeJob(const nlohmann::json& description, const JobLimits& limits = {});
// Parses text first; a parse error is one `not_json` problem at pointer "".
DecodeResult DecodeJobText(std::string_view text, const JobLimits& limits = {});

// The problem list as a JSON array of {pointer, code, message}.
nlohmann::json ProblemsToJson(const std::vector<Problem>& problems);

}  // namespace dlcc::jobs

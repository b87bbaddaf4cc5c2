// Results as documents: the result JSON (schemas/result.schema.json, "dlcc.result/1") and the
// CSV series users plot. Pure functions of a Job and the engine's result structs.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "engine/given_path/given_path.h"
#include "engine/study/optimal_study.h"
#include "engine/study/study_summary.h"
#include "jobs/job.h"

namespace dlcc::jobs {

struct Timings {
  double given_path_s = 0.0;
  double optimal_s = 0.0;
};

// {constraint, joint (name or null), time_s, side, value, limit, description}.
nlohmann::json ViolationToJson(const Job& job, const engine::Violation& violation);
nlohmann::json GivenPathToJson(const Job& job, const engine::GivenPathResult& result);
nlohmann::json OptimalToJson(const Job& job, const engine::OptimalStudyResult& study);
// {"ipopt": {dlcc_kg, status, relative_difference, ..., "cold": {...}}} (warm at the top level).
nlohmann::json CrosscheckToJson(const engine::OptimalStudyResult& study);
// The refinement: the ILP on the continuous model, its trajectory and its verification.
nlohmann::json RefinedToJson(const Job& job, const engine::RefinedResult& refined,
                             const std::vector<engine::MeshPoint>& mesh_study = {});
// `optimal` may be null when the job did not ask for the optimal trajectory.
nlohmann::json ResultToJson(const Job& job, const engine::GivenPathResult& given_path,
                            const engine::OptimalStudyResult* optimal, const Timings& timings);

// One row per sample: t, then q, q', q'', q''', tau, tau bounds per joint, ZMP and its bounds
// when the robot has a support, and the end-effector position. Header names carry units.
std::string GivenPathSeriesCsv(const Job& job, const engine::GivenPathResult& result);
// The best start's trajectory on the Euler grid, one row per node (torques of the interval that
// starts there; the last node has none), and the iteration history of every start.
// A discrete trajectory (the Euler optimum, or the refined one) as CSV, one row per node: t, q, q'
// per joint, and of the interval starting there q'' (f of the node's state under its torque),
// tau with the motor's line at the node's speed, the interval's mean jerk; with a support the
// ground force, the ZMP (empty where the ground would pull) and the foot's bounds; the tool point.
// The last node has no interval: those cells are empty.
std::string TrajectoryCsv(const Job& job, const engine::DiscreteTrajectory& trajectory);
std::string OptimalHistoryCsv(const engine::OptimalStudyResult& study);

}  // namespace dlcc::jobs

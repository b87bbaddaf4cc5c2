// Results as documents: the result JSON (schemas/result.schema.json, "dlcc.result/1") and the
// CSV series users plot. Pure functions of a Job and the engine's result structs.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "engine/given_path/given_path.h"
#include "jobs/job.h"

namespace dlcc::jobs {

struct Timings {
  double given_path_s = 0.0;
};

nlohmann::json GivenPathToJson(const Job& job, const engine::GivenPathResult& result);
nlohmann::json ResultToJson(const Job& job, const engine::GivenPathResult& given_path,
                            const Timings& timings);

// One row per sample: t, then q, q', q'', q''', tau, tau bounds per joint, ZMP and its bounds
// when the robot has a support, and the end-effector position. Header names carry units.
std::string GivenPathSeriesCsv(const Job& job, const engine::GivenPathResult& result);

}  // namespace dlcc::jobs

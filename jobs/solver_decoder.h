// Decoding of the optimal-trajectory part of a job: `discretization`, `solver` and the
// constraint modes (docs/JOB_FORMAT.md). Internal to the job decoder.
#pragma once

#include "jobs/job.h"
#include "jobs/json_reader.h"

namespace dlcc::jobs::internal {

// Numbers of set points and of starts above `limits` are `over_limit` problems naming the limit.
void ReadDiscretization(const Json& value, const JobLimits& limits, Job* job, Problems* problems);
void ReadSolver(const Json& value, const JobLimits& limits, Job* job, Problems* problems);
// `verification`: hold, method, rtol, atol, checks_per_interval, enabled.
void ReadVerification(const Json& value, Job* job, Problems* problems);
// `refine`: enabled, tolerance, rtol, atol, max_iterations, interior_checks, hold (zoh|linear),
// mesh_study.
void ReadRefine(const Json& value, const JobLimits& limits, Job* job, Problems* problems);
// constraints.static_bound, constraints.zmp_mode, constraints.jerk_mode.
void ReadConstraintModes(ObjectReader& constraints, Job* job);

}  // namespace dlcc::jobs::internal

// Decoding of what a job says about the tool (docs/JOB_FORMAT.md): the `payload` it carries (the
// paper's point mass by default, or a rigid body fixed to the tool link, its centre of mass offset
// from the tool point and its inertia given per kilogram or by a shape of uniform density), and
// the orientation a Cartesian task holds it in (`task.orientation`). Internal to the job decoder.
#pragma once

#include <optional>
#include <string>

#include "engine/model/model.h"
#include "engine/path/path.h"
#include "jobs/json_reader.h"

namespace dlcc::jobs::internal {

// The payload body, or nothing when a problem was reported (each at its pointer under /payload).
std::optional<engine::PayloadBody> ReadPayload(const Json& value, Problems* problems);

// `task.orientation` into the task's coordinates and orientation targets; false after reporting
// problems (each at its pointer under /task/orientation).
bool ReadOrientation(const Json& value, engine::Task* task, Problems* problems);

// `task.redundancy` for a task with fewer coordinates than the model's active joints: the posture
// and weights of task->posture_rad / posture_weights, and the resolution's name ("posture" or
// "joint_limits"); nothing after reporting problems.
std::optional<std::string> ReadRedundancy(const Json& value, const engine::Model& model, engine::Task* task,
                    Problems* problems);

// Inertia about the centre of mass per kilogram of a uniform solid, in its own axes (m^2).
Eigen::Matrix3d BoxInertiaPerKg(const Eigen::Vector3d& size_m);
// A solid cylinder whose axis is the given coordinate axis (0 = x, 1 = y, 2 = z).
Eigen::Matrix3d CylinderInertiaPerKg(double radius_m, double length_m, int axis);
Eigen::Matrix3d SphereInertiaPerKg(double radius_m);

}  // namespace dlcc::jobs::internal

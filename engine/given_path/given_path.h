// DLCC on a given trajectory ("DLCC I", METHOD section 4).
//
// On a prescribed q(t) every bound is affine in the payload, a_i(t) + m_l b_i(t) <= c_i(t), so
//   DLCC = min over t, i with b_i(t) > 0 of (c_i(t) - a_i(t)) / b_i(t),
// found on a dense time grid and refined between samples by a golden-section search on the
// binding row. Rows with b_i = 0 (joint limits, jerk) are pass/fail: if any is violated, or any row
// is violated with no payload at all, the trajectory is infeasible and the DLCC is 0.
// The minimiser is the certificate: constraint, joint, time, side.
// Thread-safe: a call owns all its state; the Model may be shared.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/model/model.h"
#include "engine/path/joint_trajectory.h"
#include "engine/path/path.h"
#include "engine/problem/constraints.h"
#include "engine/util/outcome.h"

namespace dlcc::engine {

struct GivenPathOptions {
  // Time samples on [0, T], >= 11. More samples find narrow minima more surely; the refinement
  // makes the value converge far faster than the grid alone.
  int samples = 2001;
  // Golden-section refinement of the binding rows between samples.
  bool refine = true;
  // Refinement stops when the bracket is this narrow (s), > 0.
  double refine_tolerance_s = 1e-11;
  bool IsValid(std::string* why) const;
};

struct Certificate {
  ConstraintKind constraint = ConstraintKind::kTorqueSpeed;
  int joint = -1;  // dof index; -1 for the ZMP
  double time_s = 0.0;
  Side side = Side::kUpper;
  double value = 0.0;  // the DLCC this row allows (kg), or the violation for pass/fail rows
};

struct GivenPathSeries {
  std::vector<double> t_s;
  std::vector<Eigen::VectorXd> q, qd, qdd, qddd;
  std::vector<Eigen::VectorXd> tau_Nm, tau_lower_Nm, tau_upper_Nm;  // tau at the DLCC
  std::vector<double> zmp_x_m, zmp_lower_m, zmp_upper_m;           // empty without a support
  std::vector<Eigen::Vector3d> ee_m;
};

// How closely the samples follow a Cartesian task: the largest distance of the tool point from the
// path in the constrained coordinates, and the largest angle between the tool's orientation (or
// tool axis) and the one the task asks, with the times where they occur.
struct PathTracking {
  double position_error_m = 0.0, position_at_s = 0.0;
  std::optional<double> orientation_error_rad, orientation_at_s;
};

// kOk: dlcc_kg is the capacity (infinite when no enabled row depends on the payload);
// kInfeasibleWithoutPayload: a row is violated even unloaded, dlcc_kg 0, limited_by says where;
// kPathFailed: the path could not be followed (path_failure says where).
enum class GivenPathStatus { kOk, kInfeasibleWithoutPayload, kPathFailed };
const char* ToString(GivenPathStatus status);  // "ok", "infeasible_without_payload", "path_failed"

// status and message (one sentence a user can read): util/outcome.h.
struct GivenPathResult : Outcome<GivenPathStatus, GivenPathStatus::kPathFailed> {
  using Status = GivenPathStatus;
  double dlcc_kg = 0.0;
  Certificate limited_by;
  std::optional<double> torque_only_dlcc_kg;    // torque-speed rows alone
  std::optional<double> torque_speed_dlcc_kg;   // per constraint (same as torque-only)
  std::optional<double> zmp_dlcc_kg;
  // Largest payload held at rest at each end (torque rows at q' = q'' = 0); min of the two.
  std::optional<double> static_capacity_start_kg, static_capacity_end_kg, static_capacity_kg;
  bool joint_limits_ok = true;
  std::optional<double> worst_joint_limit_margin_rad;  // min over samples of distance to a limit
  bool jerk_ok = true;
  std::optional<double> worst_jerk_margin_rad_s3;      // min over samples of limit - |q'''|
  std::optional<PathFailure> path_failure;             // status kPathFailed
  int samples = 0;
  std::optional<PathTracking> tracking;  // Cartesian tasks
  GivenPathSeries series;
};

// `options` must be valid (IsValid); jobs/ validates a user's before they get here.
GivenPathResult SolveGivenPath(const Model& model, const Task& task,
                               const ConstraintSet& constraints, const GivenPathOptions& options);

// Affine rows a + m_l b <= c of one joint state: the building block the solver minimises over,
// public so that tests and the optimal-trajectory code can check the same rows independently.
struct ConstraintRow {
  ConstraintKind constraint;
  int joint;
  Side side;
  double a, b, c;
};
// (At state.t_s: it sets data's time.)
void EvaluateRows(const Model& model, DynamicsData& data, const ConstraintSet& constraints,
                  const JointState& state, std::vector<ConstraintRow>* rows);

// Largest payload the robot holds at rest in configuration q (torque rows only), at time t_s of
// the task: the active joints stand still, driven joints (model.h) move as prescribed then.
double StaticCapacity(const Model& model, DynamicsData& data, const Eigen::VectorXd& q, double t_s);

}  // namespace dlcc::engine

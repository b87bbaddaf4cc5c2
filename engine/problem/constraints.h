// The vocabulary every DLCC problem is stated in (docs/METHOD.md section 3): which constraints a
// job states, their kinds and sides, how the torques of a discrete grid become a function of
// time, and a violation of one constraint at one time. The given path, the ILP, the continuous
// verification and the Ipopt cross-check all speak it; the rows themselves are in rows.h.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

namespace dlcc::engine {

enum class ConstraintKind { kTorqueSpeed, kJointLimits, kZmp, kJerk };
enum class Side { kUpper, kLower };
const char* ToString(ConstraintKind kind);  // "torque_speed", "joint_limits", "zmp", "jerk"
const char* ToString(Side side);            // "upper", "lower"

struct ConstraintSet {
  bool torque_speed = true;  // -k1 - k2 q' <= tau <= k1 - k2 q' on every active joint
  bool joint_limits = true;  // q_min <= q <= q_max where the model has limits
  bool zmp = false;          // the ZMP stays on the support; requires model.support
  std::optional<Eigen::VectorXd> jerk_max_rad_s3;  // |q'''| <= limit per joint, when set
};

// How the torques tau(0..m-1) of the m intervals of a grid become a function of time.
enum class TorqueHold {
  kZeroOrder,  // tau(j) on [t_j, t_j+1): the ILP's Euler model's assumption
  kLinear,     // tau(j) -> tau(j+1) linearly on [t_j, t_j+1); the last interval holds tau(m-1)
};

// What a Violation is of: a constraint kind, or (a verification's failures only) the continuous
// end state missing its target. kNone: no constraint applies (an empty worst).
enum class ViolationKind { kNone, kTorqueSpeed, kJointLimits, kZmp, kJerk, kFinalState };
const char* ToString(ViolationKind kind);  // "", "torque_speed", ..., "jerk", "final_state"
ViolationKind Of(ConstraintKind kind);
// The constraint kind a violation is of; none for kNone and kFinalState.
std::optional<ConstraintKind> ConstraintOf(ViolationKind kind);

// The bound a violation is at: upper or lower, or for a final-state error the position or the
// velocity that misses.
enum class ViolationSide { kUpper, kLower, kPosition, kVelocity };
const char* ToString(ViolationSide side);  // "upper", "lower", "position", "velocity"
ViolationSide Of(Side side);

struct Violation {
  double value = 0.0;       // > 0 is a violation, <= 0 a margin, in the constraint's unit
  ViolationKind kind = ViolationKind::kNone;
  int joint = -1;           // dof index; -1 for the ZMP
  double time_s = 0.0;
  ViolationSide side = ViolationSide::kUpper;
  double limit = 0.0;       // what the value is measured against (0 for a final-state error): the
                            // bound itself (stall torque, joint limit, support edge, jerk limit)
  bool empty() const { return kind == ViolationKind::kNone; }
};

}  // namespace dlcc::engine

#include "engine/problem/constraints.h"

namespace dlcc::engine {

const char* ToString(ConstraintKind kind) {
  switch (kind) {
    case ConstraintKind::kTorqueSpeed:
      return "torque_speed";
    case ConstraintKind::kJointLimits:
      return "joint_limits";
    case ConstraintKind::kZmp:
      return "zmp";
    case ConstraintKind::kJerk:
      return "jerk";
  }
  return "?";
}

const char* ToString(Side side) { return side == Side::kUpper ? "upper" : "lower"; }

}  // namespace dlcc::engine

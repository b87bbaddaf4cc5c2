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

const char* ToString(ViolationKind kind) {
  if (kind == ViolationKind::kNone) return "";
  if (kind == ViolationKind::kFinalState) return "final_state";
  return ToString(*ConstraintOf(kind));
}

ViolationKind Of(ConstraintKind kind) {
  switch (kind) {
    case ConstraintKind::kTorqueSpeed:
      return ViolationKind::kTorqueSpeed;
    case ConstraintKind::kJointLimits:
      return ViolationKind::kJointLimits;
    case ConstraintKind::kZmp:
      return ViolationKind::kZmp;
    case ConstraintKind::kJerk:
      return ViolationKind::kJerk;
  }
  return ViolationKind::kNone;
}

std::optional<ConstraintKind> ConstraintOf(ViolationKind kind) {
  switch (kind) {
    case ViolationKind::kTorqueSpeed:
      return ConstraintKind::kTorqueSpeed;
    case ViolationKind::kJointLimits:
      return ConstraintKind::kJointLimits;
    case ViolationKind::kZmp:
      return ConstraintKind::kZmp;
    case ViolationKind::kJerk:
      return ConstraintKind::kJerk;
    case ViolationKind::kNone:
    case ViolationKind::kFinalState:
      break;
  }
  return std::nullopt;
}

const char* ToString(ViolationSide side) {
  switch (side) {
    case ViolationSide::kUpper:
      return "upper";
    case ViolationSide::kLower:
      return "lower";
    case ViolationSide::kPosition:
      return "position";
    case ViolationSide::kVelocity:
      return "velocity";
  }
  return "?";
}

ViolationSide Of(Side side) { return side == Side::kUpper ? ViolationSide::kUpper : ViolationSide::kLower; }

}  // namespace dlcc::engine

// Which coordinates of the tool a Cartesian task fixes, and the values they must take: a subset
// of the tool point's world position (x, y, z), and optionally the tool link's orientation, either
// all of it (3 coordinates) or the direction of one axis of the tool link (2 coordinates: the
// rotation about that axis stays free). Value types, shared by the task (path.h), inverse
// kinematics and differential kinematics.
#pragma once

#include <array>

#include <Eigen/Core>

namespace dlcc::engine {

enum class OrientationMode {
  kFree,      // the orientation is not part of the task
  kFull,      // world_R_tool follows a given rotation
  kToolAxis,  // one tool-link axis points along a given world direction
};

struct ToolCoordinates {
  std::array<bool, 3> position = {true, true, true};  // world x, y, z of the tool point
  OrientationMode orientation = OrientationMode::kFree;
  Eigen::Vector3d tool_axis = Eigen::Vector3d::UnitZ();  // kToolAxis: unit, tool link frame

  int PositionCount() const {
    return static_cast<int>(position[0]) + static_cast<int>(position[1]) +
           static_cast<int>(position[2]);
  }
  int OrientationCount() const {
    return orientation == OrientationMode::kFull ? 3 : orientation == OrientationMode::kToolAxis ? 2 : 0;
  }
  int Count() const { return PositionCount() + OrientationCount(); }
};

// Where the tool must be at one point of the path.
struct ToolTarget {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // kFull: world_R_tool
  Eigen::Vector3d direction = -Eigen::Vector3d::UnitZ();  // kToolAxis: unit, world
};

}  // namespace dlcc::engine

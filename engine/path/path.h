// Paths and time laws (METHOD section 4): a geometric curve P(s), s in [0, 1], re-timed by a
// rest-to-rest time law s(t) over a duration. Cartesian curves live in the world frame (3-D;
// planar tasks ignore y); joint-space curves have one coordinate per active joint.
// Value types, immutable after construction, safe to share between threads.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/ik/tool_coordinates.h"

namespace dlcc::engine {

enum class TimeLaw {
  kCubic,    // s = 3u^2 - 2u^3
  kQuintic,  // s = 10u^3 - 15u^4 + 6u^5
};

// s(t) and its first three time derivatives (1/s, 1/s^2, 1/s^3).
struct TimeLawValue {
  double s = 0.0, s_t = 0.0, s_tt = 0.0, s_ttt = 0.0;
};
TimeLawValue EvaluateTimeLaw(TimeLaw law, double t_s, double duration_s);

// A curve value and its first three derivatives with respect to the path parameter s.
struct CurveSample {
  Eigen::VectorXd value, d1, d2, d3;
};

class Curve {
 public:
  static Curve Linear(const Eigen::Vector3d& start, const Eigen::Vector3d& end);
  // Circle in the x-z plane through `center`; angle from +x towards +z.
  static Curve Circular(const Eigen::Vector3d& center, double radius, double start_angle_rad,
                        double end_angle_rad);
  // Natural cubic spline through the points (all of one size >= 1), parametrised by normalised
  // chord length. Requires >= 2 points and no two consecutive points equal.
  static Curve Spline(const std::vector<Eigen::VectorXd>& points);

  int dimension() const { return dimension_; }
  // Defined for s outside [0, 1] too (the end pieces extend), which finite differences use.
  void Evaluate(double s, CurveSample* out) const;

 private:
  enum class Kind { kLinear, kCircular, kSpline };
  Kind kind_ = Kind::kLinear;
  int dimension_ = 0;
  Eigen::VectorXd a_, b_;                      // linear: start, end; circular: center
  double radius_ = 0.0, angle0_ = 0.0, angle1_ = 0.0;
  std::vector<double> knots_;                  // spline knots in [0, 1]
  std::vector<Eigen::VectorXd> points_, second_;  // spline values and second derivatives
};

// What the task asks of the end effector (or the joints).
struct Task {
  enum class Space { kCartesian, kJoint };
  Space space = Space::kCartesian;
  Curve path;
  // Cartesian tasks: which coordinates of the tool the path fixes. A planar task given as
  // [x, z] points constrains x and z only; an orientation adds 3 (full) or 2 (a tool axis).
  ToolCoordinates coordinates;
  // kFull: world_R_tool at s = 0 and s = 1, and between them the shortest rotation from one to
  // the other at a constant rate in s (slerp), so it follows the same time law as the point.
  Eigen::Quaterniond orientation_start = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond orientation_end = Eigen::Quaterniond::Identity();
  // kToolAxis: the world direction the tool axis keeps (unit).
  Eigen::Vector3d axis_direction = -Eigen::Vector3d::UnitZ();
  // Redundant arms (more active joints than constrained coordinates): at every point of the path
  // q is the configuration nearest to `posture_rad` in the weighted norm
  //   min (q - posture)^T diag(weights) (q - posture)  subject to the task,
  // the weighted pseudo-inverse with a null-space pull towards the posture, converged.
  // Empty posture: the task must be square.
  Eigen::VectorXd posture_rad, posture_weights;
  TimeLaw time_law = TimeLaw::kCubic;
  double duration_s = 1.0;
  std::optional<Eigen::VectorXd> ik_seed_rad;  // seeds IK at the start (branch choice)

  int TaskDimension() const;  // number of constrained coordinates (Cartesian) or dof (joint)
  bool Redundant() const { return posture_rad.size() > 0; }
  // The tool's target at path parameter s (any s: the rotation extends beyond [0, 1] at the same
  // rate), given the path's point there.
  ToolTarget TargetAt(double s, const Eigen::Vector3d& point_m) const;
  // kFull: the target's world angular velocity per unit s, constant along the slerp.
  Eigen::Vector3d OrientationRatePerS() const;
};

}  // namespace dlcc::engine

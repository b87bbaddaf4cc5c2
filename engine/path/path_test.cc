// Paths and time laws: derivatives against central differences, rest-to-rest boundary values,
// the spline through its points, and joint trajectories consistent with the path (J q' = p'),
// also for pose tasks on the unedited UR5 URDF (full orientation by slerp, a held tool axis): the
// pose, its velocity and acceleration along the samples, and the IK residual's exact Jacobian.
#include <fstream>
#include <random>
#include <sstream>
#include <variant>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "engine/model/builders.h"
#include "engine/path/joint_trajectory.h"
#include "engine/path/path.h"

namespace dlcc::engine {
namespace {

TEST(TimeLaw, RestToRestAndDerivatives) {
  for (TimeLaw law : {TimeLaw::kCubic, TimeLaw::kQuintic}) {
    const double T = 1.7;
    EXPECT_NEAR(EvaluateTimeLaw(law, 0.0, T).s, 0.0, 1e-15);
    EXPECT_NEAR(EvaluateTimeLaw(law, T, T).s, 1.0, 1e-15);
    EXPECT_NEAR(EvaluateTimeLaw(law, 0.0, T).s_t, 0.0, 1e-15);
    EXPECT_NEAR(EvaluateTimeLaw(law, T, T).s_t, 0.0, 1e-15);
    for (double t : {0.1, 0.6, 1.3}) {
      const double h = 1e-5;
      const TimeLawValue v = EvaluateTimeLaw(law, t, T), p = EvaluateTimeLaw(law, t + h, T),
                         m = EvaluateTimeLaw(law, t - h, T);
      EXPECT_NEAR(v.s_t, (p.s - m.s) / (2 * h), 1e-8);
      EXPECT_NEAR(v.s_tt, (p.s_t - m.s_t) / (2 * h), 1e-7);
      EXPECT_NEAR(v.s_ttt, (p.s_tt - m.s_tt) / (2 * h), 1e-6);
    }
  }
  EXPECT_NEAR(EvaluateTimeLaw(TimeLaw::kQuintic, 0.0, 1.0).s_tt, 0.0, 1e-15);
}

TEST(Curve, DerivativesMatchDifferences) {
  std::vector<Eigen::VectorXd> points = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0.5),
                                         Eigen::Vector3d(1.5, 0.2, 1.5), Eigen::Vector3d(2, 0, 1)};
  const Curve curves[] = {Curve::Linear({0, 0, 0}, {1, 2, 3}), Curve::Circular({0.1, 0, 0.2}, 0.3, 3.0, 0.2),
                          Curve::Spline(points)};
  for (const Curve& c : curves) {
    for (double s : {0.05, 0.4, 0.77}) {
      const double h = 1e-6;
      CurveSample v, p, m;
      c.Evaluate(s, &v);
      c.Evaluate(s + h, &p);
      c.Evaluate(s - h, &m);
      EXPECT_LT((v.d1 - (p.value - m.value) / (2 * h)).norm(), 1e-7);
      EXPECT_LT((v.d2 - (p.d1 - m.d1) / (2 * h)).norm(), 1e-6);
    }
  }
  CurveSample at;
  const Curve spline = Curve::Spline(points);
  spline.Evaluate(0.0, &at);
  EXPECT_LT((at.value - points[0]).norm(), 1e-14);
  spline.Evaluate(1.0, &at);
  EXPECT_LT((at.value - points[3]).norm(), 1e-14);
  Curve::Circular({0.1, 0, 0.2}, 0.3, 3.0, 0.2).Evaluate(1.0, &at);
  EXPECT_NEAR(at.value.x(), 0.1 + 0.3 * std::cos(0.2), 1e-15);
  EXPECT_NEAR(at.value.z(), 0.2 + 0.3 * std::sin(0.2), 1e-15);
}

TEST(JointTrajectory, FollowsThePathWithConsistentDerivatives) {
  const Model model = *BuildPreset("arm2");
  Task task;
  task.path = Curve::Circular({0.159, 0.0, 0.1935}, 0.09, M_PI, 0.0);
  task.coordinates.position = {true, false, true};
  task.time_law = TimeLaw::kQuintic;
  task.duration_s = 1.0;
  task.ik_seed_rad = Eigen::Vector2d(0.6, 1.5);
  JointTrajectory trajectory(model, task);
  std::vector<JointState> states;
  ASSERT_FALSE(trajectory.Sample(401, &states));
  DynamicsData data(model);
  ToolKinematics tool(2);
  for (size_t k = 1; k + 1 < states.size(); ++k) {
    const JointState& s = states[k];
    ComputeToolKinematics(model, data, s.q, s.qd, s.qdd, &tool);
    const TimeLawValue law = EvaluateTimeLaw(task.time_law, s.t_s, task.duration_s);
    CurveSample c;
    task.path.Evaluate(law.s, &c);
    EXPECT_LT(std::hypot(tool.position_m.x() - c.value[0], tool.position_m.z() - c.value[2]), 1e-10);
    const Eigen::Vector3d v = Eigen::Vector3d(c.d1) * law.s_t;
    EXPECT_LT(std::hypot(tool.velocity_m_s.x() - v.x(), tool.velocity_m_s.z() - v.z()), 1e-9);
    const Eigen::Vector3d a = Eigen::Vector3d(c.d2) * law.s_t * law.s_t + Eigen::Vector3d(c.d1) * law.s_tt;
    EXPECT_LT(std::hypot(tool.acceleration_m_s2.x() - a.x(), tool.acceleration_m_s2.z() - a.z()), 1e-8);
    // q''' against a difference of q'' between neighbours.
    const double dt = states[k + 1].t_s - states[k - 1].t_s;
    const Eigen::VectorXd jerk = (states[k + 1].qdd - states[k - 1].qdd) / dt;
    EXPECT_LT((s.qddd - jerk).norm(), 2e-3 * std::max(1.0, s.qddd.norm()));
  }
}

TEST(JointTrajectory, UnreachableStartNamesPointAndDistance) {
  const Model model = *BuildPreset("arm2");
  Task task;
  task.path = Curve::Linear({0.8, 0.0, 0.0}, {0.3, 0.0, 0.0});
  task.coordinates.position = {true, false, true};
  JointTrajectory trajectory(model, task);
  auto failure = trajectory.Start();
  ASSERT_TRUE(failure);
  EXPECT_NEAR(failure->distance_m, 0.8 - 0.49, 1e-6);
  EXPECT_NE(failure->message.find("x 0.8"), std::string::npos) << failure->message;
}

// The unedited UR5 URDF; motors from its <limit effort velocity>; the joints not listed held at 0.
Model Ur5(const std::vector<std::string>& active) {
  std::ifstream file(DLCC_UR5_URDF);
  std::ostringstream text;
  text << file.rdbuf();
  UrdfSpec spec;
  spec.name = "ur5";
  spec.xml = text.str();
  spec.active_joints = active;
  spec.tool_link = "tool0";
  ModelOrErrors built = BuildFromUrdf(spec);
  EXPECT_TRUE(std::holds_alternative<Model>(built));
  return std::get<Model>(std::move(built));
}

const std::vector<std::string> kUr5Joints = {"shoulder_pan_joint", "shoulder_lift_joint",
                                             "elbow_joint",        "wrist_1_joint",
                                             "wrist_2_joint",      "wrist_3_joint"};

double AngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

// A pose task around the tool pose at q_seed: the point moves by `move`, and the orientation
// turns by 40 degrees about a tilted axis (kFull) or keeps the tool's z axis (kToolAxis).
Task PoseTaskFrom(const Model& model, const Eigen::VectorXd& q_seed, OrientationMode mode) {
  DynamicsData data(model);
  ToolKinematics tool(model.dof());
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.dof());
  ComputeToolKinematics(model, data, q_seed, zero, zero, &tool);
  Task task;
  const Eigen::Vector3d move(0.12, -0.1, 0.08);
  task.path = Curve::Linear(tool.position_m, tool.position_m + move);
  task.time_law = TimeLaw::kQuintic;
  task.duration_s = 0.8;
  task.ik_seed_rad = q_seed;
  task.coordinates.orientation = mode;
  task.orientation_start = Eigen::Quaterniond(tool.rotation);
  task.orientation_end = task.orientation_start *
                         Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -1.0, 0.5).normalized()));
  task.coordinates.tool_axis = Eigen::Vector3d::UnitZ();
  task.axis_direction = tool.rotation * Eigen::Vector3d::UnitZ();
  return task;
}

// How far sample `s` of a full-pose task is from the task: the pose (position, angle) and the
// tool's velocity, angular velocity, acceleration and angular acceleration (norms of the misses).
struct PoseMiss {
  double position_m, angle_rad, velocity, angular_velocity, acceleration, angular_acceleration;
};
PoseMiss MissOfSample(const Model& model, const Task& task, const JointState& s) {
  DynamicsData data(model);
  ToolKinematics tool(model.dof());
  ComputeToolKinematics(model, data, s.q, s.qd, s.qdd, &tool);
  const TimeLawValue law = EvaluateTimeLaw(task.time_law, s.t_s, task.duration_s);
  CurveSample c;
  task.path.Evaluate(law.s, &c);
  const ToolTarget target = task.TargetAt(law.s, c.value);
  const Eigen::Vector3d rate = task.OrientationRatePerS();
  const Eigen::Vector3d a = Eigen::Vector3d(c.d2) * law.s_t * law.s_t + Eigen::Vector3d(c.d1) * law.s_tt;
  return {(tool.position_m - target.position_m).norm(),
          AngleBetween(tool.rotation, target.rotation),
          (tool.velocity_m_s - Eigen::Vector3d(c.d1) * law.s_t).norm(),
          (tool.angular_velocity_rad_s - rate * law.s_t).norm(),
          (tool.acceleration_m_s2 - a).norm(),
          (tool.angular_acceleration_rad_s2 - rate * law.s_tt).norm()};
}

TEST(JointTrajectory, AUr5FollowsAFullPoseWithItsVelocityAndAcceleration) {
  const Model model = Ur5(kUr5Joints);
  Eigen::VectorXd seed(6);
  seed << 0.3, -1.3, 1.6, -1.9, -1.5, 0.2;
  const Task task = PoseTaskFrom(model, seed, OrientationMode::kFull);
  ASSERT_EQ(task.TaskDimension(), 6);
  JointTrajectory trajectory(model, task);
  std::vector<JointState> states;
  const auto failure = trajectory.Sample(301, &states);
  ASSERT_FALSE(failure) << failure->message;
  double worst_position = 0.0, worst_angle = 0.0;
  EXPECT_NEAR(task.OrientationRatePerS().norm(), 0.7, 1e-12);
  for (size_t k = 0; k < states.size(); ++k) {
    const PoseMiss miss = MissOfSample(model, task, states[k]);
    worst_position = std::max(worst_position, miss.position_m);
    worst_angle = std::max(worst_angle, miss.angle_rad);
    EXPECT_LT(miss.velocity, 1e-9) << k;
    EXPECT_LT(miss.angular_velocity, 1e-9) << k;
    EXPECT_LT(miss.acceleration, 1e-8) << k;
    EXPECT_LT(miss.angular_acceleration, 1e-8) << k;
  }
  EXPECT_LT(worst_position, 1e-9);
  EXPECT_LT(worst_angle, 1e-9);
  // The end pose is the end orientation, not its 180-degree twin.
  EXPECT_LT(AngleBetween(task.TargetAt(1.0, Eigen::Vector3d::Zero()).rotation,
                         task.orientation_end.toRotationMatrix()), 1e-12);
}

TEST(JointTrajectory, AFiveJointUr5KeepsItsToolAxisAlongTheDirection) {
  const Model model = Ur5({kUr5Joints.begin(), kUr5Joints.begin() + 5});
  Eigen::VectorXd seed(5);
  seed << 0.3, -1.3, 1.6, -1.9, -1.5;
  const Task task = PoseTaskFrom(model, seed, OrientationMode::kToolAxis);
  ASSERT_EQ(task.TaskDimension(), 5);
  JointTrajectory trajectory(model, task);
  std::vector<JointState> states;
  const auto failure = trajectory.Sample(301, &states);
  ASSERT_FALSE(failure) << failure->message;
  DynamicsData data(model);
  ToolKinematics tool(5);
  for (const JointState& s : states) {
    ComputeToolKinematics(model, data, s.q, s.qd, s.qdd, &tool);
    const Eigen::Vector3d axis = tool.rotation * Eigen::Vector3d::UnitZ();
    EXPECT_LT((axis - task.axis_direction).norm(), 1e-9);
    // d/dt a = w x a and d2/dt2 a = alpha x a + w x (w x a) vanish with it.
    const Eigen::Vector3d& w = tool.angular_velocity_rad_s;
    EXPECT_LT(w.cross(axis).norm(), 1e-9);
    EXPECT_LT((tool.angular_acceleration_rad_s2.cross(axis) + w.cross(w.cross(axis))).norm(), 1e-8);
  }
}

// The residual's Jacobian (what Newton and Levenberg-Marquardt step with) against central
// differences, for both orientation modes, away from the solution.
TEST(InverseKinematics, PoseResidualJacobiansMatchCentralDifferences) {
  std::mt19937 rng(43);
  std::uniform_real_distribution<double> angle(-2.0, 2.0);
  for (OrientationMode mode : {OrientationMode::kFull, OrientationMode::kToolAxis}) {
    const int n = mode == OrientationMode::kFull ? 6 : 5;
    const Model model = Ur5({kUr5Joints.begin(), kUr5Joints.begin() + n});
    ToolCoordinates coordinates;
    coordinates.orientation = mode;
    coordinates.tool_axis = Eigen::Vector3d(0.2, 0.5, 1.0).normalized();
    InverseKinematics ik(model, coordinates);
    ToolTarget target;
    target.position_m = {0.3, 0.2, 0.4};
    target.rotation = AxisAngle(Eigen::Vector3d(1, 2, 3).normalized(), 0.9);
    target.direction = Eigen::Vector3d(0.1, -0.3, -1.0).normalized();
    for (int trial = 0; trial < 5; ++trial) {
      Eigen::VectorXd q(n);
      for (int k = 0; k < n; ++k) q[k] = angle(rng);
      Eigen::VectorXd r, rp, rm;
      Eigen::MatrixXd J, unused;
      ik.Evaluate(q, target, &r, &J);
      ASSERT_EQ(r.size(), coordinates.Count());
      for (int j = 0; j < n; ++j) {
        const double h = 1e-6;
        Eigen::VectorXd plus = q, minus = q;
        plus[j] += h;
        minus[j] -= h;
        ik.Evaluate(plus, target, &rp, nullptr);
        ik.Evaluate(minus, target, &rm, nullptr);
        // Relative: far from the target the residuals (tangents of half angles) grow steep.
        const Eigen::VectorXd difference = (rp - rm) / (2 * h);
        EXPECT_LT((J.col(j) - difference).norm(), 1e-7 * std::max(1.0, difference.norm()))
            << static_cast<int>(mode) << " joint " << j << " residual " << r.norm();
      }
    }
  }
}

// A redundant arm: the Panda with all 7 joints on a 6-coordinate pose task, each sample the
// configuration nearest a posture. The pose, its velocity and acceleration follow the path; the
// samples are the constrained minimum (the posture pull has no component left in the task's
// null space); q' and q'' agree with differences of neighbouring samples.
TEST(JointTrajectory, ARedundantPandaFollowsThePoseNearestItsPosture) {
  std::ifstream file(DLCC_PANDA_URDF);
  std::ostringstream text;
  text << file.rdbuf();
  UrdfSpec spec;
  spec.xml = text.str();
  for (int i = 1; i <= 7; ++i) spec.active_joints.push_back("panda_joint" + std::to_string(i));
  spec.tool_link = "panda_hand_tcp";
  ModelOrErrors built = BuildFromUrdf(spec);
  ASSERT_TRUE(std::holds_alternative<Model>(built));
  const Model model = std::get<Model>(std::move(built));
  // The hand turned by 60 degrees about the vertical while it moves 30 cm (as a user's job).
  Task task;
  task.path = Curve::Linear({0.5, -0.15, 0.35}, {0.45, 0.15, 0.45});
  task.time_law = TimeLaw::kQuintic;
  task.duration_s = 1.0;
  task.coordinates.orientation = OrientationMode::kFull;
  task.orientation_start = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  task.orientation_end = Eigen::AngleAxisd(M_PI / 3, Eigen::Vector3d::UnitZ()) * task.orientation_start;
  Eigen::VectorXd seed(7);
  seed << 0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785;
  task.ik_seed_rad = seed;
  ASSERT_EQ(task.TaskDimension(), 6);
  task.posture_rad = Eigen::VectorXd(7);
  task.posture_weights = Eigen::VectorXd(7);
  for (int k = 0; k < 7; ++k) {
    task.posture_rad[k] = 0.5 * (model.q_lower_rad[k] + model.q_upper_rad[k]);
    task.posture_weights[k] = 4.0 / std::pow(model.q_upper_rad[k] - model.q_lower_rad[k], 2);
  }
  JointTrajectory trajectory(model, task);
  std::vector<JointState> states;
  const auto failure = trajectory.Sample(201, &states);
  ASSERT_FALSE(failure) << failure->message;
  InverseKinematics ik(model, task.coordinates);
  for (size_t k = 0; k < states.size(); ++k) {
    const JointState& s = states[k];
    const PoseMiss miss = MissOfSample(model, task, s);
    EXPECT_LT(miss.position_m, 1e-12) << k;
    EXPECT_LT(miss.angle_rad, 1e-12) << k;
    EXPECT_LT(miss.velocity, 1e-7) << k;
    EXPECT_LT(miss.angular_velocity, 1e-7) << k;
    EXPECT_LT(miss.acceleration, 1e-6) << k;
    EXPECT_LT(miss.angular_acceleration, 1e-6) << k;
    const TimeLawValue law = EvaluateTimeLaw(task.time_law, s.t_s, task.duration_s);
    CurveSample c;
    task.path.Evaluate(law.s, &c);
    const ToolTarget target = task.TargetAt(law.s, c.value);
    // Optimality: W (q - posture) lies in the row space of J, so its null-space part vanishes.
    Eigen::VectorXd r;
    Eigen::MatrixXd J;
    ik.Evaluate(s.q, target, &r, &J);
    const Eigen::VectorXd gradient = task.posture_weights.cwiseProduct(s.q - task.posture_rad);
    const Eigen::VectorXd in_rows = J.transpose() * (J * J.transpose()).ldlt().solve(J * gradient);
    EXPECT_LT((gradient - in_rows).norm(), 1e-10) << k;
    if (k > 0 && k + 1 < states.size()) {
      const double dt = states[k + 1].t_s - states[k - 1].t_s;
      EXPECT_LT((s.qd - (states[k + 1].q - states[k - 1].q) / dt).norm(), 1e-3 * std::max(1.0, s.qd.norm()));
      EXPECT_LT((s.qdd - (states[k + 1].qd - states[k - 1].qd) / dt).norm(), 1e-2 * std::max(1.0, s.qdd.norm()));
    }
  }
}

}  // namespace
}  // namespace dlcc::engine

// Paths and time laws: derivatives against central differences, rest-to-rest boundary values,
// the spline through its points, and joint trajectories consistent with the path (J q' = p').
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
  task.constrained = {true, false, true};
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
  task.constrained = {true, false, true};
  JointTrajectory trajectory(model, task);
  auto failure = trajectory.Start();
  ASSERT_TRUE(failure);
  EXPECT_NEAR(failure->distance_m, 0.8 - 0.49, 1e-6);
  EXPECT_NE(failure->message.find("x 0.8"), std::string::npos) << failure->message;
}

}  // namespace
}  // namespace dlcc::engine

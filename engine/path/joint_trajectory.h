// A Task (path.h) turned into joint space: q(t), q'(t), q''(t), q'''(t) by inverse kinematics at
// the path point and differential kinematics (METHOD section 4):
//   J q_s = P_s,   J q_ss = P_ss - (dJ/ds) q_s,   q_sss by a central difference of q_ss,
// then the chain rule through the time law s(t). Sample() differences q_ss between neighbouring
// samples instead where they are far enough apart, which saves two IK solves per sample. Joint-space tasks are differentiated exactly.
// A model with driven joints (model.h) is solved with them at their angles at t = 0: the path is
// fixed to the robot as it stands then, so it moves with the body the arm is mounted on.
// Not thread-safe (owns an IK solver and a dynamics workspace); the Model may be shared.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

#include "engine/dynamics/dynamics.h"
#include "engine/ik/inverse_kinematics.h"
#include "engine/model/model.h"
#include "engine/path/path.h"

namespace dlcc::engine {

struct JointState {
  double t_s = 0.0;
  Eigen::VectorXd q, qd, qdd, qddd;  // rad, rad/s, rad/s^2, rad/s^3
};

// Why the path cannot be followed at some time.
struct PathFailure {
  double t_s = 0.0;
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();
  double distance_m = 0.0;  // from the closest reachable point
  std::string message;
};

class JointTrajectory {
 public:
  JointTrajectory(const Model& model, const Task& task);

  // Solves the start configuration (global IK, seeded by task.ik_seed_rad). Call first.
  std::optional<PathFailure> Start();
  const Eigen::VectorXd& start_q() const { return start_q_; }

  // The joint state at time t; `seed_q` is a nearby solution (the previous sample's q).
  // Without `with_jerk` q''' is left zero, which saves two of the three IK solves.
  std::optional<PathFailure> At(double t_s, const Eigen::VectorXd& seed_q, JointState* out,
                                bool with_jerk = true);

  // The whole path on `samples` equally spaced times, each seeded by the previous one.
  std::optional<PathFailure> Sample(int samples, std::vector<JointState>* out);

 private:
  struct Geometry {
    Eigen::VectorXd q, q_s, q_ss;
  };
  std::optional<PathFailure> GeometryAt(double s, double t_s, const Eigen::VectorXd& seed,
                                        Geometry* out);
  // Redundant tasks: q(s) = the task's configuration nearest the posture (path.h), from `q` (a
  // configuration near it); false when it does not converge or leaves the joint limits.
  bool ResolvePosture(const ToolTarget& target, Eigen::VectorXd* q);
  // Redundant tasks: q, q_s, q_ss at s, the derivatives by five-point differences of the
  // resolved q(s) (it is smooth where the task Jacobian has full rank).
  std::optional<PathFailure> RedundantGeometryAt(double s, double t_s, const Eigen::VectorXd& seed,
                                                 Geometry* out);
  // q_sss at s by a central difference of q_ss over +-kThirdDerivativeStep.
  std::optional<PathFailure> ThirdDerivative(double s, double t_s, const Geometry& g,
                                             Eigen::VectorXd* q_sss);
  // Chain rule through the time law.
  static void Assemble(double t_s, const TimeLawValue& law, const Geometry& g,
                       const Eigen::VectorXd& q_sss, JointState* out);

  const Model& model_;
  const Task& task_;
  InverseKinematics ik_;
  DynamicsData data_;
  ToolKinematics tool_;
  CurveSample curve_;
  Eigen::VectorXd start_q_;
  Geometry last_;        // geometry of the last At(), for the next sample's predictor
  double last_s_ = 0.0;
};

}  // namespace dlcc::engine

// The series a result reports for a discrete trajectory (the ILP's Euler optimum or the refined
// continuous one), each quantity measured the way the problem defines it (rows.h), so that what a
// user plots is what the solver constrained and what the verification measured. The serialisers
// only map these fields; they compute nothing.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "engine/model/model.h"
#include "engine/problem/discrete_trajectory.h"

namespace dlcc::engine {

// q'' at the nodes 0..m-1: f of the node state and its interval's torque (from the right).
std::vector<Eigen::VectorXd> NodeAccelerations(const Model& model, const DiscreteTrajectory& t);

// The jerk a limit bounds (docs/METHOD.md section 8), one per interval j = 0..m-1: its mean q''',
// (q''(t_j+1 +) - q''(t_j +)) / p with q''(t_j +) = f(X(j), tau(j), m_l) and, for the last,
// q''(T -) = f(X(m), tau(m-1), m_l) (JerkRows::IntervalMean). On the continuous model this is the
// refinement's jerk row and what the verification measures; on a converged Euler trajectory the
// first m - 1 equal the paper's finite difference (JerkRows::Difference). Stamped at the
// interval's midpoint (j + 1/2) p, like the verification.
std::vector<Eigen::VectorXd> IntervalJerks(const Model& model, const DiscreteTrajectory& t);

struct TrajectorySeries {
  std::vector<double> t_s;                  // the nodes 0..m
  std::vector<Eigen::VectorXd> q, qd;       // at the nodes (rad, rad/s)
  std::vector<double> interval_t_s;         // the intervals' starts 0..m-1
  std::vector<Eigen::VectorXd> qdd;         // NodeAccelerations, at the intervals' starts
  std::vector<Eigen::VectorXd> tau;         // the intervals' torques (N m)
  // The motor's line at the interval's start speed: LowerTorque(q'(j)), UpperTorque(q'(j)).
  std::vector<Eigen::VectorXd> tau_lower, tau_upper;
  std::vector<double> qddd_t_s;             // the intervals' midpoints
  std::vector<Eigen::VectorXd> qddd;        // IntervalJerks (rad/s^3)
  // With a support, at the intervals' starts: the ground's vertical force D (N, the ZMP's
  // denominator) and the ZMP x = N / D (m), NaN where D <= 0 (the foot would have to pull: the
  // ratio is no point on the ground there, and the undivided rows count it as a violation).
  std::vector<double> ground_force_N, zmp_x_m;
  double zmp_lower_m = 0.0, zmp_upper_m = 0.0;  // the stance foot's (without a schedule, every node's)
  // The support's extent at the intervals' starts: each node's phase's (Support::LowerX(t)).
  std::vector<double> zmp_lower_by_node_m, zmp_upper_by_node_m;
  std::vector<Eigen::Vector3d> ee_m;        // the tool point at the nodes (m, world frame)
};

TrajectorySeries SampleTrajectory(const Model& model, const DiscreteTrajectory& t);

}  // namespace dlcc::engine

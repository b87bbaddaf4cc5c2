// Single shooting onto the target (shooting.h) on arm2: a trajectory whose nodes are the open-loop
// states of one torque profile, its torques then disturbed, is corrected back onto its last node,
// as a fixed-step RK4 of its own (no CVODES) confirms; the correction is no larger than the
// disturbance (it is the least one); an end state already on the target is left alone; a
// correction larger than allowed is refused, not made.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/dynamics/dynamics.h"
#include "engine/integrate/shooting.h"
#include "engine/model/builders.h"

namespace dlcc::engine {
namespace {

using Eigen::VectorXd;

// The end state of the zero-order-hold profile t.tau from t's first node, by classical RK4 with
// `steps` fixed steps per interval.
VectorXd OpenLoopEnd(const Model& model, const DiscreteTrajectory& t, int steps) {
  const int n = model.dof();
  DynamicsData data(model);
  VectorXd qdd(n), x(2 * n);
  x << t.q[0], t.qd[0];
  const double dt = t.step_s() / steps;
  for (int j = 0; j < t.intervals(); ++j) {
    auto rhs = [&](const VectorXd& s) {
      ForwardDynamics(model, data, s.head(n), s.tail(n), t.tau[j], t.m_l, qdd);
      VectorXd ds(2 * n);
      ds << s.tail(n), qdd;
      return ds;
    };
    for (int k = 0; k < steps; ++k) {
      const VectorXd k1 = rhs(x), k2 = rhs(x + 0.5 * dt * k1), k3 = rhs(x + 0.5 * dt * k2), k4 = rhs(x + dt * k3);
      x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }
  return x;
}

struct Disturbed {
  Model model;
  DiscreteTrajectory trajectory;  // nodes of the undisturbed profile, torques disturbed
  double disturbance = 0.0;       // 2-norm of the disturbance over the stall torques
};

// arm2, 10 intervals in 0.5 s, 0.7 kg, a smooth torque profile; its open-loop nodes by RK4; then
// every torque moved by `relative` of its stall torque in a pattern of signs.
Disturbed Arm2Disturbed(double relative) {
  std::optional<Model> model = BuildPreset("arm2");
  EXPECT_TRUE(model.has_value());
  Disturbed d{*model, {}, 0.0};
  DiscreteTrajectory& t = d.trajectory;
  const int m = 10, n = d.model.dof();
  t.duration_s = 0.5;
  t.m_l = 0.7;
  t.q.assign(m + 1, VectorXd::Zero(n));
  t.qd.assign(m + 1, VectorXd::Zero(n));
  t.q[0] << 0.3, 1.1;
  t.qd[0] << 0.5, -0.4;
  for (int j = 0; j < m; ++j) {
    t.tau.push_back(VectorXd(n));
    t.tau[j] << 4.0 * std::sin(0.7 * j), -2.0 + 0.3 * j;
  }
  for (int j = 1; j <= m; ++j) {
    DiscreteTrajectory first = t;
    first.tau.resize(j);
    first.duration_s = t.step_s() * j;
    const VectorXd x = OpenLoopEnd(d.model, first, 2000);
    t.q[j] = x.head(n);
    t.qd[j] = x.tail(n);
  }
  double squares = 0.0;
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) {
      const double k1 = d.model.motors[i].stall_torque_Nm;
      const double change = ((j + i) % 3 == 0 ? 1.0 : -0.5) * relative;
      t.tau[j][i] += change * k1;
      squares += change * change;
    }
  }
  d.disturbance = std::sqrt(squares);
  return d;
}

ConstraintSet NoConstraints() {
  ConstraintSet none;
  none.torque_speed = false;
  none.joint_limits = false;
  return none;
}

ShootingOptions Tight() {
  ShootingOptions options;
  options.verify.rtol = 1e-12;
  options.verify.atol = 1e-14;
  options.verify.checks_per_interval = 2;
  options.transition.rtol = 1e-12;
  options.transition.atol = 1e-14;
  return options;
}

TEST(Shooting, DisturbedTorquesAreCorrectedOntoTheTargetAsAnIndependentRk4Confirms) {
  const Disturbed d = Arm2Disturbed(1e-5);
  const int n = d.model.dof(), m = d.trajectory.intervals();
  std::vector<VectorXd> first_tau;
  for (const int threads : {1, 3}) {
    ShootingOptions options = Tight();
    options.threads = threads;
    const ShootingResult r = ShootToTarget(d.model, NoConstraints(), d.trajectory, options);
    std::printf("threads %d: %s %s\n", threads, ToString(r.status), r.message.c_str());
    ASSERT_TRUE(r.reached()) << r.message;
    EXPECT_GT(r.initial_error, 1e-6);  // the disturbance moved the end state
    EXPECT_LE(r.final_error, options.tolerance);
    EXPECT_LE(r.independent_error, 1e-8);
    EXPECT_GE(r.iterations, 1);
    EXPECT_GT(r.sensitivity, 0.0);
    // The least change: never larger than the disturbance it undoes (which is one such change).
    EXPECT_LE(r.max_torque_change, d.disturbance);
    EXPECT_GT(r.max_torque_change, 0.0);
    // The payload and the target stay; the inner nodes are the open-loop states.
    EXPECT_EQ(r.trajectory.m_l, d.trajectory.m_l);
    EXPECT_EQ(r.trajectory.q[m], d.trajectory.q[m]);
    EXPECT_EQ(r.trajectory.qd[m], d.trajectory.qd[m]);
    const VectorXd end = OpenLoopEnd(d.model, r.trajectory, 4000);
    VectorXd target(2 * n);
    target << d.trajectory.q[m], d.trajectory.qd[m];
    EXPECT_LE((end - target).cwiseAbs().maxCoeff(), 1e-8) << "RK4 disagrees with the shooting's end state";
    // The same bits on any number of threads.
    if (first_tau.empty()) first_tau = r.trajectory.tau;
    for (int j = 0; j < m; ++j) EXPECT_EQ(r.trajectory.tau[j], first_tau[j]) << "interval " << j;
    const VectorXd before = OpenLoopEnd(d.model, d.trajectory, 4000);
    EXPECT_GT((before - target).cwiseAbs().maxCoeff(), 1e-6);
  }
}

TEST(Shooting, AnEndStateAlreadyOnTheTargetNeedsNoCorrection) {
  // The nodes are the torques' own open-loop states, by RK4: 1.2e-9 from CVODES' (RK4's error).
  const Disturbed d = Arm2Disturbed(0.0);
  ShootingOptions options = Tight();
  options.tolerance = 1e-8;
  const ShootingResult r = ShootToTarget(d.model, NoConstraints(), d.trajectory, options);
  ASSERT_TRUE(r.reached()) << r.message;
  EXPECT_EQ(r.iterations, 0);
  EXPECT_LE(r.initial_error, options.tolerance);
  EXPECT_EQ(r.max_torque_change, 0.0);
  EXPECT_TRUE(std::isnan(r.sensitivity));  // never computed: reported as unknown, not as 0
  EXPECT_NE(r.message.find("No correction needed"), std::string::npos) << r.message;
  for (int j = 0; j < d.trajectory.intervals(); ++j) EXPECT_EQ(r.trajectory.tau[j], d.trajectory.tau[j]);
}

TEST(Shooting, ACorrectionLargerThanAllowedIsRefusedNotMade) {
  const Disturbed d = Arm2Disturbed(1e-2);
  ShootingOptions options = Tight();
  options.max_torque_change = 1e-4;
  const ShootingResult r = ShootToTarget(d.model, NoConstraints(), d.trajectory, options);
  EXPECT_EQ(r.status, ShootingStatus::kNotReached);
  EXPECT_NE(r.message.find("stall torque"), std::string::npos) << r.message;
  EXPECT_GT(r.max_torque_change, options.max_torque_change);
}

TEST(Shooting, BadOptionsAndInputsAreRefused) {
  const Disturbed d = Arm2Disturbed(1e-5);
  ShootingOptions options = Tight();
  options.max_iterations = 0;
  ShootingResult r = ShootToTarget(d.model, NoConstraints(), d.trajectory, options);
  EXPECT_EQ(r.status, ShootingStatus::kFailed);
  EXPECT_NE(r.message.find("max_iterations"), std::string::npos) << r.message;
  DiscreteTrajectory short_of_nodes = d.trajectory;
  short_of_nodes.q.pop_back();
  r = ShootToTarget(d.model, NoConstraints(), short_of_nodes, Tight());
  EXPECT_EQ(r.status, ShootingStatus::kFailed);
  EXPECT_FALSE(r.message.empty());
}

}  // namespace
}  // namespace dlcc::engine

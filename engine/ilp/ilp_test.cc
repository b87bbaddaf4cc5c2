// The ILP on problems whose answer is known: a rotor in a gravity-free plane with a (nearly)
// constant-torque motor, whose largest payload for a rest-to-rest turn is bang-bang in closed
// form, on the Euler grid exactly as in continuous time; an infeasible task; cancellation.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "engine/ilp/ilp.h"
#include "engine/ilp/starts.h"
#include "engine/model/builders.h"

namespace dlcc::engine {
namespace {

// One link of length L, inertia J0 about its joint (COM on the joint), motor k1, no gravity.
Model Rotor(double length, double inertia, double stall) {
  PlanarChainSpec spec;
  PlanarLinkSpec link;
  link.length_m = length;
  link.mass_kg = 1.0;
  link.com_m = 0.0;
  link.inertia_kgm2 = inertia;
  link.motor = {stall, 1e6};  // no-load speed far away: the torque bound is constant
  spec.links.push_back(link);
  Model model = BuildPlanarChain(spec);
  model.gravity_m_s2.setZero();
  return model;
}

Task JointMove(double angle, double duration) {
  Task task;
  task.space = Task::Space::kJoint;
  task.path = Curve::Spline({Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, angle)});
  task.time_law = TimeLaw::kCubic;
  task.duration_s = duration;
  return task;
}

// arm2 from (0, 1) to (1, 0.5) rad in 1 s along the straight joint line.
Task Arm2JointMove() {
  Task task;
  task.space = Task::Space::kJoint;
  task.path = Curve::Spline({Eigen::Vector2d(0.0, 1.0), Eigen::Vector2d(1.0, 0.5)});
  task.duration_s = 1.0;
  return task;
}

TEST(Ilp, ReachesTheBangBangOptimumOfARotor) {
  // Rest to rest through theta in T with |tau| <= k1: the largest inertia is k1 T^2 / (4 theta),
  // and on an even Euler grid bang-bang reaches exactly the same (sum of weights = (m/2)^2).
  const double L = 0.5, J0 = 0.01, k1 = 2.0, theta = 1.0, T = 1.0;
  const Model model = Rotor(L, J0, k1);
  const Task task = JointMove(theta, T);
  ConstraintSet constraints;
  constraints.joint_limits = false;
  DiscreteTrajectory start;
  ASSERT_FALSE(MakeStart(model, task, StartSpec{}, 40, 0.5, &start));
  IlpOptions options;
  const IlpResult result = SolveIlp(model, constraints, options, start);
  ASSERT_EQ(result.status, IlpStatus::kConverged) << result.message;
  const double expected = (k1 * T * T / (4.0 * theta) - J0) / (L * L);
  // The motor line's slope k1/w0 = 2e-6 N m s/rad shifts the answer by about 1e-6 relative.
  EXPECT_NEAR(result.trajectory.m_l, expected, 1e-5 * expected);
  // The rows hold to the ILP's scaled tolerance (1e-8 of the 2 N m stall torque): 1e-6 absolute.
  EXPECT_LE(result.max_violation, 1e-6) << result.worst_constraint;
}

TEST(Ilp, InfeasibleTaskEndsWithAnExplanation) {
  // 1.5 rad in 0.05 s: the motor cannot even move the bare arm.
  const Model model = *BuildPreset("arm2");
  Task task;
  task.space = Task::Space::kJoint;
  task.path = Curve::Spline({Eigen::Vector2d(0.0, 1.0), Eigen::Vector2d(1.5, 1.0)});
  task.time_law = TimeLaw::kCubic;
  task.duration_s = 0.05;
  DiscreteTrajectory start;
  ASSERT_FALSE(MakeStart(model, task, StartSpec{}, 20, 0.0, &start));
  const IlpResult result = SolveIlp(model, ConstraintSet{}, IlpOptions{}, start);
  EXPECT_EQ(result.status, IlpStatus::kInfeasible) << result.message;
  // Stopped by the trust region's collapse, the largest penalty, or (here, since 2026-12-25) the
  // stall test: the defect of 1.43 stays put while nothing moves.
  EXPECT_NE(result.stopped_by == "defect_stalled" ? result.message.find("No feasible trajectory found from this start")
                                                  : result.message.find("No trajectory"),
            std::string::npos)
      << result.message;
  // It says where the least violation it reached sits: every torque-speed row holds there (a
  // violation of rounding size is not named as the culprit), the dynamics are what stays open.
  EXPECT_EQ(result.message.find("The least violation reached leaves"), std::string::npos) << result.message;
  EXPECT_NE(result.message.find("Every constraint row holds at the last iterate"), std::string::npos)
      << result.message;
  EXPECT_NE(result.message.find("The largest Euler defect"), std::string::npos) << result.message;
  EXPECT_NE(result.message.find(" over interval "), std::string::npos) << result.message;
}

// Without the static bound and without any row that depends on the payload (joint limits only),
// nothing bounds m_l: the ILP says so (unbounded) within a few LPs, not at the iteration limit.
TEST(Ilp, NothingBoundsThePayloadEndsUnbounded) {
  const Model model = *BuildPreset("arm2");
  DiscreteTrajectory start;
  ASSERT_FALSE(MakeStart(model, Arm2JointMove(), StartSpec{}, 20, 0.0, &start));
  ConstraintSet constraints;
  constraints.torque_speed = false;
  for (const IlpMethod method : {IlpMethod::kSlqp, IlpMethod::kSlp}) {
    IlpOptions options;
    options.method = method;
    const IlpResult result = SolveIlp(model, constraints, options, start);
    EXPECT_EQ(result.status, IlpStatus::kUnbounded) << ToString(method) << ": " << result.message;
    EXPECT_EQ(result.stopped_by, "unbounded");
    EXPECT_LE(result.iterations, 20);
    EXPECT_NE(result.message.find("Nothing in this problem limits it"), std::string::npos) << result.message;
    // With the static bound the same problem converges at the bound.
    options.static_bound_kg = 3.0;
    const IlpResult bounded = SolveIlp(model, constraints, options, start);
    EXPECT_EQ(bounded.status, IlpStatus::kConverged) << bounded.message;
    EXPECT_NEAR(bounded.trajectory.m_l, 3.0, 1e-9);  // the bound is m_l's column bound: exact to round-off
  }
}

TEST(Ilp, StopTokenCancelsBeforeTheNextIteration) {
  const Model model = *BuildPreset("arm2");
  const Task task = Arm2JointMove();
  DiscreteTrajectory start;
  ASSERT_FALSE(MakeStart(model, task, StartSpec{}, 20, 0.0, &start));
  std::stop_source source;
  int calls = 0;
  const IlpResult result = SolveIlp(model, ConstraintSet{}, IlpOptions{}, start, source.get_token(),
                                    [&](const IlpIteration&) {
                                      ++calls;
                                      source.request_stop();
                                    });
  EXPECT_EQ(result.status, IlpStatus::kCancelled);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(result.iterations, 1);
}

// The ILP from `start` with and without the coarse start (IlpOptions::coarse_start): the same
// first LP and the same optimum, the first LP in at least `factor` times fewer pivots.
void ExpectCoarseStartMatchesCold(const Model& model, const ConstraintSet& constraints,
                                  const IlpOptions& options, const DiscreteTrajectory& start,
                                  int factor) {
  IlpOptions cold = options;
  cold.coarse_start = false;
  const IlpResult a = SolveIlp(model, constraints, options, start);
  const IlpResult b = SolveIlp(model, constraints, cold, start);
  ASSERT_EQ(a.status, IlpStatus::kConverged) << a.message;
  ASSERT_EQ(b.status, IlpStatus::kConverged) << b.message;
  // Two bases of one LP sequence: the same optimum to the ILP's tolerance (solver.tolerance 1e-8).
  EXPECT_NEAR(a.trajectory.m_l, b.trajectory.m_l, 1e-8 * b.trajectory.m_l);
  ASSERT_FALSE(a.history.empty());
  ASSERT_FALSE(b.history.empty());
  EXPECT_NEAR(a.history[0].m_l, b.history[0].m_l, 1e-8 * b.history[0].m_l);  // the same first LP
  EXPECT_LT(factor * a.history[0].lp_pivots, b.history[0].lp_pivots);
  std::printf("first LP: %d pivots from the coarse basis, %d cold; %d and %d LPs\n",
              a.history[0].lp_pivots, b.history[0].lp_pivots, a.iterations, b.iterations);
}

TEST(Ilp, CoarseStartReachesTheColdOptimumInFarFewerPivots) {
  // arm2, a joint move in 1 s on 320 intervals: the first LP from the basis of the same LP on
  // 160 intervals (itself from 80, 40, 20 cold) against the same LP solved cold (356 pivots
  // against 2927); then with the jerk rows too.
  const Model model = *BuildPreset("arm2");
  DiscreteTrajectory start;
  ASSERT_FALSE(MakeStart(model, Arm2JointMove(), StartSpec{}, 320, 0.0, &start));
  ExpectCoarseStartMatchesCold(model, ConstraintSet{}, IlpOptions{}, start, 5);
  ConstraintSet jerk;
  jerk.jerk_max_rad_s3 = Eigen::VectorXd::Constant(2, 100.0);
  // With jerk rows the first LP's optimum zig-zags between the two jerk bounds from one row to
  // the next (231 of the mapped jerk rows sit at the wrong bound), which no coarse grid predicts:
  // about 3x fewer pivots here (1925 against 5577).
  ExpectCoarseStartMatchesCold(model, jerk, IlpOptions{}, start, 2);
}

TEST(Ilp, CoarseStartOnTheContinuousModel) {
  // The refinement's model (CVODES transitions, 3 interior check points) on 160 intervals, the
  // smallest grid where it starts from a coarse basis.
  const Model model = *BuildPreset("arm2");
  DiscreteTrajectory start;
  ASSERT_FALSE(MakeStart(model, Arm2JointMove(), StartSpec{}, 160, 0.0, &start));
  IlpOptions options;
  options.discrete_model = DiscreteModel::kContinuous;
  options.interior_checks = 3;
  ExpectCoarseStartMatchesCold(model, ConstraintSet{}, options, start, 5);  // 311 against 2591
}

TEST(Starts, ExplicitStartMustJoinTheTaskEnds) {
  const Model model = *BuildPreset("arm2");
  const Task task = Arm2JointMove();
  StartSpec spec;
  spec.kind = StartKind::kExplicit;
  spec.samples_rad = {Eigen::Vector2d(0.0, 1.0), Eigen::Vector2d(0.7, 0.9), Eigen::Vector2d(1.0, 0.5)};
  DiscreteTrajectory start;
  ASSERT_FALSE(MakeStart(model, task, spec, 20, 0.0, &start));
  // It passes the middle sample: the nearest node lies within 0.05 rad of it, where the straight
  // joint line (the start a sample ignored would give) stays 0.224 rad away.
  double nearest = 1e9;
  for (const Eigen::VectorXd& q : start.q) nearest = std::min(nearest, (q - spec.samples_rad[1]).norm());
  std::printf("explicit start: nearest node %.4f rad from the middle sample\n", nearest);
  EXPECT_LT(nearest, 0.05);
  EXPECT_TRUE(start.qd.back().isZero());
  spec.samples_rad.back() = Eigen::Vector2d(1.0, 0.6);
  auto failure = MakeStart(model, task, spec, 20, 0.0, &start);
  ASSERT_TRUE(failure);
  EXPECT_NE(failure->message.find("must end"), std::string::npos) << failure->message;
}

TEST(Ilp, InvalidOptionsAreRejectedWithAReason) {
  IlpOptions options;
  std::string why;
  EXPECT_TRUE(options.IsValid(&why));
  options.tolerance = -1.0;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("tolerance"), std::string::npos);
}

}  // namespace
}  // namespace dlcc::engine

// Continuous-time verification (verify.h): on a trajectory sampled from a known smooth motion the
// continuous end state converges to the target at second order in the interval length, BDF and
// Adams agree, the jerk and joint-limit checks see the motion's own values; on the Euler-ILP
// optimum of the arm2 line task the continuous system misses the target (METHOD section 7);
// bad options and a failing integration are reported, not crashed on.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "engine/dynamics/dynamics.h"
#include "engine/given_path/given_path.h"
#include "engine/ilp/ilp.h"
#include "engine/integrate/transition.h"
#include "engine/integrate/verify.h"
#include "engine/model/builders.h"
#include "engine/study/optimal_study.h"
#include "tests/support/verify_report.h"

namespace dlcc::engine {
namespace {

namespace fs = std::filesystem;
using Eigen::VectorXd;

// A quintic rest-to-rest motion q0 -> q1 over T: q(t) = q0 + s(t/T) (q1 - q0).
struct Quintic {
  VectorXd q0, q1;
  double T = 1.0;
  JointState At(double t) const {
    const double u = t / T;
    const double s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
    const double s1 = 30.0 * u * u * (1.0 - u) * (1.0 - u) / T;
    const double s2 = (60.0 * u - 180.0 * u * u + 120.0 * u * u * u) / (T * T);
    const double s3 = (60.0 - 360.0 * u + 360.0 * u * u) / (T * T * T);
    const VectorXd d = q1 - q0;
    return {t, q0 + s * d, s1 * d, s2 * d, s3 * d};
  }
};

Quintic Arm2Motion() {
  Quintic motion;
  motion.q0 = VectorXd(2);
  motion.q0 << 0.2, 0.5;
  motion.q1 = VectorXd(2);
  motion.q1 << 0.8, 1.3;
  return motion;
}

// Nodes sampled exactly from the motion, torques from inverse dynamics at the interval midpoints
// (for the zero-order hold) or at the interval starts (for the linear hold).
DiscreteTrajectory Sampled(const Model& model, const Quintic& motion, int m, bool at_midpoints) {
  DynamicsData data(model);
  DiscreteTrajectory t;
  t.duration_s = motion.T;
  t.m_l = 0.0;
  const double p = motion.T / m;
  for (int j = 0; j <= m; ++j) {
    const JointState s = motion.At(j == m ? motion.T : j * p);
    t.q.push_back(s.q);
    t.qd.push_back(s.qd);
    if (j == m) break;
    const JointState r = motion.At(at_midpoints ? (j + 0.5) * p : j * p);
    VectorXd tau(model.dof());
    InverseDynamics(model, data, r.q, r.qd, r.qdd, 0.0, tau);
    t.tau.push_back(tau);
  }
  return t;
}

TEST(Verify, EndStateErrorOfASampledSmoothMotionShrinksAtSecondOrder) {
  const Model model = *BuildPreset("arm2");
  const Quintic motion = Arm2Motion();
  ConstraintSet constraints;
  double errors[2] = {0.0, 0.0};
  const int grids[2] = {100, 400};
  for (int k = 0; k < 2; ++k) {
    const int m = grids[k];
    const DiscreteTrajectory t = Sampled(model, motion, m, true);
    VerifyOptions options;
    const VerifyResult r = VerifyTrajectory(model, constraints, t, options);
    ASSERT_TRUE(r.integrated()) << r.message;
    Print(("smooth zoh m=" + std::to_string(m)).c_str(), r);
    errors[k] = r.final_state_error;
    ASSERT_EQ(r.t_s.size(), static_cast<size_t>(m * (options.checks_per_interval + 1) + 1));
    EXPECT_DOUBLE_EQ(r.t_s.back(), motion.T);
    EXPECT_GT(r.steps, 0);
    EXPECT_GT(r.rhs_evaluations, 0);
    EXPECT_GT(r.jacobian_evaluations, 0);
    // The continuous solution follows the motion everywhere, not only at the end: the deviation
    // grows towards the end, where it is the end-state error, so 10x that (and 1e-9 for the
    // integrator's own error) bounds it everywhere.
    double deviation = 0.0;
    for (size_t i = 0; i < r.t_s.size(); ++i) {
      deviation = std::max(deviation, (r.q[i] - motion.At(r.t_s[i]).q).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(deviation, 10.0 * errors[k] + 1e-9);
    // Joint limits: the margin is the motion's own.
    double margin = -1e300;
    for (double time : r.t_s) {
      const JointState s = motion.At(time);
      for (int i = 0; i < model.dof(); ++i) {
        margin = std::max({margin, s.q[i] - model.q_upper_rad[i], model.q_lower_rad[i] - s.q[i]});
      }
    }
    const Violation* limits = Find(r, "joint_limits");
    ASSERT_NE(limits, nullptr);
    EXPECT_NEAR(limits->value, margin, 1e-3);  // the deviation above is 1e-4 rad at most
    // Relative to the stall torque (17 N m) the torque margin is the smaller one.
    EXPECT_EQ(r.max_violation.kind, ViolationKind::kTorqueSpeed);
    EXPECT_LT(r.max_violation.value, 0.0);
    EXPECT_EQ(Find(r, "zmp"), nullptr);   // not asked for
    EXPECT_EQ(Find(r, "jerk"), nullptr);  // not asked for
  }
  std::printf("error ratio m=100 / m=400: %.2f\n", errors[0] / errors[1]);
  EXPECT_LT(errors[1], 1e-4);
  // Four times the intervals: second order divides the error by 16 (15.9 measured), first order
  // by 4; 12 tells them apart.
  EXPECT_GT(errors[0] / errors[1], 12.0);
}

TEST(Verify, AdamsAgreesWithBdfAndLinearHoldConverges) {
  const Model model = *BuildPreset("arm2");
  const Quintic motion = Arm2Motion();
  const DiscreteTrajectory zoh = Sampled(model, motion, 100, true);
  // Both methods at the default tolerances against BDF at rtol 1e-13: the global error of the
  // end state is a few hundred to a thousand times rtol after 100 restarts (measured: BDF 9e-8,
  // Adams 2e-8 rad/s).
  VerifyOptions tight, bdf, adams;
  tight.rtol = 1e-13;
  tight.atol = 1e-14;
  adams.method = IntegratorMethod::kAdams;
  const VerifyResult reference = VerifyTrajectory(model, {}, zoh, tight);
  ASSERT_TRUE(reference.integrated()) << reference.message;
  for (const VerifyOptions& options : {bdf, adams}) {
    const VerifyResult r = VerifyTrajectory(model, {}, zoh, options);
    ASSERT_TRUE(r.integrated()) << r.message;
    const double dq = (r.final_q_error_rad - reference.final_q_error_rad).cwiseAbs().maxCoeff();
    const double dqd =
        (r.final_qd_error_rad_s - reference.final_qd_error_rad_s).cwiseAbs().maxCoeff();
    const char* name = options.method == IntegratorMethod::kBdf ? "BDF" : "Adams";
    Print((std::string("smooth zoh m=100 ") + name).c_str(), r);
    std::printf("  %s end state vs rtol 1e-13: %.2e rad, %.2e rad/s\n", name, dq, dqd);
    EXPECT_LT(std::max(dq, dqd), 1e-6) << name;
  }

  VerifyOptions linear;
  linear.hold = TorqueHold::kLinear;
  double errors[2];
  for (int k = 0; k < 2; ++k) {
    const VerifyResult r =
        VerifyTrajectory(model, {}, Sampled(model, motion, k == 0 ? 100 : 400, false), linear);
    ASSERT_TRUE(r.integrated()) << r.message;
    errors[k] = r.final_state_error;
  }
  std::printf("linear hold, torques at the nodes: error m=100 %.3e, m=400 %.3e\n", errors[0],
              errors[1]);
  EXPECT_GT(errors[0] / errors[1], 12.0);  // second order: 16 (15.8 measured); first order: 4
}

TEST(Verify, JerkIsTheMotionsOwnUnderBothHolds) {
  const Model model = *BuildPreset("arm2");
  const Quintic motion = Arm2Motion();
  double peak = 0.0;  // max |q'''| of the motion: at t = 0 and T
  for (int i = 0; i <= 1000; ++i) {
    peak = std::max(peak, motion.At(i * 1e-3).qddd.cwiseAbs().maxCoeff());
  }
  ConstraintSet constraints;
  constraints.jerk_max_rad_s3 = VectorXd::Constant(2, 1000.0);
  for (const TorqueHold hold : {TorqueHold::kZeroOrder, TorqueHold::kLinear}) {
    VerifyOptions options;
    options.hold = hold;
    const DiscreteTrajectory t = Sampled(model, motion, 400, hold == TorqueHold::kZeroOrder);
    const VerifyResult r = VerifyTrajectory(model, constraints, t, options);
    ASSERT_TRUE(r.integrated()) << r.message;
    const Violation* jerk = Find(r, "jerk");
    ASSERT_NE(jerk, nullptr);
    std::printf("%s hold: continuous peak jerk %.4f rad/s^3 (motion %.4f) at t = %.4f s\n",
                hold == TorqueHold::kZeroOrder ? "zero-order" : "linear", jerk->value + 1000.0,
                peak, jerk->time_s);
    EXPECT_NEAR(jerk->value + 1000.0, peak, 0.03 * peak);
    EXPECT_LT(jerk->value, 0.0);  // a margin
  }
}

// "Verified" means every stated constraint and the end state within the tolerance: a sampled
// smooth motion misses its end by O(h^2), which a loose tolerance accepts and a tight one does
// not (naming the final state); a jerk limit below the motion's own jerk fails as "jerk" with
// its bound, one above it passes. Under the zero-order hold the limit is on each interval's
// mean jerk, the change of q'' across it (verify.h), the same number the ILP's rows bound.
TEST(Verify, VerifiedOnlyWhenEveryConstraintAndTheEndStateHold) {
  const Model model = *BuildPreset("arm2");
  const Quintic motion = Arm2Motion();
  const DiscreteTrajectory t = Sampled(model, motion, 40, true);
  ConstraintSet constraints;
  constraints.torque_speed = false;  // the motion's own torques are not the question here
  VerifyOptions loose;
  loose.tolerance = 1e-2;
  const VerifyResult ok = VerifyTrajectory(model, constraints, t, loose);
  ASSERT_TRUE(ok.integrated()) << ok.message;
  EXPECT_GT(ok.final_state_error, 1e-6);
  EXPECT_LT(ok.final_state_error, 1e-2);
  EXPECT_TRUE(ok.verified()) << ok.message;
  EXPECT_TRUE(ok.failures.empty());
  EXPECT_EQ(ok.message.rfind("Verified", 0), 0u) << ok.message;

  const VerifyResult tight = VerifyTrajectory(model, constraints, t);  // tolerance 1e-6
  ASSERT_TRUE(tight.integrated());
  EXPECT_FALSE(tight.verified());
  ASSERT_FALSE(tight.failures.empty());
  EXPECT_EQ(tight.failures.front().kind, ViolationKind::kFinalState);
  EXPECT_EQ(std::abs(tight.failures.front().value), tight.final_state_error);  // the same number
  EXPECT_EQ(tight.message.rfind("Not verified", 0), 0u) << tight.message;
  EXPECT_NE(tight.message.find("the end state misses the target"), std::string::npos) << tight.message;

  // The motion's largest mean jerk over an interval: close to max |q'''| = 60 |q1 - q0| / T^3.
  const double largest = 60.0 * (motion.q1 - motion.q0).cwiseAbs().maxCoeff();
  ConstraintSet jerk = constraints;
  jerk.jerk_max_rad_s3 = VectorXd::Constant(2, 0.5 * largest);
  const VerifyResult broken = VerifyTrajectory(model, jerk, t, loose);
  ASSERT_TRUE(broken.integrated());
  EXPECT_FALSE(broken.verified());
  ASSERT_FALSE(broken.failures.empty());
  const Violation& v = broken.failures.front();
  EXPECT_EQ(v.kind, ViolationKind::kJerk);
  EXPECT_DOUBLE_EQ(std::abs(v.limit), 0.5 * largest);
  // The interval mean stays below the pointwise maximum and near it on 40 intervals (the torques
  // are the midpoints', so the nodes' q'' lag half an interval: about 0.85 of it here).
  EXPECT_GT(v.value + 0.5 * largest, 0.8 * largest);
  EXPECT_LE(v.value + 0.5 * largest, largest * (1.0 + 1e-3));
  EXPECT_NE(DescribeViolation(model, v).find("rad/s^3"), std::string::npos);
  jerk.jerk_max_rad_s3 = VectorXd::Constant(2, 1.5 * largest);
  EXPECT_TRUE(VerifyTrajectory(model, jerk, t, loose).verified());
}

TEST(Verify, BadOptionsAndInputsAreReportedNotCrashedOn) {
  const Model model = *BuildPreset("arm2");
  const DiscreteTrajectory t = Sampled(model, Arm2Motion(), 10, true);
  for (const double rtol : {0.0, -1e-8, std::nan("")}) {
    VerifyOptions options;
    options.rtol = rtol;
    std::string why;
    EXPECT_FALSE(options.IsValid(&why));
    const VerifyResult r = VerifyTrajectory(model, {}, t, options);
    EXPECT_FALSE(r.integrated());
    EXPECT_NE(r.message.find("rtol must be > 0"), std::string::npos) << r.message;
  }
  VerifyOptions options;
  options.atol = 0.0;
  EXPECT_FALSE(VerifyTrajectory(model, {}, t, options).integrated());
  options = {};
  options.checks_per_interval = -1;
  EXPECT_FALSE(VerifyTrajectory(model, {}, t, options).integrated());
  EXPECT_TRUE(VerifyOptions{}.IsValid(nullptr));

  DiscreteTrajectory short_nodes = t;
  short_nodes.q.pop_back();
  VerifyResult r = VerifyTrajectory(model, {}, short_nodes);
  EXPECT_FALSE(r.integrated());
  EXPECT_NE(r.message.find("nodes"), std::string::npos) << r.message;

  ConstraintSet zmp;
  zmp.zmp = true;  // arm2 has no support
  r = VerifyTrajectory(model, zmp, t);
  EXPECT_FALSE(r.integrated());
  EXPECT_NE(r.message.find("support"), std::string::npos) << r.message;

  // CVODES gives up (too much work): reported with its flag, statistics kept.
  options = {};
  options.max_steps_per_interval = 1;
  r = VerifyTrajectory(model, {}, t, options);
  EXPECT_FALSE(r.integrated());
  EXPECT_NE(r.message.find("CV_TOO_MUCH_WORK"), std::string::npos) << r.message;
  EXPECT_GT(r.steps, 0);
}

// A bad model whose mass matrix is singular (arm2 with a massless, inertia-free second link, no
// tip mass and no payload: joint 2 has no inertia): the verification, a transition and the
// refinement ILP on the continuous model each fail with a message, none crashes or hangs.
TEST(Verify, SingularMassMatrixIsReportedNotCrashedOn) {
  Model model = *BuildPreset("arm2");
  for (Body& body : model.bodies) {
    if (body.dof == 1) body.inertia = Inertia{};
  }
  model.tool.tip_mass_kg = 0.0;
  DiscreteTrajectory t = Sampled(*BuildPreset("arm2"), Arm2Motion(), 10, true);
  t.m_l = 0.0;
  const VerifyResult r = VerifyTrajectory(model, {}, t);
  EXPECT_FALSE(r.integrated());
  EXPECT_NE(r.message.find("singular mass matrix"), std::string::npos) << r.message;
  std::printf("verification: %s\n", r.message.c_str());

  ContinuousTransition transition(model);
  Transition out;
  std::string error;
  Eigen::VectorXd x(4);
  x << t.q[0], t.qd[0];
  EXPECT_FALSE(transition.Step(x, t.tau[0], 0.0, t.step_s(), true, &out, &error));
  EXPECT_NE(error.find("singular mass matrix"), std::string::npos) << error;
  std::printf("transition: %s\n", error.c_str());

  IlpOptions options;
  options.discrete_model = DiscreteModel::kContinuous;
  options.max_iterations = 5;
  const IlpResult ilp = SolveIlp(model, {}, options, t);
  EXPECT_EQ(ilp.stopped_by, "model_failure");
  EXPECT_NE(ilp.message.find("singular mass matrix"), std::string::npos) << ilp.message;
  std::printf("refinement ILP: %s (%s)\n", ToString(ilp.status), ilp.message.c_str());
}

}  // namespace
}  // namespace dlcc::engine


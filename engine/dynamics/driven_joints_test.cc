// Driven joints (model.h, joint_motion.h): held joints that follow a prescribed motion, the
// walking biped's legs. Checked against computations that share nothing with the recursion's
// velocity and acceleration passes:
//   * the ZMP and the active joints' torques from finite differences in time of the bodies'
//     positions and orientations alone (whole-body linear and angular momentum);
//   * the same model with the driven joints made active (their motion then given as q, q', q'');
//   * a motion that never moves gives the standing model bit for bit;
// and the motions themselves: spline and Fourier rates against differences, validation.
#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <variant>

#include <gtest/gtest.h>

#include "engine/dynamics/dynamics.h"
#include "engine/dynamics/internal/recursion.h"
#include "engine/dynamics/support_schedule.h"
#include "engine/integrate/transition.h"
#include "engine/model/builders.h"

namespace dlcc::engine {
namespace {

const Motor kTestMotor{17.0, 2.5};

// The biped10 preset's specification (presets.cc), with `motions` on some held joints and
// `extra_active` joints made active.
UrdfSpec Biped10Spec(const std::map<std::string, JointMotion>& motions,
                     const std::vector<std::string>& extra_active = {}) {
  UrdfSpec spec;
  spec.name = "biped10";
  spec.xml = std::string(PresetUrdf("biped10"));
  spec.active_joints = {"r_shoulder", "r_elbow"};
  for (const std::string& joint : extra_active) spec.active_joints.push_back(joint);
  spec.posture_rad = {{"l_shoulder", -1.5707963267948966}};
  spec.tool_link = "r_hand";
  spec.tip_mass_kg = 0.11;
  for (const std::string& joint : spec.active_joints) spec.motors[joint] = kTestMotor;
  SupportSpec foot;
  foot.ankle_m = {0.0, 0.0};
  foot.heel_m = 0.05;
  foot.toe_m = 0.072;
  spec.support = foot;
  spec.motions = motions;
  return spec;
}

Model Build(const UrdfSpec& spec) {
  ModelOrErrors built = BuildFromUrdf(spec);
  if (const auto* errors = std::get_if<std::vector<ModelError>>(&built)) {
    ADD_FAILURE() << (errors->empty() ? "no model" : errors->front().where + ": " + errors->front().message);
    return Model{};
  }
  return std::get<Model>(std::move(built));
}

// A gait-like motion of the legs and the spine: the stance leg moves the pelvis and everything
// above it (the root is the left foot), the swing leg moves only itself.
std::map<std::string, JointMotion> LegMotions() {
  return {{"l_ankle", JointMotion::Fourier(1.2, 0.05, {0.08, -0.02}, {0.12, 0.03})},
          {"l_knee", JointMotion::Fourier(1.2, -0.1, {0.15}, {-0.05, 0.04})},
          {"l_hip", JointMotion::Fourier(1.2, 0.08, {-0.1, 0.02}, {0.2})},
          {"r_hip", JointMotion::Fourier(1.2, -0.05, {0.25}, {-0.1})},
          {"r_knee", JointMotion::Samples({0.0, 0.3, 0.6, 0.9, 1.4}, {0.0, 0.4, 0.7, 0.3, 0.1})},
          {"spine", JointMotion::Fourier(0.6, 0.02, {}, {0.05})}};
}

// A walking case: the robot reaches a split stance at t = 0.3 s (the right foot flat on the
// ground 0.0998 m ahead, SupportSchedule's), then stands on the right foot while the left leg
// (the root's) swings, so the base frame moves. Spline samples, not a gait: every joint moves.
Model WalkingOnTheRightFoot();

// The arm's own motion, in closed form.
struct ArmMotion {
  Eigen::Vector2d q0{0.4, 0.9}, amplitude{0.6, -0.5}, rate{2.1, 3.3}, phase{0.3, -0.7};
  Eigen::VectorXd q(double t) const { return Eval(t, 0); }
  Eigen::VectorXd qd(double t) const { return Eval(t, 1); }
  Eigen::VectorXd qdd(double t) const { return Eval(t, 2); }
  Eigen::VectorXd Eval(double t, int order) const {
    Eigen::VectorXd out(2);
    for (int k = 0; k < 2; ++k) {
      const double x = rate[k] * t + phase[k];
      if (order == 0) out[k] = q0[k] + amplitude[k] * std::sin(x);
      if (order == 1) out[k] = amplitude[k] * rate[k] * std::cos(x);
      if (order == 2) out[k] = -amplitude[k] * rate[k] * rate[k] * std::sin(x);
    }
    return out;
  }
};

// Positions and orientations of every body at time t, from the recursion's position pass only.
struct Pose {
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
};

// With a support schedule the base frame stands where its phase anchors it, or (right stance)
// wherever keeps the right foot at its anchor: placed here from the positions alone.
Pose PoseAt(const Model& model, const ArmMotion& arm, double t) {
  internal::Recursion<double> r(model);  // the base at the identity
  for (size_t k = 0; k < model.driven.size(); ++k) r.driven_q[k] = model.driven[k].motion.At(t).q;
  const Eigen::VectorXd q = arm.q(t);
  internal::Positions(model, q.data(), r);
  Pose pose{r.world_R, r.world_p};
  const int phase = model.support ? model.support->PhaseAt(t) : -1;
  if (phase < 0) return pose;
  const SupportPhase& held = model.support->phases[phase];
  Eigen::Matrix3d R_base = held.anchor_R;
  Eigen::Vector3d p_base = held.anchor_p;
  if (held.stance == Stance::kRight) {
    const int foot = model.support->other_foot_body;
    R_base = held.anchor_R * pose.R[foot].transpose();
    p_base = held.anchor_p - R_base * pose.p[foot];
  }
  for (size_t i = 0; i < pose.R.size(); ++i) {
    pose.R[i] = R_base * pose.R[i];
    pose.p[i] = p_base + R_base * pose.p[i];
  }
  return pose;
}

// Fourth-order central differences in time of a quantity f(t) (a vector).
template <typename F>
Eigen::VectorXd Rate(const F& f, double t, double h) {
  return (-f(t + 2.0 * h) + 8.0 * f(t + h) - 8.0 * f(t - h) + f(t - 2.0 * h)) / (12.0 * h);
}
template <typename F>
Eigen::VectorXd SecondRate(const F& f, double t, double h) {
  return (-f(t + 2.0 * h) + 16.0 * f(t + h) - 30.0 * f(t) + 16.0 * f(t - h) - f(t - 2.0 * h)) / (12.0 * h * h);
}

constexpr double kStep_s = 2e-3;

// A mass point on the robot: body index and offset in that body.
struct MassPoint {
  int body;
  Eigen::Vector3d offset;
  double mass;
};

std::vector<MassPoint> MassPoints(const Model& model, double m_l) {
  std::vector<MassPoint> points;
  for (size_t i = 0; i < model.bodies.size(); ++i) {
    points.push_back({static_cast<int>(i), model.bodies[i].inertia.com_m, model.bodies[i].inertia.mass_kg});
  }
  EXPECT_TRUE(model.tool.payload.IsPointAtTool());
  points.push_back({model.tool.body, model.tool.offset_m, model.tool.tip_mass_kg + m_l});
  return points;
}

Eigen::Vector3d WorldPoint(const Model& model, const ArmMotion& arm, const MassPoint& m, double t) {
  const Pose pose = PoseAt(model, arm, t);
  return pose.p[m.body] + pose.R[m.body] * m.offset;
}

// World angular momentum of body i about its centre of mass, omega from R' R^T.
Eigen::Vector3d SpinMomentum(const Model& model, const ArmMotion& arm, int i, double t) {
  auto rotation = [&](double s) {
    const Eigen::Matrix3d R = PoseAt(model, arm, s).R[i];
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(R.data(), 9));
  };
  const Eigen::VectorXd dR = Rate(rotation, t, kStep_s);
  const Eigen::Matrix3d R_dot = Eigen::Map<const Eigen::Matrix3d>(dR.data());
  const Eigen::Matrix3d R = PoseAt(model, arm, t).R[i];
  const Eigen::Matrix3d W = R_dot * R.transpose();
  const Eigen::Vector3d omega(W(2, 1), W(0, 2), W(1, 0));
  return R * model.bodies[i].inertia.inertia_com_kgm2 * R.transpose() * omega;
}

Eigen::Vector3d SpinMomentumRate(const Model& model, const ArmMotion& arm, int i, double t) {
  return Rate([&](double s) { return Eigen::VectorXd(SpinMomentum(model, arm, i, s)); }, t, kStep_s);
}

Eigen::Vector3d PointAccelerationByDifferences(const Model& model, const ArmMotion& arm, const MassPoint& m, double t) {
  return SecondRate([&](double s) { return Eigen::VectorXd(WorldPoint(model, arm, m, s)); }, t, kStep_s);
}

bool InSubtree(const Model& model, int body, int root) {
  for (int i = body; i >= 0; i = model.bodies[i].parent) {
    if (i == root) return true;
  }
  return false;
}

Model WalkingOnTheRightFoot() {
  const std::vector<double> t = {0.0, 0.3, 0.6, 0.9, 1.2, 1.5};
  std::map<std::string, JointMotion> motions = {
      {"l_ankle", JointMotion::Samples(t, {0.05, -0.1, -0.2, -0.05, 0.1, 0.0})},
      {"l_knee", JointMotion::Samples(t, {0.1, 0.0, 0.3, 0.5, 0.2, 0.1})},
      {"l_hip", JointMotion::Samples(t, {-0.1, 0.1, 0.0, -0.2, -0.1, 0.05})},
      {"r_hip", JointMotion::Samples(t, {0.0, 0.1, 0.12, 0.05, 0.0, 0.1})},
      {"r_knee", JointMotion::Samples(t, {0.2, 0.0, -0.1, -0.3, -0.1, 0.0})},
      {"r_ankle", JointMotion::Samples(t, {0.0, -0.1, 0.0, 0.1, 0.05, 0.0})},
      {"spine", JointMotion::Fourier(0.6, 0.02, {}, {0.05})}};
  Model model = Build(Biped10Spec(motions));
  for (size_t i = 0; i < model.bodies.size(); ++i) {
    if (model.bodies[i].name == "r_foot") model.support->other_foot_body = static_cast<int>(i);
  }
  const auto error = PlaceSupportPhases(&model, {{0.3, Stance::kLeft}, {1.5, Stance::kRight}});
  EXPECT_FALSE(error) << error->message;
  return model;
}

// The models of the momentum tests, each with times inside one phase (the differences span
// +-2 steps): legs that move the root's subtree, and a right stance that moves the root itself.
struct MomentumCase {
  const char* name;
  Model model;
  std::vector<double> times;
};
std::vector<MomentumCase> MomentumCases() {
  std::vector<MomentumCase> cases;
  cases.push_back({"legs moving", Build(Biped10Spec(LegMotions())), {0.05, 0.37, 0.71, 1.13}});
  cases.push_back({"on the right foot", WalkingOnTheRightFoot(), {0.41, 0.77, 1.13, 1.42}});
  return cases;
}

TEST(DrivenJoints, TheModelKeepsTheLegsAsDrivenJoints) {
  const Model model = Build(Biped10Spec(LegMotions()));
  std::string why;
  ASSERT_TRUE(model.IsValid(&why)) << why;
  EXPECT_EQ(model.dof(), 2);
  ASSERT_EQ(model.driven.size(), 6u);
  for (const DrivenJoint& d : model.driven) {
    EXPECT_EQ(model.bodies[d.body].joint_name, d.name);
    EXPECT_EQ(model.bodies[d.body].joint_type, JointType::kRevolute);
  }
}

// The ZMP of METHOD section 3 from whole-body momentum: positions only, differenced in time.
TEST(DrivenJoints, ZmpMatchesDifferencesOfWholeBodyMomentum) {
 for (const MomentumCase& c : MomentumCases()) {
  SCOPED_TRACE(c.name);
  const Model& model = c.model;
  DynamicsData data(model);
  const ArmMotion arm;
  const double ground = model.support->ground_z_m;
  const Eigen::Vector3d g = model.gravity_m_s2;
  for (double t : c.times) {
    for (double m_l : {0.0, 1.3}) {
      data.SetTime(model, t);
      const ZmpTerms z = ComputeZmp(model, data, arm.q(t), arm.qd(t), arm.qdd(t));
      double numerator = 0.0, denominator = 0.0;
      for (const MassPoint& m : MassPoints(model, m_l)) {
        if (m.mass == 0.0) continue;
        const Eigen::Vector3d x = WorldPoint(model, arm, m, t);
        const Eigen::Vector3d a = PointAccelerationByDifferences(model, arm, m, t) - g;
        numerator += m.mass * (a.z() * x.x() - a.x() * (x.z() - ground));
        denominator += m.mass * a.z();
      }
      for (size_t i = 0; i < model.bodies.size(); ++i) {
        numerator -= SpinMomentumRate(model, arm, static_cast<int>(i), t).y();
      }
      const double weight = RestWeight(model, data);
      EXPECT_NEAR(z.numerator_0 + m_l * z.numerator_p, numerator, 1e-6 * weight) << "t = " << t;
      EXPECT_NEAR(z.denominator_0 + m_l * z.denominator_p, denominator, 1e-6 * weight) << "t = " << t;
      // The legs' motion matters: the same arm motion with the legs held at their angles of
      // time t gives another ZMP.
      if (m_l == 0.0) {
        std::map<std::string, JointMotion> frozen;
        for (const DrivenJoint& d : model.driven) frozen.emplace(d.name, JointMotion::Constant(d.motion.At(t).q));
        const Model held = Build(Biped10Spec(frozen));
        DynamicsData held_data(held);
        const ZmpTerms still = ComputeZmp(held, held_data, arm.q(t), arm.qd(t), arm.qdd(t));
        EXPECT_GT(std::abs(still.numerator_0 - z.numerator_0), 1e-3 * weight) << "t = " << t;
      }
    }
  }
 }
}

// In right stance the base moves so that the right foot stands still where it was put down: its
// world pose stays the phase's anchor, its velocity and acceleration vanish (the dynamics' own
// passes), and the left foot lifts; the extent of the phase is the right foot's.
TEST(DrivenJoints, ARightStanceHoldsTheRightFootAndMovesTheRoot) {
  const Model model = WalkingOnTheRightFoot();
  const int foot = model.support->other_foot_body;
  const SupportPhase& right = model.support->phases[1];
  EXPECT_NEAR(right.anchor_p.x(), std::sin(0.1), 1e-12);
  EXPECT_NEAR(right.lower_x_m, std::sin(0.1) - model.support->heel_m, 1e-12);
  EXPECT_NEAR(right.upper_x_m, std::sin(0.1) + model.support->toe_m, 1e-12);
  const ArmMotion arm;
  internal::Recursion<double> rec(model);
  double root_moved = 0.0;
  for (double t : {0.31, 0.45, 0.8, 1.2, 1.5}) {
    for (size_t k = 0; k < model.driven.size(); ++k) {
      const DrivenState s = model.driven[k].motion.At(t);
      rec.driven_q[k] = s.q;
      rec.driven_qd[k] = s.qd;
      rec.driven_qdd[k] = s.qdd;
    }
    internal::BaseMotion(model, t, rec);
    const Eigen::VectorXd q = arm.q(t), qd = arm.qd(t), qdd = arm.qdd(t);
    internal::Positions(model, q.data(), rec);
    internal::Motion(model, qd.data(), qdd.data(), /*gravity=*/false, /*driven=*/true, rec);
    EXPECT_LT((rec.world_p[foot] - right.anchor_p).norm(), 1e-12) << "t = " << t;
    EXPECT_LT((rec.world_R[foot] - right.anchor_R).norm(), 1e-12) << "t = " << t;
    EXPECT_LT(rec.v[foot].norm(), 1e-12) << "t = " << t;
    EXPECT_LT(rec.w[foot].norm(), 1e-12) << "t = " << t;
    EXPECT_LT(rec.a[foot].norm(), 1e-10) << "t = " << t;
    EXPECT_LT(rec.wd[foot].norm(), 1e-10) << "t = " << t;
    root_moved = std::max(root_moved, rec.world_p[0].norm());
  }
  EXPECT_GT(root_moved, 0.05);  // the left foot swung
}

// The active joints' torques: the moment about each joint's axis of the rate of the outboard
// bodies' momentum and of their weight, from positions only.
TEST(DrivenJoints, ActiveTorquesMatchDifferencesOfOutboardMomentum) {
 for (const MomentumCase& c : MomentumCases()) {
  SCOPED_TRACE(c.name);
  const Model& model = c.model;
  DynamicsData data(model);
  const ArmMotion arm;
  const Eigen::Vector3d g = model.gravity_m_s2;
  for (double t : c.times) {
    const double m_l = 0.7;
    data.SetTime(model, t);
    Eigen::VectorXd tau(2);
    InverseDynamics(model, data, arm.q(t), arm.qd(t), arm.qdd(t), m_l, tau);
    const Pose pose = PoseAt(model, arm, t);
    for (int k = 0; k < 2; ++k) {
      const int joint_body = model.dof_body[k];
      const Eigen::Vector3d origin = pose.p[joint_body];
      const Eigen::Vector3d axis = pose.R[joint_body] * model.bodies[joint_body].axis;
      Eigen::Vector3d moment = Eigen::Vector3d::Zero();
      for (const MassPoint& m : MassPoints(model, m_l)) {
        if (!InSubtree(model, m.body, joint_body)) continue;
        const Eigen::Vector3d x = WorldPoint(model, arm, m, t);
        moment += (x - origin).cross(m.mass * (PointAccelerationByDifferences(model, arm, m, t) - g));
      }
      for (size_t i = 0; i < model.bodies.size(); ++i) {
        if (InSubtree(model, static_cast<int>(i), joint_body)) moment += SpinMomentumRate(model, arm, static_cast<int>(i), t);
      }
      EXPECT_NEAR(tau[k], axis.dot(moment), 1e-6 * std::max(1.0, std::abs(tau[k]))) << "joint " << k << " t = " << t;
    }
  }
 }
}

// The same robot with the driven joints made active, their motion given as q, q', q'': the arm's
// torques, its mass matrix and the ZMP are the same.
TEST(DrivenJoints, DrivenJointsActLikeActiveJointsOnTheirPrescribedMotion) {
  const std::map<std::string, JointMotion> motions = LegMotions();
  const Model model = Build(Biped10Spec(motions));
  std::vector<std::string> legs;
  for (const auto& [name, motion] : motions) legs.push_back(name);
  const Model full = Build(Biped10Spec({}, legs));
  ASSERT_EQ(full.dof(), 2 + static_cast<int>(legs.size()));
  DynamicsData data(model), full_data(full);
  const ArmMotion arm;
  for (double t : {0.0, 0.29, 0.83, 1.61}) {
    data.SetTime(model, t);
    Eigen::VectorXd q(full.dof()), qd(full.dof()), qdd(full.dof());
    for (int k = 0; k < full.dof(); ++k) {
      const std::string& name = full.active_joint_names[k];
      if (k < 2) {
        q[k] = arm.q(t)[k];
        qd[k] = arm.qd(t)[k];
        qdd[k] = arm.qdd(t)[k];
      } else {
        const DrivenState s = motions.at(name).At(t);
        q[k] = s.q;
        qd[k] = s.qd;
        qdd[k] = s.qdd;
      }
    }
    Eigen::VectorXd tau(2), tau_full(full.dof());
    InverseDynamics(model, data, arm.q(t), arm.qd(t), arm.qdd(t), 0.9, tau);
    InverseDynamics(full, full_data, q, qd, qdd, 0.9, tau_full);
    EXPECT_LT((tau - tau_full.head(2)).norm(), 1e-12 * (1.0 + tau.norm())) << "t = " << t;
    Eigen::MatrixXd M(2, 2), M_full(full.dof(), full.dof());
    MassMatrix(model, data, arm.q(t), 0.9, M);
    MassMatrix(full, full_data, q, 0.9, M_full);
    EXPECT_LT((M - M_full.topLeftCorner(2, 2)).norm(), 1e-12) << "t = " << t;
    const ZmpTerms z = ComputeZmp(model, data, arm.q(t), arm.qd(t), arm.qdd(t));
    const ZmpTerms z_full = ComputeZmp(full, full_data, q, qd, qdd);
    EXPECT_NEAR(z.numerator_0, z_full.numerator_0, 1e-9);
    EXPECT_NEAR(z.numerator_p, z_full.numerator_p, 1e-9);
    EXPECT_NEAR(z.denominator_0, z_full.denominator_0, 1e-9);
    EXPECT_NEAR(z.denominator_p, z_full.denominator_p, 1e-9);
    // The rest weight does not depend on the legs' motion.
    EXPECT_NEAR(RestWeight(model, data), RestWeight(full, full_data), 1e-9);
  }
}

// A gait that never moves (constant values, a Fourier series without terms) is the standing
// model: every number bit for bit.
TEST(DrivenJoints, AFrozenGaitIsTheStandingModelBitForBit) {
  const Model standing = *BuildPreset("biped10");
  const Model frozen = Build(Biped10Spec({{"l_knee", JointMotion::Constant(0.0)},
                                          {"r_hip", JointMotion::Fourier(1.0, 0.0, {0.0}, {})},
                                          {"l_ankle", JointMotion::Samples({0.0, 1.0}, {0.0, 0.0})}}));
  EXPECT_TRUE(frozen.driven.empty());
  DynamicsData a(standing), b(frozen);
  b.SetTime(frozen, 0.7);
  const ArmMotion arm;
  for (double t : {0.0, 0.4, 0.9}) {
    Eigen::VectorXd tau_a(2), tau_b(2);
    InverseDynamics(standing, a, arm.q(t), arm.qd(t), arm.qdd(t), 1.1, tau_a);
    InverseDynamics(frozen, b, arm.q(t), arm.qd(t), arm.qdd(t), 1.1, tau_b);
    EXPECT_EQ(tau_a, tau_b);
    const ZmpTerms za = ComputeZmp(standing, a, arm.q(t), arm.qd(t), arm.qdd(t));
    const ZmpTerms zb = ComputeZmp(frozen, b, arm.q(t), arm.qd(t), arm.qdd(t));
    EXPECT_EQ(za.numerator_0, zb.numerator_0);
    EXPECT_EQ(za.numerator_p, zb.numerator_p);
    EXPECT_EQ(za.denominator_0, zb.denominator_0);
    EXPECT_EQ(za.denominator_p, zb.denominator_p);
  }
}

// CVODES over an interval that starts at t0 evaluates the legs at t0 + t: it matches a classical
// Runge-Kutta integration of the forward dynamics at small steps, at their own times.
TEST(DrivenJoints, TheIntegratorEvaluatesTheLegsAtTheIntervalsOwnTime) {
  const Model model = Build(Biped10Spec(LegMotions()));
  DynamicsData data(model);
  const Eigen::VectorXd tau = Eigen::Vector2d(1.2, 0.4);
  const double m_l = 0.3, t0 = 0.41, h = 0.05;
  Eigen::VectorXd x(4);
  x << 0.4, 0.9, 0.3, -0.2;
  auto derivative = [&](double t, const Eigen::VectorXd& state) {
    data.SetTime(model, t);
    Eigen::VectorXd qdd(2), out(4);
    ForwardDynamics(model, data, state.head(2), state.tail(2), tau, m_l, qdd);
    out << state.tail(2), qdd;
    return out;
  };
  Eigen::VectorXd rk = x;
  const int steps = 2000;
  for (int k = 0; k < steps; ++k) {
    const double t = t0 + k * h / steps, d = h / steps;
    const Eigen::VectorXd k1 = derivative(t, rk), k2 = derivative(t + d / 2, rk + d / 2 * k1),
                          k3 = derivative(t + d / 2, rk + d / 2 * k2), k4 = derivative(t + d, rk + d * k3);
    rk += d / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  TransitionOptions options;
  options.rtol = 1e-10;
  options.atol = 1e-12;
  ContinuousTransition transition(model, options);
  transition.SetStartTime(t0);
  Transition out;
  std::string error;
  ASSERT_TRUE(transition.Step(x, tau, m_l, h, false, &out, &error)) << error;
  EXPECT_LT((out.next - rk).norm(), 1e-8) << out.next.transpose() << " vs " << rk.transpose();
  // From t = 0 instead the legs are elsewhere: another end state.
  transition.SetStartTime(0.0);
  ASSERT_TRUE(transition.Step(x, tau, m_l, h, false, &out, &error)) << error;
  EXPECT_GT((out.next - rk).norm(), 1e-5);
}

TEST(DrivenJoints, BadMotionsPointAtTheirJoint) {
  auto first_error = [](const UrdfSpec& spec) {
    ModelOrErrors built = BuildFromUrdf(spec);
    const auto* errors = std::get_if<std::vector<ModelError>>(&built);
    return errors == nullptr || errors->empty() ? ModelError{} : errors->front();
  };
  const JointMotion sway = JointMotion::Fourier(1.0, 0.0, {0.1}, {});
  EXPECT_EQ(first_error(Biped10Spec({{"r_elbow", sway}})).where, "motions/r_elbow");  // active
  EXPECT_EQ(first_error(Biped10Spec({{"l_shoulder", sway}})).where, "motions/l_shoulder");  // has a posture
  EXPECT_EQ(first_error(Biped10Spec({{"no_such_joint", sway}})).where, "motions/no_such_joint");
  EXPECT_EQ(first_error(Biped10Spec({{"r_tool", sway}})).where, "motions/r_tool");  // fixed
  const ModelError bad_period = first_error(Biped10Spec({{"l_knee", JointMotion::Fourier(0.0, 0.0, {0.1}, {})}}));
  EXPECT_EQ(bad_period.where, "motions/l_knee");
  EXPECT_NE(bad_period.message.find("period"), std::string::npos) << bad_period.message;
  const ModelError bad_times = first_error(Biped10Spec({{"l_knee", JointMotion::Samples({0.0, 0.5, 0.5}, {0.0, 0.1, 0.2})}}));
  EXPECT_EQ(bad_times.where, "motions/l_knee");
  EXPECT_NE(bad_times.message.find("increase"), std::string::npos) << bad_times.message;
  const ModelError counts = first_error(Biped10Spec({{"l_knee", JointMotion::Samples({0.0, 0.5, 1.0}, {0.0, 0.1})}}));
  EXPECT_NE(counts.message.find("differ in number"), std::string::npos) << counts.message;
}

TEST(JointMotion, RatesMatchDifferencesAndTheSplineInterpolates) {
  const std::vector<double> t = {0.0, 0.2, 0.5, 0.6, 1.0};
  const std::vector<double> q = {0.1, -0.3, 0.4, 0.45, 0.0};
  const JointMotion spline = JointMotion::Samples(t, q);
  const JointMotion fourier = JointMotion::Fourier(0.8, 0.2, {0.3, -0.1, 0.05}, {0.1, 0.2});
  for (size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(spline.At(t[i]).q, q[i], 1e-15);
  // Natural ends, and held outside the span.
  EXPECT_NEAR(spline.At(1e-12).qdd, 0.0, 1e-9);
  EXPECT_EQ(spline.At(-0.5).q, q.front());
  EXPECT_EQ(spline.At(1.5).q, q.back());
  EXPECT_EQ(spline.At(1.5).qd, 0.0);
  const double h = 1e-5;
  for (const JointMotion* m : {&spline, &fourier}) {
    for (double s : {0.07, 0.33, 0.55, 0.81}) {
      const DrivenState x = m->At(s);
      EXPECT_NEAR(x.qd, (m->At(s + h).q - m->At(s - h).q) / (2.0 * h), 1e-7);
      EXPECT_NEAR(x.qdd, (m->At(s + h).qd - m->At(s - h).qd) / (2.0 * h), 1e-6);
    }
  }
  // Second derivatives are continuous across the inner samples (C2).
  for (size_t i = 1; i + 1 < t.size(); ++i) {
    EXPECT_NEAR(spline.At(t[i] - 1e-9).qdd, spline.At(t[i] + 1e-9).qdd, 1e-6);
  }
  // A period later the Fourier gait is where it was.
  EXPECT_NEAR(fourier.At(0.3).q, fourier.At(1.1).q, 1e-12);
  std::string why;
  EXPECT_FALSE(JointMotion::Samples({0.0}, {0.0}).IsValid(&why));
  EXPECT_NE(why.find("two samples"), std::string::npos);
  EXPECT_FALSE(JointMotion::Fourier(1.0, std::nan(""), {}, {}).IsValid(&why));
}

}  // namespace
}  // namespace dlcc::engine

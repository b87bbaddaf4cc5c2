// The given-path DLCC of real arms on pose tasks, against a computation that shares no code with
// the engine: the shipped examples ur5-tray-level (the unedited UR5 URDF, all six joints, the
// flange held pointing down along a line, a rigid box as payload) and panda-redundant-turn (the
// unedited Panda URDF, all seven joints, a slerp of the hand, the seventh degree of freedom
// resolved away from the joint limits, a cylinder as payload) redone from the URDFs' numbers.
//
// * The URDF is read with urdfdom directly (the parser, not dlcc's model builder); the chain from
//   the root to tool0 becomes a list of homogeneous transforms (origin, then a turn about the axis).
// * Forward kinematics multiplies them out (Eigen::Isometry3d); the geometric Jacobian is
//   a_j x (p - o_j) and a_j, from those frames.
// * Inverse kinematics is Newton on position and the rotation vector log(R*^T R), seeded by the
//   job's ik_seed_rad and then by the previous sample; q' and q'' come from J q' = v and
//   J q'' = a - (dJ/dt) q', with dJ/dt by a central difference along q'.
// * The dynamics are Euler-Lagrange: M(q) = sum over bodies of m Jc^T Jc + Jw^T (R I R^T) Jw,
//   the velocity terms from the Christoffel symbols of M (central differences of M), gravity as
//   -sum m Jc^T g, the payload as one more rigid body of 1 kg for tau_p.
// * DLCC I is the least, over the same 2,001 samples and the six joints, of what the torque-speed
//   lines -k1 - k2 q' <= tau_0 + m tau_p <= k1 - k2 q' allow (k1, w0 from <limit effort velocity>).
//
// * The redundant Panda: each configuration solves the optimality conditions of
//   min (q - p)^T W (q - p) / 2 subject to the pose, F(q, lambda, s) = [W (q - p) + J^T lambda;
//   pose error] = 0, by Newton with F's Jacobian by central differences; q_s from the implicit
//   function theorem, q_ss by a five-point difference of q_s along s; each row's sampled
//   minimum is then refined between its neighbours by golden-section search in t.
//
// It must match dlcc's given-path DLCC to 1e-6 relative, and dlcc's samples must hold the pose
// to 1e-9 by this forward kinematics.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include "engine/given_path/given_path.h"
#include "jobs/job.h"
#include "tests/support/example_jobs.h"

namespace dlcc {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

Isometry3d Pose(const urdf::Pose& p) {
  Isometry3d T = Isometry3d::Identity();
  double x, y, z, w;
  p.rotation.getQuaternion(x, y, z, w);
  T.linear() = Eigen::Quaterniond(w, x, y, z).toRotationMatrix();
  T.translation() = Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

// One link of the serial chain root -> tool0: the fixed transform before it (every joint
// between the previous movable joint and this one folded in), its axis, its inertia.
struct Link {
  Isometry3d before = Isometry3d::Identity();
  Vector3d axis = Vector3d::UnitZ();
  bool movable = false;
  double mass = 0.0;
  Vector3d com = Vector3d::Zero();  // in the link frame
  Matrix3d inertia = Matrix3d::Zero();  // about the COM, link axes
  double effort = 0.0, velocity = 0.0;
};

class SerialArmByHand {
 public:
  SerialArmByHand(const std::string& xml, const std::string& tool_link) {
    const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
    EXPECT_TRUE(model);
    // Walk up from the tool link to the root, then reverse.
    std::vector<urdf::JointConstSharedPtr> joints;
    for (urdf::LinkConstSharedPtr link = model->getLink(tool_link); link && link->parent_joint;
         link = model->getLink(link->parent_joint->parent_link_name)) {
      joints.push_back(link->parent_joint);
    }
    std::reverse(joints.begin(), joints.end());
    Isometry3d pending = Isometry3d::Identity();
    for (const auto& joint : joints) {
      pending = pending * Pose(joint->parent_to_joint_origin_transform);
      const auto child = model->getLink(joint->child_link_name);
      const bool movable = joint->type == urdf::Joint::REVOLUTE;
      if (movable) {
        Link l;
        l.before = pending;
        l.axis = Vector3d(joint->axis.x, joint->axis.y, joint->axis.z).normalized();
        l.movable = true;
        l.effort = joint->limits->effort;
        l.velocity = joint->limits->velocity;
        links_.push_back(l);
        pending = Isometry3d::Identity();
      }
      // The child's inertia, carried into the frame of the last movable joint, and that of every
      // link hanging off the chain below it (fingers, held at 0), which moves with it.
      if (!links_.empty()) {
        AddSubtree(*model, child, pending, joints, &links_.back());
      }
    }
    tool_ = pending;  // last movable joint's frame -> tool0
  }

  int dof() const { return static_cast<int>(links_.size()); }
  const Link& link(int j) const { return links_[j]; }

  // Frames of the movable joints (after their turn) and the tool frame.
  void Forward(const VectorXd& q, std::vector<Isometry3d>* frames, Isometry3d* tool) const {
    Isometry3d T = Isometry3d::Identity();
    frames->clear();
    for (int j = 0; j < dof(); ++j) {
      T = T * links_[j].before * Eigen::AngleAxisd(q[j], links_[j].axis);
      frames->push_back(T);
    }
    *tool = T * tool_;
  }

  // Geometric Jacobian (6 x n: linear, angular) of a point fixed to link `last` (and every
  // joint up to it), world frame.
  MatrixXd Jacobian(const std::vector<Isometry3d>& frames, int last, const Vector3d& point) const {
    MatrixXd J = MatrixXd::Zero(6, dof());
    for (int j = 0; j <= last; ++j) {
      const Vector3d a = frames[j].linear() * links_[j].axis;
      J.block<3, 1>(0, j) = a.cross(point - frames[j].translation());
      J.block<3, 1>(3, j) = a;
    }
    return J;
  }

  // Mass matrix with an extra rigid body (mass, COM and inertia in the tool frame) on the last link.
  MatrixXd Mass(const VectorXd& q, double extra_mass, const Vector3d& extra_com,
                const Matrix3d& extra_inertia, bool links_too) const {
    std::vector<Isometry3d> frames;
    Isometry3d tool;
    Forward(q, &frames, &tool);
    MatrixXd M = MatrixXd::Zero(dof(), dof());
    auto add = [&](int j, double m, const Vector3d& c_world, const Matrix3d& I_world) {
      const MatrixXd J = Jacobian(frames, j, c_world);
      M += m * J.topRows(3).transpose() * J.topRows(3) + J.bottomRows(3).transpose() * I_world * J.bottomRows(3);
    };
    if (links_too) {
      for (int j = 0; j < dof(); ++j) {
        const Matrix3d R = frames[j].linear();
        add(j, links_[j].mass, frames[j] * links_[j].com, R * links_[j].inertia * R.transpose());
      }
    }
    const Matrix3d R = tool.linear();
    add(dof() - 1, extra_mass, tool * extra_com, R * extra_inertia * R.transpose());
    return M;
  }

  // Euler-Lagrange torques M q'' + C(q, q') q' + G for the links (links_too) or the extra body.
  VectorXd Torque(const VectorXd& q, const VectorXd& qd, const VectorXd& qdd, double extra_mass,
                  const Vector3d& extra_com, const Matrix3d& extra_inertia, bool links_too) const {
    const int n = dof();
    const MatrixXd M = Mass(q, extra_mass, extra_com, extra_inertia, links_too);
    std::vector<MatrixXd> dM(n);
    const double h = 1e-6;
    for (int k = 0; k < n; ++k) {
      VectorXd plus = q, minus = q;
      plus[k] += h;
      minus[k] -= h;
      dM[k] = (Mass(plus, extra_mass, extra_com, extra_inertia, links_too) -
               Mass(minus, extra_mass, extra_com, extra_inertia, links_too)) / (2 * h);
    }
    VectorXd c = VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        for (int k = 0; k < n; ++k) c[i] += (dM[k](i, j) - 0.5 * dM[i](j, k)) * qd[j] * qd[k];
      }
    }
    // Gravity: -sum m Jc^T g.
    std::vector<Isometry3d> frames;
    Isometry3d tool;
    Forward(q, &frames, &tool);
    const Vector3d g(0.0, 0.0, -9.81);
    VectorXd G = VectorXd::Zero(n);
    if (links_too) {
      for (int j = 0; j < n; ++j) {
        G -= links_[j].mass * Jacobian(frames, j, frames[j] * links_[j].com).topRows(3).transpose() * g;
      }
    }
    G -= extra_mass * Jacobian(frames, n - 1, tool * extra_com).topRows(3).transpose() * g;
    return M * qdd + c + G;
  }

 private:
  // The link's own inertia (at `pose` in the last movable link's frame) and, recursively, that of
  // every child not on the chain, its joint held at 0.
  static void AddSubtree(const urdf::ModelInterface& model, const urdf::LinkConstSharedPtr& link,
                         const Isometry3d& pose, const std::vector<urdf::JointConstSharedPtr>& chain,
                         Link* into) {
    if (link->inertial) {
      const urdf::Inertial& in = *link->inertial;
      const Isometry3d at = pose * Pose(in.origin);
      Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      AddMass(into, in.mass, at.translation(), at.linear() * I * at.linear().transpose());
    }
    for (const auto& joint : link->child_joints) {
      if (std::find(chain.begin(), chain.end(), joint) != chain.end()) continue;
      AddSubtree(model, model.getLink(joint->child_link_name), pose * Pose(joint->parent_to_joint_origin_transform),
                 chain, into);
    }
  }

  static void AddMass(Link* l, double m, const Vector3d& c, const Matrix3d& I) {
    // Combine two bodies about their joint COM (parallel axis theorem).
    const double total = l->mass + m;
    if (total <= 0.0) return;
    const Vector3d com = (l->mass * l->com + m * c) / total;
    auto shift = [](double mass, const Vector3d& d) {
      return mass * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
    };
    l->inertia = l->inertia + shift(l->mass, l->com - com) + I + shift(m, c - com);
    l->com = com;
    l->mass = total;
  }

  std::vector<Link> links_;
  Isometry3d tool_ = Isometry3d::Identity();
};

Vector3d RotationVector(const Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

TEST(PoseReference, Ur5TrayLevelGivenPathDlccByEulerLagrangeFromTheUrdfAlone) {
  const jobs::Job job = testing_support::LoadExample("ur5-tray-level.json");
  const nlohmann::json& d = job.description;
  const SerialArmByHand arm(d["robot"]["urdf"]["xml"].get<std::string>(), "tool0");
  ASSERT_EQ(arm.dof(), 6);

  // The task, from the job's own numbers.
  const auto& path = d["task"]["path"];
  const Vector3d p0(path["start_m"][0], path["start_m"][1], path["start_m"][2]);
  const Vector3d p1(path["end_m"][0], path["end_m"][1], path["end_m"][2]);
  const auto& rpy = d["task"]["orientation"]["rpy_rad"];
  const Matrix3d R_target = (Eigen::AngleAxisd(rpy[2], Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(rpy[1], Vector3d::UnitY()) *
                             Eigen::AngleAxisd(rpy[0], Vector3d::UnitX())).toRotationMatrix();
  const double T = d["task"]["duration_s"];
  ASSERT_EQ(d["task"]["time_law"], "quintic");
  const auto& payload = d["payload"];
  const Vector3d payload_com(payload["com_offset_m"][0], payload["com_offset_m"][1], payload["com_offset_m"][2]);
  const Vector3d size(payload["shape"]["size_m"][0], payload["shape"]["size_m"][1], payload["shape"]["size_m"][2]);
  const Matrix3d box = (Vector3d(size.y() * size.y() + size.z() * size.z(), size.x() * size.x() + size.z() * size.z(),
                                 size.x() * size.x() + size.y() * size.y()) / 12.0).asDiagonal();
  const int samples = d["given_path"]["samples"];

  const engine::GivenPathResult engine_result =
      engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  ASSERT_EQ(engine_result.status, engine::GivenPathResult::Status::kOk);
  ASSERT_EQ(static_cast<int>(engine_result.series.q.size()), samples);

  VectorXd q(6);
  for (int j = 0; j < 6; ++j) q[j] = d["task"]["ik_seed_rad"][j];
  double dlcc = std::numeric_limits<double>::infinity();
  double worst_pose_of_engine = 0.0, worst_q_difference = 0.0;
  std::vector<Isometry3d> frames;
  Isometry3d tool;
  for (int k = 0; k < samples; ++k) {
    const double t = T * k / (samples - 1), u = t / T;
    const double s = u * u * u * (10 - 15 * u + 6 * u * u);
    const double s_t = 30 * u * u * (1 - u) * (1 - u) / T;
    const double s_tt = 60 * u * (1 - u) * (1 - 2 * u) / (T * T);
    const Vector3d target = p0 + s * (p1 - p0);
    // Newton on [position; rotation vector].
    for (int iteration = 0; iteration < 50; ++iteration) {
      arm.Forward(q, &frames, &tool);
      VectorXd e(6);
      e.head<3>() = tool.translation() - target;
      e.tail<3>() = R_target * RotationVector(R_target.transpose() * tool.linear());
      if (e.norm() < 1e-14) break;
      q -= arm.Jacobian(frames, 5, tool.translation()).lu().solve(e);
    }
    arm.Forward(q, &frames, &tool);
    const MatrixXd J = arm.Jacobian(frames, 5, tool.translation());
    VectorXd twist(6), accel(6);
    twist << (p1 - p0) * s_t, Vector3d::Zero();
    const VectorXd qd = J.lu().solve(twist);
    const double h = 1e-6;
    std::vector<Isometry3d> fp, fm;
    Isometry3d tp, tm;
    arm.Forward(q + h * qd, &fp, &tp);
    arm.Forward(q - h * qd, &fm, &tm);
    const MatrixXd J_dot = (arm.Jacobian(fp, 5, tp.translation()) - arm.Jacobian(fm, 5, tm.translation())) / (2 * h);
    accel << (p1 - p0) * s_tt, Vector3d::Zero();
    const VectorXd qdd = J.lu().solve(accel - J_dot * qd);

    // dlcc's sample holds the pose by this forward kinematics, and is this sample.
    const VectorXd& q_engine = engine_result.series.q[k];
    std::vector<Isometry3d> fe;
    Isometry3d te;
    arm.Forward(q_engine, &fe, &te);
    worst_pose_of_engine = std::max({worst_pose_of_engine, (te.translation() - target).norm(),
                                     RotationVector(R_target.transpose() * te.linear()).norm()});
    worst_q_difference = std::max(worst_q_difference, (q_engine - q).cwiseAbs().maxCoeff());

    const VectorXd tau_0 = arm.Torque(q, qd, qdd, 0.0, Vector3d::Zero(), Matrix3d::Zero(), true);
    const VectorXd tau_p = arm.Torque(q, qd, qdd, 1.0, payload_com, box, false);
    for (int j = 0; j < 6; ++j) {
      const double k1 = arm.link(j).effort, k2 = k1 / arm.link(j).velocity;
      const double upper = k1 - k2 * qd[j], lower = -k1 - k2 * qd[j];
      if (tau_p[j] > 0) dlcc = std::min(dlcc, (upper - tau_0[j]) / tau_p[j]);
      if (tau_p[j] < 0) dlcc = std::min(dlcc, (lower - tau_0[j]) / tau_p[j]);
    }
  }
  std::printf("UR5 tray level: DLCC I by hand %.12g kg, dlcc %.12g kg (relative %.2e); dlcc's "
              "samples hold the pose to %.2e, joint angles differ by %.2e rad\n",
              dlcc, engine_result.dlcc_kg, std::abs(dlcc - engine_result.dlcc_kg) / dlcc,
              worst_pose_of_engine, worst_q_difference);
  EXPECT_LT(worst_pose_of_engine, 1e-9);
  EXPECT_LT(worst_q_difference, 1e-8);
  EXPECT_NEAR(engine_result.dlcc_kg, dlcc, 1e-6 * dlcc);
  ASSERT_TRUE(engine_result.tracking);
  EXPECT_LT(engine_result.tracking->position_error_m, 1e-9);
  EXPECT_LT(*engine_result.tracking->orientation_error_rad, 1e-9);
}

// The redundant Panda, sample by sample: the constrained minimum and its derivatives in s.
class RedundantPandaByHand {
 public:
  RedundantPandaByHand(const SerialArmByHand& arm, const nlohmann::json& task) : arm_(arm) {
    const auto& path = task["path"];
    p0_ = Vector3d(path["start_m"][0], path["start_m"][1], path["start_m"][2]);
    p1_ = Vector3d(path["end_m"][0], path["end_m"][1], path["end_m"][2]);
    auto rpy = [](const nlohmann::json& a) {
      return (Eigen::AngleAxisd(a[2], Vector3d::UnitZ()) * Eigen::AngleAxisd(a[1], Vector3d::UnitY()) *
              Eigen::AngleAxisd(a[0], Vector3d::UnitX())).toRotationMatrix();
    };
    R0_ = rpy(task["orientation"]["start"]["rpy_rad"]);
    const Matrix3d R1 = rpy(task["orientation"]["end"]["rpy_rad"]);
    turn_ = Eigen::AngleAxisd(R0_.transpose() * R1);
    const int n = arm.dof();
    posture_.resize(n);
    weights_.resize(n);
    for (int j = 0; j < n; ++j) seed_[j] = task["ik_seed_rad"][j];
  }
  void SetLimits(const VectorXd& lower, const VectorXd& upper) {
    posture_ = 0.5 * (lower + upper);
    weights_ = 4.0 / (upper - lower).array().square();
  }

  // F(x, s), x = (q, lambda).
  VectorXd F(const VectorXd& x, double s) const {
    const int n = arm_.dof();
    const VectorXd q = x.head(n);
    std::vector<Isometry3d> frames;
    Isometry3d tool;
    arm_.Forward(q, &frames, &tool);
    const MatrixXd J = arm_.Jacobian(frames, n - 1, tool.translation());
    const Matrix3d R_target = R0_ * Eigen::AngleAxisd(s * turn_.angle(), turn_.axis()).toRotationMatrix();
    VectorXd out(n + 6);
    out.head(n) = weights_.cwiseProduct(q - posture_) + J.transpose() * x.tail(6);
    out.segment<3>(n) = tool.translation() - (p0_ + s * (p1_ - p0_));
    out.tail<3>() = RotationVector(R_target.transpose() * tool.linear());
    return out;
  }
  MatrixXd Fx(const VectorXd& x, double s) const {
    const double h = 1e-7;
    MatrixXd D(x.size(), x.size());
    for (int i = 0; i < x.size(); ++i) {
      VectorXd plus = x, minus = x;
      plus[i] += h;
      minus[i] -= h;
      D.col(i) = (F(plus, s) - F(minus, s)) / (2 * h);
    }
    return D;
  }
  // Newton from x; then dx/ds = -Fx^-1 dF/ds.
  void Solve(double s, VectorXd* x, VectorXd* x_s) const {
    for (int iteration = 0; iteration < 30; ++iteration) {
      const VectorXd f = F(*x, s);
      if (f.norm() < 1e-13) break;
      *x -= Fx(*x, s).fullPivLu().solve(f);
    }
    const double h = 1e-6;
    const VectorXd f_s = (F(*x, s + h) - F(*x, s - h)) / (2 * h);
    *x_s = -Fx(*x, s).fullPivLu().solve(f_s);
  }
  // q, q_s, q_ss at s, from a nearby x.
  void At(double s, VectorXd* x, VectorXd* q, VectorXd* q_s, VectorXd* q_ss) const {
    const int n = arm_.dof();
    const double h = 1e-3;
    VectorXd xs, d[5];
    for (int i = 0; i < 5; ++i) {
      VectorXd xi = *x;
      Solve(s + (i - 2) * h, &xi, &d[i]);
      if (i == 2) {
        *q = xi.head(n);
        xs = xi;
      }
    }
    *x = xs;
    *q_s = d[2].head(n);
    *q_ss = ((d[0] - 8.0 * d[1] + 8.0 * d[3] - d[4]) / (12.0 * h)).head(n);
  }
  VectorXd StartX() const {
    VectorXd x = VectorXd::Zero(arm_.dof() + 6);
    x.head(arm_.dof()) = seed_.head(arm_.dof());
    return x;
  }
  Eigen::Matrix<double, 7, 1> seed_;

 private:
  const SerialArmByHand& arm_;
  Vector3d p0_, p1_;
  Matrix3d R0_;
  Eigen::AngleAxisd turn_;
  VectorXd posture_, weights_;
};

TEST(PoseReference, RedundantPandaGivenPathDlccFromTheUrdfAlone) {
  const jobs::Job job = testing_support::LoadExample("panda-redundant-turn.json");
  const nlohmann::json& d = job.description;
  const SerialArmByHand arm(d["robot"]["urdf"]["xml"].get<std::string>(), "panda_hand_tcp");
  ASSERT_EQ(arm.dof(), 7);
  ASSERT_EQ(d["task"]["redundancy"]["resolution"], "joint_limits");
  // The joint limits, from the URDF by urdfdom.
  const urdf::ModelInterfaceSharedPtr urdf_model = urdf::parseURDF(d["robot"]["urdf"]["xml"].get<std::string>());
  VectorXd lower(7), upper(7);
  for (int j = 0; j < 7; ++j) {
    const auto joint = urdf_model->getJoint("panda_joint" + std::to_string(j + 1));
    lower[j] = joint->limits->lower;
    upper[j] = joint->limits->upper;
  }
  RedundantPandaByHand panda(arm, d["task"]);
  panda.SetLimits(lower, upper);
  const double T = d["task"]["duration_s"];
  const int samples = d["given_path"]["samples"];
  const auto& payload = d["payload"];
  const Vector3d payload_com(payload["com_offset_m"][0], payload["com_offset_m"][1], payload["com_offset_m"][2]);
  const double r = payload["shape"]["radius_m"], l = payload["shape"]["length_m"];
  ASSERT_EQ(payload["shape"]["axis"], "y");
  const Matrix3d cylinder = Vector3d((3 * r * r + l * l) / 12, r * r / 2, (3 * r * r + l * l) / 12).asDiagonal();

  const engine::GivenPathResult engine_result =
      engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  ASSERT_EQ(engine_result.status, engine::GivenPathResult::Status::kOk);

  // The payload ratio of every torque-speed row at time t (rows: joint j, upper then lower).
  VectorXd x = panda.StartX();
  auto ratios = [&](double t, VectorXd* x_near, VectorXd* q_out) {
    const double u = t / T;
    const double s = u * u * u * (10 - 15 * u + 6 * u * u);
    const double s_t = 30 * u * u * (1 - u) * (1 - u) / T;
    const double s_tt = 60 * u * (1 - u) * (1 - 2 * u) / (T * T);
    VectorXd q, q_s, q_ss;
    panda.At(s, x_near, &q, &q_s, &q_ss);
    const VectorXd qd = q_s * s_t, qdd = q_ss * s_t * s_t + q_s * s_tt;
    const VectorXd tau_0 = arm.Torque(q, qd, qdd, 0.0, Vector3d::Zero(), Matrix3d::Zero(), true);
    const VectorXd tau_p = arm.Torque(q, qd, qdd, 1.0, payload_com, cylinder, false);
    VectorXd out(14);
    for (int j = 0; j < 7; ++j) {
      const double k1 = arm.link(j).effort, k2 = k1 / arm.link(j).velocity;
      const double inf = std::numeric_limits<double>::infinity();
      out[2 * j] = tau_p[j] > 0 ? (k1 - k2 * qd[j] - tau_0[j]) / tau_p[j] : inf;
      out[2 * j + 1] = tau_p[j] < 0 ? (-k1 - k2 * qd[j] - tau_0[j]) / tau_p[j] : inf;
    }
    if (q_out != nullptr) *q_out = q;
    return out;
  };
  // Newton needs a start on the constraint: walk from the seed to s = 0 first.
  {
    VectorXd x_s;
    panda.Solve(0.0, &x, &x_s);
  }
  std::vector<VectorXd> sampled(samples), xs(samples);
  double worst_q = 0.0;
  for (int k = 0; k < samples; ++k) {
    VectorXd q;
    sampled[k] = ratios(T * k / (samples - 1), &x, &q);
    xs[k] = x;
    worst_q = std::max(worst_q, (q - engine_result.series.q[k]).cwiseAbs().maxCoeff());
  }
  // Each row's sampled minimum, refined between its neighbours by golden-section search.
  double dlcc = std::numeric_limits<double>::infinity();
  for (int row = 0; row < 14; ++row) {
    int best = 0;
    for (int k = 1; k < samples; ++k) {
      if (sampled[k][row] < sampled[best][row]) best = k;
    }
    if (!std::isfinite(sampled[best][row])) continue;
    double a = T * std::max(best - 1, 0) / (samples - 1), b = T * std::min(best + 1, samples - 1) / (samples - 1);
    const double g = (std::sqrt(5.0) - 1) / 2;
    double c = b - g * (b - a), e = a + g * (b - a);
    VectorXd xc = xs[best], xe = xs[best];
    double fc = ratios(c, &xc, nullptr)[row], fe = ratios(e, &xe, nullptr)[row];
    for (int iteration = 0; iteration < 40; ++iteration) {
      if (fc < fe) {
        b = e; e = c; fe = fc; c = b - g * (b - a); xc = xs[best]; fc = ratios(c, &xc, nullptr)[row];
      } else {
        a = c; c = e; fc = fe; e = a + g * (b - a); xe = xs[best]; fe = ratios(e, &xe, nullptr)[row];
      }
    }
    dlcc = std::min({dlcc, sampled[best][row], fc, fe});
  }
  std::printf("Panda, 7 joints, joint-limit resolution: DLCC I by hand %.12g kg, dlcc %.12g kg "
              "(relative %.2e); joint angles differ by %.2e rad\n",
              dlcc, engine_result.dlcc_kg, std::abs(dlcc - engine_result.dlcc_kg) / dlcc, worst_q);
  EXPECT_LT(worst_q, 1e-8);
  EXPECT_NEAR(engine_result.dlcc_kg, dlcc, 1e-6 * dlcc);
  ASSERT_TRUE(engine_result.tracking);
  EXPECT_LT(engine_result.tracking->position_error_m, 1e-9);
  EXPECT_LT(*engine_result.tracking->orientation_error_rad, 1e-9);
}

}  // namespace
}  // namespace dlcc

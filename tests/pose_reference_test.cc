// The given-path DLCC of a real arm on a pose task, against a computation that shares no code
// with the engine: the shipped example ur5-tray-level (the unedited UR5 URDF, all six joints,
// the flange held pointing down along a line, a rigid box as payload) redone from the URDF's
// numbers alone.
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
// It must match dlcc's given-path DLCC to 1e-6 relative, and dlcc's samples must hold the pose
// to 1e-9 by this forward kinematics.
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

class Ur5ByHand {
 public:
  explicit Ur5ByHand(const std::string& xml) {
    const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
    EXPECT_TRUE(model);
    // Walk up from tool0 to the root, then reverse.
    std::vector<urdf::JointConstSharedPtr> joints;
    for (urdf::LinkConstSharedPtr link = model->getLink("tool0"); link && link->parent_joint;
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
      // The child's inertia, carried into the frame of the last movable joint.
      if (child->inertial && !links_.empty()) {
        const urdf::Inertial& in = *child->inertial;
        const Isometry3d to_link = pending * Pose(in.origin);
        Matrix3d I;
        I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
        AddMass(&links_.back(), in.mass, to_link.translation(), to_link.linear() * I * to_link.linear().transpose());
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
  const Ur5ByHand arm(d["robot"]["urdf"]["xml"].get<std::string>());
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

}  // namespace
}  // namespace dlcc

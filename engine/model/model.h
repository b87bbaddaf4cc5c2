// The robot model: an immutable kinematic tree of rigid bodies, built once per job and shared
// read-only by every thread (each thread owns its own workspace, see dynamics/dynamics.h).
//
// Frames: every body has a frame; a body's joint frame sits at `parent_p_joint` with orientation
// `parent_R_joint` in its parent's frame, and the body frame is the joint frame rotated by the
// joint angle about `axis` (revolute) or not at all (fixed). The base frame is the world frame;
// gravity points along -z. Bodies are stored parents-first.
//
// Degrees of freedom: the *active* joints are the ones the task moves (q has one entry per active
// joint, in `active_joint_names` order). Every other joint was frozen at its held posture when the
// model was built, so it is a fixed joint here, but its body still counts in the ZMP. A held
// joint may instead be *driven*: it follows a prescribed motion in time (a walking biped's legs,
// joint_motion.h), so it is revolute without a dof, and every dynamics call evaluates it at the
// time its DynamicsData was set to (dynamics.h).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/model/joint_motion.h"

namespace dlcc::engine {

enum class JointType { kRevolute, kFixed };

// Rigid-body inertia in the body's frame.
struct Inertia {
  double mass_kg = 0.0;
  Eigen::Vector3d com_m = Eigen::Vector3d::Zero();             // COM in the body frame
  Eigen::Matrix3d inertia_com_kgm2 = Eigen::Matrix3d::Zero();  // about the COM, body axes
};

// DC motor torque-speed line (METHOD section 3): -k1 - k2 q' <= tau <= k1 - k2 q', k2 = k1 / w0.
struct Motor {
  double stall_torque_Nm = 0.0;      // k1
  double no_load_speed_rad_s = 0.0;  // w0
  double Slope() const { return stall_torque_Nm / no_load_speed_rad_s; }  // k2, N m s/rad
  double UpperTorque(double qd) const { return stall_torque_Nm - Slope() * qd; }
  double LowerTorque(double qd) const { return -stall_torque_Nm - Slope() * qd; }
};

struct Body {
  std::string name;        // link name
  std::string joint_name;  // name of the joint that connects it to its parent
  int parent = -1;         // index into Model::bodies, -1 for the world
  JointType joint_type = JointType::kFixed;
  Eigen::Matrix3d parent_R_joint = Eigen::Matrix3d::Identity();
  Eigen::Vector3d parent_p_joint = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, body frame; revolute joints only
  Inertia inertia;
  int dof = -1;     // index into q for active joints, -1 otherwise
  int driven = -1;  // index into Model::driven for driven joints, -1 otherwise
  // Reflected rotor inertia G^2 J_rotor of an active joint's drive (kg m^2): its torque adds
  // armature * q'' at the joint. Its angular momentum is left out of the ZMP.
  double armature_kgm2 = 0.0;
};

// A motionless point mass in the world frame (the rest of a body a planar chain does not model).
struct PointMass {
  double mass_kg = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};

// Which feet stand in a phase of a support schedule: the root foot of the model ("left" on
// biped10), the other foot ("right"; the root foot then moves with the gait), or both.
enum class Stance { kLeft, kRight, kDouble };
const char* ToString(Stance stance);

// One phase of a support schedule: it lasts until until_s (from the previous phase's end, or 0),
// and the ZMP must stay in [lower_x_m, upper_x_m] then (the standing feet's sagittal extent, with
// the feet where the model puts them at the phase's start).
struct SupportPhase {
  double until_s = 0.0;
  Stance stance = Stance::kLeft;
  double lower_x_m = 0.0, upper_x_m = 0.0;
  // Where the phase holds the robot in the world: in left and double support the base frame's
  // pose (the root foot where it stands), in right stance the other foot's (where it stood when
  // the phase began), from which the base's motion follows (dynamics/internal/recursion.h
  // BaseMotion). The identity until a right stance has moved the root foot.
  Eigen::Matrix3d anchor_R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d anchor_p = Eigen::Vector3d::Zero();
};

// What stands under the robot for the ZMP (METHOD section 3): the support polygon's sagittal
// extent [ankle_x - heel, ankle_x + toe] on the ground plane z = ground_z. With a schedule of
// phases (a walking biped), the extent at time t is its phase's.
struct Support {
  double ankle_x_m = 0.0;
  double ground_z_m = 0.0;
  double heel_m = 0.0;
  double toe_m = 0.0;
  std::vector<PointMass> static_masses;
  // The other foot (a biped's, for double support): its body, whose origin is its ankle point,
  // with the same heel and toe; -1 when there is none.
  int other_foot_body = -1;
  std::vector<SupportPhase> phases;  // increasing until_s; empty: the stance foot throughout
  double LowerX() const { return ankle_x_m - heel_m; }
  double UpperX() const { return ankle_x_m + toe_m; }
  // The phase holding t (phase k holds t <= until_s, the last one also everything after it), -1
  // without phases.
  int PhaseAt(double t_s) const {
    if (phases.empty()) return -1;
    for (size_t k = 0; k < phases.size(); ++k) {
      if (t_s <= phases[k].until_s) return static_cast<int>(k);
    }
    return static_cast<int>(phases.size()) - 1;
  }
  // Some phase stands on the other foot alone, so the root foot (the base frame) moves.
  bool LiftsRoot() const {
    for (const SupportPhase& phase : phases) {
      if (phase.stance == Stance::kRight) return true;
    }
    return false;
  }
  double LowerX(double t_s) const { const int k = PhaseAt(t_s); return k < 0 ? LowerX() : phases[k].lower_x_m; }
  double UpperX(double t_s) const { const int k = PhaseAt(t_s); return k < 0 ? UpperX() : phases[k].upper_x_m; }
};

// The payload m_l as a rigid body fixed to the tool body: its centre of mass sits at the tool
// point plus `com_offset_m`, and its inertia about that centre is m_l times `inertia_per_kg_m2`
// (both in the tool body's frame). Everything scales with m_l, so the dynamics stay affine in it
// (METHOD section 2). The default, both zero, is the paper's point mass at the tool point.
struct PayloadBody {
  Eigen::Vector3d com_offset_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_per_kg_m2 = Eigen::Matrix3d::Zero();  // symmetric, positive semidefinite
  bool IsPointAtTool() const { return com_offset_m.isZero(0.0) && inertia_per_kg_m2.isZero(0.0); }
};

// The point on one body that carries the end-effector mass and the payload m_l, and the task
// point the path is written for.
struct ToolPoint {
  int body = -1;
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();  // in that body's frame
  double tip_mass_kg = 0.0;                            // end effector, without the payload, at offset_m
  PayloadBody payload;
};

// A held joint that follows a prescribed motion (revolute, no dof).
struct DrivenJoint {
  std::string name;
  int body = -1;  // index into Model::bodies
  JointMotion motion;
};

struct Model {
  std::string name;
  std::vector<Body> bodies;  // parents before children
  ToolPoint tool;
  std::vector<std::string> active_joint_names;  // one per dof
  std::vector<int> dof_body;                    // body index of each dof
  std::vector<Motor> motors;                    // one per dof
  std::vector<double> q_lower_rad, q_upper_rad; // one per dof; -inf/+inf when unlimited
  std::vector<DrivenJoint> driven;              // held joints with a prescribed motion
  std::optional<Support> support;
  Eigen::Vector3d gravity_m_s2 = Eigen::Vector3d(0.0, 0.0, -9.81);

  int dof() const { return static_cast<int>(dof_body.size()); }
  // Checks the invariants every algorithm relies on; on failure says which in *why.
  bool IsValid(std::string* why) const;
};

// Rotation about a unit axis by angle (Rodrigues).
Eigen::Matrix3d AxisAngle(const Eigen::Vector3d& axis, double angle_rad);

}  // namespace dlcc::engine

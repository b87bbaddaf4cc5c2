// Newton-Euler recursions templated on the scalar T (double or ceres::Jet). Internal: include
// only from the few .cc files that instantiate it (it is heavy to compile with Jets).
//
// Body-frame quantities: w (angular velocity), v (origin velocity), wd (angular acceleration),
// a (origin acceleration). With gravity on, the base accelerates at -g, so every `a` is the true
// acceleration minus g ("gravity-offset"), which is what both Newton-Euler and the ZMP need.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/model/model.h"

namespace dlcc::engine::internal {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

template <typename T>
struct Recursion {
  std::vector<Mat3<T>> parent_R;  // parent_R_body
  std::vector<Mat3<T>> world_R;   // world_R_body
  std::vector<Vec3<T>> world_p;   // body origin in the world
  std::vector<Vec3<T>> w, v, wd, a, f, n;
  std::vector<T> joint_qdd;  // q'' per dof of the last Motion() (0 when it had none)
  // The driven joints' state at the time the DynamicsData was set to (Model::driven order).
  std::vector<double> driven_q, driven_qd, driven_qdd;
  std::vector<char> moving;  // the body is in the subtree of an active joint
  std::vector<T> rest;       // dof zeros (a posture or rate the base's motion does not depend on)
  // The base frame (the root body's parent) in the world, and its motion in base coordinates:
  // the identity standing still, unless the stance of a support schedule lifts the root foot
  // (BaseMotion below). Functions of time only, set with the driven joints' state. The velocities
  // and the (true) acceleration act only in a pass with the driven joints moving; the pose always.
  Eigen::Matrix3d base_R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d base_p = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_w = Eigen::Vector3d::Zero(), base_v = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_wd = Eigen::Vector3d::Zero(), base_a = Eigen::Vector3d::Zero();
  // Rodrigues terms pre-multiplied by the joint's fixed rotation: parent_R_body(q) =
  // joint_R + sin(q) joint_R K + (1 - cos(q)) joint_R K^2, with K the axis' cross matrix.
  std::vector<Eigen::Matrix3d> joint_RK, joint_RK2;

  explicit Recursion(const Model& model) {
    const size_t count = model.bodies.size();
    parent_R.resize(count);
    world_R.resize(count);
    world_p.resize(count);
    w.resize(count);
    v.resize(count);
    wd.resize(count);
    a.resize(count);
    f.resize(count);
    n.resize(count);
    moving.resize(count);
    rest.assign(model.dof(), T(0.0));
    joint_qdd.resize(model.dof());
    driven_q.assign(model.driven.size(), 0.0);
    driven_qd.assign(model.driven.size(), 0.0);
    driven_qdd.assign(model.driven.size(), 0.0);
    joint_RK.resize(count);
    joint_RK2.resize(count);
    for (size_t i = 0; i < count; ++i) {
      const Body& b = model.bodies[i];
      moving[i] = b.dof >= 0 || (b.parent >= 0 && moving[b.parent]);
      Eigen::Matrix3d K;
      K << 0.0, -b.axis.z(), b.axis.y(), b.axis.z(), 0.0, -b.axis.x(), -b.axis.y(), b.axis.x(), 0.0;
      joint_RK[i] = b.parent_R_joint * K;
      joint_RK2[i] = b.parent_R_joint * K * K;
    }
  }
};

// Orientations and positions of every body for joint angles q (dof entries) and the driven
// joints' angles in r.
template <typename T>
void Positions(const Model& model, const T* q, Recursion<T>& r) {
  for (size_t i = 0; i < model.bodies.size(); ++i) {
    const Body& b = model.bodies[i];
    if (b.dof >= 0 || b.driven >= 0) {
      using std::cos;
      using std::sin;
      const T angle = b.dof >= 0 ? q[b.dof] : T(r.driven_q[b.driven]);
      const T s = sin(angle), c = T(1.0) - cos(angle);
      for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) {
          r.parent_R[i](row, col) = T(b.parent_R_joint(row, col)) + s * r.joint_RK[i](row, col) +
                                    c * r.joint_RK2[i](row, col);
        }
      }
    } else {
      r.parent_R[i] = b.parent_R_joint.template cast<T>();
    }
    if (b.parent < 0) {
      r.world_R[i] = r.base_R.template cast<T>() * r.parent_R[i];
      r.world_p[i] = (r.base_p + r.base_R * b.parent_p_joint).template cast<T>();
    } else {
      r.world_R[i] = r.world_R[b.parent] * r.parent_R[i];
      r.world_p[i] = r.world_p[b.parent] + r.world_R[b.parent] * b.parent_p_joint.template cast<T>();
    }
  }
}

// Velocities and accelerations; qd, qdd have dof entries (qdd may be null for zero). `driven`:
// the driven joints move as r says (their rates and accelerations), else they stand still at
// their angles (the mass matrix's unit-acceleration passes).
template <typename T>
void Motion(const Model& model, const T* qd, const T* qdd, bool gravity, bool driven, Recursion<T>& r) {
  // The base frame's motion in its own coordinates; gravity enters as the base accelerating
  // upwards (R_base^T (-g)), so every `a` is gravity-offset.
  Eigen::Vector3d base_w = Eigen::Vector3d::Zero(), base_v = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_wd = Eigen::Vector3d::Zero(), base_a = Eigen::Vector3d::Zero();
  if (driven) {
    base_w = r.base_w;
    base_v = r.base_v;
    base_wd = r.base_wd;
    base_a = r.base_a;
  }
  if (gravity) base_a -= r.base_R.transpose() * model.gravity_m_s2;
  for (size_t i = 0; i < model.bodies.size(); ++i) {
    const Body& b = model.bodies[i];
    const Mat3<T> Rt = r.parent_R[i].transpose();
    const Vec3<T> p = b.parent_p_joint.template cast<T>();
    if (b.parent < 0) {
      const Eigen::Vector3d pd = b.parent_p_joint;
      r.w[i] = Rt * base_w.cast<T>();
      r.v[i] = Rt * (base_v + base_w.cross(pd)).cast<T>();
      r.wd[i] = Rt * base_wd.cast<T>();
      r.a[i] = Rt * (base_a + base_wd.cross(pd) + base_w.cross(base_w.cross(pd))).cast<T>();
    } else {
      const Vec3<T>& wp = r.w[b.parent];
      const Vec3<T>& wdp = r.wd[b.parent];
      r.w[i] = Rt * wp;
      r.v[i] = Rt * (r.v[b.parent] + wp.cross(p));
      r.wd[i] = Rt * wdp;
      r.a[i] = Rt * (r.a[b.parent] + wdp.cross(p) + wp.cross(wp.cross(p)));
    }
    if (b.dof >= 0) {
      const Vec3<T> axis = b.axis.template cast<T>();
      const Vec3<T> spin = axis * qd[b.dof];
      r.wd[i] += r.w[i].cross(spin);
      if (qdd != nullptr) r.wd[i] += axis * qdd[b.dof];
      r.joint_qdd[b.dof] = qdd != nullptr ? qdd[b.dof] : T(0.0);
      r.w[i] += spin;
    } else if (b.driven >= 0 && driven) {
      const Vec3<T> axis = b.axis.template cast<T>();
      const Vec3<T> spin = axis * T(r.driven_qd[b.driven]);
      r.wd[i] += r.w[i].cross(spin) + axis * T(r.driven_qdd[b.driven]);
      r.w[i] += spin;
    }
  }
}

// Acceleration (body frame) of a point at `offset` on body i.
template <typename T>
Vec3<T> PointAcceleration(const Recursion<T>& r, int i, const Vec3<T>& offset) {
  return r.a[i] + r.wd[i].cross(offset) + r.w[i].cross(r.w[i].cross(offset));
}

// The base frame's pose and motion at time t under the model's support schedule, into r (whose
// driven joints' state must be t's; its per-body state is overwritten). While the root foot
// stands (left or double support) the base is held where its phase anchors it. In right stance
// the base moves so that the other foot stays where it stood when the phase began: with the base
// at the identity and still, the other foot has the pose (R_f, p_f) and moves at w_f, v_f, wd_f,
// a_f relative to it (base coordinates); holding it at the phase's anchor (R_F, p_F) needs
//   R_B = R_F R_f^T,  p_B = p_F - R_B p_f,
//   w_B = -w_f,  v_B = w_f x p_f - v_f,  wd_B = -wd_f,
//   a_B = wd_f x p_f - w_f x (w_f x p_f) + 2 w_f x v_f - a_f            (base coordinates),
// from differentiating p_B + R_B p_f = p_F and w_B + R_B w_f = 0 twice. The root then moves as
// the gait's joints say, whatever they do: the whole robot's motion in the world is the same as
// with the dynamics rooted at the right foot (METHOD, "A support schedule").
inline void BaseMotion(const Model& model, double t_s, Recursion<double>& r) {
  r.base_R.setIdentity();
  r.base_p.setZero();
  r.base_w.setZero();
  r.base_v.setZero();
  r.base_wd.setZero();
  r.base_a.setZero();
  if (!model.support) return;
  const int k = model.support->PhaseAt(t_s);
  if (k < 0) return;
  const SupportPhase& phase = model.support->phases[k];
  if (phase.stance != Stance::kRight) {
    r.base_R = phase.anchor_R;
    r.base_p = phase.anchor_p;
    return;
  }
  const int foot = model.support->other_foot_body;
  Positions(model, r.rest.data(), r);
  Motion(model, r.rest.data(), r.rest.data(), /*gravity=*/false, /*driven=*/true, r);
  const Eigen::Matrix3d R_f = r.world_R[foot];
  const Eigen::Vector3d p_f = r.world_p[foot];
  const Eigen::Vector3d w_f = R_f * r.w[foot], v_f = R_f * r.v[foot];
  const Eigen::Vector3d wd_f = R_f * r.wd[foot], a_f = R_f * r.a[foot];
  r.base_R = phase.anchor_R * R_f.transpose();
  r.base_p = phase.anchor_p - r.base_R * p_f;
  r.base_w = -w_f;
  r.base_v = w_f.cross(p_f) - v_f;
  r.base_wd = -wd_f;
  r.base_a = wd_f.cross(p_f) - w_f.cross(w_f.cross(p_f)) + 2.0 * w_f.cross(v_f) - a_f;
}

// Backward pass after Motion(): joint torques for payload m_l; tau has dof entries.
// `with_bodies` false leaves out the links and tip mass, so only the payload acts (tau_p).
template <typename T>
void Forces(const Model& model, const T& m_l, bool with_bodies, Recursion<T>& r, T* tau) {
  const int count = static_cast<int>(model.bodies.size());
  for (int i = 0; i < count; ++i) {
    if (!r.moving[i]) continue;
    const Body& b = model.bodies[i];
    r.f[i].setZero();
    r.n[i].setZero();
    if (with_bodies && b.inertia.mass_kg > 0.0) {
      const Vec3<T> c = b.inertia.com_m.template cast<T>();
      const Mat3<T> I = b.inertia.inertia_com_kgm2.template cast<T>();
      const Vec3<T> F = PointAcceleration(r, i, c) * T(b.inertia.mass_kg);
      r.f[i] = F;
      r.n[i] = I * r.wd[i] + r.w[i].cross(I * r.w[i]) + c.cross(F);
    } else if (with_bodies) {
      const Mat3<T> I = b.inertia.inertia_com_kgm2.template cast<T>();
      r.n[i] = I * r.wd[i] + r.w[i].cross(I * r.w[i]);
    }
    if (i == model.tool.body) {
      const Vec3<T> o = model.tool.offset_m.template cast<T>();
      const PayloadBody& payload = model.tool.payload;
      if (payload.IsPointAtTool()) {
        // The paper's point payload shares the tool point with the end effector.
        const T point_mass = with_bodies ? T(model.tool.tip_mass_kg) + m_l : m_l;
        const Vec3<T> F = PointAcceleration(r, i, o) * point_mass;
        r.f[i] += F;
        r.n[i] += o.cross(F);
      } else {
        if (with_bodies) {
          const Vec3<T> F = PointAcceleration(r, i, o) * T(model.tool.tip_mass_kg);
          r.f[i] += F;
          r.n[i] += o.cross(F);
        }
        // A rigid payload: Newton-Euler about its own centre, every term times m_l.
        const Vec3<T> c = (model.tool.offset_m + payload.com_offset_m).template cast<T>();
        const Mat3<T> J = payload.inertia_per_kg_m2.template cast<T>();
        const Vec3<T> F = PointAcceleration(r, i, c) * m_l;
        r.f[i] += F;
        r.n[i] += c.cross(F) + (J * r.wd[i] + r.w[i].cross(J * r.w[i])) * m_l;
      }
    }
  }
  for (int i = count - 1; i >= 0; --i) {
    if (!r.moving[i]) continue;
    const Body& b = model.bodies[i];
    if (b.dof >= 0) {
      tau[b.dof] = b.axis.template cast<T>().dot(r.n[i]);
      if (with_bodies && b.armature_kgm2 > 0.0) tau[b.dof] += T(b.armature_kgm2) * r.joint_qdd[b.dof];
    }
    if (b.parent >= 0 && r.moving[b.parent]) {
      const Vec3<T> f_parent = r.parent_R[i] * r.f[i];
      r.f[b.parent] += f_parent;
      r.n[b.parent] += r.parent_R[i] * r.n[i] + b.parent_p_joint.template cast<T>().cross(f_parent);
    }
  }
}

// Whole-robot ZMP terms after Positions() and Motion() with gravity on (METHOD section 3):
// out = {numerator_0, numerator_p, denominator_0, denominator_p} as in dynamics.h ZmpTerms.
template <typename T>
void Zmp(const Model& model, const Recursion<T>& r, T out[4]) {
  const double ground = model.support->ground_z_m;
  for (int k = 0; k < 4; ++k) out[k] = T(0.0);
  // A point mass m at world position x with gravity-offset acceleration a contributes
  // m (a_z x - a_x (z - ground)) to the numerator and m a_z to the denominator.
  auto add_point = [&](const T& mass, const Vec3<T>& x, const Vec3<T>& a, T* numerator,
                       T* denominator) {
    *numerator += mass * (a.z() * x.x() - a.x() * (x.z() - ground));
    *denominator += mass * a.z();
  };
  for (size_t i = 0; i < model.bodies.size(); ++i) {
    const Body& b = model.bodies[i];
    const Vec3<T> c = b.inertia.com_m.template cast<T>();
    const Vec3<T> x = r.world_p[i] + r.world_R[i] * c;
    const Vec3<T> a = r.world_R[i] * PointAcceleration(r, static_cast<int>(i), c);
    add_point(T(b.inertia.mass_kg), x, a, &out[0], &out[2]);
    // Rate of angular momentum about the COM; a rotation from +x towards +z is about -y, so
    // the moment the ground must supply enters as -dL_y/dt.
    const Mat3<T> I = b.inertia.inertia_com_kgm2.template cast<T>();
    const Vec3<T> L_dot = r.world_R[i] * (I * r.wd[i] + r.w[i].cross(I * r.w[i]));
    out[0] -= L_dot.y();
  }
  const int b = model.tool.body;
  const Vec3<T> o = model.tool.offset_m.template cast<T>();
  const Vec3<T> p = r.world_p[b] + r.world_R[b] * o;
  const Vec3<T> a = r.world_R[b] * PointAcceleration(r, b, o);
  add_point(T(model.tool.tip_mass_kg), p, a, &out[0], &out[2]);
  const PayloadBody& payload = model.tool.payload;
  if (payload.IsPointAtTool()) {
    add_point(T(1.0), p, a, &out[1], &out[3]);
  } else {
    // Per kg of a rigid payload: its centre's motion and its angular momentum's rate.
    const Vec3<T> c = (model.tool.offset_m + payload.com_offset_m).template cast<T>();
    add_point(T(1.0), r.world_p[b] + r.world_R[b] * c, r.world_R[b] * PointAcceleration(r, b, c),
              &out[1], &out[3]);
    const Mat3<T> J = payload.inertia_per_kg_m2.template cast<T>();
    const Vec3<T> L_dot = r.world_R[b] * (J * r.wd[b] + r.w[b].cross(J * r.w[b]));
    out[1] -= L_dot.y();
  }
  const Vec3<T> still = (-model.gravity_m_s2).template cast<T>();
  for (const PointMass& m : model.support->static_masses) {
    add_point(T(m.mass_kg), m.position_m.template cast<T>(), still, &out[0], &out[2]);
  }
}

}  // namespace dlcc::engine::internal

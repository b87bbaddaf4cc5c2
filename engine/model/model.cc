#include "engine/model/model.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace dlcc::engine {

Eigen::Matrix3d AxisAngle(const Eigen::Vector3d& axis, double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, axis).toRotationMatrix();
}

const char* ToString(Stance stance) {
  switch (stance) {
    case Stance::kLeft:
      return "left";
    case Stance::kRight:
      return "right";
    case Stance::kDouble:
      return "double";
  }
  return "?";
}

bool Model::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
  };
  const int n = dof();
  if (n < 1) return fail("model has no active joint");
  if (static_cast<int>(motors.size()) != n || static_cast<int>(q_lower_rad.size()) != n ||
      static_cast<int>(q_upper_rad.size()) != n ||
      static_cast<int>(active_joint_names.size()) != n) {
    return fail("per-dof arrays differ in size");
  }
  for (int i = 0; i < static_cast<int>(bodies.size()); ++i) {
    const Body& b = bodies[i];
    if (b.parent >= i) return fail("body " + b.name + " comes before its parent");
    if (b.joint_type == JointType::kRevolute && std::abs(b.axis.norm() - 1.0) > 1e-12) {
      return fail("joint " + b.joint_name + " has a non-unit axis");
    }
    if (b.inertia.mass_kg < 0.0) return fail("body " + b.name + " has negative mass");
    if ((b.dof >= 0 || b.driven >= 0) != (b.joint_type == JointType::kRevolute) || (b.dof >= 0 && b.driven >= 0)) {
      return fail("joint " + b.joint_name + ": a revolute joint is either active (a dof) or driven");
    }
    if (b.driven >= 0 && (b.driven >= static_cast<int>(driven.size()) || driven[b.driven].body != i)) {
      return fail("driven joint table inconsistent");
    }
  }
  for (int k = 0; k < n; ++k) {
    if (dof_body[k] < 0 || dof_body[k] >= static_cast<int>(bodies.size()) ||
        bodies[dof_body[k]].dof != k) {
      return fail("dof table inconsistent");
    }
    if (!(motors[k].stall_torque_Nm > 0.0) || !(motors[k].no_load_speed_rad_s > 0.0)) {
      return fail("motor of " + active_joint_names[k] + " is not positive");
    }
    if (!(q_lower_rad[k] < q_upper_rad[k])) return fail("limits of " + active_joint_names[k]);
  }
  for (const DrivenJoint& d : driven) {
    if (d.body < 0 || d.body >= static_cast<int>(bodies.size()) || bodies[d.body].driven < 0 ||
        &driven[bodies[d.body].driven] != &d) {
      return fail("driven joint table inconsistent");
    }
    if (std::string motion; !d.motion.IsValid(&motion)) return fail("motion of " + d.name + ": " + motion);
  }
  if (support) {
    const Support& f = *support;
    if (f.other_foot_body >= static_cast<int>(bodies.size())) return fail("the other foot is no body");
    for (size_t k = 0; k < f.phases.size(); ++k) {
      const SupportPhase& p = f.phases[k];
      if (!std::isfinite(p.until_s) || (k > 0 && !(p.until_s > f.phases[k - 1].until_s))) {
        return fail("support phase " + std::to_string(k) + " does not end after the one before");
      }
      if (!(p.lower_x_m < p.upper_x_m)) return fail("support phase " + std::to_string(k) + " has no extent");
      if (p.stance != Stance::kLeft && f.other_foot_body < 0) {
        return fail("support phase " + std::to_string(k) + " stands on a foot the model does not have");
      }
    }
  }
  if (tool.body < 0 || tool.body >= static_cast<int>(bodies.size())) return fail("no tool body");
  const Eigen::Matrix3d& J = tool.payload.inertia_per_kg_m2;
  if (!tool.payload.com_offset_m.allFinite() || !J.allFinite() ||
      (J - J.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, J.cwiseAbs().maxCoeff()) ||
      J.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff() < -1e-12 * std::max(1.0, J.norm())) {
    return fail("the payload's inertia per kg is not symmetric positive semidefinite");
  }
  return true;
}

}  // namespace dlcc::engine

// URDF -> Model through urdfdom. urdfdom reports parse errors through console_bridge's global
// output handler; we install a capturing handler for the duration of one parse, under a mutex.
#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <set>

#include <Eigen/Geometry>
#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "engine/model/builders.h"

namespace dlcc::engine {

namespace {

class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!text_.empty()) text_ += "; ";
      text_ += text;
    }
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

std::mutex& UrdfMutex() {
  static std::mutex mutex;
  return mutex;
}

Eigen::Vector3d ToEigen(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

Eigen::Matrix3d ToEigen(const urdf::Rotation& r) {
  return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
}

// The motor a URDF states for a joint: <limit effort> as the stall torque and <limit velocity> as
// the no-load speed, when both are positive.
std::optional<Motor> MotorFromLimit(const urdf::Joint& joint) {
  if (!joint.limits || !(joint.limits->effort > 0.0) || !(joint.limits->velocity > 0.0) ||
      !std::isfinite(joint.limits->effort) || !std::isfinite(joint.limits->velocity)) {
    return std::nullopt;
  }
  return Motor{joint.limits->effort, joint.limits->velocity};
}

bool IsRevolute(const urdf::Joint& joint) {
  return joint.type == urdf::Joint::REVOLUTE || joint.type == urdf::Joint::CONTINUOUS;
}

}  // namespace

ModelOrErrors BuildFromUrdf(const UrdfSpec& spec) {
  std::vector<ModelError> errors;
  urdf::ModelInterfaceSharedPtr urdf;
  {
    std::lock_guard<std::mutex> lock(UrdfMutex());
    CapturingHandler handler;
    console_bridge::useOutputHandler(&handler);
    urdf = urdf::parseURDF(spec.xml);
    console_bridge::restorePreviousOutputHandler();
    if (!urdf) {
      const std::string reason = handler.text().empty() ? "no reason given" : handler.text();
      errors.push_back({ModelErrorKind::kInvalidUrdf, "xml", "URDF does not parse: " + reason});
      return errors;
    }
  }
  auto root = urdf->getRoot();
  if (!root) {
    errors.push_back({ModelErrorKind::kInvalidUrdf, "xml", "URDF has no root link"});
    return errors;
  }

  // Validate names before building.
  std::set<std::string> active(spec.active_joints.begin(), spec.active_joints.end());
  for (size_t i = 0; i < spec.active_joints.size(); ++i) {
    const std::string& name = spec.active_joints[i];
    auto joint = urdf->getJoint(name);
    const std::string where = "active_joints/" + std::to_string(i);
    if (!joint) {
      errors.push_back({ModelErrorKind::kUnknownJoint, where, "the URDF has no joint '" + name + "'"});
    } else if (!IsRevolute(*joint)) {
      errors.push_back({ModelErrorKind::kNotRevolute, where,
                        "joint '" + name + "' is not revolute; only revolute joints can be active"});
    }
    if (joint && spec.motors.find(name) == spec.motors.end() && !MotorFromLimit(*joint)) {
      const std::string limit =
          joint->limits ? "effort " + std::to_string(joint->limits->effort) + ", velocity " +
                              std::to_string(joint->limits->velocity)
                        : "none";
      errors.push_back({ModelErrorKind::kMissingMotor, "motors/" + name,
                        "active joint '" + name + "' has no motor, and its URDF <limit> gives no "
                        "positive effort and velocity to take as stall torque and no-load speed (" +
                            limit + "): give motors/" + name});
    }
  }
  for (const auto& [name, angle] : spec.posture_rad) {
    auto joint = urdf->getJoint(name);
    if (!joint) {
      errors.push_back({ModelErrorKind::kUnknownJoint, "posture_rad/" + name,
                        "the URDF has no joint '" + name + "'"});
    } else if (active.count(name) != 0) {
      errors.push_back({ModelErrorKind::kUnknownJoint, "posture_rad/" + name,
                        "joint '" + name + "' is active; a posture is only for held joints"});
    } else if (!IsRevolute(*joint) && joint->type != urdf::Joint::PRISMATIC) {
      errors.push_back({ModelErrorKind::kNotRevolute, "posture_rad/" + name,
                        "joint '" + name + "' is fixed; it has no posture"});
    }
  }
  for (const auto& [name, motion] : spec.motions) {
    auto joint = urdf->getJoint(name);
    std::string why;
    if (!joint) {
      errors.push_back({ModelErrorKind::kUnknownJoint, "motions/" + name, "the URDF has no joint '" + name + "'"});
    } else if (active.count(name) != 0) {
      errors.push_back({ModelErrorKind::kUnknownJoint, "motions/" + name,
                        "joint '" + name + "' is active; a prescribed motion is only for held joints"});
    } else if (spec.posture_rad.count(name) != 0) {
      errors.push_back({ModelErrorKind::kUnknownJoint, "motions/" + name,
                        "joint '" + name + "' has a posture too; give it one or the other"});
    } else if (!IsRevolute(*joint)) {
      errors.push_back({ModelErrorKind::kNotRevolute, "motions/" + name,
                        "joint '" + name + "' is not revolute; only a revolute joint can be driven"});
    } else if (!motion.IsValid(&why)) {
      errors.push_back({ModelErrorKind::kInvalidUrdf, "motions/" + name, "the motion of '" + name + "': " + why});
    }
  }
  for (const auto& [name, motor] : spec.motors) {
    if (active.count(name) == 0) {
      errors.push_back({ModelErrorKind::kUnknownJoint, "motors/" + name,
                        "'" + name + "' is not an active joint"});
    }
  }
  for (const auto& [name, armature] : spec.armature_kgm2) {
    if (active.count(name) == 0) {
      errors.push_back({ModelErrorKind::kUnknownJoint, "motors/" + name,
                        "'" + name + "' is not an active joint"});
    }
  }
  if (!urdf->getLink(spec.tool_link)) {
    errors.push_back({ModelErrorKind::kUnknownLink, "tool/link",
                      "the URDF has no link '" + spec.tool_link + "'"});
  }
  if (!errors.empty()) return errors;

  constexpr double kInf = std::numeric_limits<double>::infinity();
  Model model;
  model.name = spec.name;
  model.dof_body.assign(spec.active_joints.size(), -1);
  model.motors.resize(spec.active_joints.size());
  model.q_lower_rad.assign(spec.active_joints.size(), -kInf);
  model.q_upper_rad.assign(spec.active_joints.size(), kInf);
  model.active_joint_names = spec.active_joints;

  // Depth-first from the root; the root link itself is welded to the world.
  struct Pending {
    urdf::LinkConstSharedPtr link;
    int parent_body;
    Eigen::Matrix3d parent_R_joint;
    Eigen::Vector3d parent_p_joint;
    urdf::JointConstSharedPtr joint;
  };
  std::vector<Pending> stack;
  stack.push_back({root, -1, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), nullptr});
  std::set<std::string> reached_links, reached_joints;
  while (!stack.empty()) {
    Pending item = stack.back();
    stack.pop_back();
    // A link reached twice would be a loop; urdfdom rejects a link with two parents, so this
    // is only a guard against walking forever.
    if (!reached_links.insert(item.link->name).second) continue;
    if (item.joint) reached_joints.insert(item.joint->name);
    Body body;
    body.name = item.link->name;
    body.parent = item.parent_body;
    body.parent_R_joint = item.parent_R_joint;
    body.parent_p_joint = item.parent_p_joint;
    if (item.joint) {
      const urdf::Joint& joint = *item.joint;
      body.joint_name = joint.name;
      const Eigen::Vector3d axis = ToEigen(joint.axis).normalized();
      const auto active_it =
          std::find(spec.active_joints.begin(), spec.active_joints.end(), joint.name);
      if (active_it != spec.active_joints.end()) {
        const int k = static_cast<int>(active_it - spec.active_joints.begin());
        body.joint_type = JointType::kRevolute;
        body.axis = axis;
        body.dof = k;
        model.dof_body[k] = static_cast<int>(model.bodies.size());
        const auto motor = spec.motors.find(joint.name);
        model.motors[k] = motor != spec.motors.end() ? motor->second : *MotorFromLimit(joint);
        const auto armature = spec.armature_kgm2.find(joint.name);
        if (armature != spec.armature_kgm2.end()) body.armature_kgm2 = armature->second;
        if (spec.use_urdf_limits && joint.type == urdf::Joint::REVOLUTE && joint.limits &&
            joint.limits->lower < joint.limits->upper) {
          model.q_lower_rad[k] = joint.limits->lower;
          model.q_upper_rad[k] = joint.limits->upper;
        }
      } else {
        // Held joint: driven by its motion, or frozen at its posture (or at a motion that never
        // moves).
        const auto posture = spec.posture_rad.find(joint.name);
        const auto motion = spec.motions.find(joint.name);
        const bool driven = motion != spec.motions.end() && !motion->second.IsConstant();
        double value = posture == spec.posture_rad.end() ? 0.0 : posture->second;
        if (motion != spec.motions.end() && !driven) value = motion->second.At(0.0).q;
        if (driven && IsRevolute(joint)) {
          body.joint_type = JointType::kRevolute;
          body.axis = axis;
          body.driven = static_cast<int>(model.driven.size());
          model.driven.push_back({joint.name, static_cast<int>(model.bodies.size()), motion->second});
        } else if (IsRevolute(joint)) {
          body.parent_R_joint = body.parent_R_joint * AxisAngle(axis, value);
        } else if (joint.type == urdf::Joint::PRISMATIC) {
          body.parent_p_joint += body.parent_R_joint * axis * value;
        } else if (joint.type != urdf::Joint::FIXED) {
          errors.push_back({ModelErrorKind::kInvalidUrdf, "xml",
                            "joint '" + joint.name + "' is floating or planar; not supported"});
        }
      }
    } else {
      body.joint_name = "world";
    }
    if (item.link->inertial) {
      const urdf::Inertial& in = *item.link->inertial;
      const Eigen::Matrix3d R = ToEigen(in.origin.rotation);
      Eigen::Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      body.inertia.mass_kg = in.mass;
      body.inertia.com_m = ToEigen(in.origin.position);
      body.inertia.inertia_com_kgm2 = R * I * R.transpose();
    }
    const int index = static_cast<int>(model.bodies.size());
    if (body.name == spec.tool_link) model.tool.body = index;
    model.bodies.push_back(body);
    for (const auto& child_joint : item.link->child_joints) {
      auto child = urdf->getLink(child_joint->child_link_name);
      const auto& origin = child_joint->parent_to_joint_origin_transform;
      stack.push_back({child, index, ToEigen(origin.rotation), ToEigen(origin.position), child_joint});
    }
  }
  // Parts of the URDF that no joint connects to the root (a joint that is its own link's
  // parent, say) are not in the model: the tool and the named joints must not be there.
  const std::string unconnected = "' is not connected to the root link '" + root->name + "'";
  if (model.tool.body < 0) {
    errors.push_back({ModelErrorKind::kUnknownLink, "tool/link", "link '" + spec.tool_link + unconnected});
  }
  for (size_t i = 0; i < spec.active_joints.size(); ++i) {
    if (reached_joints.count(spec.active_joints[i]) == 0) {
      errors.push_back({ModelErrorKind::kUnknownJoint, "active_joints/" + std::to_string(i),
                        "joint '" + spec.active_joints[i] + unconnected});
    }
  }
  for (const auto& [name, angle] : spec.posture_rad) {
    if (reached_joints.count(name) == 0) {
      errors.push_back({ModelErrorKind::kUnknownJoint, "posture_rad/" + name, "joint '" + name + unconnected});
    }
  }
  int other_foot = -1;
  if (spec.support && !spec.support->other_foot_link.empty()) {
    for (size_t i = 0; i < model.bodies.size(); ++i) {
      if (model.bodies[i].name == spec.support->other_foot_link) other_foot = static_cast<int>(i);
    }
    if (other_foot < 0) {
      errors.push_back({ModelErrorKind::kUnknownLink, "support/other_foot_link",
                        "link '" + spec.support->other_foot_link + unconnected});
    }
  }
  if (!errors.empty()) return errors;
  model.tool.offset_m = spec.tool_offset_m;
  model.tool.tip_mass_kg = spec.tip_mass_kg;
  model.support = internal::MakeSupport(spec.support);
  if (model.support) model.support->other_foot_body = other_foot;
  return model;
}

}  // namespace dlcc::engine

// The three sources of a robot Model: a planar chain described in numbers, a URDF document, and
// the presets shipped with dlcc. All produce the same Model type (model.h). Input here is already
// decoded and range-checked by jobs/; what only the model can tell (a URDF that does not parse, a
// joint name it lacks) comes back as a ModelError list, never as an exception or abort.
// Thread-safe: BuildFromUrdf serialises its use of urdfdom's global console handler.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "engine/model/model.h"

namespace dlcc::engine {

struct StaticMassSpec {
  double mass_kg = 0.0;
  Eigen::Vector2d com_m = Eigen::Vector2d::Zero();  // [x, z] in the base frame
};

struct SupportSpec {
  Eigen::Vector2d ankle_m = Eigen::Vector2d::Zero();  // [x, z]: the ankle point on the ground
  double heel_m = 0.0;                               // support behind the ankle, along -x
  double toe_m = 0.0;                                // support in front of the ankle, along +x
  std::vector<StaticMassSpec> static_masses;
  // URDF only: the link of a biped's other foot (Support::other_foot_body, for a support
  // schedule's right and double phases), whose origin is its ankle point; empty: none.
  std::string other_foot_link;
};

struct PlanarLinkSpec {
  double length_m = 0.0;
  double mass_kg = 0.0;
  double com_m = 0.0;         // distance of the COM from the link's joint, along the link
  double inertia_kgm2 = 0.0;  // about the COM, perpendicular to the x-z plane
  std::optional<double> lower_rad, upper_rad;
  Motor motor;                 // at the joint
  double armature_kgm2 = 0.0;  // reflected rotor inertia at the joint
};

// A serial chain in the vertical x-z plane: q1 from +x towards +z (a rotation about -y), every
// further angle relative to the previous link; the tool point is the end of the last link.
struct PlanarChainSpec {
  std::string name = "planar_chain";
  Eigen::Vector2d base_m = Eigen::Vector2d::Zero();  // joint 1, [x, z]
  std::vector<PlanarLinkSpec> links;
  double tip_mass_kg = 0.0;
  std::optional<SupportSpec> support;
};

Model BuildPlanarChain(const PlanarChainSpec& spec);

struct UrdfSpec {
  std::string name = "urdf";
  std::string xml;
  std::vector<std::string> active_joints;
  std::map<std::string, double> posture_rad;  // held joints; unlisted ones are held at 0
  // Held revolute joints that follow a prescribed motion instead (driven joints, model.h); one
  // that never moves (JointMotion::IsConstant) is frozen at its angle like a posture, so the model
  // is exactly the one with that posture. A joint has a posture or a motion, not both.
  std::map<std::string, JointMotion> motions;
  std::string tool_link;
  Eigen::Vector3d tool_offset_m = Eigen::Vector3d::Zero();
  double tip_mass_kg = 0.0;
  // At the joint, per active joint. An active joint without an entry takes its URDF
  // <limit effort velocity> as stall torque and no-load speed (both must be > 0).
  std::map<std::string, Motor> motors;
  std::map<std::string, double> armature_kgm2;  // reflected rotor inertia per active joint, default 0
  bool use_urdf_limits = true;
  std::optional<SupportSpec> support;
};

enum class ModelErrorKind {
  kInvalidUrdf,      // the XML does not parse or the tree is not usable (message: why)
  kUnknownJoint,     // an active joint, a posture or motor entry names no joint of the URDF
  kNotRevolute,      // an active joint is not revolute/continuous
  kUnknownLink,      // the tool link is not in the URDF
  kMissingMotor,     // an active joint without a motor, and its URDF <limit> gives none
};

struct ModelError {
  ModelErrorKind kind;
  std::string where;  // "active_joints/0", "posture_rad/knee", "motions/knee", "tool/link", "motors/j1", "xml"
  std::string message;
};

using ModelOrErrors = std::variant<Model, std::vector<ModelError>>;

ModelOrErrors BuildFromUrdf(const UrdfSpec& spec);

// Presets: "biped10" (the paper's biped, right arm active) and "arm2" (its arm alone).
// Assumptions in engine/model/presets/ASSUMPTIONS.md.
std::vector<std::string> PresetNames();
std::optional<Model> BuildPreset(std::string_view name);
// A preset with some of its held joints driven by prescribed motions (model.h, UrdfSpec::motions);
// a motion replaces the preset's posture for that joint. Errors point at "motions/<joint>".
ModelOrErrors BuildPresetWithMotions(std::string_view name, const std::map<std::string, JointMotion>& motions);
// The URDF text a preset is built from (empty for presets that are not URDF-based).
std::string_view PresetUrdf(std::string_view name);

namespace internal {
std::optional<Support> MakeSupport(const std::optional<SupportSpec>& spec);
}  // namespace internal

}  // namespace dlcc::engine

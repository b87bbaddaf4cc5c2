// The presets: the paper's robot (Table 1) with every open assumption stated in
// engine/model/presets/ASSUMPTIONS.md. The biped's URDF is compiled into the library.
#include <array>
#include <variant>

#include "engine/model/builders.h"
#include "engine/util/demand.h"

namespace dlcc::engine {

namespace internal {
extern const char* const kBiped10Urdf;  // generated from presets/biped10.urdf
}  // namespace internal

namespace {

constexpr double kArmLength_m = 0.245;
constexpr double kArmMass_kg = 0.135;
constexpr double kArmInertia_kgm2 = 0.054;
constexpr double kEndEffector_kg = 0.11;
const Motor kArmMotor{17.0, 2.5};

SupportSpec PaperFoot() {
  SupportSpec foot;
  foot.ankle_m = Eigen::Vector2d(0.0, 0.0);
  foot.heel_m = 0.05;
  foot.toe_m = 0.072;
  return foot;
}

Model BuildArm2() {
  PlanarChainSpec spec;
  spec.name = "arm2";
  for (int i = 0; i < 2; ++i) {
    PlanarLinkSpec link;
    link.length_m = kArmLength_m;
    link.mass_kg = kArmMass_kg;
    link.com_m = kArmLength_m / 2.0;
    link.inertia_kgm2 = kArmInertia_kgm2;
    link.lower_rad = i == 0 ? -3.1 : -2.8;
    link.upper_rad = i == 0 ? 3.1 : 2.8;
    link.motor = kArmMotor;
    spec.links.push_back(link);
  }
  spec.tip_mass_kg = kEndEffector_kg;
  return BuildPlanarChain(spec);
}

UrdfSpec Biped10Spec() {
  UrdfSpec spec;
  spec.name = "biped10";
  spec.xml = internal::kBiped10Urdf;
  spec.active_joints = {"r_shoulder", "r_elbow"};
  spec.posture_rad = {{"l_shoulder", -1.5707963267948966}};
  spec.tool_link = "r_hand";
  spec.tip_mass_kg = kEndEffector_kg;
  spec.motors = {{"r_shoulder", kArmMotor}, {"r_elbow", kArmMotor}};
  spec.support = PaperFoot();
  spec.support->other_foot_link = "r_foot";  // the other foot of a support schedule
  return spec;
}

Model BuildBiped10() {
  ModelOrErrors built = BuildFromUrdf(Biped10Spec());
  DLCC_DEMAND(std::holds_alternative<Model>(built));
  Model model = std::get<Model>(std::move(built));
  DLCC_DEMAND(model.support->other_foot_body >= 0);
  return model;
}

}  // namespace

std::vector<std::string> PresetNames() { return {"arm2", "biped10"}; }

std::optional<Model> BuildPreset(std::string_view name) {
  if (name == "arm2") return BuildArm2();
  if (name == "biped10") return BuildBiped10();
  return std::nullopt;
}

ModelOrErrors BuildPresetWithMotions(std::string_view name, const std::map<std::string, JointMotion>& motions) {
  if (name == "biped10") {
    UrdfSpec spec = Biped10Spec();
    for (const auto& [joint, motion] : motions) spec.posture_rad.erase(joint);
    spec.motions = motions;
    return BuildFromUrdf(spec);
  }
  std::vector<ModelError> errors;
  for (const auto& [joint, motion] : motions) {
    errors.push_back({ModelErrorKind::kUnknownJoint, "motions/" + joint,
                      "the preset " + std::string(name) + " holds no joint: every joint is active"});
  }
  if (errors.empty()) {
    if (std::optional<Model> model = BuildPreset(name)) return *std::move(model);
    errors.push_back({ModelErrorKind::kInvalidUrdf, "", "no preset " + std::string(name)});
  }
  return errors;
}

std::string_view PresetUrdf(std::string_view name) {
  if (name == "biped10") return internal::kBiped10Urdf;
  return {};
}

}  // namespace dlcc::engine

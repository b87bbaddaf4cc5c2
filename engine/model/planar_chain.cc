#include <cmath>
#include <limits>

#include "engine/model/builders.h"

namespace dlcc::engine {
namespace {

// A planar angle from +x towards +z is a rotation about -y.
const Eigen::Vector3d kPlanarAxis(0.0, -1.0, 0.0);

Eigen::Vector3d InPlane(const Eigen::Vector2d& xz) { return {xz.x(), 0.0, xz.y()}; }

}  // namespace

std::optional<Support> internal::MakeSupport(const std::optional<SupportSpec>& spec) {
  if (!spec) return std::nullopt;
  Support support;
  support.ankle_x_m = spec->ankle_m.x();
  support.ground_z_m = spec->ankle_m.y();
  support.heel_m = spec->heel_m;
  support.toe_m = spec->toe_m;
  for (const StaticMassSpec& m : spec->static_masses) {
    support.static_masses.push_back({m.mass_kg, InPlane(m.com_m)});
  }
  return support;
}

Model BuildPlanarChain(const PlanarChainSpec& spec) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Model model;
  model.name = spec.name;
  const int n = static_cast<int>(spec.links.size());
  for (int i = 0; i < n; ++i) {
    const PlanarLinkSpec& link = spec.links[i];
    Body body;
    body.name = "link" + std::to_string(i + 1);
    body.joint_name = "joint" + std::to_string(i + 1);
    body.parent = i - 1;
    body.joint_type = JointType::kRevolute;
    body.parent_p_joint =
        i == 0 ? InPlane(spec.base_m) : Eigen::Vector3d(spec.links[i - 1].length_m, 0.0, 0.0);
    body.axis = kPlanarAxis;
    body.inertia.mass_kg = link.mass_kg;
    body.inertia.com_m = Eigen::Vector3d(link.com_m, 0.0, 0.0);
    // A slender link along x: the in-plane inertia about y (and z); none about its own axis.
    body.inertia.inertia_com_kgm2 =
        Eigen::Vector3d(0.0, link.inertia_kgm2, link.inertia_kgm2).asDiagonal();
    body.dof = i;
    body.armature_kgm2 = link.armature_kgm2;
    model.bodies.push_back(body);
    model.active_joint_names.push_back(body.joint_name);
    model.dof_body.push_back(i);
    model.motors.push_back(link.motor);
    model.q_lower_rad.push_back(link.lower_rad.value_or(-kInf));
    model.q_upper_rad.push_back(link.upper_rad.value_or(kInf));
  }
  model.tool.body = n - 1;
  model.tool.offset_m = Eigen::Vector3d(n > 0 ? spec.links[n - 1].length_m : 0.0, 0.0, 0.0);
  model.tool.tip_mass_kg = spec.tip_mass_kg;
  model.support = internal::MakeSupport(spec.support);
  return model;
}

}  // namespace dlcc::engine

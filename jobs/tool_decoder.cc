#include "jobs/tool_decoder.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace dlcc::jobs::internal {
namespace {

const Bound kPositive{0.0, true};
constexpr double kMaxSize_m = 100.0;

// The six numbers of a symmetric inertia, URDF's names: ixx, iyy, izz (>= 0), ixy, ixz, iyz
// (default 0). It must be a physical one: positive semidefinite, each principal moment at most the
// sum of the other two (the triangle inequality every mass distribution obeys).
std::optional<Eigen::Matrix3d> ReadInertia(const Json& value, const std::string& pointer,
                                           Problems* problems) {
  ObjectReader r(value, pointer, problems);
  if (!r.ok()) return std::nullopt;
  const size_t before = problems->size();
  const Bound non_negative{0.0, false};
  auto ixx = r.Number("ixx", true, non_negative);
  auto iyy = r.Number("iyy", true, non_negative);
  auto izz = r.Number("izz", true, non_negative);
  auto ixy = r.Number("ixy", false);
  auto ixz = r.Number("ixz", false);
  auto iyz = r.Number("iyz", false);
  r.Finish();
  if (problems->size() != before || !ixx || !iyy || !izz) return std::nullopt;
  Eigen::Matrix3d J;
  J << *ixx, ixy.value_or(0.0), ixz.value_or(0.0), ixy.value_or(0.0), *iyy, iyz.value_or(0.0),
      ixz.value_or(0.0), iyz.value_or(0.0), *izz;
  const Eigen::Vector3d principal = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(J).eigenvalues();
  const double scale = std::max(principal.cwiseAbs().maxCoeff(), 1e-300);
  if (principal.minCoeff() < -1e-12 * scale) {
    problems->Add(pointer, "not_physical",
                  "is not positive semidefinite: its smallest principal moment is " +
                      std::to_string(principal.minCoeff()) + " m^2");
    return std::nullopt;
  }
  const double sum = principal.sum();
  if (2.0 * principal.maxCoeff() > sum * (1.0 + 1e-12)) {
    problems->Add(pointer, "not_physical",
                  "breaks the triangle inequality: the largest principal moment (" +
                      std::to_string(principal.maxCoeff()) +
                      " m^2) exceeds the sum of the other two (" +
                      std::to_string(sum - principal.maxCoeff()) + " m^2); no body has it");
    return std::nullopt;
  }
  return J;
}

std::optional<Eigen::Matrix3d> ReadShape(const Json& value, const std::string& pointer,
                                         Problems* problems) {
  ObjectReader r(value, pointer, problems);
  if (!r.ok()) return std::nullopt;
  auto type = r.Enum("type", true, {"box", "cylinder", "sphere"});
  if (!type) return std::nullopt;  // the other keys depend on it
  std::optional<Eigen::Matrix3d> inertia;
  if (*type == "box") {
    if (auto size = r.Numbers("size_m", true, 3, 3, kPositive, Bound{kMaxSize_m})) {
      inertia = BoxInertiaPerKg(Eigen::Vector3d((*size)[0], (*size)[1], (*size)[2]));
    }
  } else if (*type == "cylinder") {
    auto radius = r.Number("radius_m", true, kPositive, Bound{kMaxSize_m});
    auto length = r.Number("length_m", true, kPositive, Bound{kMaxSize_m});
    auto axis = r.Enum("axis", true, {"x", "y", "z"});
    if (radius && length && axis) {
      inertia = CylinderInertiaPerKg(*radius, *length, (*axis)[0] - 'x');
    }
  } else if (auto radius = r.Number("radius_m", true, kPositive, Bound{kMaxSize_m})) {
    inertia = SphereInertiaPerKg(*radius);
  }
  r.Finish();
  return inertia;
}

// {"rpy_rad": [roll, pitch, yaw]} (URDF's convention: R = Rz(yaw) Ry(pitch) Rx(roll), about the
// fixed world axes) or {"quaternion_wxyz": [w, x, y, z]} (unit within 1e-3, then normalised).
std::optional<Eigen::Quaterniond> ReadRotation(ObjectReader& r, Problems* problems) {
  const bool rpy = r.Has("rpy_rad"), quaternion = r.Has("quaternion_wxyz");
  if (rpy == quaternion) {
    r.Get("rpy_rad", false);
    r.Get("quaternion_wxyz", false);
    problems->Add(r.pointer(), "exclusive",
                  "must give the rotation as exactly one of rpy_rad and quaternion_wxyz");
    return std::nullopt;
  }
  if (rpy) {
    auto angles = r.Numbers("rpy_rad", true, 3, 3, Bound{-100.0}, Bound{100.0});
    if (!angles) return std::nullopt;
    using Eigen::AngleAxisd;
    using Eigen::Vector3d;
    return Eigen::Quaterniond(AngleAxisd((*angles)[2], Vector3d::UnitZ()) *
                              AngleAxisd((*angles)[1], Vector3d::UnitY()) *
                              AngleAxisd((*angles)[0], Vector3d::UnitX()));
  }
  auto wxyz = r.Numbers("quaternion_wxyz", true, 4, 4);
  if (!wxyz) return std::nullopt;
  Eigen::Quaterniond q((*wxyz)[0], (*wxyz)[1], (*wxyz)[2], (*wxyz)[3]);
  if (!(std::abs(q.norm() - 1.0) <= 1e-3)) {
    problems->Add(r.PointerTo("quaternion_wxyz"), "out_of_range",
                  "must be a unit quaternion (norm within 1e-3 of 1), got norm " + std::to_string(q.norm()));
    return std::nullopt;
  }
  return q.normalized();
}

std::optional<Eigen::Vector3d> ReadDirection(ObjectReader& r, std::string_view key) {
  auto v = r.Numbers(key, true, 3, 3);
  if (!v) return std::nullopt;
  Eigen::Vector3d d((*v)[0], (*v)[1], (*v)[2]);
  return d;
}

}  // namespace

bool ReadOrientation(const Json& value, engine::Task* task, Problems* problems) {
  ObjectReader r(value, "/task/orientation", problems);
  if (!r.ok()) return false;
  const size_t before = problems->size();
  auto type = r.Enum("type", true, {"fixed", "slerp", "tool_axis"});
  if (!type) return false;  // the other keys depend on it
  if (*type == "fixed") {
    if (auto q = ReadRotation(r, problems)) task->orientation_start = task->orientation_end = *q;
    task->coordinates.orientation = engine::OrientationMode::kFull;
  } else if (*type == "slerp") {
    for (const char* key : {"start", "end"}) {
      const Json* end = r.Get(key, true);
      if (end == nullptr) continue;
      ObjectReader e(*end, r.PointerTo(key), problems);
      if (!e.ok()) continue;
      auto q = ReadRotation(e, problems);
      e.Finish();
      if (q) (std::string_view(key) == "start" ? task->orientation_start : task->orientation_end) = *q;
    }
    task->coordinates.orientation = engine::OrientationMode::kFull;
  } else {
    auto axis = ReadDirection(r, "tool_axis");
    auto direction = ReadDirection(r, "direction");
    for (auto [v, key] : {std::pair{&axis, "tool_axis"}, std::pair{&direction, "direction"}}) {
      if (*v && !((*v)->norm() > 1e-9)) {
        problems->Add(r.PointerTo(key), "out_of_range", "must be a non-zero vector, got [0, 0, 0]");
        v->reset();
      }
    }
    if (axis && direction) {
      task->coordinates.tool_axis = axis->normalized();
      task->axis_direction = direction->normalized();
    }
    task->coordinates.orientation = engine::OrientationMode::kToolAxis;
  }
  r.Finish();
  return problems->size() == before;
}

std::optional<std::string> ReadRedundancy(const Json& value, const engine::Model& model, engine::Task* task,
                    Problems* problems) {
  ObjectReader r(value, "/task/redundancy", problems);
  if (!r.ok()) return std::nullopt;
  const size_t before = problems->size();
  const int n = model.dof();
  auto resolution = r.Enum("resolution", true, {"posture", "joint_limits"});
  if (!resolution) return std::nullopt;
  Eigen::VectorXd posture(n), weights = Eigen::VectorXd::Ones(n);
  if (*resolution == "posture") {
    auto angles = r.Numbers("posture_rad", true, 1, 64);
    auto given_weights = r.Numbers("weights", false, 1, 64, Bound{0.0, true});
    if (angles && static_cast<int>(angles->size()) != n) {
      problems->Add(r.PointerTo("posture_rad"), "size_mismatch",
                    "must have one angle per active joint (" + std::to_string(n) + "), got " +
                        std::to_string(angles->size()));
    } else if (angles) {
      posture = Eigen::Map<const Eigen::VectorXd>(angles->data(), n);
    }
    if (given_weights && static_cast<int>(given_weights->size()) != n) {
      problems->Add(r.PointerTo("weights"), "size_mismatch",
                    "must have one weight per active joint (" + std::to_string(n) + "), got " +
                        std::to_string(given_weights->size()));
    } else if (given_weights) {
      weights = Eigen::Map<const Eigen::VectorXd>(given_weights->data(), n);
    }
  } else {
    // Joint-limit avoidance: the middle of every range, each joint's distance measured in
    // half-ranges (weight 4 / range^2).
    for (int k = 0; k < n; ++k) {
      const double lo = model.q_lower_rad[k], hi = model.q_upper_rad[k];
      if (!std::isfinite(lo) || !std::isfinite(hi)) {
        problems->Add(r.PointerTo("resolution"), "required",
                      "joint_limits needs finite limits on every active joint; " +
                          model.active_joint_names[k] + " has none (give resolution posture)");
        continue;
      }
      posture[k] = 0.5 * (lo + hi);
      weights[k] = 4.0 / ((hi - lo) * (hi - lo));
    }
  }
  r.Finish();
  if (problems->size() != before) return std::nullopt;
  task->posture_rad = posture;
  task->posture_weights = weights;
  return resolution;
}

Eigen::Matrix3d BoxInertiaPerKg(const Eigen::Vector3d& size_m) {
  const Eigen::Vector3d s2 = size_m.cwiseProduct(size_m);
  return (Eigen::Vector3d(s2.y() + s2.z(), s2.x() + s2.z(), s2.x() + s2.y()) / 12.0).asDiagonal();
}

Eigen::Matrix3d CylinderInertiaPerKg(double radius_m, double length_m, int axis) {
  const double across = (3.0 * radius_m * radius_m + length_m * length_m) / 12.0;
  Eigen::Vector3d diagonal = Eigen::Vector3d::Constant(across);
  diagonal[axis] = 0.5 * radius_m * radius_m;
  return diagonal.asDiagonal();
}

Eigen::Matrix3d SphereInertiaPerKg(double radius_m) {
  return Eigen::Matrix3d::Identity() * (0.4 * radius_m * radius_m);
}

std::optional<engine::PayloadBody> ReadPayload(const Json& value, Problems* problems) {
  ObjectReader r(value, "/payload", problems);
  if (!r.ok()) return std::nullopt;
  const size_t before = problems->size();
  engine::PayloadBody payload;
  if (auto offset = r.Numbers("com_offset_m", false, 3, 3, Bound{-kMaxSize_m}, Bound{kMaxSize_m})) {
    payload.com_offset_m = Eigen::Vector3d((*offset)[0], (*offset)[1], (*offset)[2]);
  }
  const bool has_inertia = r.Has("inertia_per_kg_m2"), has_shape = r.Has("shape");
  if (has_inertia && has_shape) {
    r.Get("inertia_per_kg_m2", false);
    r.Get("shape", false);
    problems->Add("/payload", "exclusive",
                  "give the inertia either as inertia_per_kg_m2 or as a shape, not both");
  } else if (const Json* inertia = r.Get("inertia_per_kg_m2", false)) {
    if (auto J = ReadInertia(*inertia, r.PointerTo("inertia_per_kg_m2"), problems)) {
      payload.inertia_per_kg_m2 = *J;
    }
  } else if (const Json* shape = r.Get("shape", false)) {
    if (auto J = ReadShape(*shape, r.PointerTo("shape"), problems)) payload.inertia_per_kg_m2 = *J;
  }
  r.Finish();
  if (problems->size() != before) return std::nullopt;
  return payload;
}

}  // namespace dlcc::jobs::internal

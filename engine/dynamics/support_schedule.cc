#include "engine/dynamics/support_schedule.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/dynamics/internal/recursion.h"

namespace dlcc::engine {

namespace {

// Tolerances of "standing on the ground": height above the ground and drift along it over a
// double-support phase (m), and the sole's pitch (rad).
constexpr double kOnGround_m = 1e-3;
constexpr double kFlat_rad = 1e-2;
constexpr double kSamplesPerPhase = 20;

// A rigid transform: a frame's pose in the world.
struct Frame {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Frame operator*(const Frame& b) const { return {R * b.R, p + R * b.p}; }
  Frame Inverse() const { return {R.transpose(), -(R.transpose() * p)}; }
};

std::string Metres(double value) {
  std::ostringstream text;
  text.precision(3);
  text << value << " m";
  return text.str();
}

// The pitch of a frame about y (rotations in the sagittal plane).
double Pitch(const Eigen::Matrix3d& R) { return std::atan2(R(0, 2), R(0, 0)); }

}  // namespace

std::optional<SupportScheduleError> PlaceSupportPhases(Model* model, const std::vector<SupportPhaseSpec>& phases) {
  if (!model->support) return SupportScheduleError{-1, "the robot has no support"};
  Support& support = *model->support;
  if (phases.empty()) return SupportScheduleError{-1, "a schedule needs at least one phase"};
  internal::Recursion<double> r(*model);
  // The other foot's pose relative to the base frame at time t (its ankle point is its origin).
  auto other_foot = [&](double t) {
    for (size_t k = 0; k < model->driven.size(); ++k) r.driven_q[k] = model->driven[k].motion.At(t).q;
    internal::Positions(*model, r.rest.data(), r);
    return Frame{r.world_R[support.other_foot_body], r.world_p[support.other_foot_body]};
  };
  // The root foot's ankle point in the base frame.
  const Eigen::Vector3d root_ankle(support.ankle_x_m, 0.0, support.ground_z_m);
  // A foot about to carry the robot must stand on the ground, flat.
  auto standing = [&](const char* which, const Frame& foot, double t) -> std::optional<std::string> {
    const double height = foot.p.z() - support.ground_z_m, pitch = Pitch(foot.R);
    if (std::abs(height) <= kOnGround_m && std::abs(pitch) <= kFlat_rad) return std::nullopt;
    std::ostringstream text;
    text << "at t = " << t << " s the " << which << " foot is to carry the robot, but its ankle is " << Metres(height)
         << " above the ground and its sole pitched by " << pitch
         << " rad: let the gait put it down flat (within " << kOnGround_m << " m and " << kFlat_rad << " rad)";
    return text.str();
  };
  std::vector<SupportPhase> placed;
  Frame base;  // the base frame in the world as the phase begins
  double start = 0.0;
  Stance previous = Stance::kLeft;
  for (size_t k = 0; k < phases.size(); ++k) {
    const SupportPhaseSpec& spec = phases[k];
    const int index = static_cast<int>(k);
    if (!(spec.until_s > start) || !std::isfinite(spec.until_s)) {
      return SupportScheduleError{index, "the phase must end after it starts (at " + std::to_string(start) + " s)"};
    }
    SupportPhase phase{spec.until_s, spec.stance, 0.0, 0.0};
    if (spec.stance != Stance::kLeft) {
      if (support.other_foot_body < 0) {
        return SupportScheduleError{index, "standing on the other foot needs the robot's other foot, and it has none"};
      }
      if (r.moving[support.other_foot_body]) {
        return SupportScheduleError{index, "the other foot is beyond an active joint: the task would move it"};
      }
    }
    const double root_x = (base.p + base.R * root_ankle).x();
    if (spec.stance == Stance::kRight) {
      const Frame foot = base * other_foot(start);
      if (auto why = standing("right", foot, start)) return SupportScheduleError{index, *why};
      phase.anchor_R = foot.R;
      phase.anchor_p = foot.p;
      phase.lower_x_m = foot.p.x() - support.heel_m;
      phase.upper_x_m = foot.p.x() + support.toe_m;
      // The root foot comes down where the gait puts it relative to the foot that stood.
      base = foot * other_foot(spec.until_s).Inverse();
    } else {
      if (previous == Stance::kRight) {
        if (auto why = standing("left", base * Frame{Eigen::Matrix3d::Identity(), root_ankle}, start)) {
          return SupportScheduleError{index, *why};
        }
      }
      phase.anchor_R = base.R;
      phase.anchor_p = base.p;
      phase.lower_x_m = root_x - support.heel_m;
      phase.upper_x_m = root_x + support.toe_m;
    }
    if (spec.stance == Stance::kDouble) {
      const Frame at_start = base * other_foot(start);
      if (auto why = standing("right", at_start, start)) return SupportScheduleError{index, *why};
      for (int s = 0; s <= kSamplesPerPhase; ++s) {
        const double t = start + (spec.until_s - start) * s / kSamplesPerPhase;
        const Eigen::Vector3d foot = (base * other_foot(t)).p;
        const double height = foot.z() - support.ground_z_m, drift = std::abs(foot.x() - at_start.p.x());
        if (std::abs(height) > kOnGround_m || drift > kOnGround_m) {
          std::ostringstream text;
          text << "in double support both feet must stand on the ground, but at t = " << t << " s the right foot's ankle is "
               << Metres(height) << " above the ground and has moved " << Metres(drift)
               << " since the phase began: let the gait put it down and hold it there";
          return SupportScheduleError{index, text.str()};
        }
      }
      phase.lower_x_m = std::min(root_x, at_start.p.x()) - support.heel_m;
      phase.upper_x_m = std::max(root_x, at_start.p.x()) + support.toe_m;
    }
    placed.push_back(phase);
    start = spec.until_s;
    previous = spec.stance;
  }
  support.phases = std::move(placed);
  return std::nullopt;
}

}  // namespace dlcc::engine

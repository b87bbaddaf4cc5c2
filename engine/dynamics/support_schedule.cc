#include "engine/dynamics/support_schedule.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/dynamics/internal/recursion.h"

namespace dlcc::engine {

namespace {

// Tolerances of "standing on the ground" in double support: height above the ground and drift
// along the ground over the phase, m.
constexpr double kOnGround_m = 1e-3;
constexpr double kSamplesPerPhase = 20;

std::string Metres(double value) {
  std::ostringstream text;
  text.precision(3);
  text << value << " m";
  return text.str();
}

}  // namespace

std::optional<SupportScheduleError> PlaceSupportPhases(Model* model, const std::vector<SupportPhaseSpec>& phases) {
  if (!model->support) return SupportScheduleError{-1, "the robot has no support"};
  Support& support = *model->support;
  if (phases.empty()) return SupportScheduleError{-1, "a schedule needs at least one phase"};
  internal::Recursion<double> r(*model);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model->dof());
  // The other foot's ankle point in the world at time t.
  auto other_foot = [&](double t) {
    for (size_t k = 0; k < model->driven.size(); ++k) r.driven_q[k] = model->driven[k].motion.At(t).q;
    internal::Positions(*model, zero.data(), r);
    return r.world_p[support.other_foot_body];
  };
  std::vector<SupportPhase> placed;
  double start = 0.0;
  for (size_t k = 0; k < phases.size(); ++k) {
    const SupportPhaseSpec& spec = phases[k];
    const int index = static_cast<int>(k);
    if (!(spec.until_s > start) || !std::isfinite(spec.until_s)) {
      return SupportScheduleError{index, "the phase must end after it starts (at " + std::to_string(start) + " s)"};
    }
    SupportPhase phase{spec.until_s, spec.stance, support.LowerX(), support.UpperX()};
    if (spec.stance == Stance::kRight) {
      return SupportScheduleError{index, "standing on the right foot alone needs the dynamics rooted at that foot "
                                         "(re-rooting at a change of stance), which dlcc does not do yet; the "
                                         "left foot is the root"};
    }
    if (spec.stance == Stance::kDouble) {
      if (support.other_foot_body < 0) {
        return SupportScheduleError{index, "double support needs the robot's other foot, and it has none"};
      }
      if (r.moving[support.other_foot_body]) {
        return SupportScheduleError{index, "the other foot is beyond an active joint: the task would move it"};
      }
      const Eigen::Vector3d at_start = other_foot(start);
      for (int s = 0; s <= kSamplesPerPhase; ++s) {
        const double t = start + (spec.until_s - start) * s / kSamplesPerPhase;
        const Eigen::Vector3d foot = other_foot(t);
        const double height = foot.z() - support.ground_z_m, drift = std::abs(foot.x() - at_start.x());
        if (std::abs(height) > kOnGround_m || drift > kOnGround_m) {
          std::ostringstream text;
          text << "in double support both feet must stand on the ground, but at t = " << t << " s the right foot's ankle is "
               << Metres(height) << " above the ground and has moved " << Metres(drift)
               << " since the phase began: let the gait put it down and hold it there";
          return SupportScheduleError{index, text.str()};
        }
      }
      phase.lower_x_m = std::min(support.LowerX(), at_start.x() - support.heel_m);
      phase.upper_x_m = std::max(support.UpperX(), at_start.x() + support.toe_m);
    }
    placed.push_back(phase);
    start = spec.until_s;
  }
  support.phases = std::move(placed);
  return std::nullopt;
}

}  // namespace dlcc::engine

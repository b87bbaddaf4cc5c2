// A support schedule for a walking biped (model.h Support::phases): which feet stand when, and
// where. The feet stand where the model has them when a phase begins (its driven joints at their
// angles then): the root foot's [heel, toe] in left stance, the other foot's in right stance,
// from the rear foot's heel to the front foot's toe in double support.
//
// The dynamics stay rooted at the root foot throughout. While it stands (left or double support)
// the base frame is held where it landed; in right stance the base moves so that the other foot
// stays where it stood (dynamics/internal/recursion.h BaseMotion), which is the same motion of
// every body in the world as re-rooting the tree at the right foot would give. A phase records
// where it holds the robot (SupportPhase::anchor_*), each placed from the one before, so the
// robot walks on: a left stance after a right one stands where the left foot came down.
//
// What the gait must do, checked here: the other foot is not beyond an active joint; a foot that
// starts to carry the robot (the other foot for a right or double phase, the root foot after a
// right phase) stands on the ground, flat; in double support the other foot stays where it is.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "engine/model/model.h"

namespace dlcc::engine {

struct SupportPhaseSpec {
  double until_s = 0.0;
  Stance stance = Stance::kLeft;
};

struct SupportScheduleError {
  int phase = -1;  // the phase at fault, -1 for the schedule as a whole
  std::string message;
};

// Places the phases into model->support (which must exist); nothing changes on an error.
std::optional<SupportScheduleError> PlaceSupportPhases(Model* model, const std::vector<SupportPhaseSpec>& phases);

}  // namespace dlcc::engine

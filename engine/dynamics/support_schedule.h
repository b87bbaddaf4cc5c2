// A support schedule for a walking biped (model.h Support::phases): which feet stand when, and
// where. Each phase's sagittal extent comes from the feet where the model has them at the phase's
// start (its driven joints at their angles then): the stance foot's [heel, toe], or in double
// support from the rear foot's heel to the front foot's toe. The stance foot is the model's root;
// the other foot must not be beyond an active joint, and in double support it must stand on the
// ground and stay there for the whole phase (the gait's job; checked here).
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

// Places the phases into model->support (which must exist); nothing changes on an error. The
// "right" stance (the other foot as the root) is refused: the dynamics are rooted at one foot.
std::optional<SupportScheduleError> PlaceSupportPhases(Model* model, const std::vector<SupportPhaseSpec>& phases);

}  // namespace dlcc::engine

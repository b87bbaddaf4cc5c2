// Initial guesses for the ILP (METHOD section 6): the task's own path, the straight line in joint
// space, seeded perturbations of either, and joint samples a user supplies, each sampled on the Euler grid with torques from
// inverse dynamics at a guessed payload. Pure functions; thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/ilp/ilp.h"
#include "engine/model/model.h"
#include "engine/path/joint_trajectory.h"
#include "engine/path/path.h"

namespace dlcc::engine {

// kIpoptCold: a start the study adds from the Ipopt cross-check's cold optimum when that beats
// every start (optimal_study.h); it is not built by MakeStart, and a job cannot ask for it.
enum class StartKind { kGivenPath, kJointLine, kPerturbed, kExplicit, kIpoptCold };
const char* ToString(StartKind kind);

struct StartSpec {
  StartKind kind = StartKind::kGivenPath;
  std::string label;                       // shown in results; unique within a study
  StartKind base = StartKind::kGivenPath;  // perturbed: what is perturbed
  std::uint64_t seed = 1;                  // perturbed: reproducible from this
  double amplitude_rad = 0.1;              // perturbed: size of the bumps
  // explicit: joint samples (one entry per active joint each), a joint-space spline through
  // them re-timed by the task's time law; must begin and end at the task's end configurations.
  std::vector<Eigen::VectorXd> samples_rad;
};

// The default set: given_path, joint_line, and a perturbation of each.
std::vector<StartSpec> DefaultStarts();

// Samples `spec` on `intervals` Euler intervals over the task's duration. Fails when the task's
// path cannot be followed (given_path) or its end configurations cannot be reached.
std::optional<PathFailure> MakeStart(const Model& model, const Task& task, const StartSpec& spec,
                                     int intervals, double m_l_guess, DiscreteTrajectory* out);

}  // namespace dlcc::engine

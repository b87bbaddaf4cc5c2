// A job's answer in the order a user needs it, and only as strong as it was checked:
//   1. the capacity on the user's own path (DLCC I, given_path.h);
//   2. the capacity on the best trajectory between the same end poses (DLCC II), refined on the
//      continuous robot, with whether the continuous integration bears it out (verify.h's
//      "verified") and how far that trajectory's tool leaves the user's path;
//   3. the headline: the largest value that holds on the continuous robot (the given path's
//      DLCC I, the refined optimum or the Euler optimum when verified), labelled with what it
//      is. An optimum that is not verified never becomes the headline; the summary names the
//      constraint it breaks, by how much and where.
// Pure functions of the results; the Model is read only.
#pragma once

#include <optional>
#include <string>

#include "engine/given_path/given_path.h"
#include "engine/integrate/verify.h"
#include "engine/study/optimal_study.h"

namespace dlcc::engine {

enum class HeadlineKind { kGivenPath, kOptimalEuler, kRefined };
const char* ToString(HeadlineKind kind);  // "given_path", "optimal_euler", "refined"

struct StudySummary {
  double given_path_kg = 0.0;
  // DLCC II: the best Euler optimum (when a start converged) and the refined one (when the
  // refinement's ILP converged), each with its continuous-time verdict.
  std::optional<double> optimal_kg, refined_kg;
  std::optional<bool> optimal_verified, refined_verified;
  // Why the optimum shown (the refined one, else the Euler one) is not verified: its largest
  // failure (VerifyResult::failures), when it was verified and failed.
  std::optional<Violation> optimum_failure;
  // Largest distance of the optimum's tool (refined, else Euler; on the verification's dense
  // output when verified, else at the trajectory's nodes) from the given path's tool curve, m.
  std::optional<double> max_path_deviation_m;
  HeadlineKind headline_kind = HeadlineKind::kGivenPath;
  double headline_kg = 0.0;
  std::string headline;  // what the headline number is, for people
  // The Ipopt cross-check converged (cold or warm) to a payload above the ILP's best Euler optimum
  // by more than kBetterOptimumRelative, on the same grid: the starts agree on a local optimum
  // and a better one exists. Ipopt's payload, and which run found it.
  std::optional<double> better_optimum_kg;
  std::string better_optimum_by;  // "cold" or "warm"
  // Both numbers with their meaning, the user's path first, in one or two sentences.
  std::string text;
};

// How far above the ILP's optimum Ipopt's must be to count as a better optimum (relative): the
// default agreement tolerance of the starts.
inline constexpr double kBetterOptimumRelative = 1e-3;

// `optimal` may be null (the job asked for the given path only).
StudySummary Summarize(const Model& model, const GivenPathResult& given_path,
                       const OptimalStudyResult* optimal);

// The refined result's status for people: the ILP's own status, except that a refinement whose
// ILP converged but whose continuous optimum misses refine_tolerance is "tolerance_not_reached",
// never "converged".
const char* RefinedStatus(const RefinedResult& refined);

}  // namespace dlcc::engine

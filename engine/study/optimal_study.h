// DLCC on the optimal trajectory ("DLCC II") from several starts: each start is an independent
// ILP (ilp.h); they run in parallel on an executor the caller provides; the result compares them
// (spread of m_l, largest distance between converged trajectories, which starts agree) and says
// so in a sentence. Thread-safe; the Model and Task are shared read-only by the starts.
#pragma once

#include <functional>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "engine/given_path/given_path.h"
#include "engine/ilp/ilp.h"
#include "engine/ilp/starts.h"
#include "engine/integrate/shooting.h"
#include "engine/integrate/verify.h"
#include "engine/nlp/ipopt_crosscheck.h"

namespace dlcc::engine {

// Runs every task and returns when all have finished.
using Executor = std::function<void(std::vector<std::function<void()>>& tasks)>;
// An executor of `threads` std::threads (>= 1), created per call.
Executor ThreadExecutor(int threads);

struct OptimalStudyOptions {
  int intervals = 40;                          // m, Euler intervals (set points)
  std::vector<StartSpec> starts = DefaultStarts();
  IlpOptions ilp;
  bool static_bound = true;                    // m_l <= the static capacity at both ends (Eq. 34)
  double agreement_tolerance = 1e-3;           // relative difference of m_l to the best
  bool ipopt_crosscheck = true;                // solve the same NLP with Ipopt, cold and warm
  // When the cold cross-check beats every start by more than agreement_tolerance: one more start
  // from its optimum ("seeded from ipopt_cold"), and the later stages on it if it is the best.
  bool ipopt_seeded_start = true;
  IpoptOptions ipopt;
  bool verify = true;                          // integrate the best optimum in continuous time
  // Tight by default: the refined optimum's final-state error is then far below 1e-6.
  VerifyOptions verify_options = [] {
    VerifyOptions o;
    o.rtol = 1e-12;
    o.atol = 1e-14;
    return o;
  }();
  // Refinement (METHOD section 7): the same ILP on the continuous model (CVODES transitions),
  // warm-started from the Euler optimum, then verified like it.
  bool refine = true;
  // The refinement repeats, warm from its last optimum, until the verified continuous final-state
  // error (rad and rad/s) and every violation on the dense output (scaled by the constraint's
  // natural size) are below this, at most 4 rounds: a round with too large a final-state error
  // tightens the ILP tolerance 100x, one with a violation between the check points adds a check
  // point where it is (IlpOptions::extra_checks).
  double refine_tolerance = 1e-6;
  bool refine_add_checks = true;  // false: never add check points (the rows stay where they are)
  // A round that converged but whose open-loop end state misses refine_tolerance gets its torques
  // corrected by single shooting (integrate/shooting.h), the payload fixed, before another round.
  bool refine_shooting = true;
  IlpOptions refine_ilp = [] {
    IlpOptions o;
    o.discrete_model = DiscreteModel::kContinuous;
    o.transition.rtol = 1e-12;
    o.transition.atol = 1e-14;
    o.interior_checks = 3;
    return o;
  }();
  // A mesh study (needs refine): the best start solved again, Euler then refined, at each of
  // these numbers of set points, so a user sees how the DLCC converges with the mesh.
  std::vector<int> mesh_study;
  // Every field and nested options struct, and the rules between them.
  bool IsValid(std::string* why) const;
};

// One mesh of a mesh study: the Euler optimum and its refinement at `intervals` set points.
struct MeshPoint {
  int intervals = 0;
  IlpStatus euler_status = IlpStatus::kLpFailure;
  double euler_kg = 0.0;
  std::optional<double> euler_final_state_error;  // of the Euler optimum, continuous
  std::optional<IlpStatus> refined_status;
  std::optional<double> refined_kg, refined_final_state_error;
  bool reached_tolerance = false;
  double time_s = 0.0;
};

struct RefinedResult {
  IlpResult result;                          // of the last round
  std::optional<VerifyResult> verification;  // of the last round's trajectory
  int rounds = 0;
  // The final-state error and every violation on the dense output (scaled, as
  // VerifyResult::max_violation) are below refine_tolerance.
  bool reached_tolerance = false;
  int added_checks = 0;  // check points added where a round's verification found a violation
  // The last single-shooting correction tried (refine_shooting); when it reached the target, the
  // result's trajectory and the verification are its own.
  std::optional<ShootingResult> shooting;
  double time_s = 0.0;   // wall clock of every round and its verification
};

// The same discrete problem solved by Ipopt: cold from the first start, warm from the ILP's
// best optimum; relative differences are to the ILP's best m_l, or to kCrosscheckScale_kg where
// that is smaller (a payload near zero).
inline constexpr double kCrosscheckScale_kg = 1e-3;
struct IpoptCrosscheck {
  IpoptResult cold, warm;
  double cold_relative_difference = 0.0, warm_relative_difference = 0.0;
};

struct StartOutcome {
  StartSpec spec;
  std::optional<std::string> error;  // the start could not be built (path out of reach)
  IlpResult result;
};

struct Agreement {
  int agreeing = 0;
  int converged = 0;
  int total = 0;
  double best_kg = 0.0;
  double spread_kg = 0.0;         // max - min m_l over converged starts
  double max_distance_rad = 0.0;  // largest joint-angle distance between agreeing trajectories
  std::vector<bool> agrees;       // per start
  // Per start: "agrees"; "local_optimum" (converged, to a value outside the tolerance of the
  // best); "not_converged" (its status says why); "start_failed" (it could not be built).
  std::vector<std::string> outcomes;
  std::string verdict;
};

// Wall-clock seconds of each stage of a study (0 for a stage that did not run). A cross-check
// stage includes the time it waited for Ipopt (in-process solves share one lock; the solve's own
// time is IpoptResult::time_s).
struct StudyTimings {
  double starts_s = 0.0;          // every start, the parallel part
  double verification_s = 0.0;    // the Euler optimum integrated and checked
  double refinement_s = 0.0;      // every refinement round, its verifications included
  double crosscheck_cold_s = 0.0;
  double crosscheck_warm_s = 0.0;
  double mesh_study_s = 0.0;
};

struct OptimalStudyResult {
  std::vector<StartOutcome> starts;
  int best = -1;  // index of the best converged start, -1 if none converged
  Agreement agreement;
  std::optional<double> static_bound_kg;
  std::optional<IpoptCrosscheck> ipopt;  // when asked for and some start converged
  // The best optimum's torques applied to the continuous robot (METHOD section 7).
  std::optional<VerifyResult> verification;
  std::optional<RefinedResult> refined;  // when asked for and some start converged
  std::vector<MeshPoint> mesh_study;     // when asked for and refined
  StudyTimings timings;
};

// The stages of a study, in the order they run (stages not asked for are skipped).
// kSeededStart (between the cross-check and the mesh study): one more start, from the cold
// cross-check's optimum, when that beats every start; the verification, the refinement and the
// warm cross-check then run again on it if it becomes the best.
enum class StudyPhase { kStarts, kVerification, kRefinement, kCrosscheck, kMeshStudy, kSeededStart };
const char* StudyPhaseName(StudyPhase phase);  // "starts", "verification", ...

// Live progress, for a daemon to show. Callbacks may come from several threads at once (the
// starts run in parallel) and must be cheap; either may be empty.
struct StudyObserver {
  std::function<void(StudyPhase)> phase;
  // (start index, its iteration record); start index kRefinementStart for the refinement ILP.
  std::function<void(int, const IlpIteration&)> iteration;
};
inline constexpr int kRefinementStart = -1;

// Solves every start somewhere else and returns their outcomes in order, each exactly as
// SolveStudyStart would have made it here (a batch system running `dlcc worker`, which calls
// SolveStudyStart). Called with the study's m_l guess and its number of starts; reports the
// iterations it learns of to `iteration` (start index, record; may be empty) and must return
// early on a stop request.
using StartIteration = std::function<void(int start, const IlpIteration& iteration)>;
using RemoteStarts = std::function<std::vector<StartOutcome>(
    double m_l_guess, size_t starts, std::stop_token stop, const StartIteration& iteration)>;

// Solves the Ipopt cross-check somewhere else (a child process: Ipopt 3.11 with MUMPS is not
// thread-safe, so in-process solves share one lock): one result per start, in order, each exactly
// as SolveStudyCrosscheck would give it here, and each solve's wall time there (what it took
// from the moment the remote side was ready, for the first one from when it was asked). Must
// return early, with status "cancelled", on a stop request, and report solves that died (a
// crashed process) as failed IpoptResults, not throw.
struct RemoteSolve {
  IpoptResult result;
  double wall_s = 0.0;
};
using RemoteCrosscheck =
    std::function<std::vector<RemoteSolve>(const std::vector<DiscreteTrajectory>& starts, std::stop_token stop)>;

// Where the parts of a study that can run elsewhere run: each one that is empty runs here.
struct StudyBackends {
  RemoteStarts starts;          // the starts (else as tasks on the study's executor)
  RemoteCrosscheck crosscheck;  // the Ipopt solves, cold and warm together (else SolveStudyCrosscheck)
};

// A stop request ends the running stage at its next check (each ILP iteration, each Ipopt
// iteration) and skips the stages after it; the result then holds what had finished.
OptimalStudyResult RunOptimalStudy(const Model& model, const Task& task,
                                   const ConstraintSet& constraints,
                                   const OptimalStudyOptions& options, double m_l_guess,
                                   const Executor& executor, std::stop_token stop = {},
                                   const StudyObserver& observer = {},
                                   const StudyBackends& backends = {});

// Start `index` of a study on its own, as RunOptimalStudy solves it (the static bound of
// Eq. 34 included): what a remote worker runs.
StartOutcome SolveStudyStart(const Model& model, const Task& task, const ConstraintSet& constraints,
                             const OptimalStudyOptions& options, double m_l_guess, size_t index,
                             std::stop_token stop = {}, const IlpProgress& progress = {});

// The study's Ipopt cross-check from `start` (the first start's initial trajectory for the cold
// solve, the best start's optimum for the warm one), under the study's ILP options (the static
// bound included): what a cross-check process runs.
IpoptResult SolveStudyCrosscheck(const Model& model, const Task& task, const ConstraintSet& constraints,
                                 const OptimalStudyOptions& options, const DiscreteTrajectory& start,
                                 std::stop_token stop = {});

}  // namespace dlcc::engine

#include "engine/study/optimal_study.h"

#include <chrono>
#include <future>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>
#include <thread>

#include "engine/dynamics/dynamics.h"
#include "engine/lp/lp.h"
#include "engine/util/option_checks.h"

namespace dlcc::engine {

Executor ThreadExecutor(int threads) {
  return [threads](std::vector<std::function<void()>>& tasks) {
    std::atomic<size_t> next{0};
    auto worker = [&] {
      for (size_t i = next++; i < tasks.size(); i = next++) tasks[i]();
      ReleaseLpThreadResources();
    };
    const int count = std::max(1, std::min<int>(threads, static_cast<int>(tasks.size())));
    std::vector<std::thread> pool;
    for (int t = 1; t < count; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& thread : pool) thread.join();
  };
}

namespace {

double Distance(const DiscreteTrajectory& a, const DiscreteTrajectory& b) {
  double distance = 0.0;
  for (size_t j = 0; j < a.q.size(); ++j) {
    distance = std::max(distance, (a.q[j] - b.q[j]).cwiseAbs().maxCoeff());
  }
  return distance;
}

std::string Kg(double value) {
  std::ostringstream text;
  text.precision(4);
  text << std::fixed << value << " kg";
  return text.str();
}

Agreement Compare(const std::vector<StartOutcome>& starts, int best, double tolerance) {
  Agreement a;
  a.total = static_cast<int>(starts.size());
  a.agrees.assign(starts.size(), false);
  const DiscreteTrajectory* reference = best >= 0 ? &starts[best].result.trajectory : nullptr;
  a.best_kg = reference != nullptr ? reference->m_l : 0.0;
  double lo = a.best_kg, hi = a.best_kg;
  std::ostringstream others;
  a.outcomes.assign(starts.size(), "");
  for (size_t k = 0; k < starts.size(); ++k) {
    const StartOutcome& s = starts[k];
    if (s.error) {
      a.outcomes[k] = "start_failed";
      others << " Start " << k + 1 << " (" << s.spec.label << ") could not be built: " << *s.error << ".";
      continue;
    }
    const IlpResult& r = s.result;
    if (r.status != IlpStatus::kConverged) {
      a.outcomes[k] = "not_converged";
      std::ostringstream text;
      text.precision(3);
      text << " Start " << k + 1 << " (" << s.spec.label << ") did not converge: " << ToString(r.status)
           << " after " << r.iterations << " LPs at " << Kg(r.trajectory.m_l) << " (scaled defect "
           << r.defect << ")";
      if (r.status == IlpStatus::kInfeasible && reference != nullptr) {
        // Its own message says no trajectory satisfies the constraints; another start's does.
        text << ": it found no feasible trajectory from where it began, but start " << best + 1
             << "'s optimum is one, so the problem is feasible";
      }
      text << ".";
      others << text.str();
      continue;
    }
    ++a.converged;
    const double m = r.trajectory.m_l;
    lo = std::min(lo, m);
    hi = std::max(hi, m);
    if (std::abs(m - a.best_kg) <= tolerance * std::max(1e-12, std::abs(a.best_kg))) {
      a.agrees[k] = true;
      a.outcomes[k] = "agrees";
      ++a.agreeing;
      a.max_distance_rad = std::max(a.max_distance_rad, Distance(r.trajectory, *reference));
    } else {
      // Converged (a small defect and a stationary payload or step): a local optimum, with the
      // first-order residual its last LP certifies.
      a.outcomes[k] = "local_optimum";
      std::ostringstream text;
      text.precision(3);
      text << " Start " << k + 1 << " (" << s.spec.label << ") converged to a lower local optimum of "
           << Kg(m) << " (" << 100.0 * (a.best_kg - m) / std::max(1e-12, std::abs(a.best_kg))
           << "% below the best; KKT residual " << r.kkt_residual << ").";
      others << text.str();
    }
  }
  a.spread_kg = hi - lo;
  if (reference == nullptr) {
    a.verdict = "No start converged." + others.str();
    return a;
  }
  std::ostringstream verdict;
  verdict << a.agreeing << " of " << a.total << " starts agree on " << Kg(a.best_kg)
          << " (within " << tolerance * 100.0 << "%)";
  if (a.agreeing > 1 && a.max_distance_rad > 1e-3) {
    std::ostringstream rad;
    rad.precision(3);
    rad << a.max_distance_rad;
    verdict << ", with trajectories up to " << rad.str()
            << " rad apart (the same load on different motions: the optimum is not unique)";
  }
  verdict << "." << others.str();
  a.verdict = verdict.str();
  return a;
}

}  // namespace

const char* StudyPhaseName(StudyPhase phase) {
  switch (phase) {
    case StudyPhase::kStarts:
      return "starts";
    case StudyPhase::kVerification:
      return "verification";
    case StudyPhase::kRefinement:
      return "refinement";
    case StudyPhase::kCrosscheck:
      return "crosscheck";
    case StudyPhase::kMeshStudy:
      return "mesh_study";
    case StudyPhase::kSeededStart:
      return "seeded_start";
  }
  return "unknown";
}

namespace {

// The ILP options of every start: the study's, with the static bound of Eq. (34) (the smaller
// static capacity of the two end configurations) when asked for and computable.
IlpOptions StartIlpOptions(const Model& model, const Task& task, const ConstraintSet& constraints,
                           const OptimalStudyOptions& options) {
  IlpOptions ilp = options.ilp;
  if (options.static_bound && constraints.torque_speed) {
    DiscreteTrajectory ends;
    StartSpec line;
    line.kind = StartKind::kJointLine;
    if (!MakeStart(model, task, line, 2, 0.0, &ends)) {
      DynamicsData data(model);
      ilp.static_bound_kg = std::min(StaticCapacity(model, data, ends.q.front(), 0.0),
                                     StaticCapacity(model, data, ends.q.back(), task.duration_s));
    }
  }
  return ilp;
}

StartOutcome SolveStart(const Model& model, const Task& task, const ConstraintSet& constraints,
                        const OptimalStudyOptions& options, const IlpOptions& ilp,
                        double m_l_guess, size_t index, std::stop_token stop,
                        const IlpProgress& progress) {
  StartOutcome outcome;
  outcome.spec = options.starts[index];
  DiscreteTrajectory start;
  if (auto failure = MakeStart(model, task, outcome.spec, options.intervals, m_l_guess, &start)) {
    outcome.error = failure->message;
    return outcome;
  }
  outcome.result = SolveIlp(model, constraints, ilp, start, stop, progress);
  return outcome;
}

}  // namespace

StartOutcome SolveStudyStart(const Model& model, const Task& task, const ConstraintSet& constraints,
                             const OptimalStudyOptions& options, double m_l_guess, size_t index,
                             std::stop_token stop, const IlpProgress& progress) {
  return SolveStart(model, task, constraints, options,
                    StartIlpOptions(model, task, constraints, options), m_l_guess, index, stop,
                    progress);
}

IpoptResult SolveStudyCrosscheck(const Model& model, const Task& task, const ConstraintSet& constraints,
                                 const OptimalStudyOptions& options, const DiscreteTrajectory& start,
                                 std::stop_token stop) {
  return SolveWithIpopt(model, constraints, StartIlpOptions(model, task, constraints, options), start,
                        options.ipopt, stop);
}

bool OptimalStudyOptions::IsValid(std::string* why) const {
  bool meshes = true;
  for (const int mesh : mesh_study) meshes = meshes && mesh >= 2;
  return OptionChecks(why)
      .AtLeast("intervals", intervals, 2)
      .Rule(!starts.empty(), "starts must not be empty")
      .Positive("agreement_tolerance", agreement_tolerance)
      .Positive("refine_tolerance", refine_tolerance)
      .Rule(meshes, "mesh_study entries must be >= 2 intervals")
      .Rule(mesh_study.empty() || refine, "mesh_study needs refine")
      .Nested("ilp", ilp)
      .Nested("ipopt", ipopt)
      .Nested("verify_options", verify_options)
      .Nested("refine_ilp", refine_ilp)
      .ok();
}

// The smallest trust radius a refinement round after the first starts with (scaled units).
constexpr double kRefineRoundMinRadius = 1e-4;

OptimalStudyResult RunOptimalStudy(const Model& model, const Task& task,
                                   const ConstraintSet& constraints,
                                   const OptimalStudyOptions& options, double m_l_guess,
                                   const Executor& executor, std::stop_token stop,
                                   const StudyObserver& observer, const StudyBackends& backends) {
  auto enter = [&observer](StudyPhase phase) {
    if (observer.phase) observer.phase(phase);
  };
  using Clock = std::chrono::steady_clock;
  auto seconds_since = [](Clock::time_point began) {
    return std::chrono::duration<double>(Clock::now() - began).count();
  };
  OptimalStudyResult study;
  const IlpOptions ilp = StartIlpOptions(model, task, constraints, options);
  study.static_bound_kg = ilp.static_bound_kg;
  enter(StudyPhase::kStarts);
  const Clock::time_point starts_began = Clock::now();
  if (backends.starts) {
    study.starts = backends.starts(m_l_guess, options.starts.size(), stop, observer.iteration);
    study.starts.resize(options.starts.size());
    for (size_t k = 0; k < options.starts.size(); ++k) study.starts[k].spec = options.starts[k];
  } else {
    study.starts.resize(options.starts.size());
    std::vector<std::function<void()>> tasks;
    for (size_t k = 0; k < options.starts.size(); ++k) {
      tasks.push_back([&, k] {
        IlpProgress forward;
        if (observer.iteration) {
          forward = [&, k](const IlpIteration& it) { observer.iteration(static_cast<int>(k), it); };
        }
        study.starts[k] = SolveStart(model, task, constraints, options, ilp, m_l_guess, k, stop, forward);
      });
    }
    executor(tasks);
  }
  study.timings.starts_s = seconds_since(starts_began);
  // The best start: the first converged one within 1e-9 of the largest payload, so that starts
  // agreeing to rounding are not ranked by their last bits (at a degenerate optimum, such as the
  // static bound, their trajectories differ, and the refinement starts from the one picked).
  auto pick_best = [&] {
    double largest = -std::numeric_limits<double>::infinity();
    for (const StartOutcome& s : study.starts) {
      if (!s.error && s.result.status == IlpStatus::kConverged) largest = std::max(largest, s.result.trajectory.m_l);
    }
    study.best = -1;
    for (size_t k = 0; k < study.starts.size() && study.best < 0; ++k) {
      const StartOutcome& s = study.starts[k];
      if (s.error || s.result.status != IlpStatus::kConverged) continue;
      if (s.result.trajectory.m_l >= largest - 1e-9 * std::max(1.0, std::abs(largest))) study.best = static_cast<int>(k);
    }
    study.agreement = Compare(study.starts, study.best, options.agreement_tolerance);
  };
  pick_best();
  // The mesh study re-samples one of the job's own starts (a seeded start has no spec): this one.
  const int best_of_job_starts = study.best;
  auto verify_best = [&] {
    enter(StudyPhase::kVerification);
    // "Verified" means within the refinement's tolerance, for the Euler optimum as for the
    // refined one.
    VerifyOptions verify = options.verify_options;
    verify.tolerance = options.refine_tolerance;
    const Clock::time_point began = Clock::now();
    study.verification = VerifyTrajectory(model, constraints,
                                          study.starts[study.best].result.trajectory, verify);
    study.timings.verification_s += seconds_since(began);
  };
  auto refine_best = [&] {
    enter(StudyPhase::kRefinement);
    IlpProgress forward;
    if (observer.iteration) {
      forward = [&](const IlpIteration& it) { observer.iteration(kRefinementStart, it); };
    }
    RefinedResult refined;
    IlpOptions refine = options.refine_ilp;
    refine.static_bound_kg = ilp.static_bound_kg;
    refine.zmp_mode = ilp.zmp_mode;
    refine.jerk_mode = ilp.jerk_mode;
    refine.lp = ilp.lp;
    const DiscreteTrajectory* from = &study.starts[study.best].result.trajectory;
    const Clock::time_point began = Clock::now();
    refine.extra_checks.assign(options.intervals, {});
    // The refined optimum is verified under the hold it was refined with.
    VerifyOptions refined_verify = options.verify_options;
    refined_verify.hold = refine.transition.hold;
    refined_verify.tolerance = options.refine_tolerance;
    constexpr int kMaxRounds = 4;
    // A round after the first starts its first LP from the last round's last basis: cold, on the
    // UR5 that LP took 17,252 pivots (3.2 s) where the round's other LPs took a few hundred.
    std::shared_ptr<const IlpWarmStart> warm;
    for (int round = 0; round < kMaxRounds && !stop.stop_requested(); ++round) {
      IlpResult result = SolveIlp(model, constraints, refine, *from, stop, forward, warm.get());
      warm = result.warm_start;
      refined.rounds = round + 1;
      if (round > 0 && result.status != IlpStatus::kConverged) {
        // A later round asks more of the same problem (a tighter ILP tolerance, more check points);
        // that it fails says nothing against the last round's optimum, which stays the result, with
        // its verification ("tolerance_not_reached"). The Panda's second round ended "infeasible"
        // at a scaled defect of 9e-9 against a tightened tolerance of 1e-10: a numerical floor.
        std::ostringstream said;
        said << " Round " << round + 1 << " (ILP tolerance " << refine.tolerance << ", " << refined.added_checks
             << " check points added) ended " << ToString(result.status) << ": " << result.message
             << " The optimum of round " << round << " stands.";
        refined.result.message += said.str();
        break;
      }
      refined.result = std::move(result);
      refined.verification = VerifyTrajectory(model, constraints, refined.result.trajectory,
                                              refined_verify);
      // Every node meets the continuous model (the round converged), yet the open-loop end state
      // misses: the dynamics amplify the nodes' defects (the Panda's by about 1e6). The torques'
      // least correction that meets the target (shooting.h) then ends the refinement, if it gets
      // there in both integrations; a tighter ILP tolerance could not (its floor is near 1e-9).
      if (options.refine_shooting && refined.result.status == IlpStatus::kConverged &&
          refined.verification->integrated() &&
          refined.verification->final_state_error > options.refine_tolerance) {
        ShootingOptions shoot;
        // The end state's sensitivity makes the integrator's own error count: on the Panda, BDF
        // at rtol 1e-12 put it 3e-6 off where BDF and Adams at 1e-14 agree on 1.39e-4. Newton
        // aims at Adams at 1e-14 (high order, fewer steps than BDF), BDF at 1e-14 checks it.
        shoot.verify = refined_verify;
        shoot.verify.method = IntegratorMethod::kAdams;
        shoot.verify.rtol = 1e-14;
        shoot.verify.atol = 1e-16;
        shoot.transition = refine.transition;
        shoot.threads = std::max(1, refine.transition_threads);
        refined.shooting = ShootToTarget(model, constraints, refined.result.trajectory, shoot);
        if (refined.shooting->reached()) {
          refined.result.trajectory = refined.shooting->trajectory;
          refined.verification = refined.shooting->verification;
        }
      }
      const VerifyResult& verified = *refined.verification;
      const bool end_state = verified.integrated() && verified.final_state_error <= options.refine_tolerance;
      int added = 0;
      for (const InteriorViolation& v : verified.interior_violations) {
        if (!options.refine_add_checks || v.scaled <= options.refine_tolerance) continue;
        refine.extra_checks[v.interval].push_back(v.fraction);
        ++added;
      }
      refined.added_checks += added;
      refined.reached_tolerance = verified.verified();
      if (refined.reached_tolerance || !verified.integrated()) break;
      if (refined.result.status != IlpStatus::kConverged) break;
      // What is left over is at a node or of the jerk, which the rows already hold to the ILP's
      // tolerance: another round of the same cannot help.
      if (end_state && added == 0) break;
      if (!end_state) refine.tolerance *= 1e-2;
      from = &refined.result.trajectory;
      // The next round starts from this round's optimum and only has to meet the rows it added:
      // its trust box starts at 4 x the radius this round ended with (at least
      // kRefineRoundMinRadius), not at the default. From the default box the iterate left the
      // optimum along a degenerate face (at the static bound, where any trajectory in the box is
      // optimal) and met new interior violations there, round after round: urdf-arm6-line took 9
      // LPs a round (4 rejected) instead of 3.
      if (!refined.result.history.empty()) {
        refine.initial_trust_radius =
            std::min(options.refine_ilp.initial_trust_radius,
                     std::max(4.0 * refined.result.history.back().trust_radius, kRefineRoundMinRadius));
      }
    }
    refined.time_s = seconds_since(began);
    study.timings.refinement_s += refined.time_s;
    study.refined = std::move(refined);
  };
  // Ipopt from each of `from`, here or through the backend, with each solve's wall time.
  auto solve_ipopt = [&](const std::vector<DiscreteTrajectory>& from, std::vector<IpoptResult>* solved,
                         std::vector<double>* wall_s) {
    if (backends.crosscheck) {
      const Clock::time_point began = Clock::now();
      std::vector<RemoteSolve> remote = backends.crosscheck(from, stop);
      const double total = seconds_since(began);
      remote.resize(from.size());
      for (const RemoteSolve& r : remote) {
        solved->push_back(r.result);
        wall_s->push_back(r.wall_s);
      }
      // The first solve carries what the remote side took to start.
      double later = 0.0;
      for (size_t k = 1; k < wall_s->size(); ++k) later += (*wall_s)[k];
      wall_s->front() = std::max(0.0, total - later);
    } else {
      for (const DiscreteTrajectory& start : from) {
        const Clock::time_point began = Clock::now();
        solved->push_back(SolveWithIpopt(model, constraints, ilp, start, options.ipopt, stop));
        wall_s->push_back(seconds_since(began));
      }
    }
  };
  // Relative to the best payload, or to 1 g where that is smaller: near a zero payload a relative
  // difference means nothing (a 0 kg optimum against Ipopt's 5.6e-12 kg read as 5.6).
  auto relative = [&study](const IpoptResult& r) {
    const double best = study.agreement.best_kg;
    return std::abs(r.dlcc_kg - best) / std::max(kCrosscheckScale_kg, std::abs(best));
  };
  // The cross-check needs only the first start's initial trajectory (cold) and the best start's
  // optimum (warm), so it runs beside the verification and the refinement, on a thread of its own
  // that waits for Ipopt (in this process Ipopt serialises itself with one process-wide lock; a
  // remote cross-check, a child process per study, does not wait for other studies' solves). It
  // writes only its own result, taken over once the refinement is done.
  struct Crosscheck {
    IpoptCrosscheck check;
    double cold_s = 0.0, warm_s = 0.0;
  };
  auto crosscheck = [&]() {
    Crosscheck out;
    // Cold from the first start's initial trajectory (when it can be built), warm from the best
    // start's optimum.
    std::vector<DiscreteTrajectory> from(1);
    const bool cold = !MakeStart(model, task, options.starts.front(), options.intervals, m_l_guess, &from.front());
    if (!cold) from.clear();
    from.push_back(study.starts[study.best].result.trajectory);
    std::vector<IpoptResult> solved;
    std::vector<double> wall_s;
    solve_ipopt(from, &solved, &wall_s);
    if (cold) {
      out.check.cold = solved.front();
      out.check.cold_relative_difference = relative(out.check.cold);
      out.cold_s = wall_s.front();
    } else {
      out.check.cold.message = "the first start could not be built";
    }
    out.check.warm = solved.back();
    out.check.warm_relative_difference = relative(out.check.warm);
    out.warm_s = wall_s.back();
    return out;
  };
  const bool crosschecked = options.ipopt_crosscheck && study.best >= 0 && !stop.stop_requested();
  std::future<Crosscheck> beside;
  if (crosschecked) beside = std::async(std::launch::async, crosscheck);
  if (options.verify && study.best >= 0 && !stop.stop_requested()) verify_best();
  if (options.refine && study.best >= 0 && !stop.stop_requested()) refine_best();
  if (crosschecked) {
    enter(StudyPhase::kCrosscheck);  // waiting for what is left of it
    Crosscheck done = beside.get();
    study.ipopt = std::move(done.check);
    study.timings.crosscheck_cold_s = done.cold_s;
    study.timings.crosscheck_warm_s = done.warm_s;
  }
  // No start converged: Ipopt cold alone, from the first start, as a second opinion. Where it
  // converges, a start is seeded from its optimum (below); where it fails too, the verdict says so.
  std::optional<IpoptResult> cold_alone;
  if (options.ipopt_crosscheck && study.best < 0 && !stop.stop_requested()) {
    enter(StudyPhase::kCrosscheck);
    std::vector<DiscreteTrajectory> from(1);
    if (!MakeStart(model, task, options.starts.front(), options.intervals, m_l_guess, &from.front())) {
      std::vector<IpoptResult> solved;
      std::vector<double> wall_s;
      solve_ipopt(from, &solved, &wall_s);
      cold_alone = solved.front();
      study.timings.crosscheck_cold_s = wall_s.front();
      if (!cold_alone->converged() || !options.ipopt_seeded_start) {
        study.agreement.verdict += " Ipopt, started cold from the first start, ended " +
                                   std::string(ToString(cold_alone->status)) + " too: " + cold_alone->message;
      }
    }
  }
  const IpoptResult* cold = study.ipopt ? &study.ipopt->cold : cold_alone ? &*cold_alone : nullptr;
  // A cold cross-check that beats every start by more than the agreement tolerance (or converged
  // where no start did) found an optimum the starts missed: one more ILP start from Ipopt's
  // optimum, so that the ILP reaches it too and certifies it (its KKT residual), and the
  // verification, the refinement and the warm cross-check then run on the new best.
  if (options.ipopt_seeded_start && cold != nullptr && cold->converged() && !stop.stop_requested() &&
      (study.best < 0 || cold->dlcc_kg > study.agreement.best_kg * (1.0 + options.agreement_tolerance))) {
    enter(StudyPhase::kSeededStart);
    const double cold_kg = cold->dlcc_kg, before_kg = study.agreement.best_kg;
    const bool none_before = study.best < 0;
    const int defaults = static_cast<int>(study.starts.size());
    const Clock::time_point began = Clock::now();
    StartOutcome seeded;
    seeded.spec.kind = StartKind::kIpoptCold;
    seeded.spec.label = "seeded from ipopt_cold";
    seeded.result = SolveIlp(model, constraints, ilp, cold->trajectory, stop, {});
    study.starts.push_back(std::move(seeded));
    const IlpResult& got = study.starts.back().result;
    study.timings.starts_s += seconds_since(began);
    const std::string before_verdict = study.agreement.verdict;
    pick_best();
    std::ostringstream said;
    if (none_before) {
      said << " Ipopt, started cold from the first start, converged to " << Kg(cold_kg)
           << ", so a start was seeded from its optimum: ";
    } else {
      said << " The Ipopt cross-check's cold start reached " << Kg(cold_kg) << ", above every start's "
           << Kg(before_kg) << ", so a start was seeded from it: ";
    }
    if (study.best == defaults) {
      said << "it converged to " << Kg(got.trajectory.m_l) << " in " << got.iterations
           << " LPs (KKT residual " << got.kkt_residual << "), now the best; "
           << (none_before ? "the other starts found no feasible trajectory from where they began."
                           : "the other starts stopped at a local optimum.");
    } else {
      said << "it ended " << ToString(got.status) << " (" << got.message << "), so "
           << (none_before ? std::string("no start converged.") : "the best stays " + Kg(study.agreement.best_kg) + ".");
    }
    if (none_before && study.best != defaults) study.agreement.verdict = before_verdict;
    study.agreement.verdict += said.str();
    if (study.best == defaults && !study.ipopt) {
      study.ipopt = IpoptCrosscheck{};
      study.ipopt->cold = *cold_alone;
    }
    if (study.best == defaults) {
      if (options.verify) verify_best();
      if (options.refine && !stop.stop_requested()) refine_best();
      if (!stop.stop_requested()) {
        enter(StudyPhase::kCrosscheck);
        std::vector<IpoptResult> solved;
        std::vector<double> wall_s;
        solve_ipopt({study.starts[study.best].result.trajectory}, &solved, &wall_s);
        study.ipopt->warm = solved.back();
        study.timings.crosscheck_warm_s += wall_s.back();
      }
      study.ipopt->warm_relative_difference = relative(study.ipopt->warm);
      study.ipopt->cold_relative_difference = relative(study.ipopt->cold);
    }
  }
  if (!options.mesh_study.empty() && study.refined && best_of_job_starts >= 0 && !stop.stop_requested()) {
    enter(StudyPhase::kMeshStudy);
    // Each mesh: the best start alone, its Euler optimum verified and refined, no cross-check.
    OptimalStudyOptions mesh = options;
    mesh.starts = {options.starts[best_of_job_starts]};
    mesh.ipopt_crosscheck = false;
    mesh.verify = true;
    mesh.refine = true;
    mesh.mesh_study.clear();
    const Clock::time_point mesh_began = Clock::now();
    for (int intervals : options.mesh_study) {
      if (stop.stop_requested()) break;
      const Clock::time_point began = Clock::now();
      mesh.intervals = intervals;
      const OptimalStudyResult at = RunOptimalStudy(model, task, constraints, mesh, m_l_guess,
                                                    ThreadExecutor(1), stop);
      MeshPoint point;
      point.intervals = intervals;
      const IlpResult& euler = at.starts.front().result;
      point.euler_status = euler.status;
      point.euler_kg = euler.trajectory.m_l;
      if (at.verification) point.euler_final_state_error = at.verification->final_state_error;
      if (at.refined) {
        point.refined_status = at.refined->result.status;
        point.refined_kg = at.refined->result.trajectory.m_l;
        if (at.refined->verification) {
          point.refined_final_state_error = at.refined->verification->final_state_error;
        }
        point.reached_tolerance = at.refined->reached_tolerance;
      }
      point.time_s = seconds_since(began);
      study.mesh_study.push_back(point);
    }
    study.timings.mesh_study_s = seconds_since(mesh_began);
  }
  return study;
}

}  // namespace dlcc::engine

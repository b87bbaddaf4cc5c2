#include "engine/ilp/ilp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <sstream>

#include "engine/ilp/internal/ilp_solver.h"
#include "engine/problem/series.h"
#include "engine/util/demand.h"
#include "engine/util/option_checks.h"

namespace dlcc::engine {
namespace ilp_internal {

std::optional<std::vector<double>> IlpSolver::SecondOrderCorrection(const WorkingSet& working,
                                                                     const std::vector<double>& x,
                                                                     double radius, double penalty) {
  DiscreteTrajectory trial = Extract(x);
  std::swap(x_, trial);
  std::string error;
  const bool linearised = Linearize(&error);
  std::optional<std::vector<double>> corrected;
  if (linearised) {
    const LinearProgram relinearised = Assemble(radius, penalty);
    corrected = working.Correct(x, working.Residuals(relinearised, x));
  }
  std::swap(x_, trial);
  return corrected;
}

double IlpSolver::Step(const DiscreteTrajectory& a, const DiscreteTrajectory& b) const {
  double step = std::abs(a.m_l - b.m_l) / scales_.mass;
  for (int j = 0; j < layout_.m; ++j) {
    step = std::max(step, ((a.tau[j] - b.tau[j]).cwiseQuotient(scales_.torque)).cwiseAbs().maxCoeff());
  }
  for (int j = 1; j <= layout_.m; ++j) {
    step = std::max(step, (a.q[j] - b.q[j]).cwiseAbs().maxCoeff());
    step = std::max(step, ((a.qd[j] - b.qd[j]).cwiseQuotient(scales_.speed)).cwiseAbs().maxCoeff());
  }
  return step;
}

// Filter: a trial is acceptable when no accepted pair dominates it (less defect or more m_l).
// Against the current iterate it must also either reduce the defect or buy any increase of the
// defect with at least as large a (scaled) gain in m_l: a step that trades a large defect for a
// negligible m_l gain would otherwise enter and lock the filter.
bool IlpSolver::Acceptable(double defect, double m_l, double current_defect,
                           double current_m_l) const {
  for (const auto& [theta, mass] : filter_) {
    if (!(defect <= (1.0 - kFilterGamma) * theta || m_l >= mass + kFilterGamma * theta)) return false;
  }
  if (defect <= (1.0 - kFilterGamma) * current_defect || defect <= options_.tolerance) return true;
  return (m_l - current_m_l) / scales_.mass >= defect - current_defect;
}

IlpResult IlpSolver::Run(std::stop_token stop, const IlpProgress& progress, const IlpWarmStart* warm) {
  const auto started = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  };
  IlpResult result;
  double radius = options_.initial_trust_radius;
  double penalty = options_.elastic_penalty;
  scales_ = MakeScales(model_, x_.m_l);
  double defect = Infeasibility(model_, rows_, constraints_, options_, data_, *dynamics_, x_, scales_);
  filter_.push_back({std::max(defect, 1.0) * 10.0, -kInf});  // cap on the defect
  int stationary = 0;
  bool lp_has_basis = false;
  // The radius of the last rejected trial: the box does not grow back past half of it at once
  // (it did, and the next trial failed again: the radius cycled r, 2r, 4r, r/2 on the 6-joint
  // arm, a rejected LP every third or fourth); each capped growth doubles it, so it ages out.
  double failed_radius = kInf;
  // SLQP: the payload has stopped moving at a certified optimum but the defect is still open. The
  // next steps only restore feasibility: the LP's step in a box about the defect's size, without
  // the QP's (which on a non-unique optimum walks along the optimal face, each long step reopening
  // the defect it was to close: the 6-joint arm at m = 160 ran into the iteration limit so, its m_l
  // certified for the last 8 LPs).
  bool restoring = false;
  // The defect and m_l as each of the last LPs began, and the trial step each LP took.
  struct Progress {
    double defect, m_l, step;
  };
  std::deque<Progress> recent;
  double last_step = kInf;  // the last LP's trial step (none yet)
  auto stalled = [&] {
    if (static_cast<int>(recent.size()) < kStallWindow + 1 || defect <= kStallDefect) return false;
    double longest = 0.0;
    for (size_t k = 1; k < recent.size(); ++k) longest = std::max(longest, recent[k].step);
    return defect > 0.9 * recent.front().defect && longest <= kStallStep &&
           std::abs(x_.m_l - recent.front().m_l) <= kStallPayload * std::max(1.0, std::abs(x_.m_l));
  };
  for (int iteration = 1;; ++iteration) {
    if (stop.stop_requested()) {
      result.status = IlpStatus::kCancelled;
      result.stopped_by = "cancelled";
      break;
    }
    recent.push_back({defect, x_.m_l, last_step});
    if (static_cast<int>(recent.size()) > kStallWindow + 1) recent.pop_front();
    if (stalled()) {
      result.status = IlpStatus::kInfeasible;
      result.stopped_by = "defect_stalled";
      break;
    }
    last_step = 0.0;  // an LP that fails moves nothing
    if (iteration > options_.max_iterations) {
      result.status = IlpStatus::kIterationLimit;
      result.stopped_by = "iteration_limit";
      break;
    }
    if (elapsed() > options_.time_limit_s) {
      result.status = IlpStatus::kTimeLimit;
      result.stopped_by = "time_limit";
      break;
    }
    scales_ = MakeScales(model_, x_.m_l);
    std::string error;
    if (!Linearize(&error)) {
      result.status = IlpStatus::kLpFailure;
      result.stopped_by = "model_failure";
      result.message = "The discrete model could not be evaluated: " + error + ".";
      break;
    }
    // An LP starts from the last one's basis. The first (or the first after a failed one) has
    // none and starts from a coarser grid's basis (CoarseBasis). The same for later LPs, whose
    // iterate the last LP may have moved far, was tried: on the 6-joint arm it needed about as many
    // pivots as the last basis, since a coarse copy of a (chattering) LP optimum is a different
    // problem, not a smaller one.
    // The first LP of a run given an earlier run's last LP starts from that one's basis instead.
    const bool warm_start = !lp_has_basis && warm != nullptr && lp_->UsesStartingBasis();
    const bool coarse_start = !lp_has_basis && !warm_start && CoarseStartApplies();
    BlockMarks marks;
    CurvedRows curved;
    const LinearProgram lp = Assemble(radius, penalty, &marks, &curved);
    std::optional<LpBasis> start;
    if (warm_start) {
      start = WarmBasis(*warm, lp, marks);
      warm = nullptr;
    } else if (coarse_start) {
      start = CoarseBasis(radius, penalty, lp, marks, stop);
    }
    LpSolution solution = lp_->Solve(lp, start ? &*start : nullptr);
    // A mapped basis is only a guess: should CLP fail from it (numerically, say), the LP is
    // solved again cold before the ILP counts it as failed.
    if (start && solution.status != LpStatus::kOptimal) solution = lp_->Solve(lp, nullptr);
    lp_has_basis = solution.status == LpStatus::kOptimal;
    if (lp_has_basis && solution.basis.Fits(lp)) {
      auto last = std::make_shared<IlpWarmStart>();
      last->intervals = layout_.m;
      last->basis = solution.basis;
      last->marks = std::move(marks);
      last->x = solution.x;
      last->fractions = interior_fractions_;
      result.warm_start = std::move(last);
    }
    IlpIteration record;
    record.iteration = iteration;
    record.lp_status = solution.status;
    record.lp_pivots = solution.iterations;
    record.trust_radius = radius;
    if (solution.status != LpStatus::kOptimal) {
      // The elastic LP is feasible by construction; anything else is numerical trouble.
      record.m_l = x_.m_l;
      record.defect = defect;
      record.elapsed_s = elapsed();
      result.history.push_back(record);
      if (progress) progress(record);
      radius *= 0.25;
      if (radius < kMinTrustRadius) {
        result.status = IlpStatus::kLpFailure;
        result.stopped_by = std::string("lp_") + ToString(solution.status);
        break;
      }
      continue;
    }
    // What the LP's optimum certifies: the multipliers of the trust box's bounds (zero when the
    // box binds nowhere), relative to the objective's size.
    const int primary = options_.assembly == Assembly::kSparse ? layout_.size() : 1 + layout_.m * layout_.n;
    std::vector<double> scale = PrimaryScales();
    scale.resize(primary);  // condensed: the m_l and torque columns come first, as in the sparse LP
    record.kkt_residual = TrustBoxMultiplier(lp, solution, primary, curved.natural_lower, curved.natural_upper, scale,
                                             curved.box_rows);
    result.kkt_residual = record.kkt_residual;
    DiscreteTrajectory trial = Extract(solution.x);
    double trial_defect = kInf;
    bool qp_at_boundary = false;  // the QP step taken was cut short, by its radius or a constraint
    // The LP's working set, factorised on first use (SLQP only): the QP's step and the second-order
    // corrections stand on it.
    QpStepInput qp;
    std::optional<WorkingSet> working;
    auto working_set = [&]() -> const WorkingSet* {
      if (!SecondOrderApplies()) return nullptr;
      if (!working) {
        qp.lp = &lp;
        qp.solution = &solution;
        qp.primary = primary;
        qp.natural_lower = curved.natural_lower;
        qp.natural_upper = curved.natural_upper;
        qp.x0 = PrimaryValues();
        qp.scale = scale;
        qp.radius = kQpRadiusFactor * radius;
        working.emplace(qp);
      }
      return &*working;
    };
    // A trial point (the LP's full column vector) on the nonlinear model; it, or else its
    // second-order correction, when the filter accepts it.
    struct Candidate {
      DiscreteTrajectory trajectory;
      double defect = kInf;
      bool corrected = false;
    };
    auto evaluate = [&](const std::vector<double>& x, bool corrected) {
      Candidate c{Extract(x), kInf, corrected};
      c.defect = Infeasibility(model_, rows_, constraints_, options_, data_, *dynamics_, c.trajectory, scales_);
      return c;
    };
    auto accepted = [&](const Candidate& c) { return Acceptable(c.defect, c.trajectory.m_l, defect, x_.m_l); };
    auto take_or_correct = [&](const std::vector<double>& x, Candidate first) -> std::optional<Candidate> {
      if (accepted(first)) return first;
      const WorkingSet* w = working_set();
      if (w == nullptr || !w->ok()) return std::nullopt;
      const std::optional<std::vector<double>> corrected = SecondOrderCorrection(*w, x, radius, penalty);
      if (!corrected) return std::nullopt;
      Candidate soc = evaluate(*corrected, true);
      if (accepted(soc)) return soc;
      return std::nullopt;
    };
    // SLQP: the QP's step on the LP's working set (or its correction) when the filter accepts it,
    // else the LP's step (or its correction). The QP only where it can help: where the trust box
    // binds (record.kkt_residual > 0; otherwise the LP's optimum is a vertex of the linearisation
    // and its step already converges fast).
    if (SecondOrderApplies() && record.kkt_residual > 0.0 && !restoring) {
      const WorkingSet* w = working_set();
      qp.curvature = Curvature(solution, curved);  // read by Step() only
      const QpStep step = w->Step();
      record.qp_status = step.ok ? "solved" : step.why;
      if (step.ok) {
        std::vector<double> x = solution.x;
        std::copy(step.x.begin(), step.x.end(), x.begin());
        std::optional<Candidate> taken = take_or_correct(x, evaluate(x, false));
        // Rejected: back along the step from the iterate, half and a quarter of it, before the
        // LP's own step is tried. Near the optimum of a large problem the QP's step is many times
        // the LP's box and curves the defect up quadratically; half of it gains half the payload
        // at a quarter of the defect (the 6-joint arm at m = 160 had every third trial rejected,
        // then crawled on the LP's box at 1e-4 kg per LP).
        if (!taken) {
          const std::vector<double> from = PrimaryValues();  // the first `primary` are the LP's
          for (const double fraction : {0.5, 0.25}) {
            std::vector<double> y = x;
            for (int i = 0; i < primary; ++i) y[i] = from[i] + fraction * (x[i] - from[i]);
            Candidate shorter = evaluate(y, false);
            if (accepted(shorter)) {
              taken = std::move(shorter);
              record.qp_status = fraction == 0.5 ? "solved, half of it taken" : "solved, a quarter of it taken";
              break;
            }
          }
        }
        if (taken) {
          trial = std::move(taken->trajectory);
          trial_defect = taken->defect;
          record.second_order = true;
          record.corrected = taken->corrected;
          qp_at_boundary = step.at_boundary || step.alpha < 1.0;
        } else {
          record.qp_status = "rejected by the filter";
        }
      }
    }
    if (!record.second_order) {
      Candidate lp_step = evaluate(solution.x, false);
      std::optional<Candidate> taken = take_or_correct(solution.x, lp_step);
      if (!taken) taken = std::move(lp_step);  // rejected below
      trial = std::move(taken->trajectory);
      trial_defect = taken->defect;
      record.corrected = taken->corrected;
    }
    const double step = Step(trial, x_);
    last_step = step;
    record.m_l = trial.m_l;
    record.step = step;
    record.defect = trial_defect;
    const bool accept = Acceptable(trial_defect, trial.m_l, defect, x_.m_l);
    record.accepted = accept;
    record.elapsed_s = elapsed();
    result.history.push_back(record);
    if (progress) progress(record);
    if (!accept) {
      failed_radius = radius;
      radius = std::max(0.25 * std::min(radius, step), kMinTrustRadius);
      if (radius <= kMinTrustRadius) {
        result.status = defect > options_.tolerance ? IlpStatus::kInfeasible
                        : Certified(result.kkt_residual) ? IlpStatus::kConverged
                                                         : IlpStatus::kStalled;
        result.stopped_by = "trust_region_collapsed";
        break;
      }
      continue;
    }
    const double previous_m = x_.m_l;
    const double previous_defect = defect;
    filter_.push_back({defect, previous_m});
    x_ = std::move(trial);
    defect = trial_defect;
    if (defect > previous_defect && defect > options_.tolerance) {
      // Accepted for its m_l but it made the defect worse: the linearisation is being trusted too
      // far (a degenerate LP lets the trajectory wander). Tighten the box; this stops 2-cycles.
      radius = std::max(std::min(radius, 0.5 * step), 10.0 * kMinTrustRadius);
    } else if (step >= 0.9 * radius || qp_at_boundary) {
      const double grown = std::min(2.0 * radius, kMaxTrustRadius);
      if (grown >= failed_radius) {
        radius = std::max(radius, 0.5 * failed_radius);
        failed_radius *= 2.0;
      } else {
        radius = grown;
      }
    }
    // m_l has passed a payload no robot carries with nothing stopping it (SolveIlp handles the
    // problems where no row depends on m_l at all).
    if (!options_.static_bound_kg && x_.m_l > kUnboundedPayloadKg) {
      result.status = IlpStatus::kUnbounded;
      result.stopped_by = "unbounded";
      break;
    }
    const bool small_defect = defect <= options_.tolerance;
    const bool small_step = step <= options_.tolerance;
    stationary = std::abs(x_.m_l - previous_m) <= options_.tolerance * scales_.mass ? stationary + 1 : 0;
    // Converged only with a first-order certificate; without one the search goes on (a small step
    // or a stationary m_l there is the trust box holding the iterate, not an optimum).
    const bool certified = Certified(record.kkt_residual);
    if (small_defect && small_step && certified) {
      result.status = IlpStatus::kConverged;
      result.stopped_by = "step";
      break;
    }
    if (stationary >= 1 && !small_defect) {
      // m_l has stopped moving (typically at the static bound, where the LP is degenerate and
      // its vertex wanders): shrink the box so the remaining steps only close the defect, but
      // not below the defect itself, the size of the steps that can still close it.
      radius = std::max({std::min(radius, 0.25 * step), std::min(radius, defect), 10.0 * kMinTrustRadius});
    }
    // One accepted step that left m_l where it was is enough with a first-order certificate and a
    // closed defect (the pure ILP's two stationary steps predate the certificate): on the 6-joint
    // arm at m = 160, where the optimum is not unique, the iterate otherwise wanders along the
    // optimal face until the iteration limit, its m_l fixed and certified for the last 9 LPs.
    if (small_defect && stationary >= 1 && certified) {
      result.status = IlpStatus::kConverged;
      result.stopped_by = "stationary_m_l";
      break;
    }
    restoring = RestorationApplies() && stationary >= 1 && certified && !small_defect;
    if (restoring) radius = std::max(std::min(radius, 10.0 * defect), 10.0 * kMinTrustRadius);
    if (!small_defect && (small_step || stationary >= 3)) {
      // The LP cannot close the defect at this penalty: weigh the slacks more.
      if (penalty >= kMaxPenalty) {
        result.status = IlpStatus::kInfeasible;
        result.stopped_by = "defect_not_closable";
        break;
      }
      penalty *= 10.0;
      stationary = 0;
    }
  }
  result.trajectory = x_;
  result.iterations = static_cast<int>(result.history.size());
  result.defect = defect;
  const DiscreteCheck check = CheckDiscrete(model_, constraints_, x_);
  result.max_violation = check.max_violation;
  result.worst_constraint = check.where;
  result.time_s = elapsed();
  std::ostringstream text;
  text.precision(6);
  switch (result.status) {
    case IlpStatus::kConverged:
      text << "Converged to " << x_.m_l << " kg after " << result.iterations << " LPs ("
           << result.stopped_by << "), scaled infeasibility " << defect << ".";
      break;
    case IlpStatus::kInfeasible:
      if (result.stopped_by == "defect_stalled") {
        text << "No feasible trajectory found from this start in " << x_.duration_s
             << " s on this grid: for the last " << kStallWindow << " LPs the scaled defect has stayed near "
             << defect << " and the payload near " << x_.m_l << " kg (after " << result.iterations
             << " LPs; the search is stuck away from feasibility, as at a local minimum of the violation).";
      } else {
        text << "No trajectory satisfies the constraints in " << x_.duration_s
             << " s on this grid: the dynamics cannot be closed (scaled defect " << defect << " after "
             << result.iterations << " LPs).";
      }
      // Where the least violation reached sits: a constraint row, or (every row holding) the
      // dynamics themselves.
      if (!result.worst_constraint.empty() && result.max_violation > kReportedViolation) {
        text << " The least violation reached leaves " << result.worst_constraint << " violated by "
             << result.max_violation << ".";
      } else {
        text << " Every constraint row holds at the last iterate (to " << kReportedViolation << ").";
      }
      if (options_.discrete_model == DiscreteModel::kExplicitEuler && !check.defect_where.empty()) {
        text << " The largest Euler defect, " << check.defect << ", is in " << check.defect_where << ".";
      }
      break;
    case IlpStatus::kUnbounded:
      text << "Unbounded: the payload grew past " << kUnboundedPayloadKg << " kg in " << result.iterations
           << " LPs with the trajectory feasible (scaled defect " << defect
           << "). Nothing in this problem limits it: the static bound (Eq. 34) is off, and no "
              "torque-speed, ZMP or other row binds the payload.";
      break;
    case IlpStatus::kStalled:
      text << "Stalled at " << x_.m_l << " kg after " << result.iterations
           << " LPs: the trajectory is feasible (scaled defect " << defect
           << ") but not certified a local optimum: the LP still sees an ascent (KKT residual "
           << result.kkt_residual << ", above " << options_.kkt_tolerance
           << ") that no step it accepts takes, and the trust region collapsed.";
      break;
    default:
      text << "Stopped by " << result.stopped_by << " after " << result.iterations
           << " LPs at " << x_.m_l << " kg, scaled defect " << defect << ".";
      if (!result.message.empty()) text << " " << result.message;
      break;
  }
  result.message = text.str();
  return result;
}

}  // namespace ilp_internal

using ilp_internal::IlpSolver;
using ilp_internal::kInf;

bool IlpOptions::IsValid(std::string* why) const {
  bool fractions = true;
  for (const std::vector<double>& interval : extra_checks) {
    for (double f : interval) fractions = fractions && f > 0.0 && f < 1.0;
  }
  const bool continuous = discrete_model == DiscreteModel::kContinuous;
  return OptionChecks(why)
      .AtLeast("max_iterations", max_iterations, 1)
      .Positive("tolerance", tolerance)
      .Positive("kkt_tolerance", kkt_tolerance)
      .Positive("time_limit_s", time_limit_s)
      .Positive("initial_trust_radius", initial_trust_radius)
      .Positive("elastic_penalty", elastic_penalty)
      .InRange("interior_checks", interior_checks, 0, 100)
      .InRange("transition_threads", transition_threads, 1, 64)
      .Rule(continuous || (interior_checks == 0 && extra_checks.empty()),
            "interior_checks and extra_checks need the continuous discrete model")
      .Rule(!transition.linear() || (continuous && assembly == Assembly::kSparse),
            "the linear hold needs the continuous discrete model and the sparse assembly")
      .Rule(fractions, "extra_checks must be fractions in (0, 1)")
      .Nested("transition", transition)
      .ok();
}

const char* ToString(IlpMethod method) { return method == IlpMethod::kSlp ? "ilp" : "slqp"; }

const char* ToString(Assembly assembly) {
  return assembly == Assembly::kSparse ? "sparse" : "condensed";
}

const char* ToString(IlpStatus status) {
  switch (status) {
    case IlpStatus::kConverged:
      return "converged";
    case IlpStatus::kIterationLimit:
      return "iteration_limit";
    case IlpStatus::kTimeLimit:
      return "time_limit";
    case IlpStatus::kInfeasible:
      return "infeasible";
    case IlpStatus::kCancelled:
      return "cancelled";
    case IlpStatus::kLpFailure:
      return "lp_failure";
    case IlpStatus::kUnbounded:
      return "unbounded";
    case IlpStatus::kStalled:
      return "stalled";
  }
  return "?";
}

DiscreteCheck CheckDiscrete(const Model& model, const ConstraintSet& constraints,
                            const DiscreteTrajectory& t) {
  DiscreteCheck check;
  DynamicsData data(model);
  const int m = t.intervals(), n = model.dof();
  const double p = t.step_s();
  const std::vector<Eigen::VectorXd> qdd = NodeAccelerations(model, t);
  const PointRows rows(model, constraints, data);
  PointRows::Kinds kinds = rows.Stated(/*linear_hold=*/false);
  std::string at;
  auto note = [&](ConstraintKind kind, int joint, Side side, double violation, double) {
    if (violation > check.max_violation) {
      check.max_violation = violation;
      check.where = std::string(ToString(kind)) + (kind == ConstraintKind::kJerk ? "" : std::string(" ") + ToString(side)) +
                    (joint >= 0 ? " " + model.active_joint_names[joint] : "") + at;
    }
  };
  for (int j = 0; j < m; ++j) {
    at = " at node " + std::to_string(j);
    data.SetTime(model, j * p);  // the node's time: driven joints and the support phase
    for (int i = 0; i < n; ++i) {
      const double speed = std::abs(t.qd[j + 1][i] - t.qd[j][i] - p * qdd[j][i]);
      const double position = std::abs(t.q[j + 1][i] - t.q[j][i] - p * t.qd[j][i]);
      if (std::max(speed, position) > check.defect) {
        check.defect = std::max(speed, position);
        std::ostringstream where;
        where << "the " << (speed >= position ? "speed" : "position") << " of " << model.active_joint_names[i]
              << " over interval " << j << " (t = " << j * p << " s to " << (j + 1) * p << " s)";
        check.defect_where = where.str();
      }
      if (constraints.jerk_max_rad_s3 && j + 2 <= m) {
        const double jerk = JerkRows::Difference(t.qd[j][i], t.qd[j + 1][i], t.qd[j + 2][i], p);
        note(ConstraintKind::kJerk, i, Side::kUpper, JerkRows::Excess(jerk, (*constraints.jerk_max_rad_s3)[i]), 0.0);
      }
    }
    rows.Evaluate(kinds, data, t.q[j], t.qd[j], t.tau[j], t.m_l, qdd[j], nullptr, note);
  }
  return check;
}

IlpResult SolveIlp(const Model& model, const ConstraintSet& constraints, const IlpOptions& options,
                   const DiscreteTrajectory& start, std::stop_token stop,
                   const IlpProgress& progress, const IlpWarmStart* warm) {
  DLCC_DEMAND(start.intervals() >= 2);
  DLCC_DEMAND(static_cast<int>(start.q.size()) == start.intervals() + 1);
  DLCC_DEMAND(!constraints.zmp || model.support.has_value());
  if (std::string why; !options.IsValid(&why)) {
    IlpResult result;
    result.status = IlpStatus::kLpFailure;
    result.stopped_by = "invalid_options";
    result.message = "Invalid ILP options: " + why + ".";
    result.trajectory = start;
    return result;
  }
  if (warm != nullptr && warm->intervals != start.intervals()) warm = nullptr;  // another grid's
  if (!options.static_bound_kg && !constraints.torque_speed && !constraints.zmp) {
    // No row depends on m_l and the torques are free: every payload moves along any trajectory
    // that is feasible at all. Find one with the payload held at the start's, then say so.
    IlpOptions held = options;
    held.static_bound_kg = std::max(0.0, start.m_l);
    IlpSolver solver(model, constraints, held, start);
    IlpResult result = solver.Run(stop, progress, warm);
    if (result.status != IlpStatus::kConverged) return result;
    result.status = IlpStatus::kUnbounded;
    result.stopped_by = "unbounded";
    std::ostringstream text;
    text << "Unbounded: a feasible trajectory exists (found after " << result.iterations
         << " LPs), and no constraint depends on the payload. Nothing in this problem limits it: the "
            "static bound (Eq. 34) is off, and without torque-speed or ZMP rows the torques are free.";
    result.message = text.str();
    return result;
  }
  IlpSolver solver(model, constraints, options, start);
  return solver.Run(stop, progress, warm);
}

}  // namespace dlcc::engine

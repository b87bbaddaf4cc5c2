// DLCC on the optimal trajectory by iterative linear programming (METHOD section 5, the paper's
// Eq. 13-45), in the full-space ("sparse") form: the payload m_l, the torques tau(0..m-1) and the
// states X(1..m) = [q; q'] are LP variables; the explicit Euler dynamics
//   q(j+1) = q(j) + p q'(j),   q'(j+1) = q'(j) + p f(X(j), tau(j), m_l),   p = T / m
// are equality rows, linearised about the current iterate with exact Jet derivatives; the
// torque-speed bounds are exactly linear in (tau, q'); joint limits and the final state are
// variable bounds; ZMP rows are linearised (with q'' = f linearised too); jerk rows are finite
// differences of q' (on the continuous model: the change of q'' = f from node to node, what the
// verification measures). Maximise m_l.
//
// What the paper leaves out, done here: every row (dynamics and constraints) has elastic slacks
// penalised in the objective (an SL1 LP), so each LP is feasible; a box trust region on the
// scaled change of every variable; a filter on (nonlinear defect, m_l) accepts or rejects each
// step; convergence needs a small defect and either a small step or a stationary m_l
// (degenerate LPs); iteration and time limits; a stop token checked every iteration; a progress
// callback. By default (IlpMethod::kSlqp) each LP also picks a working set on which Newton's step,
// an equality-constrained QP with the Lagrangian's Hessian (second_order.h), is taken when it
// exists and the filter accepts it: where the optimum is not a vertex the LP steps alone crawl at
// the pace of the trust radius. Each LP's trust-box multipliers give the start's KKT residual. Each LP starts from the last one's basis, the first from a coarser grid's
// (IlpOptions::coarse_start), so that the cost grows about linearly with m.
// Thread-safe: a call owns its state; the Model may be shared between concurrent calls.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/integrate/transition.h"
#include "engine/lp/lp.h"
#include "engine/model/model.h"
#include "engine/problem/constraints.h"
#include "engine/problem/discrete_trajectory.h"
#include "engine/util/outcome.h"

namespace dlcc::engine {

enum class RowMode { kInLp, kPostCheck };

// Two assemblies of the same LP (METHOD section 5). kSparse: states are LP variables and the
// linearised dynamics equality rows, O(m n^2) nonzeros. kCondensed (the paper's Eq. 24-28):
// states eliminated by unrolling X(j) = Xp(j) + lambda_j m_l + sum_{i<j} mu_{j,i} tau(i), dense
// lower-triangular rows, O(m^2 n^2) nonzeros. Both converge to the same optimum.
enum class Assembly { kSparse, kCondensed };

// The discrete model: the paper's explicit Euler step, or the continuous dynamics over each
// interval under the held torque (CVODES with sensitivities; METHOD section 7's refinement).
enum class DiscreteModel { kExplicitEuler, kContinuous };
const char* ToString(Assembly assembly);

// How each iteration steps. kSlp: the paper's pure iterative linear programming, the LP's optimum
// (inside the trust box) is the step. kSlqp: the LP picks the working set, and the step runs from
// the LP's optimum towards the maximiser of an equality-constrained QP on it with the Hessian of
// the Lagrangian (second_order.h), as far as the linearised constraints allow, when the filter
// accepts it; else the LP's step. A rejected step gets a second-order correction (the least-norm
// change that cancels the working rows' nonlinear residuals at the trial point) before it is
// given up. On the explicit Euler model with the sparse assembly (elsewhere it steps as kSlp).
enum class IlpMethod { kSlp, kSlqp };
const char* ToString(IlpMethod method);  // "ilp", "slqp"

struct IlpOptions {
  IlpMethod method = IlpMethod::kSlqp;
  int max_iterations = 50;       // LP solves at most
  double tolerance = 1e-8;       // on the scaled defect and step
  // on the KKT residual (IlpIteration::kkt_residual): converged needs it too, a first-order
  // certificate of the optimum, not only a stop of m_l.
  double kkt_tolerance = 1e-6;
  double time_limit_s = 300.0;   // wall clock per start
  LpBackend lp = LpBackend::kClp;
  Assembly assembly = Assembly::kSparse;
  DiscreteModel discrete_model = DiscreteModel::kExplicitEuler;
  TransitionOptions transition;  // kContinuous: CVODES tolerances
  RowMode zmp_mode = RowMode::kInLp;    // ZMP rows in the LP, or only checked afterwards
  RowMode jerk_mode = RowMode::kInLp;   // jerk rows in the LP, or only checked afterwards
  std::optional<double> static_bound_kg;  // m_l <= m_l+ (Eq. 34) when set
  double initial_trust_radius = 1.0;  // scaled units: rad, no-load speeds, stall torques, kg
  double elastic_penalty = 1e4;       // weight of the dynamics slacks against m_l
  // kContinuous only: the torque-speed, joint-limit and ZMP rows (and under the linear hold the
  // smooth q''' rows) also at K = interior_checks points h/K, 2h/K, ..., h after every node (the
  // last one is where the interval's torque meets the next node's speed), their states from one
  // CVODES integration with sensitivities through the interval, so the continuous trajectory
  // keeps those limits between the nodes too. 0: nodes only. Under transition.linear() the
  // torque ramps from tau(j) to tau(j + 1) over interval j (the last one holds): that needs the
  // continuous model and the sparse assembly.
  int interior_checks = 0;
  // kContinuous only: more check points, per interval j (extra_checks[j], fractions of the
  // interval in (0, 1)), with the same rows; where a verification found a violation between the
  // uniform ones (the refinement adds them). Intervals past its size have none.
  std::vector<std::vector<double>> extra_checks;
  // Sparse assembly with CLP, m >= 40 (160 on the continuous model): an LP without a previous
  // basis (the first) starts from the same LP's optimal basis on half the grid, found the same
  // way, mapped onto this grid. Cold, CLP's dual simplex needs a number of pivots that grows
  // with m, each costing about m: arm2's first LP at m = 1280 took 10574 pivots, from the
  // coarse basis 44.
  bool coarse_start = true;
  // kContinuous only: threads that integrate the intervals' transitions (CVODES with
  // sensitivities) at once, 1..64; the result is the same for every count. The study sets it to
  // the job's `threads` for the refinement, which runs alone once the starts are done.
  int transition_threads = 1;
  bool IsValid(std::string* why) const;
};

// kConverged: the defect below tolerance, the steps (or m_l) stopped, and the KKT residual below
// kkt_tolerance. kUnbounded: without the static bound, nothing bounds m_l: no torque-speed or ZMP
// rows (the torques are free) and a feasible trajectory was found, or m_l passed a payload no robot
// carries (1e6 kg) with the trajectory feasible. kStalled: the trust region collapsed at a feasible
// point whose KKT residual is above kkt_tolerance: the LP still sees an ascent that no accepted step
// takes, so it is not certified a local optimum.
enum class IlpStatus { kConverged, kIterationLimit, kTimeLimit, kInfeasible, kCancelled, kLpFailure, kUnbounded, kStalled };
const char* ToString(IlpStatus status);

struct IlpIteration {
  int iteration = 0;
  double m_l = 0.0;
  double step = 0.0;          // largest scaled change of any variable
  double defect = 0.0;        // largest scaled infeasibility after the step: Euler defect and
                              // constraint violation on the nonlinear model
  double trust_radius = 0.0;
  LpStatus lp_status = LpStatus::kOptimal;
  int lp_pivots = 0;          // simplex iterations of the LP (with a coarse start: of this grid's)
  bool accepted = false;
  // The trust box's multipliers at this LP's optimum over the objective's size: the first-order
  // optimality residual the LP certifies (second_order.h's TrustBoxMultiplier).
  double kkt_residual = 0.0;
  bool second_order = false;  // the step taken was the QP's (kSlqp)
  bool corrected = false;     // ... after its second-order correction (kSlqp)
  // kSlqp: "solved", "solved, half of it taken" or "solved, a quarter of it taken" (the full step
  // rejected, a shorter one along it accepted), why there was no QP step, or "rejected by the filter"
  std::string qp_status;
  double elapsed_s = 0.0;
};

// The last optimal LP of an ILP run: its basis, where its blocks lie and its solution. Opaque (its
// definition is internal to engine/ilp); SolveIlp on the same grid starts its first LP from it
// instead of cold, mapped block by block (interval j to interval j; a check point keeps the statuses
// of the earlier one at the same fraction, one added since gets basic logicals; then balanced,
// BalanceBasis).
struct IlpWarmStart;

// status and message (sentences for people): util/outcome.h.
struct IlpResult : Outcome<IlpStatus, IlpStatus::kLpFailure> {
  // The last optimal LP (CLP only: GLPK reports no basis), for a later run's warm start; null
  // when no LP was optimal. Stays in the process: the Slurm start files do not carry it.
  std::shared_ptr<const IlpWarmStart> warm_start;
  std::string stopped_by;   // which test ended it: "step", "stationary_m_l", "iteration_limit", ...
  DiscreteTrajectory trajectory;
  int iterations = 0;
  std::vector<IlpIteration> history;
  double defect = 0.0;          // final scaled infeasibility (Euler defect, row violations)
  double max_violation = 0.0;   // largest violation of any constraint on the discrete model
  std::string worst_constraint; // where that violation is
  double kkt_residual = 0.0;    // of the last LP solved (IlpIteration::kkt_residual)
  double time_s = 0.0;
};

using IlpProgress = std::function<void(const IlpIteration&)>;

// `start` fixes the end states (its first and last node) and seeds the iteration. The end states
// must be at rest.
// `warm`, when given, is an earlier run's IlpResult::warm_start on the same number of intervals:
// the first LP starts from its basis (the refinement's rounds: on the UR5 the next round's first
// LP took 17,252 pivots and 3.2 s cold).
IlpResult SolveIlp(const Model& model, const ConstraintSet& constraints, const IlpOptions& options,
                   const DiscreteTrajectory& start, std::stop_token stop = {},
                   const IlpProgress& progress = {}, const IlpWarmStart* warm = nullptr);

// Constraint check of a discrete trajectory on the nonlinear Euler model: the largest violation
// (in the constraint's unit) and where. Used after convergence and by tests.
struct DiscreteCheck {
  double max_violation = 0.0;
  std::string where;
  double defect = 0.0;  // largest unscaled Euler defect, of a position (rad) or a speed (rad/s)
  std::string defect_where;  // e.g. "the speed of joint2 over interval 15 (t = 0.075 s to 0.08 s)"
};
DiscreteCheck CheckDiscrete(const Model& model, const ConstraintSet& constraints,
                            const DiscreteTrajectory& trajectory);

}  // namespace dlcc::engine

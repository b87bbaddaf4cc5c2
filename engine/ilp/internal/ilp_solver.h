// The ILP's solver (ilp.h) and what its translation units share; internal to engine/ilp.
//   defect.cc       the scaled infeasibility of an iterate on the nonlinear model (the filter's
//                   defect) and the variables' scales;
//   lp_assembly.cc  the linearisation about the iterate and the LP assembled from it (sparse or
//                   condensed), its curvature for the second-order step, and the iterate's columns;
//   coarse_basis.cc the first LP's starting basis from the same LP on half the grid, or from an
//                   earlier run's last LP (IlpWarmStart);
//   ilp.cc          the trust-region loop: steps, the filter, the stopping tests, the result.
#pragma once

#include <limits>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "engine/dynamics/dynamics.h"
#include "engine/ilp/discrete_dynamics.h"
#include "engine/ilp/ilp.h"
#include "engine/ilp/second_order.h"
#include "engine/lp/lp.h"
#include "engine/problem/discrete_trajectory.h"
#include "engine/problem/rows.h"

namespace dlcc::engine::ilp_internal {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kFilterGamma = 1e-5;
inline constexpr double kMaxTrustRadius = 10.0;
inline constexpr double kMinTrustRadius = 1e-12;
// The QP step's own trust region (2-norm, scaled), as a multiple of the LP's box (max-norm): the
// box's 2-norm already reaches sqrt(columns) times its radius, and the QP's model is second order.
inline constexpr double kQpRadiusFactor = 10.0;
inline constexpr double kMaxPenalty = 1e10;
// A start is stuck away from feasibility when, over the last kStallWindow LPs, its defect (above
// kStallDefect) has not fallen by a tenth, its payload has not moved by kStallPayload of itself
// and no LP's trial step was longer than kStallStep (scaled): the trust region holds it in
// place and nothing progresses (arm2's line in 0.75 s with the jerk limit, where Ipopt too ends
// locally infeasible, crept at a defect of 0.014 in steps of 1e-6 to 1e-4 to the 50-LP limit).
// A start that converges slowly moves: biped10's line on GLPK, its defect between 6e-6 and 1e-4
// for 10 LPs while it climbs by 1e-4 kg per LP in steps of 0.01 to 0.1.
inline constexpr int kStallWindow = 10;
inline constexpr double kStallDefect = 1e-6;
inline constexpr double kStallPayload = 1e-3;
inline constexpr double kStallStep = 1e-3;
inline constexpr double kMaxSpeedScale_rad_s = 10.0;
// A payload no robot carries: an ILP without the static bound whose accepted iterate passes it has
// nothing bounding m_l (IlpStatus::kUnbounded).
inline constexpr double kUnboundedPayloadKg = 1e6;
// A constraint violation below this (N m, rad, m, rad/s^3) is rounding: an infeasible start's
// message does not name it as where the least violation sits.
inline constexpr double kReportedViolation = 1e-9;
// From this many intervals on, an LP without a basis to start from starts from a coarser grid's
// (CoarseBasis); below, it is solved cold. The continuous model's coarse copy costs CVODES
// integrations with sensitivities, more than the cold LP saves at m = 40 (the biped's
// refinement: 2.5 s -> 3.3 s), so there it starts later.
inline constexpr int kCoarseBasisMinIntervals = 40;
inline constexpr int kCoarseBasisMinIntervalsContinuous = 160;

// Scales that make every variable and defect dimensionless: rad, no-load speed, stall torque, kg.
struct Scales {
  Eigen::VectorXd speed, torque;
  double mass = 1.0;
};
Scales MakeScales(const Model& model, double m_l);

inline bool ZmpInLp(const ConstraintSet& constraints, const IlpOptions& options) {
  return constraints.zmp && options.zmp_mode == RowMode::kInLp;
}
inline bool JerkInLp(const ConstraintSet& constraints, const IlpOptions& options) {
  return constraints.jerk_max_rad_s3.has_value() && options.jerk_mode == RowMode::kInLp;
}

// Which jerk rows the LP carries. The Euler model: the paper's finite difference of the node speeds,
//   (q'(j+2) - 2 q'(j+1) + q'(j)) / p^2,  j = 0..m-2  (Eq. 33).
// The continuous model: the change of q'' from node to node, q''(t_j +) = f(X(j), tau(j), m_l),
//   (q''(t_j+1 +) - q''(t_j +)) / p,  j = 0..m-2,  and  (q''(T -) - q''(t_m-1 +)) / p,
// q''(T -) = f(X(m), tau(m-1), m_l): on the Euler model the first m-1 are the paper's rows, and
// all m are what the verification (verify.h) measures on the continuous solution.
inline bool NodeJerkInLp(const ConstraintSet& constraints, const IlpOptions& options) {
  return JerkInLp(constraints, options) && options.discrete_model == DiscreteModel::kContinuous;
}

// The check points of interval j as fractions of it, ascending, each once: k/K for k = 1..K
// (K = interior_checks; the last is the interval's end) and the interval's extra_checks.
inline std::vector<double> CheckFractions(const IlpOptions& options, int j) {
  std::vector<double> fractions;
  for (int k = 1; k <= options.interior_checks; ++k) {
    fractions.push_back(k == options.interior_checks ? 1.0 : static_cast<double>(k) / options.interior_checks);
  }
  if (j < static_cast<int>(options.extra_checks.size())) {
    fractions.insert(fractions.end(), options.extra_checks[j].begin(), options.extra_checks[j].end());
  }
  std::sort(fractions.begin(), fractions.end());
  fractions.erase(std::unique(fractions.begin(), fractions.end()), fractions.end());
  return fractions;
}

// The times of those check points in an interval p long, ending with p itself (the interval's end
// is always integrated to, a check point or not).
inline std::vector<double> CheckTimes(const std::vector<double>& fractions, double p) {
  std::vector<double> times;
  for (double f : fractions) times.push_back(p * f);
  if (fractions.empty() || fractions.back() != 1.0) times.push_back(p);
  return times;
}

// The torque interval j ramps to under the linear hold (the next interval's; the last one holds).
inline int EndInterval(int j, int m) { return std::min(j + 1, m - 1); }

// The torque at fraction theta of interval j: held, or (linear hold) (1 - theta) tau(j) + theta
// tau(j + 1).
inline Eigen::VectorXd TorqueAt(const IlpOptions& options, const DiscreteTrajectory& t, int j, double theta) {
  if (!options.transition.linear()) return t.tau[j];
  return (1.0 - theta) * t.tau[j] + theta * t.tau[EndInterval(j, t.intervals())];
}

// Which points carry smooth-jerk rows: under the linear hold, with jerk rows in the LP, on the
// continuous model (q'' is continuous there, so q''' is a function the limit can bound).
inline bool SmoothJerkInLp(const ConstraintSet& constraints, const IlpOptions& options) {
  return NodeJerkInLp(constraints, options) && options.transition.linear();
}

// Largest scaled infeasibility of a trajectory on the nonlinear discrete model: the dynamics
// defect (rad, and velocity over its scale) and the scaled excess (rows.h) of every constraint row
// the LP carries. Infinite when the discrete model cannot be evaluated (an integrator failure).
double Infeasibility(const Model& model, const PointRows& rows, const ConstraintSet& constraints,
                     const IlpOptions& options, DynamicsData& data, DiscreteDynamics& dynamics,
                     const DiscreteTrajectory& t, const Scales& scales);

// The grid point a block of the sparse LP's rows and columns belongs to, so that a basis found on
// a coarser grid can be mapped onto this one (CoarseBasis). A block runs from its mark to the next
// one; entries of a block are told apart by their order in it.
enum class Block {
  kMass,
  kTorques,
  kStates,
  kCondensed,
  kDynamics,
  kTorqueSpeed,
  kInterior,
  kSmoothJerk,
  kZmp,
  kZmpAtRest,
  kNodeJerk,
  kDifferenceJerk,
};

struct BlockMark {
  int first_row, first_col;
  Block block;
  int j;      // node or interval index
  bool node;  // j is a node (0..m), else an interval (0..m-1)
};
using BlockMarks = std::vector<BlockMark>;

}  // namespace dlcc::engine::ilp_internal

namespace dlcc::engine {

struct IlpWarmStart {
  int intervals = 0;
  LpBasis basis;
  ilp_internal::BlockMarks marks;
  std::vector<double> x;  // the LP's optimal primal values
  std::vector<std::vector<double>> fractions;  // [j]: interval j's check points (CheckFractions)
};

}  // namespace dlcc::engine

namespace dlcc::engine::ilp_internal {

// What SLQP needs to know of an assembled LP (sparse assembly): the primary columns' own bounds
// (without the trust box) and the rows whose functions are curved, by node or interval j.
struct CurvedRows {
  std::vector<double> natural_lower, natural_upper;  // per primary column
  // Condensed assembly: the trust box on the eliminated states is rows, each with its state's
  // scale; their multipliers belong to the KKT residual as the box columns' do (TrustBoxMultiplier).
  std::vector<TrustBoxRow> box_rows;
  std::vector<int> dynamics;  // [j * n + i]: the velocity row of joint i, interval j
  std::vector<int> zmp;       // [j * 2 + side]: the ZMP row at node j (empty without ZMP rows)
};

class IlpSolver {
 public:
  IlpSolver(const Model& model, const ConstraintSet& constraints, const IlpOptions& options,
            const DiscreteTrajectory& start)
      : model_(model),
        constraints_(constraints),
        options_(options),
        data_(model),
        rows_(model, constraints, data_),
        lp_(MakeLpSolver(options.lp)),
        dynamics_(options.discrete_model == DiscreteModel::kContinuous
                      ? MakeContinuousDynamics(model, options.transition)
                      : MakeEulerDynamics(model)),
        x_(start) {
    layout_.n = model.dof();
    layout_.m = start.intervals();
  }

  // `warm` (may be null; must outlive Run): the first LP starts from it.
  IlpResult Run(std::stop_token stop, const IlpProgress& progress, const IlpWarmStart* warm = nullptr);

 private:
  bool Linearize(std::string* error);
  // The transitions of every interval about the iterate (transitions_, interior_,
  // interior_fractions_), on options_.transition_threads threads for the continuous model.
  bool LinearizeTransitions(std::string* error);
  // The LP about the current iterate; `marks`, when given, receives its blocks (BlockMark);
  // `rows`, when given, the variables' own bounds and where the curved rows are (SLQP).
  LinearProgram Assemble(double radius, double penalty, BlockMarks* marks = nullptr,
                         CurvedRows* rows = nullptr) const;
  // W = sum_r y_r Hess g_r over the curved rows (the Euler dynamics' velocity rows and the ZMP
  // rows), by central differences of their exact gradients, on the primary columns.
  Eigen::SparseMatrix<double> Curvature(const LpSolution& solution, const CurvedRows& rows) const;
  // The iterate as the LP's primary columns, and their scales.
  std::vector<double> PrimaryValues() const;
  std::vector<double> PrimaryScales() const;
  // The second-order correction of the trial point x (the LP's full column vector) on `working`:
  // the LP assembled about x gives the working rows' nonlinear residuals there. Leaves the
  // linearisation at x (the next iteration's Linearize restores it). nullopt when the model
  // cannot be evaluated there.
  std::optional<std::vector<double>> SecondOrderCorrection(const WorkingSet& working, const std::vector<double>& x,
                                                           double radius, double penalty);
  // The LP's optimum certifies first-order optimality to kkt_tolerance (a NaN: it cannot say).
  bool Certified(double kkt_residual) const { return kkt_residual <= options_.kkt_tolerance; }
  bool SecondOrderApplies() const {
    return options_.method == IlpMethod::kSlqp && options_.discrete_model == DiscreteModel::kExplicitEuler &&
           options_.assembly == Assembly::kSparse;
  }
  // The restoration steps (an LP step in a box of 10 x the defect once m_l is stationary and
  // certified): where the QP runs, and on the continuous model (the refinement), where the
  // iterate at the static bound otherwise shrinks its box by 4 per LP, the defect by 16.
  bool RestorationApplies() const {
    return SecondOrderApplies() ||
           (options_.method == IlpMethod::kSlqp && options_.discrete_model == DiscreteModel::kContinuous);
  }
  // A starting basis for `lp` (this grid's LP, its blocks `marks`) from the optimal basis of the
  // same LP on half as many intervals about a coarse copy of the iterate, itself started the same
  // way: cold, the dual simplex needs a number of pivots that grows with m, each costing about
  // m. Sparse assembly only.
  std::optional<LpBasis> CoarseBasis(double radius, double penalty, const LinearProgram& lp,
                                     const BlockMarks& marks, std::stop_token stop) const;
  // A starting basis for `lp` (its blocks `marks`) from an earlier run's last LP on this grid.
  LpBasis WarmBasis(const IlpWarmStart& warm, const LinearProgram& lp, const BlockMarks& marks) const;
  bool CoarseStartApplies() const {
    const bool euler = options_.discrete_model == DiscreteModel::kExplicitEuler;
    return options_.coarse_start && lp_->UsesStartingBasis() && options_.assembly == Assembly::kSparse &&
           layout_.m >= (euler ? kCoarseBasisMinIntervals : kCoarseBasisMinIntervalsContinuous);
  }
  DiscreteTrajectory Extract(const std::vector<double>& x) const;
  double Step(const DiscreteTrajectory& a, const DiscreteTrajectory& b) const;
  bool Acceptable(double defect, double m_l, double current_defect, double current_m_l) const;

  const Model& model_;
  const ConstraintSet& constraints_;
  const IlpOptions& options_;
  mutable DynamicsData data_;  // scratch; Assemble() evaluates the rest ZMP with it
  PointRows rows_;             // the constraint rows (rows.h)
  std::unique_ptr<LpSolver> lp_;
  std::unique_ptr<DiscreteDynamics> dynamics_;
  // kContinuous with transition_threads > 1: the other threads' models, made on first use.
  std::vector<std::unique_ptr<DiscreteDynamics>> thread_dynamics_;
  SparseColumns layout_;
  Scales scales_;
  DiscreteTrajectory x_;  // current iterate
  std::vector<LinearTransition> transitions_;
  // interior_[j][c]: the state at the c-th interior check point of interval j, linearised.
  std::vector<std::vector<LinearTransition>> interior_;
  std::vector<std::vector<double>> interior_fractions_;  // [j][c]: where, as a fraction of h
  // Under the linear hold: the smooth q''' at the node ([j][0]) and the check points ([j][c + 1]).
  std::vector<std::vector<SmoothJerk>> smooth_jerk_;
  // q'' = f and the ZMP at the nodes under their interval's torque, j = 0..m-1; for the jerk rows
  // of the continuous model also f at the last node under the last torque (j = m).
  std::vector<ForwardDynamicsJacobians> f_;
  std::vector<ZmpDerivatives> zmp_;
  // The same at the interior check points (continuous model with ZMP rows): [j][c] like interior_.
  std::vector<std::vector<ForwardDynamicsJacobians>> interior_f_;
  std::vector<std::vector<ZmpDerivatives>> interior_zmp_;
  // Condensed assembly: X(j) = P_[j] + G_[j] [m_l; tau(0..m-1)] (Eq. 24-28), j = 0..m.
  std::vector<Eigen::VectorXd> P_;
  std::vector<Eigen::MatrixXd> G_;
  std::vector<std::pair<double, double>> filter_;  // accepted (defect, m_l)
};

}  // namespace dlcc::engine::ilp_internal

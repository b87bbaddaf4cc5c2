#include "engine/ilp/ilp.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "engine/dynamics/dynamics.h"
#include "engine/ilp/discrete_dynamics.h"
#include "engine/ilp/second_order.h"
#include "engine/problem/rows.h"
#include "engine/util/demand.h"

namespace dlcc::engine {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kFilterGamma = 1e-5;
constexpr double kMaxTrustRadius = 10.0;
constexpr double kMinTrustRadius = 1e-12;
// The QP step's own trust region (2-norm, scaled), as a multiple of the LP's box (max-norm): the
// box's 2-norm already reaches sqrt(columns) times its radius, and the QP's model is second order.
constexpr double kQpRadiusFactor = 10.0;
constexpr double kMaxPenalty = 1e10;
constexpr double kMaxSpeedScale_rad_s = 10.0;
// A payload no robot carries: an ILP without the static bound whose accepted iterate passes it has
// nothing bounding m_l (IlpStatus::kUnbounded).
constexpr double kUnboundedPayloadKg = 1e6;
// From this many intervals on, an LP without a basis to start from starts from a coarser grid's
// (CoarseBasis); below, it is solved cold. The continuous model's coarse copy costs CVODES
// integrations with sensitivities, more than the cold LP saves at m = 40 (the biped's
// refinement: 2.5 s -> 3.3 s), so there it starts later.
constexpr int kCoarseBasisMinIntervals = 40;
constexpr int kCoarseBasisMinIntervalsContinuous = 160;

// Scales that make every variable and defect dimensionless: rad, no-load speed, stall torque, kg.
struct Scales {
  Eigen::VectorXd speed, torque;
  double mass = 1.0;
};

Scales MakeScales(const Model& model, double m_l) {
  Scales s;
  const int n = model.dof();
  s.speed.resize(n);
  s.torque.resize(n);
  for (int i = 0; i < n; ++i) {
    // A free-running motor (huge no-load speed) must not make velocity errors look free.
    s.speed[i] = std::min(model.motors[i].no_load_speed_rad_s, kMaxSpeedScale_rad_s);
    s.torque[i] = model.motors[i].stall_torque_Nm;
  }
  s.mass = std::max(1.0, m_l);
  return s;
}

bool ZmpInLp(const ConstraintSet& constraints, const IlpOptions& options) {
  return constraints.zmp && options.zmp_mode == RowMode::kInLp;
}
bool JerkInLp(const ConstraintSet& constraints, const IlpOptions& options) {
  return constraints.jerk_max_rad_s3.has_value() && options.jerk_mode == RowMode::kInLp;
}

// Which jerk rows the LP carries. The Euler model: the paper's finite difference of the node speeds,
//   (q'(j+2) - 2 q'(j+1) + q'(j)) / p^2,  j = 0..m-2  (Eq. 33).
// The continuous model: the change of q'' from node to node, q''(t_j +) = f(X(j), tau(j), m_l),
//   (q''(t_j+1 +) - q''(t_j +)) / p,  j = 0..m-2,  and  (q''(T -) - q''(t_m-1 +)) / p,
// q''(T -) = f(X(m), tau(m-1), m_l): on the Euler model the first m-1 are the paper's rows, and
// all m are what the verification (verify.h) measures on the continuous solution.
bool NodeJerkInLp(const ConstraintSet& constraints, const IlpOptions& options) {
  return JerkInLp(constraints, options) && options.discrete_model == DiscreteModel::kContinuous;
}

// The check points of interval j as fractions of it, ascending, each once: k/K for k = 1..K
// (K = interior_checks; the last is the interval's end) and the interval's extra_checks.
std::vector<double> CheckFractions(const IlpOptions& options, int j) {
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
std::vector<double> CheckTimes(const std::vector<double>& fractions, double p) {
  std::vector<double> times;
  for (double f : fractions) times.push_back(p * f);
  if (fractions.empty() || fractions.back() != 1.0) times.push_back(p);
  return times;
}

// The torque interval j ramps to under the linear hold (the next interval's; the last one holds).
int EndInterval(int j, int m) { return std::min(j + 1, m - 1); }

// The torque at fraction theta of interval j: held, or (linear hold) (1 - theta) tau(j) + theta
// tau(j + 1).
Eigen::VectorXd TorqueAt(const IlpOptions& options, const DiscreteTrajectory& t, int j, double theta) {
  if (!options.transition.linear()) return t.tau[j];
  return (1.0 - theta) * t.tau[j] + theta * t.tau[EndInterval(j, t.intervals())];
}

// Which points carry smooth-jerk rows: under the linear hold, with jerk rows in the LP, on the
// continuous model (q'' is continuous there, so q''' is a function the limit can bound).
bool SmoothJerkInLp(const ConstraintSet& constraints, const IlpOptions& options) {
  return NodeJerkInLp(constraints, options) && options.transition.linear();
}

// Entry i of q'' = f at a point, from f's Jacobians there.
Linearized Acceleration(const ForwardDynamicsJacobians& f, int i) {
  const int n = static_cast<int>(f.qdd.size());
  Linearized a;
  a.value = f.qdd[i];
  a.d_x.resize(2 * n);
  a.d_x << f.d_q.row(i), f.d_qd.row(i);
  a.d_tau = f.d_tau.row(i);
  a.d_m = f.d_m_l[i];
  return a;
}

// Largest scaled infeasibility of a trajectory on the nonlinear discrete model: the dynamics
// defect (rad, and velocity over its scale) and the scaled excess (rows.h) of every constraint row
// the LP carries. Infinite when the discrete model cannot be evaluated (an integrator failure).
double Infeasibility(const Model& model, const PointRows& rows, const ConstraintSet& constraints,
                     const IlpOptions& options, DynamicsData& data, DiscreteDynamics& dynamics,
                     const DiscreteTrajectory& t, const Scales& scales) {
  const int m = t.intervals(), n = model.dof();
  const double p = t.step_s();
  Eigen::VectorXd state(2 * n), next(2 * n), point_qdd(n), q3(n);
  std::vector<Eigen::VectorXd> checks;  // the states at the check points of one interval
  std::string error;
  double worst = 0.0;
  const bool jerk = JerkInLp(constraints, options);
  const bool node_jerk = NodeJerkInLp(constraints, options);
  // At the nodes the joint limits are the LP's variable bounds; at the check points they are rows.
  PointRows::Kinds at_node;
  at_node.torque_speed = constraints.torque_speed;
  at_node.zmp = ZmpInLp(constraints, options);
  at_node.smooth_jerk = SmoothJerkInLp(constraints, options);
  PointRows::Kinds at_check = at_node;
  at_check.joint_limits = constraints.joint_limits;
  auto note = [&](ConstraintKind kind, int joint, Side, double excess, double) {
    worst = std::max(worst, excess / rows.Size(kind, joint));
  };
  ForwardDynamicsJacobians derivatives(n);
  // The rows of `kinds` at state x under torque tau (slope tau_dot), q'' = qdd there.
  auto point = [&](const PointRows::Kinds& kinds, const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                   const Eigen::VectorXd& tau_dot, const Eigen::VectorXd& qdd) {
    if (kinds.smooth_jerk) q3 = SmoothJerkValue(model, data, x, tau, tau_dot, t.m_l, &derivatives);
    rows.Evaluate(kinds, data, x.head(n), x.tail(n), tau, t.m_l, qdd, &q3, note);
  };
  // q'' at the nodes from the right, and at the end from the left (q''(T -)).
  std::vector<Eigen::VectorXd> qdd(m + 1, Eigen::VectorXd(n));
  for (int j = 0; j <= m; ++j) {
    const int interval = std::min(j, m - 1);
    ForwardDynamics(model, data, t.q[j], t.qd[j], t.tau[interval], t.m_l, qdd[j]);
  }
  for (int j = 0; j < m; ++j) {
    state << t.q[j], t.qd[j];
    const std::vector<double> fractions = CheckFractions(options, j);
    if (fractions.empty()) {
      if (!dynamics.Next(state, t.tau[j], t.tau[EndInterval(j, m)], t.m_l, p, &next, &error)) return kInf;
    } else {
      if (!dynamics.NextThrough(state, t.tau[j], t.tau[EndInterval(j, m)], t.m_l, CheckTimes(fractions, p),
                                &checks, &error)) {
        return kInf;
      }
      next = checks.back();
    }
    for (int i = 0; i < n; ++i) {
      worst = std::max(worst, std::abs(t.q[j + 1][i] - next[i]));
      worst = std::max(worst, std::abs(t.qd[j + 1][i] - next[n + i]) / scales.speed[i]);
      if (jerk && (node_jerk || j + 2 <= m)) {
        const double value = node_jerk ? JerkRows::IntervalMean(qdd[j][i], qdd[j + 1][i], p)
                                       : JerkRows::Difference(t.qd[j][i], t.qd[j + 1][i], t.qd[j + 2][i], p);
        note(ConstraintKind::kJerk, i, Side::kUpper, JerkRows::Excess(value, (*constraints.jerk_max_rad_s3)[i]), 0.0);
      }
    }
    const Eigen::VectorXd tau_dot = (t.tau[EndInterval(j, m)] - t.tau[j]) / p;
    point(at_node, state, t.tau[j], tau_dot, qdd[j]);
    for (size_t c = 0; c < fractions.size(); ++c) {
      const Eigen::VectorXd& at = checks[c];
      const Eigen::VectorXd tau = TorqueAt(options, t, j, fractions[c]);
      if (at_check.zmp) ForwardDynamics(model, data, at.head(n), at.tail(n), tau, t.m_l, point_qdd);
      point(at_check, at, tau, tau_dot, point_qdd);
    }
  }
  return worst;
}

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

// Where block b of an LP with `rows` and `cols` lies: from its mark to the next one's (or the end).
struct BlockExtent {
  int first_row, rows, first_col, cols;
};
BlockExtent ExtentOf(const BlockMarks& marks, size_t b, int rows, int cols) {
  const int end_row = b + 1 < marks.size() ? marks[b + 1].first_row : rows;
  const int end_col = b + 1 < marks.size() ? marks[b + 1].first_col : cols;
  return {marks[b].first_row, end_row - marks[b].first_row, marks[b].first_col, end_col - marks[b].first_col};
}

// The optimal basis of an LP on m_coarse intervals, marked by `coarse_marks`, mapped onto the
// same LP on m intervals with `rows` and `cols` marked by `marks`: each entry takes the status of
// the same entry of the coarse grid point that stands for its own (below). Entries without a
// counterpart get a basic logical, a column at its lower bound. `x` receives the coarse primal values mapped the same way, a guess of the fine
// solution. The count of basics is only about right (BalanceBasis).
LpBasis MapBasis(const BlockMarks& coarse_marks, const LpSolution& coarse_solution, int m_coarse,
                 const BlockMarks& marks, int m, int rows, int cols, std::vector<double>* x) {
  const LpBasis& coarse = coarse_solution.basis;
  std::map<std::pair<Block, int>, BlockExtent> coarse_blocks;
  for (size_t b = 0; b < coarse_marks.size(); ++b) {
    coarse_blocks[{coarse_marks[b].block, coarse_marks[b].j}] =
        ExtentOf(coarse_marks, b, static_cast<int>(coarse.rows.size()), static_cast<int>(coarse.columns.size()));
  }
  LpBasis basis;
  basis.rows.assign(rows, BasisStatus::kBasic);
  basis.columns.assign(cols, BasisStatus::kAtLower);
  x->assign(cols, 0.0);
  for (size_t b = 0; b < marks.size(); ++b) {
    const BlockMark& k = marks[b];
    const BlockExtent f = ExtentOf(marks, b, rows, cols);
    // Interval j and node j + 1 (which interval j's dynamics rows reach) go together: interval j
    // to coarse interval j / 2, but the last to the last, whose end state is fixed, and the one
    // before it to a regular one (so coarse interval m_c - 2 serves three fine ones, four for
    // odd m).
    auto interval = [&](int j) { return j == m - 1 ? m_coarse - 1 : std::min(j / 2, m_coarse - 2); };
    const int j = k.node ? (k.j == 0 ? 0 : interval(k.j - 1) + 1) : interval(k.j);
    const auto found = coarse_blocks.find({k.block, j});
    if (found == coarse_blocks.end()) continue;
    const BlockExtent& c = found->second;
    for (int r = 0; r < std::min(f.rows, c.rows); ++r) basis.rows[f.first_row + r] = coarse.rows[c.first_row + r];
    for (int q = 0; q < std::min(f.cols, c.cols); ++q) {
      basis.columns[f.first_col + q] = coarse.columns[c.first_col + q];
      (*x)[f.first_col + q] = coarse_solution.x[c.first_col + q];
    }
  }
  return basis;
}

// [lower, upper] of a variable: its natural bounds intersected with the trust box, never empty.
std::pair<double, double> Box(double natural_lo, double natural_hi, double center, double radius) {
  double lo = std::max(natural_lo, center - radius), hi = std::min(natural_hi, center + radius);
  if (lo > hi) {
    if (center + radius < natural_lo) lo = hi = natural_lo;
    else lo = hi = natural_hi;
  }
  return {lo, hi};
}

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

  IlpResult Run(std::stop_token stop, const IlpProgress& progress);

 private:
  bool Linearize(std::string* error);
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
  // A starting basis for `lp` (this grid's LP, its blocks `marks`) from the optimal basis of the
  // same LP on half as many intervals about a coarse copy of the iterate, itself started the same
  // way: cold, the dual simplex needs a number of pivots that grows with m, each costing about
  // m. Sparse assembly only.
  std::optional<LpBasis> CoarseBasis(double radius, double penalty, const LinearProgram& lp,
                                     const BlockMarks& marks, std::stop_token stop) const;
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

bool IlpSolver::Linearize(std::string* error) {
  const int m = layout_.m, n = layout_.n;
  const double p = x_.step_s();
  const bool zmp = ZmpInLp(constraints_, options_);
  const bool node_jerk = NodeJerkInLp(constraints_, options_);
  const bool interior_zmp = zmp && (options_.interior_checks > 0 || !options_.extra_checks.empty());
  const int accelerations = zmp || node_jerk ? (node_jerk ? m + 1 : m) : 0;
  f_.resize(accelerations, ForwardDynamicsJacobians(n));
  zmp_.resize(zmp ? m : 0);
  transitions_.resize(m);
  interior_.resize(m);
  interior_fractions_.resize(m);
  const bool smooth_jerk = SmoothJerkInLp(constraints_, options_);
  smooth_jerk_.resize(smooth_jerk ? m : 0);
  interior_f_.resize(interior_zmp ? m : 0);
  interior_zmp_.resize(interior_zmp ? m : 0);
  Eigen::VectorXd state(2 * n);
  for (int j = 0; j < m; ++j) {
    state << x_.q[j], x_.qd[j];
    const std::vector<double> fractions = CheckFractions(options_, j);
    if (fractions.empty()) {
      if (!dynamics_->Linearize(state, x_.tau[j], x_.tau[EndInterval(j, m)], x_.m_l, p, &transitions_[j], error)) {
        return false;
      }
      interior_[j].clear();
    } else {
      // One integration through the check points to the interval's end.
      if (!dynamics_->LinearizeThrough(state, x_.tau[j], x_.tau[EndInterval(j, m)], x_.m_l,
                                       CheckTimes(fractions, p), &interior_[j], error)) {
        return false;
      }
      transitions_[j] = interior_[j].back();
      interior_[j].resize(fractions.size());
    }
    interior_fractions_[j] = fractions;
    if (smooth_jerk) {
      // [0]: the node from the right; [c + 1]: check point c.
      const Eigen::VectorXd tau_dot = (x_.tau[EndInterval(j, m)] - x_.tau[j]) / p;
      smooth_jerk_[j].clear();
      smooth_jerk_[j].push_back(LinearizeSmoothJerk(model_, data_, state, x_.tau[j], tau_dot, x_.m_l));
      for (size_t c = 0; c < fractions.size(); ++c) {
        smooth_jerk_[j].push_back(LinearizeSmoothJerk(model_, data_, interior_[j][c].next,
                                                      TorqueAt(options_, x_, j, fractions[c]),
                                                      tau_dot, x_.m_l));
      }
    }
    if (accelerations > 0) {
      ForwardDynamicsDerivatives(model_, data_, x_.q[j], x_.qd[j], x_.tau[j], x_.m_l, &f_[j]);
    }
    if (zmp) ComputeZmpDerivatives(model_, data_, x_.q[j], x_.qd[j], f_[j].qdd, &zmp_[j]);
    if (interior_zmp) {
      interior_f_[j].resize(fractions.size(), ForwardDynamicsJacobians(n));
      interior_zmp_[j].resize(fractions.size());
      for (size_t c = 0; c < fractions.size(); ++c) {
        const Eigen::VectorXd& at = interior_[j][c].next;
        ForwardDynamicsDerivatives(model_, data_, at.head(n), at.tail(n),
                                   TorqueAt(options_, x_, j, fractions[c]), x_.m_l, &interior_f_[j][c]);
        ComputeZmpDerivatives(model_, data_, at.head(n), at.tail(n), interior_f_[j][c].qdd,
                              &interior_zmp_[j][c]);
      }
    }
  }
  if (node_jerk) {
    ForwardDynamicsDerivatives(model_, data_, x_.q[m], x_.qd[m], x_.tau[m - 1], x_.m_l, &f_[m]);
  }
  if (options_.assembly != Assembly::kCondensed) return true;
  // Unroll the linearised model from the fixed initial state (Eq. 24-28):
  //   X(j+1) = A_j X(j) + B_j tau(j) + c_j m_l + d_j,  d_j = next_j - A_j X_bar - B_j tau_bar - c_j m_bar.
  const int cols = 1 + m * n;
  P_.assign(m + 1, Eigen::VectorXd::Zero(2 * n));
  G_.assign(m + 1, Eigen::MatrixXd::Zero(2 * n, cols));
  P_[0] << x_.q[0], x_.qd[0];
  for (int j = 0; j < m; ++j) {
    const LinearTransition& t = transitions_[j];
    state << x_.q[j], x_.qd[j];
    const Eigen::VectorXd d = t.next - t.A * state - t.B * x_.tau[j] - t.c * x_.m_l;
    P_[j + 1] = t.A * P_[j] + d;
    // Only the m_l column and the tau(i < j) blocks are nonzero so far.
    const int used = 1 + j * n;
    G_[j + 1].leftCols(used) = t.A * G_[j].leftCols(used);
    G_[j + 1].col(0) += t.c;
    G_[j + 1].block(0, layout_.Tau(j, 0), 2 * n, n) = t.B;
  }
  return true;
}

LinearProgram IlpSolver::Assemble(double radius, double penalty, BlockMarks* marks,
                                  CurvedRows* curved) const {
  const int m = layout_.m, n = layout_.n;
  const double p = x_.step_s();
  LinearProgram lp;
  lp.maximize = true;
  auto mark = [&](Block block, int j, bool node) {
    if (marks != nullptr) marks->push_back({lp.num_rows(), lp.num_cols(), block, j, node});
  };
  // A primary column: its own bounds [lo, hi] intersected with the trust box about `center`.
  auto add_variable = [&](double lo, double hi, double center, double half_width, double cost) {
    if (curved != nullptr) {
      curved->natural_lower.push_back(lo);
      curved->natural_upper.push_back(hi);
    }
    const auto [a, b] = Box(lo, hi, center, half_width);
    lp.AddColumn(a, b, cost);
  };
  // Columns.
  mark(Block::kMass, 0, false);
  add_variable(0.0, options_.static_bound_kg.value_or(kInf), x_.m_l, radius * scales_.mass, 1.0);
  for (int j = 0; j < m; ++j) {
    mark(Block::kTorques, j, false);
    for (int i = 0; i < n; ++i) add_variable(-kInf, kInf, x_.tau[j][i], radius * scales_.torque[i], 0.0);
  }
  const bool condensed = options_.assembly == Assembly::kCondensed;
  for (int j = 1; j <= m && !condensed; ++j) {
    mark(Block::kStates, j, true);
    for (int i = 0; i < n; ++i) {
      if (j == m) {
        add_variable(x_.q[m][i], x_.q[m][i], x_.q[m][i], 0.0, 0.0);  // the final state is fixed (Eq. 44)
        continue;
      }
      const double lo = constraints_.joint_limits ? model_.q_lower_rad[i] : -kInf;
      const double hi = constraints_.joint_limits ? model_.q_upper_rad[i] : kInf;
      add_variable(lo, hi, x_.q[j][i], radius, 0.0);
    }
    for (int i = 0; i < n; ++i) {
      if (j == m) {
        add_variable(x_.qd[m][i], x_.qd[m][i], x_.qd[m][i], 0.0, 0.0);
        continue;
      }
      add_variable(-kInf, kInf, x_.qd[j][i], radius * scales_.speed[i], 0.0);
    }
  }
  DLCC_DEMAND(lp.num_cols() == (condensed ? 1 + m * n : layout_.size()));

  // A state term coef * state(j, i) (entry k of X(j) = [q; q']): sparse, a column for j >= 1
  // and a constant moved to the right-hand side for the fixed initial node; condensed, the
  // unrolled affine map P + G [m_l; tau].
  auto add_state = [&](int row, int j, int k, double coef, double* rhs) {
    if (j == 0) {
      *rhs -= coef * (k < n ? x_.q[0][k] : x_.qd[0][k - n]);
    } else if (!condensed) {
      lp.Add(row, k < n ? layout_.Q(j, k) : layout_.Qd(j, k - n), coef);
    } else {
      *rhs -= coef * P_[j][k];
      const int used = 1 + j * n;
      for (int c = 0; c < used; ++c) {
        const double g = G_[j](k, c);
        if (g != 0.0) lp.Add(row, c, coef * g);
      }
    }
  };
  auto add_qd = [&](int row, int j, int i, double coef, double* rhs) {
    add_state(row, j, n + i, coef, rhs);
  };
  // Elastic slacks in the row's own scale: every row may be violated at a price, so every LP
  // is feasible and a task that cannot be done shows up as slack that will not go away.
  auto add_slacks = [&](int row, double scale) {
    const int plus = lp.AddColumn(0.0, kInf, -penalty);
    const int minus = lp.AddColumn(0.0, kInf, -penalty);
    lp.Add(row, plus, scale);
    lp.Add(row, minus, -scale);
  };

  if (condensed) {
    mark(Block::kCondensed, 0, false);
    for (int j = 1; j <= m; ++j) {
      for (int k = 0; k < 2 * n; ++k) {
        const int i = k % n;
        const bool speed = k >= n;
        const double center = speed ? x_.qd[j][i] : x_.q[j][i];
        const double scale = speed ? scales_.speed[i] : 1.0;
        if (j == m) {
          // The final state (Eq. 44), elastic like every row.
          const int row = lp.AddRow(0.0, 0.0);
          double rhs = center;
          add_state(row, j, k, 1.0, &rhs);
          lp.row_lower[row] = lp.row_upper[row] = rhs;
          add_slacks(row, scale);
          continue;
        }
        // The trust region on the eliminated states, as rows.
        const int box = lp.AddRow(0.0, 0.0);
        double rhs = 0.0;
        add_state(box, j, k, 1.0, &rhs);
        lp.row_lower[box] = center - radius * scale + rhs;
        lp.row_upper[box] = center + radius * scale + rhs;
        if (curved != nullptr) curved->box_rows.push_back({box, scale});
        if (!speed && constraints_.joint_limits) {
          const int limit = lp.AddRow(0.0, 0.0);
          double r = 0.0;
          add_state(limit, j, k, 1.0, &r);
          lp.row_lower[limit] = model_.q_lower_rad[i] + r;
          lp.row_upper[limit] = model_.q_upper_rad[i] + r;
          add_slacks(limit, 1.0);
        }
      }
    }
  }

  // Linearised dynamics (Eq. 20-23), sparse assembly only, row k of
  //   X(j+1) - A X(j) - B tau(j) - c m_l = next - A X_bar - B tau_bar - c m_bar,
  // velocity rows divided by their speed scale.
  for (int j = 0; j < m && !condensed; ++j) {
    mark(Block::kDynamics, j, false);
    const LinearTransition& t = transitions_[j];
    Eigen::VectorXd state(2 * n);
    state << x_.q[j], x_.qd[j];
    // Under the linear hold the transition also depends on the torque it ramps to, tau(end).
    const int end = EndInterval(j, m);
    const bool ramp = t.B_end.cols() > 0;
    const Eigen::MatrixXd B = ramp && end == j ? Eigen::MatrixXd(t.B + t.B_end) : t.B;
    Eigen::VectorXd constant = t.next - t.A * state - B * x_.tau[j] - t.c * x_.m_l;
    if (ramp && end != j) constant -= t.B_end * x_.tau[end];
    for (int k = 0; k < 2 * n; ++k) {
      const double w = k < n ? 1.0 : 1.0 / scales_.speed[k - n];
      const int row = lp.AddRow(0.0, 0.0);
      double rhs = w * constant[k];
      add_state(row, j + 1, k, w, &rhs);
      for (int l = 0; l < 2 * n; ++l) {
        if (t.A(k, l) != 0.0) add_state(row, j, l, -w * t.A(k, l), &rhs);
      }
      for (int i = 0; i < n; ++i) {
        if (B(k, i) != 0.0) lp.Add(row, layout_.Tau(j, i), -w * B(k, i));
        if (ramp && end != j && t.B_end(k, i) != 0.0) lp.Add(row, layout_.Tau(end, i), -w * t.B_end(k, i));
      }
      if (t.c[k] != 0.0) lp.Add(row, layout_.Mass(), -w * t.c[k]);
      lp.row_lower[row] = lp.row_upper[row] = rhs;
      add_slacks(row, 1.0);
      if (curved != nullptr && k >= n) curved->dynamics.push_back(row);
    }
  }

  // Torque-speed: -k1 <= tau + k2 q' <= k1, exactly linear (Eq. 36-40).
  if (constraints_.torque_speed) {
    for (int j = 0; j < m; ++j) {
      mark(Block::kTorqueSpeed, j, false);
      for (int i = 0; i < n; ++i) {
        const Motor& motor = model_.motors[i];
        const double k1 = motor.stall_torque_Nm, k2 = motor.Slope();
        const int row = lp.AddRow(-k1, k1);
        double rhs = 0.0;
        lp.Add(row, layout_.Tau(j, i), 1.0);
        add_qd(row, j, i, k2, &rhs);
        lp.row_lower[row] += rhs;
        lp.row_upper[row] += rhs;
        add_slacks(row, k1);
      }
    }
  }

  // coef * (a Linearized quantity at a point of interval `interval`) into `row`, its constant into
  // *rhs. The point's state is X(node) itself (through == nullptr) or the state a linearised
  // transition from X(node = interval) reaches, X ~ next + A (X(j) - X_bar) + B (tau(j) -
  // tau_bar) + c (m_l - m_bar): then the row is in X(j), tau(j) and m_l.
  auto add_linearized = [&](int row, int node, int interval, const LinearTransition* through,
                            const Linearized& value, double coef, double* rhs) {
    Eigen::RowVectorXd d_x = value.d_x, d_tau = value.d_tau;
    Eigen::RowVectorXd d_tau_end =
        value.d_tau_end.size() > 0 ? value.d_tau_end : Eigen::RowVectorXd::Zero(n);
    double d_m = value.d_m;
    if (through != nullptr) {
      d_x = value.d_x * through->A;
      d_tau += value.d_x * through->B;
      if (through->B_end.cols() > 0) d_tau_end += value.d_x * through->B_end;
      d_m += value.d_x.dot(through->c);
    }
    const int end = EndInterval(interval, m);
    if (end == interval) {
      d_tau += d_tau_end;  // the last interval holds its torque
      d_tau_end.setZero();
    }
    Eigen::VectorXd x_bar(2 * n);
    x_bar << x_.q[node], x_.qd[node];
    *rhs -= coef * (value.value - d_x.dot(x_bar) - d_tau.dot(x_.tau[interval]) -
                    d_tau_end.dot(x_.tau[end]) - d_m * x_.m_l);
    for (int k = 0; k < 2 * n; ++k) {
      if (d_x[k] != 0.0) add_state(row, node, k, coef * d_x[k], rhs);
    }
    for (int i = 0; i < n; ++i) {
      if (d_tau[i] != 0.0) lp.Add(row, layout_.Tau(interval, i), coef * d_tau[i]);
      if (d_tau_end[i] != 0.0) lp.Add(row, layout_.Tau(end, i), coef * d_tau_end[i]);
    }
    if (d_m != 0.0) lp.Add(row, layout_.Mass(), coef * d_m);
  };
  // A row lo <= value <= hi, elastic in `scale`.
  auto add_bounded = [&](int node, int interval, const LinearTransition* through,
                         const Linearized& value, double lo, double hi, double scale) {
    const int row = lp.AddRow(lo, hi);
    double rhs = 0.0;
    add_linearized(row, node, interval, through, value, 1.0, &rhs);
    lp.row_lower[row] += rhs;
    lp.row_upper[row] += rhs;
    add_slacks(row, scale);
  };
  const bool linear = options_.transition.linear();
  // State entry k at a point, as a Linearized quantity.
  auto state_entry = [&](const Eigen::VectorXd& state_bar, int k) {
    Linearized v;
    v.value = state_bar[k];
    v.d_x = Eigen::RowVectorXd::Unit(2 * n, k);
    v.d_tau = Eigen::RowVectorXd::Zero(n);
    return v;
  };

  // The same limits inside the intervals and at their ends (where tau(j) still acts with the
  // next node's speed), at the state of each check point theta = 1/K, 2/K, ..., 1; with ZMP rows,
  // the ZMP there too (q'' = f under tau(j)).
  for (int j = 0; j < m; ++j) {
    mark(Block::kInterior, j, false);
    for (size_t c = 0; c < interior_[j].size(); ++c) {
      const LinearTransition& t = interior_[j][c];
      const double theta = interior_fractions_[j][c];
      for (int i = 0; i < n; ++i) {
        if (constraints_.torque_speed) {
          const Motor& motor = model_.motors[i];
          const double k1 = motor.stall_torque_Nm;
          Linearized load = TorqueSpeedRows::LinearizeLoad(motor, i, n, TorqueAt(options_, x_, j, theta)[i],
                                                           t.next[n + i]);
          load.SplitTorque(linear, theta);
          add_bounded(j, j, &t, load, -k1, k1, k1);
        }
        if (constraints_.joint_limits) {
          add_bounded(j, j, &t, state_entry(t.next, i), model_.q_lower_rad[i], model_.q_upper_rad[i], 1.0);
        }
      }
      if (!interior_zmp_.empty()) {
        for (int side = 0; side < 2; ++side) {
          Linearized g;
          rows_.zmp().Linearize(interior_zmp_[j][c], interior_f_[j][c], x_.m_l, side, &g);
          g.SplitTorque(linear, theta);
          add_bounded(j, j, &t, g, -kInf, 0.0, rows_.zmp().Size());
        }
      }
    }
  }

  // The smooth q''' under the linear hold, |q'''| <= limit, at each node and check point: in the
  // point's state, the torque there ((1 - theta) tau(j) + theta tau(j + 1)) and its slope
  // tau' = (tau(j + 1) - tau(j)) / h.
  for (int j = 0; j < static_cast<int>(smooth_jerk_.size()); ++j) {
    mark(Block::kSmoothJerk, j, false);
    for (size_t c = 0; c < smooth_jerk_[j].size(); ++c) {
      const SmoothJerk& jerk = smooth_jerk_[j][c];
      const double theta = c == 0 ? 0.0 : interior_fractions_[j][c - 1];
      const LinearTransition* through = c == 0 ? nullptr : &interior_[j][c - 1];
      for (int i = 0; i < n; ++i) {
        Linearized v;
        v.value = jerk.value[i];
        v.d_x = jerk.d_x.row(i);
        v.d_tau = jerk.d_tau.row(i);
        v.d_m = jerk.d_m[i];
        v.SplitTorque(true, theta);
        v.d_tau -= jerk.d_tau_dot.row(i) / p;
        v.d_tau_end += jerk.d_tau_dot.row(i) / p;
        const double limit = (*constraints_.jerk_max_rad_s3)[i];
        add_bounded(j, j, through, v, -limit, limit, limit);
      }
    }
  }

  // ZMP (Eq. 32) at the nodes, undivided over the weight at rest (ZmpRows), linearised with
  // q'' = f linearised too.
  if (ZmpInLp(constraints_, options_)) {
    const ZmpRows& zmp = rows_.zmp();
    Linearized g;
    for (int j = 0; j < m; ++j) {
      mark(Block::kZmp, j, false);
      for (int side = 0; side < 2; ++side) {
        if (curved != nullptr) curved->zmp.push_back(lp.num_rows());
        zmp.Linearize(zmp_[j], f_[j], x_.m_l, side, &g);
        add_bounded(j, j, nullptr, g, -kInf, 0.0, zmp.Size());
      }
    }
    // The final node is at rest: the ZMP there is the COM, affine in m_l alone, a + m_l b <= 0.
    mark(Block::kZmpAtRest, 0, false);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
    const ZmpTerms rest = ComputeZmp(model_, data_, x_.q[m], zero, zero);
    for (int side = 0; side < 2; ++side) {
      const std::array<double, 2> affine = ZmpRows::AffineInPayload(*model_.support, rest, side);
      const int row = lp.AddRow(-kInf, -affine[0] / zmp.weight());
      lp.Add(row, layout_.Mass(), affine[1] / zmp.weight());
      add_slacks(row, zmp.Size());
    }
  }

  // Jerk (Eq. 33); which rows: NodeJerkInLp.
  if (NodeJerkInLp(constraints_, options_)) {
    for (int j = 0; j < m; ++j) {
      mark(Block::kNodeJerk, j, false);
      const int next_interval = std::min(j + 1, m - 1);  // at the last node: q''(T -)
      for (int i = 0; i < n; ++i) {
        const double limit = (*constraints_.jerk_max_rad_s3)[i];
        const int row = lp.AddRow(-limit, limit);
        double rhs = 0.0;
        add_linearized(row, j + 1, next_interval, nullptr, Acceleration(f_[j + 1], i), 1.0 / p, &rhs);
        add_linearized(row, j, j, nullptr, Acceleration(f_[j], i), -1.0 / p, &rhs);
        lp.row_lower[row] += rhs;
        lp.row_upper[row] += rhs;
        add_slacks(row, limit);
      }
    }
  } else if (JerkInLp(constraints_, options_)) {
    for (int j = 0; j + 2 <= m; ++j) {
      mark(Block::kDifferenceJerk, j, false);
      for (int i = 0; i < n; ++i) {
        const double limit = (*constraints_.jerk_max_rad_s3)[i];
        const int row = lp.AddRow(-limit, limit);
        double rhs = 0.0;
        const double c = 1.0 / (p * p);
        add_qd(row, j + 2, i, c, &rhs);
        add_qd(row, j + 1, i, -2.0 * c, &rhs);
        add_qd(row, j, i, c, &rhs);
        lp.row_lower[row] += rhs;
        lp.row_upper[row] += rhs;
        add_slacks(row, limit);
      }
    }
  }
  return lp;
}

std::optional<LpBasis> IlpSolver::CoarseBasis(double radius, double penalty,
                                              const LinearProgram& fine, const BlockMarks& marks,
                                              std::stop_token stop) const {
  const int m = layout_.m;
  if (!CoarseStartApplies() || stop.stop_requested()) return std::nullopt;
  // Every other node of the iterate, the mean torque of the fine intervals in each coarse one.
  const int m_coarse = m / 2;
  DiscreteTrajectory coarse;
  coarse.duration_s = x_.duration_s;
  coarse.m_l = x_.m_l;
  for (int k = 0; k <= m_coarse; ++k) {
    const int j = k == m_coarse ? m : 2 * k;
    coarse.q.push_back(x_.q[j]);
    coarse.qd.push_back(x_.qd[j]);
    if (k == m_coarse) break;
    const int end = k + 1 == m_coarse ? m : j + 2;
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(layout_.n);
    for (int i = j; i < end; ++i) tau += x_.tau[i];
    coarse.tau.push_back(tau / (end - j));
  }
  IlpOptions options = options_;
  options.extra_checks.clear();  // they are per fine interval
  IlpSolver solver(model_, constraints_, options, coarse);
  solver.scales_ = scales_;
  std::string error;
  if (!solver.Linearize(&error)) return std::nullopt;
  BlockMarks coarse_marks;
  const LinearProgram lp = solver.Assemble(radius, penalty, &coarse_marks);
  const std::optional<LpBasis> start = solver.CoarseBasis(radius, penalty, lp, coarse_marks, stop);
  const LpSolution solution = solver.lp_->Solve(lp, start ? &*start : nullptr);
  if (solution.status != LpStatus::kOptimal || !solution.basis.Fits(lp)) return std::nullopt;
  std::vector<double> x;
  LpBasis basis = MapBasis(coarse_marks, solution, m_coarse, marks, m, fine.num_rows(), fine.num_cols(), &x);
  BalanceBasis(fine, x, &basis);
  return basis;
}

std::vector<double> IlpSolver::PrimaryValues() const {
  const int m = layout_.m, n = layout_.n;
  std::vector<double> x(layout_.size());
  x[layout_.Mass()] = x_.m_l;
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) x[layout_.Tau(j, i)] = x_.tau[j][i];
  }
  for (int j = 1; j <= m; ++j) {
    for (int i = 0; i < n; ++i) {
      x[layout_.Q(j, i)] = x_.q[j][i];
      x[layout_.Qd(j, i)] = x_.qd[j][i];
    }
  }
  return x;
}

std::vector<double> IlpSolver::PrimaryScales() const {
  const int m = layout_.m, n = layout_.n;
  std::vector<double> scale(layout_.size(), 1.0);
  scale[layout_.Mass()] = scales_.mass;
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) scale[layout_.Tau(j, i)] = scales_.torque[i];
  }
  for (int j = 1; j <= m; ++j) {
    for (int i = 0; i < n; ++i) scale[layout_.Qd(j, i)] = scales_.speed[i];
  }
  return scale;
}

Eigen::SparseMatrix<double> IlpSolver::Curvature(const LpSolution& solution, const CurvedRows& rows) const {
  const int m = layout_.m, n = layout_.n, dim = 3 * n + 1;
  const double p = x_.step_s();
  const bool zmp = !rows.zmp.empty();
  ForwardDynamicsJacobians f(n);
  ZmpDerivatives z;
  Linearized row;
  std::vector<Eigen::Triplet<double>> entries;
  for (int j = 0; j < m; ++j) {
    // Velocity row i of interval j is w_i (q'_i(j+1) - q'_i(j) - p f_i(z)), w_i = 1 / speed scale:
    // its curvature is -y w_i p Hess f_i. A ZMP row is g(z) / W, W the weight at rest (ZmpSide),
    // so its curvature is y Hess g / W.
    Eigen::VectorXd weight(n);
    for (int i = 0; i < n; ++i) weight[i] = solution.row_duals[rows.dynamics[j * n + i]] * p / scales_.speed[i];
    const double zmp_dual[2] = {zmp ? solution.row_duals[rows.zmp[2 * j]] : 0.0,
                                zmp ? solution.row_duals[rows.zmp[2 * j + 1]] : 0.0};
    const bool zmp_curved = zmp_dual[0] != 0.0 || zmp_dual[1] != 0.0;
    if (weight.isZero(0.0) && !zmp_curved) continue;
    // The gradient of sum_r y_r g_r in z = (q(j), q'(j), tau(j), m_l).
    auto gradient = [&](const Eigen::VectorXd& at) {
      const Eigen::VectorXd q = at.head(n), qd = at.segment(n, n), tau = at.segment(2 * n, n);
      const double mass = at[3 * n];
      ForwardDynamicsDerivatives(model_, data_, q, qd, tau, mass, &f);
      Eigen::VectorXd g(dim);
      g.head(n) = -(f.d_q.transpose() * weight);
      g.segment(n, n) = -(f.d_qd.transpose() * weight);
      g.segment(2 * n, n) = -(f.d_tau.transpose() * weight);
      g[3 * n] = -f.d_m_l.dot(weight);
      if (zmp_curved) {
        ComputeZmpDerivatives(model_, data_, q, qd, f.qdd, &z);
        for (int side = 0; side < 2; ++side) {
          rows_.zmp().Linearize(z, f, mass, side, &row);  // grad g / W
          const double y = zmp_dual[side];
          g.head(2 * n) += y * row.d_x.transpose();
          g.segment(2 * n, n) += y * row.d_tau.transpose();
          g[3 * n] += y * row.d_m;
        }
      }
      return g;
    };
    Eigen::VectorXd at(dim);
    at << x_.q[j], x_.qd[j], x_.tau[j], x_.m_l;
    Eigen::MatrixXd hessian(dim, dim);
    for (int k = 0; k < dim; ++k) {
      const double h = 1e-5 * std::max(1.0, std::abs(at[k]));
      Eigen::VectorXd plus = at, minus = at;
      plus[k] += h;
      minus[k] -= h;
      hessian.col(k) = (gradient(plus) - gradient(minus)) / (2.0 * h);
    }
    hessian = (0.5 * (hessian + hessian.transpose())).eval();
    // The LP column of entry k of z; node 0's state is fixed (-1).
    auto column = [&](int k) {
      if (k < n) return j == 0 ? -1 : layout_.Q(j, k);
      if (k < 2 * n) return j == 0 ? -1 : layout_.Qd(j, k - n);
      if (k < 3 * n) return layout_.Tau(j, k - 2 * n);
      return layout_.Mass();
    };
    for (int a = 0; a < dim; ++a) {
      for (int b = 0; b < dim; ++b) {
        if (hessian(a, b) != 0.0 && column(a) >= 0 && column(b) >= 0) {
          entries.emplace_back(column(a), column(b), hessian(a, b));
        }
      }
    }
  }
  Eigen::SparseMatrix<double> w(layout_.size(), layout_.size());
  w.setFromTriplets(entries.begin(), entries.end());
  return w;
}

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

DiscreteTrajectory IlpSolver::Extract(const std::vector<double>& x) const {
  DiscreteTrajectory t = x_;
  const int m = layout_.m, n = layout_.n;
  t.m_l = x[layout_.Mass()];
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) t.tau[j][i] = x[layout_.Tau(j, i)];
  }
  if (options_.assembly == Assembly::kCondensed) {
    const Eigen::Map<const Eigen::VectorXd> decision(x.data(), 1 + m * n);
    for (int j = 1; j <= m; ++j) {
      const Eigen::VectorXd state = P_[j] + G_[j] * decision;
      t.q[j] = state.head(n);
      t.qd[j] = state.tail(n);
    }
    return t;
  }
  for (int j = 1; j <= m; ++j) {
    for (int i = 0; i < n; ++i) {
      t.q[j][i] = x[layout_.Q(j, i)];
      t.qd[j][i] = x[layout_.Qd(j, i)];
    }
  }
  return t;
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

IlpResult IlpSolver::Run(std::stop_token stop, const IlpProgress& progress) {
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
  for (int iteration = 1;; ++iteration) {
    if (stop.stop_requested()) {
      result.status = IlpStatus::kCancelled;
      result.stopped_by = "cancelled";
      break;
    }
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
      result.explanation = "The discrete model could not be evaluated: " + error + ".";
      break;
    }
    // An LP starts from the last one's basis. The first (or the first after a failed one) has
    // none and starts from a coarser grid's basis (CoarseBasis). The same for later LPs, whose
    // iterate the last LP may have moved far, was tried: on the 6-joint arm it needed about as many
    // pivots as the last basis, since a coarse copy of a (chattering) LP optimum is a different
    // problem, not a smaller one.
    const bool coarse_start = !lp_has_basis && CoarseStartApplies();
    BlockMarks marks;
    CurvedRows curved;
    const LinearProgram lp = Assemble(radius, penalty, coarse_start ? &marks : nullptr, &curved);
    const std::optional<LpBasis> start =
        coarse_start ? CoarseBasis(radius, penalty, lp, marks, stop) : std::nullopt;
    LpSolution solution = lp_->Solve(lp, start ? &*start : nullptr);
    // A mapped basis is only a guess: should CLP fail from it (numerically, say), the LP is
    // solved again cold before the ILP counts it as failed.
    if (start && solution.status != LpStatus::kOptimal) solution = lp_->Solve(lp, nullptr);
    lp_has_basis = solution.status == LpStatus::kOptimal;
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
    if (SecondOrderApplies() && record.kkt_residual > 0.0) {
      const WorkingSet* w = working_set();
      qp.curvature = Curvature(solution, curved);  // read by Step() only
      const QpStep step = w->Step();
      record.qp_status = step.ok ? "solved" : step.why;
      if (step.ok) {
        std::vector<double> x = solution.x;
        std::copy(step.x.begin(), step.x.end(), x.begin());
        if (std::optional<Candidate> taken = take_or_correct(x, evaluate(x, false))) {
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
      text << "No trajectory satisfies the constraints in " << x_.duration_s
           << " s on this grid: the dynamics cannot be closed (scaled defect " << defect
           << " after " << result.iterations << " LPs).";
      if (!result.worst_constraint.empty()) {
        text << " The least violation reached leaves " << result.worst_constraint << " violated by "
             << result.max_violation << ".";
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
      if (!result.explanation.empty()) text << " " << result.explanation;
      break;
  }
  result.explanation = text.str();
  return result;
}

}  // namespace

bool IlpOptions::IsValid(std::string* why) const {
  auto fail = [why](const char* message) {
    if (why != nullptr) *why = message;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(tolerance > 0.0)) return fail("tolerance must be > 0");
  if (!(kkt_tolerance > 0.0)) return fail("kkt_tolerance must be > 0");
  if (!(time_limit_s > 0.0)) return fail("time_limit_s must be > 0");
  if (!(initial_trust_radius > 0.0)) return fail("initial_trust_radius must be > 0");
  if (!(elastic_penalty > 0.0)) return fail("elastic_penalty must be > 0");
  if (interior_checks < 0 || interior_checks > 100) return fail("interior_checks must be 0 to 100");
  if ((interior_checks > 0 || !extra_checks.empty()) &&
      discrete_model != DiscreteModel::kContinuous) {
    return fail("interior_checks and extra_checks need the continuous discrete model");
  }
  if (transition.linear() &&
      (discrete_model != DiscreteModel::kContinuous || assembly != Assembly::kSparse)) {
    return fail("the linear hold needs the continuous discrete model and the sparse assembly");
  }
  for (const std::vector<double>& fractions : extra_checks) {
    for (double f : fractions) {
      if (!(f > 0.0 && f < 1.0)) return fail("extra_checks must be fractions in (0, 1)");
    }
  }
  return true;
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

std::vector<Eigen::VectorXd> NodeAccelerations(const Model& model, const DiscreteTrajectory& t) {
  DynamicsData data(model);
  std::vector<Eigen::VectorXd> qdd(t.intervals(), Eigen::VectorXd(model.dof()));
  for (int j = 0; j < t.intervals(); ++j) {
    ForwardDynamics(model, data, t.q[j], t.qd[j], t.tau[j], t.m_l, qdd[j]);
  }
  return qdd;
}

std::vector<Eigen::VectorXd> IntervalJerks(const Model& model, const DiscreteTrajectory& t) {
  const int m = t.intervals();
  std::vector<Eigen::VectorXd> qdd = NodeAccelerations(model, t);
  DynamicsData data(model);
  Eigen::VectorXd end(model.dof());
  ForwardDynamics(model, data, t.q[m], t.qd[m], t.tau[m - 1], t.m_l, end);
  qdd.push_back(end);
  std::vector<Eigen::VectorXd> jerk;
  for (int j = 0; j < m; ++j) jerk.push_back((qdd[j + 1] - qdd[j]) / t.step_s());
  return jerk;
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
    for (int i = 0; i < n; ++i) {
      check.defect = std::max(check.defect, std::abs(t.qd[j + 1][i] - t.qd[j][i] - p * qdd[j][i]));
      check.defect = std::max(check.defect, std::abs(t.q[j + 1][i] - t.q[j][i] - p * t.qd[j][i]));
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
                   const IlpProgress& progress) {
  DLCC_DEMAND(start.intervals() >= 2);
  DLCC_DEMAND(static_cast<int>(start.q.size()) == start.intervals() + 1);
  DLCC_DEMAND(!constraints.zmp || model.support.has_value());
  if (std::string why; !options.IsValid(&why)) {
    IlpResult result;
    result.status = IlpStatus::kLpFailure;
    result.stopped_by = "invalid_options";
    result.explanation = "Invalid ILP options: " + why + ".";
    result.trajectory = start;
    return result;
  }
  if (!options.static_bound_kg && !constraints.torque_speed && !constraints.zmp) {
    // No row depends on m_l and the torques are free: every payload moves along any trajectory
    // that is feasible at all. Find one with the payload held at the start's, then say so.
    IlpOptions held = options;
    held.static_bound_kg = std::max(0.0, start.m_l);
    IlpSolver solver(model, constraints, held, start);
    IlpResult result = solver.Run(stop, progress);
    if (result.status != IlpStatus::kConverged) return result;
    result.status = IlpStatus::kUnbounded;
    result.stopped_by = "unbounded";
    std::ostringstream text;
    text << "Unbounded: a feasible trajectory exists (found after " << result.iterations
         << " LPs), and no constraint depends on the payload. Nothing in this problem limits it: the "
            "static bound (Eq. 34) is off, and without torque-speed or ZMP rows the torques are free.";
    result.explanation = text.str();
    return result;
  }
  IlpSolver solver(model, constraints, options, start);
  return solver.Run(stop, progress);
}

}  // namespace dlcc::engine

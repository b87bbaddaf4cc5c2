#include "engine/ilp/ilp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/dynamics/dynamics.h"
#include "engine/ilp/discrete_dynamics.h"
#include "engine/util/demand.h"

namespace dlcc::engine {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kFilterGamma = 1e-5;
constexpr double kMaxTrustRadius = 10.0;
constexpr double kMinTrustRadius = 1e-12;
constexpr double kMaxPenalty = 1e10;
constexpr double kMaxSpeedScale_rad_s = 10.0;

// Column layout of the sparse LP.
struct Layout {
  int n = 0, m = 0;
  int Mass() const { return 0; }
  int Tau(int j, int i) const { return 1 + j * n + i; }                   // j in [0, m)
  int Q(int j, int i) const { return 1 + m * n + (j - 1) * 2 * n + i; }   // j in [1, m]
  int Qd(int j, int i) const { return Q(j, i) + n; }
  int primary() const { return 1 + 3 * m * n; }
};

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

// Largest scaled infeasibility of a trajectory on the nonlinear Euler model: the dynamics
// defect (rad, and velocity over its scale) and the violation of every constraint row the LP
// carries (torque over the stall torque, ZMP over the foot length, jerk over its limit).
// Infinite when the discrete model cannot be evaluated (an integrator failure).
double Infeasibility(const Model& model, const ConstraintSet& constraints,
                     const IlpOptions& options, DynamicsData& data, DiscreteDynamics& dynamics,
                     const DiscreteTrajectory& t, const Scales& scales) {
  const int m = t.intervals(), n = model.dof();
  const double p = t.step_s();
  Eigen::VectorXd f(n), state(2 * n), next(2 * n);
  std::string error;
  double worst = 0.0;
  const bool zmp = constraints.zmp && options.zmp_mode == RowMode::kInLp;
  const bool jerk = constraints.jerk_max_rad_s3 && options.jerk_mode == RowMode::kInLp;
  for (int j = 0; j < m; ++j) {
    state << t.q[j], t.qd[j];
    if (!dynamics.Next(state, t.tau[j], t.m_l, p, &next, &error)) return kInf;
    ForwardDynamics(model, data, t.q[j], t.qd[j], t.tau[j], t.m_l, f);
    for (int i = 0; i < n; ++i) {
      worst = std::max(worst, std::abs(t.q[j + 1][i] - next[i]));
      worst = std::max(worst, std::abs(t.qd[j + 1][i] - next[n + i]) / scales.speed[i]);
      if (constraints.torque_speed) {
        const Motor& motor = model.motors[i];
        const double load = t.tau[j][i] + motor.Slope() * t.qd[j][i];
        worst = std::max(worst, (std::abs(load) - motor.stall_torque_Nm) / motor.stall_torque_Nm);
      }
      if (jerk && j + 2 <= m) {
        const double limit = (*constraints.jerk_max_rad_s3)[i];
        const double value = (t.qd[j + 2][i] - 2.0 * t.qd[j + 1][i] + t.qd[j][i]) / (p * p);
        worst = std::max(worst, (std::abs(value) - limit) / limit);
      }
    }
    Eigen::VectorXd end = next;  // X(j + 1) under tau(j), from above
    for (int c = 1; c <= options.interior_checks; ++c) {
      if (c == options.interior_checks) {
        next = end;
      } else if (!dynamics.Next(state, t.tau[j], t.m_l, p * c / options.interior_checks, &next, &error)) {
        return kInf;
      }
      for (int i = 0; i < n; ++i) {
        if (constraints.torque_speed) {
          const Motor& motor = model.motors[i];
          const double load = t.tau[j][i] + motor.Slope() * next[n + i];
          worst = std::max(worst, (std::abs(load) - motor.stall_torque_Nm) / motor.stall_torque_Nm);
        }
        if (constraints.joint_limits) {
          worst = std::max(worst, next[i] - model.q_upper_rad[i]);
          worst = std::max(worst, model.q_lower_rad[i] - next[i]);
        }
      }
    }
    if (zmp) {
      const double x = ComputeZmp(model, data, t.q[j], t.qd[j], f).X(t.m_l);
      const double foot = model.support->toe_m + model.support->heel_m;
      worst = std::max(worst, (x - model.support->UpperX()) / foot);
      worst = std::max(worst, (model.support->LowerX() - x) / foot);
    }
  }
  return worst;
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

class IlpSolver {
 public:
  IlpSolver(const Model& model, const ConstraintSet& constraints, const IlpOptions& options,
            const DiscreteTrajectory& start)
      : model_(model),
        constraints_(constraints),
        options_(options),
        data_(model),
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
  LinearProgram Assemble(double radius, double penalty) const;
  DiscreteTrajectory Extract(const std::vector<double>& x) const;
  double Step(const DiscreteTrajectory& a, const DiscreteTrajectory& b) const;
  bool Acceptable(double defect, double m_l, double current_defect, double current_m_l) const;

  const Model& model_;
  const ConstraintSet& constraints_;
  const IlpOptions& options_;
  mutable DynamicsData data_;  // scratch; Assemble() evaluates the rest ZMP with it
  std::unique_ptr<LpSolver> lp_;
  std::unique_ptr<DiscreteDynamics> dynamics_;
  Layout layout_;
  Scales scales_;
  DiscreteTrajectory x_;  // current iterate
  std::vector<LinearTransition> transitions_;
  // interior_[j][c]: the state at the c-th interior check point of interval j, linearised.
  std::vector<std::vector<LinearTransition>> interior_;
  std::vector<ForwardDynamicsJacobians> f_;  // ZMP rows only
  std::vector<ZmpDerivatives> zmp_;
  // Condensed assembly: X(j) = P_[j] + G_[j] [m_l; tau(0..m-1)] (Eq. 24-28), j = 0..m.
  std::vector<Eigen::VectorXd> P_;
  std::vector<Eigen::MatrixXd> G_;
  std::vector<std::pair<double, double>> filter_;  // accepted (defect, m_l)
};

bool IlpSolver::Linearize(std::string* error) {
  const int m = layout_.m, n = layout_.n;
  const double p = x_.step_s();
  const bool zmp = constraints_.zmp && options_.zmp_mode == RowMode::kInLp;
  if (zmp) {
    // The ZMP rows need q'' = f at the nodes and its derivatives, whatever the discrete model.
    f_.resize(m, ForwardDynamicsJacobians(n));
    zmp_.resize(m);
  }
  transitions_.resize(m);
  Eigen::VectorXd state(2 * n);
  for (int j = 0; j < m; ++j) {
    state << x_.q[j], x_.qd[j];
    if (!dynamics_->Linearize(state, x_.tau[j], x_.m_l, p, &transitions_[j], error)) return false;
    interior_.resize(m);
    interior_[j].resize(options_.interior_checks);
    for (int c = 0; c < options_.interior_checks; ++c) {
      if (c + 1 == options_.interior_checks) {
        interior_[j][c] = transitions_[j];  // the interval's end: its transition, already known
        continue;
      }
      const double at = p * (c + 1) / options_.interior_checks;
      if (!dynamics_->Linearize(state, x_.tau[j], x_.m_l, at, &interior_[j][c], error)) return false;
    }
    if (zmp) {
      ForwardDynamicsDerivatives(model_, data_, x_.q[j], x_.qd[j], x_.tau[j], x_.m_l, &f_[j]);
      ComputeZmpDerivatives(model_, data_, x_.q[j], x_.qd[j], f_[j].qdd, &zmp_[j]);
    }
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

LinearProgram IlpSolver::Assemble(double radius, double penalty) const {
  const int m = layout_.m, n = layout_.n;
  const double p = x_.step_s();
  LinearProgram lp;
  lp.maximize = true;
  // Columns.
  {
    const double upper = options_.static_bound_kg.value_or(kInf);
    const auto [lo, hi] = Box(0.0, upper, x_.m_l, radius * scales_.mass);
    lp.AddColumn(lo, hi, 1.0);
  }
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) {
      const auto [lo, hi] = Box(-kInf, kInf, x_.tau[j][i], radius * scales_.torque[i]);
      lp.AddColumn(lo, hi, 0.0);
    }
  }
  const bool condensed = options_.assembly == Assembly::kCondensed;
  for (int j = 1; j <= m && !condensed; ++j) {
    for (int i = 0; i < n; ++i) {
      if (j == m) {
        lp.AddColumn(x_.q[m][i], x_.q[m][i], 0.0);  // the final state is fixed (Eq. 44)
        continue;
      }
      const double lo = constraints_.joint_limits ? model_.q_lower_rad[i] : -kInf;
      const double hi = constraints_.joint_limits ? model_.q_upper_rad[i] : kInf;
      const auto [a, b] = Box(lo, hi, x_.q[j][i], radius);
      lp.AddColumn(a, b, 0.0);
    }
    for (int i = 0; i < n; ++i) {
      if (j == m) {
        lp.AddColumn(x_.qd[m][i], x_.qd[m][i], 0.0);
        continue;
      }
      const auto [a, b] = Box(-kInf, kInf, x_.qd[j][i], radius * scales_.speed[i]);
      lp.AddColumn(a, b, 0.0);
    }
  }
  DLCC_DEMAND(lp.num_cols() == (condensed ? 1 + m * n : layout_.primary()));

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
  auto add_q = [&](int row, int j, int i, double coef, double* rhs) { add_state(row, j, i, coef, rhs); };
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
    const LinearTransition& t = transitions_[j];
    Eigen::VectorXd state(2 * n);
    state << x_.q[j], x_.qd[j];
    const Eigen::VectorXd constant = t.next - t.A * state - t.B * x_.tau[j] - t.c * x_.m_l;
    for (int k = 0; k < 2 * n; ++k) {
      const double w = k < n ? 1.0 : 1.0 / scales_.speed[k - n];
      const int row = lp.AddRow(0.0, 0.0);
      double rhs = w * constant[k];
      add_state(row, j + 1, k, w, &rhs);
      for (int l = 0; l < 2 * n; ++l) {
        if (t.A(k, l) != 0.0) add_state(row, j, l, -w * t.A(k, l), &rhs);
      }
      for (int i = 0; i < n; ++i) {
        if (t.B(k, i) != 0.0) lp.Add(row, layout_.Tau(j, i), -w * t.B(k, i));
      }
      if (t.c[k] != 0.0) lp.Add(row, layout_.Mass(), -w * t.c[k]);
      lp.row_lower[row] = lp.row_upper[row] = rhs;
      add_slacks(row, 1.0);
    }
  }

  // Torque-speed: -k1 <= tau + k2 q' <= k1, exactly linear (Eq. 36-40).
  if (constraints_.torque_speed) {
    for (int j = 0; j < m; ++j) {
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

  // The same limits inside the intervals and at their ends (where tau(j) still acts with the
  // next node's speed), at the state X(j + theta) ~ next + A (X(j) - X_bar) + B (tau(j) -
  // tau_bar) + c (m_l - m_bar) of each check point theta = 1/K, 2/K, ..., 1: rows in X(j),
  // tau(j) and m_l.
  for (int j = 0; j < m && options_.interior_checks > 0; ++j) {
    Eigen::VectorXd state(2 * n);
    state << x_.q[j], x_.qd[j];
    for (const LinearTransition& t : interior_[j]) {
      const Eigen::VectorXd constant = t.next - t.A * state - t.B * x_.tau[j] - t.c * x_.m_l;
      // coef * (entry k of the interior state) into `row`; its constant into *rhs.
      auto add_interior = [&](int row, int k, double coef, double* rhs) {
        *rhs -= coef * constant[k];
        for (int l = 0; l < 2 * n; ++l) {
          if (t.A(k, l) != 0.0) add_state(row, j, l, coef * t.A(k, l), rhs);
        }
        for (int r = 0; r < n; ++r) {
          if (t.B(k, r) != 0.0) lp.Add(row, layout_.Tau(j, r), coef * t.B(k, r));
        }
        if (t.c[k] != 0.0) lp.Add(row, layout_.Mass(), coef * t.c[k]);
      };
      for (int i = 0; i < n; ++i) {
        if (constraints_.torque_speed) {
          const Motor& motor = model_.motors[i];
          const double k1 = motor.stall_torque_Nm, k2 = motor.Slope();
          const int row = lp.AddRow(-k1, k1);
          double rhs = 0.0;
          lp.Add(row, layout_.Tau(j, i), 1.0);
          add_interior(row, n + i, k2, &rhs);
          lp.row_lower[row] += rhs;
          lp.row_upper[row] += rhs;
          add_slacks(row, k1);
        }
        if (constraints_.joint_limits) {
          const int row = lp.AddRow(model_.q_lower_rad[i], model_.q_upper_rad[i]);
          double rhs = 0.0;
          add_interior(row, i, 1.0, &rhs);
          lp.row_lower[row] += rhs;
          lp.row_upper[row] += rhs;
          add_slacks(row, 1.0);
        }
      }
    }
  }

  // ZMP (Eq. 32), linearised with q'' = f linearised too; rows divided by the denominator.
  if (constraints_.zmp && options_.zmp_mode == RowMode::kInLp) {
    const double toe = model_.support->UpperX(), heel = model_.support->LowerX();
    const double foot = model_.support->toe_m + model_.support->heel_m;
    for (int j = 0; j < m; ++j) {
      const ZmpDerivatives& z = zmp_[j];
      const ForwardDynamicsJacobians& f = f_[j];
      const double mb = x_.m_l;
      const double D = z.value.denominator_0 + mb * z.value.denominator_p;
      for (int side = 0; side < 2; ++side) {
        // Upper: N - toe D <= 0. Lower: heel D - N <= 0.
        const double sign = side == 0 ? 1.0 : -1.0;
        const double bound = side == 0 ? toe : heel;
        const double g = sign * (z.value.numerator_0 + mb * z.value.numerator_p - bound * D);
        const Eigen::RowVectorXd grad =
            sign * (z.numerator_0 + mb * z.numerator_p - bound * (z.denominator_0 + mb * z.denominator_p));
        const double g_m = sign * (z.value.numerator_p - bound * z.value.denominator_p);
        const Eigen::RowVectorXd g_q = grad.segment(0, n), g_qd = grad.segment(n, n),
                                 g_qdd = grad.segment(2 * n, n);
        const Eigen::RowVectorXd c_q = g_q + g_qdd * f.d_q, c_qd = g_qd + g_qdd * f.d_qd,
                                 c_tau = g_qdd * f.d_tau;
        const double c_m = g_m + g_qdd.dot(f.d_m_l);
        const double scale = 1.0 / D;
        double rhs = -g + c_q.dot(x_.q[j]) + c_qd.dot(x_.qd[j]) + c_tau.dot(x_.tau[j]) + c_m * mb;
        rhs *= scale;
        const int row = lp.AddRow(-kInf, 0.0);
        for (int k = 0; k < n; ++k) {
          add_q(row, j, k, scale * c_q[k], &rhs);
          add_qd(row, j, k, scale * c_qd[k], &rhs);
          lp.Add(row, layout_.Tau(j, k), scale * c_tau[k]);
        }
        lp.Add(row, layout_.Mass(), scale * c_m);
        lp.row_upper[row] = rhs;
        add_slacks(row, foot);
      }
    }
    // The final node is at rest: the ZMP there is the COM, affine in m_l alone.
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
    const ZmpTerms rest = ComputeZmp(model_, data_, x_.q[m], zero, zero);
    const int upper = lp.AddRow(-kInf, (toe * rest.denominator_0 - rest.numerator_0) / rest.denominator_0);
    lp.Add(upper, layout_.Mass(), (rest.numerator_p - toe * rest.denominator_p) / rest.denominator_0);
    add_slacks(upper, foot);
    const int lower = lp.AddRow(-kInf, (rest.numerator_0 - heel * rest.denominator_0) / rest.denominator_0);
    lp.Add(lower, layout_.Mass(), (heel * rest.denominator_p - rest.numerator_p) / rest.denominator_0);
    add_slacks(lower, foot);
  }

  // Jerk (Eq. 33) by finite differences of q': (q'(j+2) - 2 q'(j+1) + q'(j)) / p^2.
  if (constraints_.jerk_max_rad_s3 && options_.jerk_mode == RowMode::kInLp) {
    for (int j = 0; j + 2 <= m; ++j) {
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
  double defect = Infeasibility(model_, constraints_, options_, data_, *dynamics_, x_, scales_);
  filter_.push_back({std::max(defect, 1.0) * 10.0, -kInf});  // cap on the defect
  int stationary = 0;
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
      result.explanation = "the discrete model could not be evaluated: " + error;
      break;
    }
    const LinearProgram lp = Assemble(radius, penalty);
    const LpSolution solution = lp_->Solve(lp);
    IlpIteration record;
    record.iteration = iteration;
    record.lp_status = solution.status;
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
    DiscreteTrajectory trial = Extract(solution.x);
    const double trial_defect = Infeasibility(model_, constraints_, options_, data_, *dynamics_, trial, scales_);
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
      radius = std::max(0.25 * std::min(radius, step), kMinTrustRadius);
      if (radius <= kMinTrustRadius) {
        result.status = defect <= options_.tolerance ? IlpStatus::kConverged : IlpStatus::kInfeasible;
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
    } else if (step >= 0.9 * radius) {
      radius = std::min(2.0 * radius, kMaxTrustRadius);
    }
    const bool small_defect = defect <= options_.tolerance;
    const bool small_step = step <= options_.tolerance;
    stationary = std::abs(x_.m_l - previous_m) <= options_.tolerance * scales_.mass ? stationary + 1 : 0;
    if (small_defect && small_step) {
      result.status = IlpStatus::kConverged;
      result.stopped_by = "step";
      break;
    }
    if (stationary >= 1 && !small_defect) {
      // m_l has stopped moving (typically at the static bound, where the LP is degenerate and
      // its vertex wanders): shrink the box so the remaining steps only close the defect.
      radius = std::max(std::min(radius, 0.25 * step), 10.0 * kMinTrustRadius);
    }
    if (small_defect && stationary >= 2) {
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
      break;
    default:
      text << "Stopped by " << result.stopped_by << " after " << result.iterations
           << " LPs at " << x_.m_l << " kg, scaled defect " << defect << ".";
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
  if (!(time_limit_s > 0.0)) return fail("time_limit_s must be > 0");
  if (!(initial_trust_radius > 0.0)) return fail("initial_trust_radius must be > 0");
  if (!(elastic_penalty > 0.0)) return fail("elastic_penalty must be > 0");
  if (interior_checks < 0 || interior_checks > 100) return fail("interior_checks must be 0 to 100");
  if (interior_checks > 0 && discrete_model != DiscreteModel::kContinuous) {
    return fail("interior_checks need the continuous discrete model");
  }
  return true;
}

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

DiscreteCheck CheckDiscrete(const Model& model, const ConstraintSet& constraints,
                            const DiscreteTrajectory& t) {
  DiscreteCheck check;
  DynamicsData data(model);
  const int m = t.intervals(), n = model.dof();
  const double p = t.step_s();
  const std::vector<Eigen::VectorXd> qdd = NodeAccelerations(model, t);
  auto note = [&](double violation, const std::string& where) {
    if (violation > check.max_violation) {
      check.max_violation = violation;
      check.where = where;
    }
  };
  for (int j = 0; j < m; ++j) {
    const std::string at = " at node " + std::to_string(j);
    for (int i = 0; i < n; ++i) {
      check.defect = std::max(check.defect, std::abs(t.qd[j + 1][i] - t.qd[j][i] - p * qdd[j][i]));
      check.defect = std::max(check.defect, std::abs(t.q[j + 1][i] - t.q[j][i] - p * t.qd[j][i]));
      const std::string& joint = model.active_joint_names[i];
      if (constraints.torque_speed) {
        note(t.tau[j][i] - model.motors[i].UpperTorque(t.qd[j][i]), "torque_speed upper " + joint + at);
        note(model.motors[i].LowerTorque(t.qd[j][i]) - t.tau[j][i], "torque_speed lower " + joint + at);
      }
      if (constraints.joint_limits) {
        note(t.q[j][i] - model.q_upper_rad[i], "joint_limits upper " + joint + at);
        note(model.q_lower_rad[i] - t.q[j][i], "joint_limits lower " + joint + at);
      }
      if (constraints.jerk_max_rad_s3 && j + 2 <= m) {
        const double jerk = (t.qd[j + 2][i] - 2.0 * t.qd[j + 1][i] + t.qd[j][i]) / (p * p);
        note(std::abs(jerk) - (*constraints.jerk_max_rad_s3)[i], "jerk " + joint + at);
      }
    }
    if (constraints.zmp) {
      const double x = ComputeZmp(model, data, t.q[j], t.qd[j], qdd[j]).X(t.m_l);
      note(x - model.support->UpperX(), "zmp upper" + at);
      note(model.support->LowerX() - x, "zmp lower" + at);
    }
  }
  return check;
}

IlpResult SolveIlp(const Model& model, const ConstraintSet& constraints, const IlpOptions& options,
                   const DiscreteTrajectory& start, std::stop_token stop,
                   const IlpProgress& progress) {
  DLCC_DEMAND(start.intervals() >= 2);
  DLCC_DEMAND(static_cast<int>(start.q.size()) == start.intervals() + 1);
  DLCC_DEMAND(!constraints.zmp || model.support.has_value());
  IlpSolver solver(model, constraints, options, start);
  return solver.Run(stop, progress);
}

}  // namespace dlcc::engine

#include "engine/ilp/internal/ilp_solver.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "engine/util/demand.h"

namespace dlcc::engine::ilp_internal {
namespace {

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

// [lower, upper] of a variable: its natural bounds intersected with the trust box, never empty.
std::pair<double, double> Box(double natural_lo, double natural_hi, double center, double radius) {
  double lo = std::max(natural_lo, center - radius), hi = std::min(natural_hi, center + radius);
  if (lo > hi) {
    if (center + radius < natural_lo) lo = hi = natural_lo;
    else lo = hi = natural_hi;
  }
  return {lo, hi};
}

}  // namespace

bool IlpSolver::LinearizeTransitions(std::string* error) {
  const int m = layout_.m, n = layout_.n;
  const double p = x_.step_s();
  const bool continuous = options_.discrete_model == DiscreteModel::kContinuous;
  const int threads = continuous ? std::min(options_.transition_threads, m) : 1;
  while (static_cast<int>(thread_dynamics_.size()) < threads - 1) {
    thread_dynamics_.push_back(MakeContinuousDynamics(model_, options_.transition));
  }
  // Interval j on thread j mod threads; each interval's transition depends on its own inputs only,
  // so the result is the same for every thread count. The first failing interval's error is kept.
  std::vector<std::string> errors(m);
  std::vector<char> failed(m, 0);
  auto intervals = [&](int thread) {
    DiscreteDynamics& dynamics = thread == 0 ? *dynamics_ : *thread_dynamics_[thread - 1];
    Eigen::VectorXd state(2 * n);
    for (int j = thread; j < m; j += threads) {
      state << x_.q[j], x_.qd[j];
      std::vector<double> fractions = CheckFractions(options_, j);
      bool ok = true;
      if (fractions.empty()) {
        ok = dynamics.Linearize(state, x_.tau[j], x_.tau[EndInterval(j, m)], x_.m_l, j * p, p, &transitions_[j], &errors[j]);
        interior_[j].clear();
      } else {
        // One integration through the check points to the interval's end.
        ok = dynamics.LinearizeThrough(state, x_.tau[j], x_.tau[EndInterval(j, m)], x_.m_l, j * p, CheckTimes(fractions, p),
                                       &interior_[j], &errors[j]);
        if (ok) {
          transitions_[j] = interior_[j].back();
          interior_[j].resize(fractions.size());
        }
      }
      interior_fractions_[j] = std::move(fractions);
      if (!ok) {
        failed[j] = 1;
        return;  // this thread's later intervals are not needed
      }
    }
  };
  if (threads == 1) {
    intervals(0);
  } else {
    std::vector<std::jthread> helpers;
    for (int thread = 1; thread < threads; ++thread) helpers.emplace_back(intervals, thread);
    intervals(0);
  }  // joined
  for (int j = 0; j < m; ++j) {
    if (failed[j]) {
      *error = std::move(errors[j]);
      return false;
    }
  }
  return true;
}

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
  if (!LinearizeTransitions(error)) return false;
  Eigen::VectorXd state(2 * n);
  for (int j = 0; j < m; ++j) {
    state << x_.q[j], x_.qd[j];
    const std::vector<double>& fractions = interior_fractions_[j];
    if (smooth_jerk) {
      // [0]: the node from the right; [c + 1]: check point c.
      const Eigen::VectorXd tau_dot = (x_.tau[EndInterval(j, m)] - x_.tau[j]) / p;
      smooth_jerk_[j].clear();
      data_.SetTime(model_, j * p);
      smooth_jerk_[j].push_back(LinearizeSmoothJerk(model_, data_, state, x_.tau[j], tau_dot, x_.m_l));
      for (size_t c = 0; c < fractions.size(); ++c) {
        data_.SetTime(model_, (j + fractions[c]) * p);
        smooth_jerk_[j].push_back(LinearizeSmoothJerk(model_, data_, interior_[j][c].next,
                                                      TorqueAt(options_, x_, j, fractions[c]),
                                                      tau_dot, x_.m_l));
      }
    }
    data_.SetTime(model_, j * p);
    if (accelerations > 0) {
      ForwardDynamicsDerivatives(model_, data_, x_.q[j], x_.qd[j], x_.tau[j], x_.m_l, &f_[j]);
    }
    if (zmp) ComputeZmpDerivatives(model_, data_, x_.q[j], x_.qd[j], f_[j].qdd, &zmp_[j]);
    if (interior_zmp) {
      interior_f_[j].resize(fractions.size(), ForwardDynamicsJacobians(n));
      interior_zmp_[j].resize(fractions.size());
      for (size_t c = 0; c < fractions.size(); ++c) {
        const Eigen::VectorXd& at = interior_[j][c].next;
        data_.SetTime(model_, (j + fractions[c]) * p);
        ForwardDynamicsDerivatives(model_, data_, at.head(n), at.tail(n),
                                   TorqueAt(options_, x_, j, fractions[c]), x_.m_l, &interior_f_[j][c]);
        ComputeZmpDerivatives(model_, data_, at.head(n), at.tail(n), interior_f_[j][c].qdd,
                              &interior_zmp_[j][c]);
      }
    }
  }
  if (node_jerk) {
    data_.SetTime(model_, m * p);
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
    // The final node is at rest (the arm; driven joints move as prescribed at T): the ZMP there is
    // affine in m_l alone, a + m_l b <= 0.
    mark(Block::kZmpAtRest, 0, false);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
    data_.SetTime(model_, x_.duration_s);
    const ZmpTerms rest = ComputeZmp(model_, data_, x_.q[m], zero, zero);
    for (int side = 0; side < 2; ++side) {
      const std::array<double, 2> affine = ZmpRows::AffineInPayload(rest, side);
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

std::vector<double> IlpSolver::PrimaryValues() const {
  std::vector<double> x(layout_.size());
  layout_.Pack(x_, x.data());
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
    // its curvature is -y w_i p Hess f_i. A ZMP row is g(z) / W, W the weight at rest (ZmpRows),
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
    data_.SetTime(model_, j * p);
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

DiscreteTrajectory IlpSolver::Extract(const std::vector<double>& x) const {
  DiscreteTrajectory t = x_;
  const bool condensed = options_.assembly == Assembly::kCondensed;
  layout_.Unpack(x.data(), /*states=*/!condensed, &t);
  if (condensed) {
    // The states are not columns: the unrolled affine map of the payload and the torques.
    const int m = layout_.m, n = layout_.n;
    const Eigen::Map<const Eigen::VectorXd> decision(x.data(), 1 + m * n);
    for (int j = 1; j <= m; ++j) {
      const Eigen::VectorXd state = P_[j] + G_[j] * decision;
      t.q[j] = state.head(n);
      t.qd[j] = state.tail(n);
    }
  }
  return t;
}

}  // namespace dlcc::engine::ilp_internal

#include "engine/ilp/internal/ilp_solver.h"

#include <algorithm>
#include <cmath>

namespace dlcc::engine::ilp_internal {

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
    data.SetTime(model, j * p);
    ForwardDynamics(model, data, t.q[j], t.qd[j], t.tau[interval], t.m_l, qdd[j]);
  }
  for (int j = 0; j < m; ++j) {
    state << t.q[j], t.qd[j];
    const std::vector<double> fractions = CheckFractions(options, j);
    if (fractions.empty()) {
      if (!dynamics.Next(state, t.tau[j], t.tau[EndInterval(j, m)], t.m_l, j * p, p, &next, &error)) return kInf;
    } else {
      if (!dynamics.NextThrough(state, t.tau[j], t.tau[EndInterval(j, m)], t.m_l, j * p, CheckTimes(fractions, p),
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
    data.SetTime(model, j * p);
    point(at_node, state, t.tau[j], tau_dot, qdd[j]);
    for (size_t c = 0; c < fractions.size(); ++c) {
      const Eigen::VectorXd& at = checks[c];
      data.SetTime(model, (j + fractions[c]) * p);
      const Eigen::VectorXd tau = TorqueAt(options, t, j, fractions[c]);
      if (at_check.zmp) ForwardDynamics(model, data, at.head(n), at.tail(n), tau, t.m_l, point_qdd);
      point(at_check, at, tau, tau_dot, point_qdd);
    }
  }
  return worst;
}

}  // namespace dlcc::engine::ilp_internal

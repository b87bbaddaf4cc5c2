#include "engine/problem/series.h"

#include <limits>

#include "engine/dynamics/dynamics.h"
#include "engine/problem/rows.h"

namespace dlcc::engine {

std::vector<Eigen::VectorXd> NodeAccelerations(const Model& model, const DiscreteTrajectory& t) {
  DynamicsData data(model);
  std::vector<Eigen::VectorXd> qdd(t.intervals(), Eigen::VectorXd(model.dof()));
  for (int j = 0; j < t.intervals(); ++j) {
    data.SetTime(model, j * t.step_s());
    ForwardDynamics(model, data, t.q[j], t.qd[j], t.tau[j], t.m_l, qdd[j]);
  }
  return qdd;
}

std::vector<Eigen::VectorXd> IntervalJerks(const Model& model, const DiscreteTrajectory& t) {
  const int m = t.intervals(), n = model.dof();
  std::vector<Eigen::VectorXd> qdd = NodeAccelerations(model, t);
  DynamicsData data(model);
  Eigen::VectorXd end(n);
  data.SetTime(model, t.duration_s);
  ForwardDynamics(model, data, t.q[m], t.qd[m], t.tau[m - 1], t.m_l, end);
  qdd.push_back(end);
  std::vector<Eigen::VectorXd> jerk(m, Eigen::VectorXd(n));
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) jerk[j][i] = JerkRows::IntervalMean(qdd[j][i], qdd[j + 1][i], t.step_s());
  }
  return jerk;
}

TrajectorySeries SampleTrajectory(const Model& model, const DiscreteTrajectory& t) {
  const int m = t.intervals(), n = model.dof();
  const double p = t.step_s();
  DynamicsData data(model);
  TrajectorySeries s;
  for (int j = 0; j <= m; ++j) s.t_s.push_back(j * p);
  for (int j = 0; j < m; ++j) s.interval_t_s.push_back(j * p);
  for (int j = 0; j < m; ++j) s.qddd_t_s.push_back((j + 0.5) * p);
  s.q = t.q;
  s.qd = t.qd;
  s.tau = t.tau;
  s.qdd = NodeAccelerations(model, t);
  s.qddd = IntervalJerks(model, t);
  for (int j = 0; j < m; ++j) {
    Eigen::VectorXd lo(n), hi(n);
    for (int i = 0; i < n; ++i) {
      lo[i] = model.motors[i].LowerTorque(t.qd[j][i]);
      hi[i] = model.motors[i].UpperTorque(t.qd[j][i]);
    }
    s.tau_lower.push_back(lo);
    s.tau_upper.push_back(hi);
  }
  if (model.support) {
    s.zmp_lower_m = model.support->LowerX();
    s.zmp_upper_m = model.support->UpperX();
    for (int j = 0; j < m; ++j) {
      data.SetTime(model, j * t.step_s());
      s.zmp_lower_by_node_m.push_back(model.support->LowerX(j * t.step_s()));
      s.zmp_upper_by_node_m.push_back(model.support->UpperX(j * t.step_s()));
      const ZmpTerms z = ComputeZmp(model, data, t.q[j], t.qd[j], s.qdd[j]);
      const double force = z.D(t.m_l);
      s.ground_force_N.push_back(force);
      s.zmp_x_m.push_back(force > 0.0 ? z.X(t.m_l) : std::numeric_limits<double>::quiet_NaN());
    }
  }
  Eigen::Vector3d position;
  Eigen::MatrixXd jacobian(3, n);
  for (int j = 0; j <= m; ++j) {
    data.SetTime(model, j * t.step_s());
    ComputeToolJacobian(model, data, t.q[j], &position, jacobian);
    s.ee_m.push_back(position);
  }
  return s;
}

}  // namespace dlcc::engine

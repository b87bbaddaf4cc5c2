// A trajectory on the Euler grid of the optimal-trajectory problem (docs/METHOD.md section 5), and
// the order in which its values are the columns of the ILP's sparse LP and of the Ipopt
// cross-check's NLP (one layout, so the two solve the same problem in the same variables).
#pragma once

#include <vector>

#include <Eigen/Core>

namespace dlcc::engine {

// Values on the grid: nodes 0..m for the state, intervals 0..m-1 for the torque.
struct DiscreteTrajectory {
  double duration_s = 1.0;
  std::vector<Eigen::VectorXd> q, qd;  // m + 1 nodes
  std::vector<Eigen::VectorXd> tau;    // m intervals
  double m_l = 0.0;
  int intervals() const { return static_cast<int>(tau.size()); }
  double step_s() const { return duration_s / intervals(); }
};

// The variables [m_l; tau(0); ...; tau(m-1); q(1); q'(1); ...; q(m); q'(m)] of a grid with n
// joints and m intervals (node 0's state is fixed, so it is not a variable).
struct SparseColumns {
  int n = 0, m = 0;
  int Mass() const { return 0; }
  int Tau(int j, int i) const { return 1 + j * n + i; }                   // j in [0, m)
  int Q(int j, int i) const { return 1 + m * n + (j - 1) * 2 * n + i; }   // j in [1, m]
  int Qd(int j, int i) const { return Q(j, i) + n; }
  int size() const { return 1 + 3 * m * n; }
  // t's values into x (size() entries).
  void Pack(const DiscreteTrajectory& t, double* x) const {
    x[Mass()] = t.m_l;
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < n; ++i) x[Tau(j, i)] = t.tau[j][i];
    }
    for (int j = 1; j <= m; ++j) {
      for (int i = 0; i < n; ++i) {
        x[Q(j, i)] = t.q[j][i];
        x[Qd(j, i)] = t.qd[j][i];
      }
    }
  }
  // x's payload and torques into *t; with states, its nodes 1..m too (node 0 stays: it is fixed).
  void Unpack(const double* x, bool states, DiscreteTrajectory* t) const {
    t->m_l = x[Mass()];
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < n; ++i) t->tau[j][i] = x[Tau(j, i)];
    }
    for (int j = 1; j <= m && states; ++j) {
      for (int i = 0; i < n; ++i) {
        t->q[j][i] = x[Q(j, i)];
        t->qd[j][i] = x[Qd(j, i)];
      }
    }
  }
};

}  // namespace dlcc::engine

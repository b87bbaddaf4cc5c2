#include "engine/nlp/ipopt_crosscheck.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <stop_token>
#include <thread>
#include <vector>

#include <Eigen/Core>
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>

#include "engine/dynamics/dynamics.h"
#include "engine/problem/discrete_trajectory.h"
#include "engine/problem/rows.h"
#include "engine/util/demand.h"
#include "engine/util/option_checks.h"

namespace dlcc::engine {
namespace {

using Ipopt::Index;
using Ipopt::Number;

// Ipopt treats |bound| >= 1e19 as no bound (nlp_lower_bound_inf, nlp_upper_bound_inf).
constexpr double kIpoptInf = 2e19;

double Finite(double bound) { return std::isfinite(bound) ? bound : std::copysign(kIpoptInf, bound); }

// Ipopt 3.11 + MUMPS is not thread-safe, and destroying an IpoptApplication calls MUMPS too
// (docs/DEPENDENCIES.md): the one piece of process-wide state this module needs.
// Never destroyed, so a solve still unwinding on some thread while the process exits cannot
// find it gone.
std::mutex& IpoptMutex() {
  static std::mutex* const mutex = new std::mutex;
  return *mutex;
}

// The discrete optimal-trajectory problem as an Ipopt TNLP. Row order: per interval j the n
// position and n velocity Euler rows; torque-speed rows per (j, joint); two ZMP rows per node and
// two final-rest rows; jerk rows per (j, joint). Rows are scaled by constants only (no-load
// speed, stall torque, robot weight, jerk limit), so the feasible set is exactly the ILP's.
class CrosscheckNlp : public Ipopt::TNLP {
 public:
  CrosscheckNlp(const Model& model, const ConstraintSet& constraints, const IlpOptions& ilp,
                const DiscreteTrajectory& start, std::stop_token stop)
      : stop_(std::move(stop)),
        model_(model),
        constraints_(constraints),
        start_(start),
        data_(model),
        zmp_(constraints.zmp && ilp.zmp_mode == RowMode::kInLp),
        jerk_(constraints.jerk_max_rad_s3.has_value() && ilp.jerk_mode == RowMode::kInLp),
        mass_upper_(ilp.static_bound_kg.value_or(kIpoptInf)),
        p_(start.step_s()) {
    const int n = model.dof();
    layout_.n = n;
    layout_.m = start.intervals();
    speed_.resize(n);
    for (int i = 0; i < n; ++i) speed_[i] = model.motors[i].no_load_speed_rad_s;
    qdd_.assign(layout_.m, Eigen::VectorXd::Zero(n));
    jacobians_.assign(layout_.m, ForwardDynamicsJacobians(n));
    if (zmp_) {
      zmp_values_.resize(layout_.m);
      zmp_derivatives_.resize(layout_.m);
      // The final node is at rest (the arm; driven joints move as prescribed at T): the ZMP there
      // is affine in m_l alone.
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
      data_.SetTime(model, start.duration_s);
      rest_ = ComputeZmp(model, data_, start.q[layout_.m], zero, zero);
      zmp_rows_.emplace(model, data_);
    }
    if (jerk_) {
      jerk_scale_.resize(n);
      for (int i = 0; i < n; ++i) {
        const double limit = (*constraints.jerk_max_rad_s3)[i];
        jerk_scale_[i] = limit > 0.0 ? 1.0 / limit : 1.0;
      }
    }
    rows_ = 2 * n * layout_.m;
    if (constraints_.torque_speed) rows_ += n * layout_.m;
    if (zmp_) rows_ += 2 * layout_.m + 2;
    if (jerk_) rows_ += n * (layout_.m - 1);
    // The structure, walked once at the start point (the walk never depends on values).
    x_.assign(layout_.size(), 0.0);
    StartVector(x_.data());
    Refresh(x_.data(), /*derivatives=*/true);
    WalkJacobian([this](int row, int col, double) {
      jac_rows_.push_back(row);
      jac_cols_.push_back(col);
    });
    HessianStructure();
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = layout_.size();
    m = rows_;
    nnz_jac_g = static_cast<Index>(jac_rows_.size());
    nnz_h_lag = static_cast<Index>(hess_rows_.size());  // the exact Hessian of the Lagrangian
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l,
                       Number* g_u) override {
    try {
      Bounds(x_l, x_u, g_l, g_u);
      return true;
    } catch (...) {
      return false;
    }
  }

  bool get_starting_point(Index, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (init_z || init_lambda) return false;  // no multipliers to offer
    if (init_x) StartVector(x);
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& obj_value) override {
    obj_value = -x[layout_.Mass()];  // maximise m_l
    return true;
  }

  bool eval_grad_f(Index n, const Number*, bool, Number* grad_f) override {
    std::fill(grad_f, grad_f + n, 0.0);
    grad_f[layout_.Mass()] = -1.0;
    return true;
  }

  bool eval_g(Index, const Number* x, bool, Index m, Number* g) override {
    try {
      Refresh(x, /*derivatives=*/false);
      Constraints(x, g);
      DLCC_DEMAND(m == rows_);
      return AllFinite(g, m);
    } catch (...) {
      return false;
    }
  }

  bool eval_jac_g(Index, const Number* x, bool, Index, Index nele_jac, Index* iRow, Index* jCol,
                  Number* values) override {
    try {
      if (values == nullptr) {
        DLCC_DEMAND(nele_jac == static_cast<Index>(jac_rows_.size()));
        std::copy(jac_rows_.begin(), jac_rows_.end(), iRow);
        std::copy(jac_cols_.begin(), jac_cols_.end(), jCol);
        return true;
      }
      Refresh(x, /*derivatives=*/true);
      Index k = 0;
      WalkJacobian([&](int, int, double value) { values[k++] = value; });
      DLCC_DEMAND(k == nele_jac);
      return AllFinite(values, nele_jac);
    } catch (...) {
      return false;
    }
  }

  // The Hessian of the Lagrangian, sum_r lambda_r Hess g_r (the objective -m_l is linear). Only the
  // Euler velocity rows and the ZMP rows are curved, each in one node's (q, q', tau) and m_l, so
  // the Hessian is a block per node coupled through m_l. Second derivatives by central differences
  // of the exact gradient (the Jacobian's walk): one coordinate perturbed at every node at once
  // (the blocks do not interact), then m_l; 2 (3n + 1) gradient evaluations in all.
  bool eval_h(Index n, const Number* x, bool, Number, Index m, const Number* lambda, bool, Index nele_hess,
              Index* iRow, Index* jCol, Number* values) override {
    try {
      if (values == nullptr) {
        DLCC_DEMAND(nele_hess == static_cast<Index>(hess_rows_.size()));
        std::copy(hess_rows_.begin(), hess_rows_.end(), iRow);
        std::copy(hess_cols_.begin(), hess_cols_.end(), jCol);
        return true;
      }
      DLCC_DEMAND(m == rows_ && n == layout_.size());
      const std::vector<double> base(x, x + n);
      std::vector<double> at = base;
      const int nodes = layout_.m, dof = layout_.n;
      std::fill(values, values + nele_hess, 0.0);
      auto gradient = [&](const std::vector<double>& point) {
        Refresh(point.data(), /*derivatives=*/true);
        std::vector<double> g(n, 0.0);
        WalkJacobian([&](int row, int col, double value) { g[col] += lambda[row] * value; });
        return g;
      };
      // H(a, b) accumulated into its lower-triangle slot; a pair of one node's (q, q', tau) entries
      // is seen from both its columns and averaged at the end (the symmetric part).
      std::vector<int> seen(nele_hess, 0);
      auto add = [&](int a, int b, double value) {
        const auto found = hess_index_.find({std::max(a, b), std::min(a, b)});
        if (found == hess_index_.end()) return;
        values[found->second] += value;
        ++seen[found->second];
      };
      for (int k = 0; k < 3 * dof; ++k) {
        std::vector<double> h(nodes, 0.0);
        std::vector<int> column(nodes, -1);
        for (int j = 0; j < nodes; ++j) {
          if (k < 2 * dof && j == 0) continue;  // the initial state is fixed
          column[j] = k < dof ? layout_.Q(j, k) : k < 2 * dof ? layout_.Qd(j, k - dof) : layout_.Tau(j, k - 2 * dof);
          h[j] = 1e-6 * std::max(1.0, std::abs(base[column[j]]));
        }
        at = base;
        for (int j = 0; j < nodes; ++j) if (column[j] >= 0) at[column[j]] += h[j];
        const std::vector<double> plus = gradient(at);
        at = base;
        for (int j = 0; j < nodes; ++j) if (column[j] >= 0) at[column[j]] -= h[j];
        const std::vector<double> minus = gradient(at);
        for (int j = 0; j < nodes; ++j) {
          if (column[j] < 0) continue;
          for (const int a : NodeVariables(j)) {
            if (a == layout_.Mass()) continue;  // mixes every node: from m_l's own column
            add(a, column[j], (plus[a] - minus[a]) / (2.0 * h[j]));
          }
        }
      }
      const int mass = layout_.Mass();
      const double h = 1e-6 * std::max(1.0, std::abs(base[mass]));
      at = base;
      at[mass] += h;
      const std::vector<double> plus = gradient(at);
      at = base;
      at[mass] -= h;
      const std::vector<double> minus = gradient(at);
      for (Index a = 0; a < n; ++a) {
        const double value = (plus[a] - minus[a]) / (2.0 * h);
        add(a, mass, value);  // pairs with m_l are seen from this column only
      }
      for (Index e = 0; e < nele_hess; ++e) {
        if (seen[e] > 1) values[e] /= seen[e];
      }
      Refresh(base.data(), /*derivatives=*/false);
      return AllFinite(values, nele_hess);
    } catch (...) {
      return false;
    }
  }

  // Called once per Ipopt iteration: returning false makes Ipopt stop (User_Requested_Stop).
  bool intermediate_callback(Ipopt::AlgorithmMode, Index, Number, Number, Number, Number, Number,
                             Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    return !stop_.stop_requested();
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    try {
      solution_.assign(x, x + n);
    } catch (...) {
      solution_.clear();
    }
  }

  // The last iterate as a trajectory; false when Ipopt returned none.
  bool Solution(DiscreteTrajectory* out) const {
    if (static_cast<int>(solution_.size()) != layout_.size()) return false;
    *out = start_;
    layout_.Unpack(solution_.data(), /*states=*/true, out);
    return true;
  }

 private:
  using ConstMap = Eigen::Map<const Eigen::VectorXd>;

  // Node states: the fixed initial node comes from the start, the others from x.
  ConstMap Q(const double* x, int j) const {
    return j == 0 ? ConstMap(start_.q[0].data(), layout_.n) : ConstMap(x + layout_.Q(j, 0), layout_.n);
  }
  ConstMap Qd(const double* x, int j) const {
    return j == 0 ? ConstMap(start_.qd[0].data(), layout_.n) : ConstMap(x + layout_.Qd(j, 0), layout_.n);
  }
  ConstMap Tau(const double* x, int j) const { return ConstMap(x + layout_.Tau(j, 0), layout_.n); }

  static bool AllFinite(const double* v, int count) {
    return std::all_of(v, v + count, [](double a) { return std::isfinite(a); });
  }

  void StartVector(double* x) const { layout_.Pack(start_, x); }

  // Evaluates f (and the ZMP terms) at every node for x, with derivatives when asked; cached
  // per point, so eval_g and eval_jac_g at the same x evaluate the dynamics once.
  void Refresh(const double* x, bool derivatives) {
    const size_t bytes = x_.size() * sizeof(double);
    if (std::memcmp(x, x_.data(), bytes) != 0) {
      std::memcpy(x_.data(), x, bytes);
      have_values_ = have_derivatives_ = false;
    }
    if (have_derivatives_ || (have_values_ && !derivatives)) return;
    const double m_l = x[layout_.Mass()];
    for (int j = 0; j < layout_.m; ++j) {
      data_.SetTime(model_, j * p_);
      if (derivatives) {
        ForwardDynamicsDerivatives(model_, data_, Q(x, j), Qd(x, j), Tau(x, j), m_l, &jacobians_[j]);
        qdd_[j] = jacobians_[j].qdd;
        if (zmp_) {
          ComputeZmpDerivatives(model_, data_, Q(x, j), Qd(x, j), qdd_[j], &zmp_derivatives_[j]);
          zmp_values_[j] = zmp_derivatives_[j].value;
        }
      } else {
        ForwardDynamics(model_, data_, Q(x, j), Qd(x, j), Tau(x, j), m_l, qdd_[j]);
        if (zmp_) zmp_values_[j] = ComputeZmp(model_, data_, Q(x, j), Qd(x, j), qdd_[j]);
      }
    }
    have_values_ = true;
    have_derivatives_ = derivatives;
  }

  void Bounds(double* x_l, double* x_u, double* g_l, double* g_u) const {
    const int m = layout_.m, n = layout_.n;
    x_l[layout_.Mass()] = 0.0;
    x_u[layout_.Mass()] = Finite(mass_upper_);
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < n; ++i) {
        x_l[layout_.Tau(j, i)] = -kIpoptInf;
        x_u[layout_.Tau(j, i)] = kIpoptInf;
      }
    }
    for (int j = 1; j <= m; ++j) {
      for (int i = 0; i < n; ++i) {
        const int q = layout_.Q(j, i), qd = layout_.Qd(j, i);
        if (j == m) {  // the final state is fixed (Eq. 44)
          x_l[q] = x_u[q] = start_.q[m][i];
          x_l[qd] = x_u[qd] = start_.qd[m][i];
          continue;
        }
        x_l[q] = constraints_.joint_limits ? Finite(model_.q_lower_rad[i]) : -kIpoptInf;
        x_u[q] = constraints_.joint_limits ? Finite(model_.q_upper_rad[i]) : kIpoptInf;
        x_l[qd] = -kIpoptInf;
        x_u[qd] = kIpoptInf;
      }
    }
    int row = 0;
    for (; row < 2 * n * m; ++row) g_l[row] = g_u[row] = 0.0;  // Euler rows
    if (constraints_.torque_speed) {
      for (int k = 0; k < n * m; ++k, ++row) {
        g_l[row] = -1.0;
        g_u[row] = 1.0;
      }
    }
    if (zmp_) {
      for (int k = 0; k < 2 * m + 2; ++k, ++row) {
        g_l[row] = -kIpoptInf;
        g_u[row] = 0.0;
      }
    }
    if (jerk_) {
      for (int j = 0; j + 2 <= m; ++j) {
        for (int i = 0; i < n; ++i, ++row) {
          const double limit = (*constraints_.jerk_max_rad_s3)[i] * jerk_scale_[i];
          g_l[row] = -limit;
          g_u[row] = limit;
        }
      }
    }
    DLCC_DEMAND(row == rows_);
  }

  void Constraints(const double* x, double* g) const {
    const int m = layout_.m, n = layout_.n;
    const double m_l = x[layout_.Mass()];
    int row = 0;
    // Explicit Euler (Eq. 13, 19); velocity rows in no-load speeds.
    for (int j = 0; j < m; ++j) {
      const ConstMap q0 = Q(x, j), qd0 = Qd(x, j), q1 = Q(x, j + 1), qd1 = Qd(x, j + 1);
      for (int i = 0; i < n; ++i) g[row++] = q1[i] - q0[i] - p_ * qd0[i];
      for (int i = 0; i < n; ++i) g[row++] = (qd1[i] - qd0[i] - p_ * qdd_[j][i]) / speed_[i];
    }
    // Torque-speed, in stall torques (Eq. 36-40).
    if (constraints_.torque_speed) {
      for (int j = 0; j < m; ++j) {
        const ConstMap tau = Tau(x, j), qd = Qd(x, j);
        for (int i = 0; i < n; ++i) {
          const Motor& motor = model_.motors[i];
          g[row++] = TorqueSpeedRows::Load(motor, tau[i], qd[i]) / TorqueSpeedRows::Size(motor);
        }
      }
    }
    // ZMP (Eq. 32) undivided, N - toe D <= 0 and heel D - N <= 0, over the robot's weight (ZmpRows).
    if (zmp_) {
      auto sides = [&](const ZmpTerms& z) {
        const std::array<double, 2> excess = zmp_rows_->Excess(z, m_l);
        g[row++] = excess[0];
        g[row++] = excess[1];
      };
      for (int j = 0; j < m; ++j) sides(zmp_values_[j]);
      sides(rest_);
    }
    // Jerk (Eq. 33): (q'(j+2) - 2 q'(j+1) + q'(j)) / p^2 in [-J, J], here over J.
    if (jerk_) {
      for (int j = 0; j + 2 <= m; ++j) {
        const ConstMap a = Qd(x, j), b = Qd(x, j + 1), c = Qd(x, j + 2);
        for (int i = 0; i < n; ++i) {
          g[row++] = JerkRows::Difference(a[i], b[i], c[i], p_) * jerk_scale_[i];
        }
      }
    }
    DLCC_DEMAND(row == rows_);
  }

  // The variables node j's curved rows depend on: its state (not node 0's, which is fixed), its
  // torque and m_l.
  std::vector<int> NodeVariables(int j) const {
    std::vector<int> out;
    for (int i = 0; i < layout_.n && j > 0; ++i) out.push_back(layout_.Q(j, i));
    for (int i = 0; i < layout_.n && j > 0; ++i) out.push_back(layout_.Qd(j, i));
    for (int i = 0; i < layout_.n; ++i) out.push_back(layout_.Tau(j, i));
    out.push_back(layout_.Mass());
    return out;
  }

  // The Hessian's lower triangle: every pair of one node's variables, once.
  void HessianStructure() {
    for (int j = 0; j < layout_.m; ++j) {
      const std::vector<int> v = NodeVariables(j);
      for (const int a : v) {
        for (const int b : v) {
          if (a < b) continue;
          if (hess_index_.emplace(std::make_pair(a, b), static_cast<int>(hess_rows_.size())).second) {
            hess_rows_.push_back(a);
            hess_cols_.push_back(b);
          }
        }
      }
    }
  }

  // Every Jacobian entry in a fixed order, emit(row, column, value); values come from the
  // derivative cache (Refresh with derivatives). Entries of the fixed initial node are left out.
  template <class Emit>
  void WalkJacobian(Emit&& emit) {
    const int m = layout_.m, n = layout_.n;
    const double m_l = x_[layout_.Mass()];
    int row = 0;
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < n; ++i, ++row) {
        emit(row, layout_.Q(j + 1, i), 1.0);
        if (j > 0) {
          emit(row, layout_.Q(j, i), -1.0);
          emit(row, layout_.Qd(j, i), -p_);
        }
      }
      const ForwardDynamicsJacobians& f = jacobians_[j];
      for (int i = 0; i < n; ++i, ++row) {
        const double w = 1.0 / speed_[i];
        emit(row, layout_.Qd(j + 1, i), w);
        if (j > 0) {
          for (int k = 0; k < n; ++k) emit(row, layout_.Q(j, k), -p_ * w * f.d_q(i, k));
          for (int k = 0; k < n; ++k) {
            emit(row, layout_.Qd(j, k), -p_ * w * f.d_qd(i, k) - (k == i ? w : 0.0));
          }
        }
        for (int k = 0; k < n; ++k) emit(row, layout_.Tau(j, k), -p_ * w * f.d_tau(i, k));
        emit(row, layout_.Mass(), -p_ * w * f.d_m_l[i]);
      }
    }
    if (constraints_.torque_speed) {
      for (int j = 0; j < m; ++j) {
        for (int i = 0; i < n; ++i, ++row) {
          const Motor& motor = model_.motors[i];
          emit(row, layout_.Tau(j, i), 1.0 / motor.stall_torque_Nm);
          if (j > 0) emit(row, layout_.Qd(j, i), motor.Slope() / motor.stall_torque_Nm);
        }
      }
    }
    if (zmp_) {
      for (int j = 0; j < m; ++j) {
        for (int side = 0; side < 2; ++side, ++row) {
          // Chain rule through q'' = f(q, q', tau, m_l) (ZmpRows::Linearize).
          zmp_rows_->Linearize(zmp_derivatives_[j], jacobians_[j], m_l, side, &zmp_row_);
          if (j > 0) {
            for (int k = 0; k < 2 * n; ++k) emit(row, k < n ? layout_.Q(j, k) : layout_.Qd(j, k - n), zmp_row_.d_x[k]);
          }
          for (int k = 0; k < n; ++k) emit(row, layout_.Tau(j, k), zmp_row_.d_tau[k]);
          emit(row, layout_.Mass(), zmp_row_.d_m);
        }
      }
      for (int side = 0; side < 2; ++side) {
        emit(row++, layout_.Mass(),
             ZmpRows::AffineInPayload(rest_, side)[1] / zmp_rows_->weight());
      }
    }
    if (jerk_) {
      for (int j = 0; j + 2 <= m; ++j) {
        for (int i = 0; i < n; ++i, ++row) {
          const double w = jerk_scale_[i] / (p_ * p_);
          emit(row, layout_.Qd(j + 2, i), w);
          emit(row, layout_.Qd(j + 1, i), -2.0 * w);
          if (j > 0) emit(row, layout_.Qd(j, i), w);
        }
      }
    }
    DLCC_DEMAND(row == rows_);
  }

  const std::stop_token stop_;
  const Model& model_;
  const ConstraintSet& constraints_;
  const DiscreteTrajectory& start_;
  DynamicsData data_;
  const bool zmp_, jerk_;
  const double mass_upper_;
  const double p_;
  SparseColumns layout_;  // the ILP's sparse LP's columns
  int rows_ = 0;
  Eigen::VectorXd speed_;
  Eigen::VectorXd jerk_scale_;  // 1 / jerk limit: jerk rows in [-1, 1]
  ZmpTerms rest_;
  std::optional<ZmpRows> zmp_rows_;
  std::vector<int> jac_rows_, jac_cols_;
  std::vector<int> hess_rows_, hess_cols_;              // lower triangle
  std::map<std::pair<int, int>, int> hess_index_;        // (row, col) -> entry
  // Cache of the point last evaluated.
  std::vector<double> x_;
  bool have_values_ = false, have_derivatives_ = false;
  std::vector<Eigen::VectorXd> qdd_;
  std::vector<ForwardDynamicsJacobians> jacobians_;
  std::vector<ZmpTerms> zmp_values_;
  std::vector<ZmpDerivatives> zmp_derivatives_;
  Linearized zmp_row_;  // scratch of the ZMP rows' gradient
  std::vector<double> solution_;
};

// Our status name for Ipopt's return code.
IpoptStatus FromIpopt(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return IpoptStatus::kConverged;
    case Ipopt::Solved_To_Acceptable_Level:
      return IpoptStatus::kAcceptable;
    case Ipopt::Infeasible_Problem_Detected:
      return IpoptStatus::kInfeasible;
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return IpoptStatus::kTinyStep;
    case Ipopt::Diverging_Iterates:
      return IpoptStatus::kDiverging;
    case Ipopt::Maximum_Iterations_Exceeded:
      return IpoptStatus::kIterationLimit;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return IpoptStatus::kTimeLimit;
    case Ipopt::Restoration_Failed:
      return IpoptStatus::kRestorationFailed;
    case Ipopt::Invalid_Number_Detected:
      return IpoptStatus::kInvalidNumber;
    case Ipopt::User_Requested_Stop:
      return IpoptStatus::kCancelled;
    default:
      return IpoptStatus::kFailed;
  }
}

// A violation and an Euler defect this small make a point feasible (the ILP's reporting threshold).
constexpr double kFeasiblePoint = 1e-9;

}  // namespace

const char* ToString(IpoptStatus status) {
  switch (status) {
    case IpoptStatus::kConverged:
      return "converged";
    case IpoptStatus::kAcceptable:
      return "acceptable";
    case IpoptStatus::kIterationLimit:
      return "iteration_limit";
    case IpoptStatus::kTimeLimit:
      return "time_limit";
    case IpoptStatus::kInfeasible:
      return "infeasible";
    case IpoptStatus::kTinyStep:
      return "tiny_step";
    case IpoptStatus::kRestorationFailed:
      return "restoration_failed";
    case IpoptStatus::kDiverging:
      return "diverging";
    case IpoptStatus::kInvalidNumber:
      return "invalid_number";
    case IpoptStatus::kInvalidOptions:
      return "invalid_options";
    case IpoptStatus::kCancelled:
      return "cancelled";
    case IpoptStatus::kFailed:
      return "failed";
  }
  return "?";
}

bool IpoptOptions::IsValid(std::string* why) const {
  return OptionChecks(why)
      .AtLeast("max_iterations", max_iterations, 1)
      .Positive("tolerance", tolerance)
      .Positive("time_limit_s", time_limit_s)
      .ok();
}

IpoptResult SolveWithIpopt(const Model& model, const ConstraintSet& constraints,
                           const IlpOptions& ilp, const DiscreteTrajectory& start,
                           const IpoptOptions& options, std::stop_token stop) {
  DLCC_DEMAND(start.intervals() >= 2);
  DLCC_DEMAND(static_cast<int>(start.q.size()) == start.intervals() + 1);
  DLCC_DEMAND(static_cast<int>(start.qd.size()) == start.intervals() + 1);
  DLCC_DEMAND(!constraints.zmp || model.support.has_value());
  IpoptResult result;
  result.trajectory = start;
  if (std::string why; !options.IsValid(&why)) {
    result.status = IpoptStatus::kInvalidOptions;
    result.message = "Ipopt was not run: " + why + ".";
    return result;
  }
  int code = 0;
  bool have_solution = false;
  try {
    // Declared first, released last: the application and the TNLP die inside the lock.
    // Another thread's solve may hold the lock for minutes: wait in slices so a stop request
    // (a cancelled job) is honoured while waiting too.
    // try_lock and a short sleep rather than a timed wait: GCC 12's timed_mutex waits with
    // pthread_mutex_clocklock, which ThreadSanitizer does not see, and then reported every
    // unlock as "unlock of an unlocked mutex".
    std::unique_lock<std::mutex> lock(IpoptMutex(), std::defer_lock);
    while (!lock.try_lock()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (stop.stop_requested()) {
        result.status = IpoptStatus::kCancelled;
        result.message = "Ipopt was not run: the solve was cancelled while waiting for Ipopt.";
        return result;
      }
    }
    const auto started = std::chrono::steady_clock::now();
    auto* nlp = new CrosscheckNlp(model, constraints, ilp, start, stop);
    const Ipopt::SmartPtr<Ipopt::TNLP> tnlp = nlp;
    const Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    app->Options()->SetIntegerValue("print_level", 0);
    app->Options()->SetStringValue("sb", "yes");
    app->Options()->SetStringValue("linear_solver", "mumps");
    // The exact Hessian (eval_h): with the limited-memory one Ipopt cold stopped at its iteration
    // limit, 10-40% off the optimum, on problems whose optimum is not a vertex.
    app->Options()->SetStringValue("mu_strategy", "adaptive");
    app->Options()->SetNumericValue("tol", options.tolerance);
    app->Options()->SetIntegerValue("max_iter", options.max_iterations);
    app->Options()->SetNumericValue("max_cpu_time", options.time_limit_s);
    // By default Ipopt relaxes every bound by 1e-8 relative, i.e. solves a slightly larger
    // problem: on arm2-line that moved m_l by 2e-8 relative and broke the jerk limit by 1e-6
    // rad/s^3. A cross-check wants the ILP's feasible set exactly.
    app->Options()->SetNumericValue("bound_relax_factor", 0.0);
    Ipopt::ApplicationReturnStatus status = app->Initialize();
    if (status == Ipopt::Solve_Succeeded) status = app->OptimizeTNLP(tnlp);
    code = static_cast<int>(status);
    result.status = FromIpopt(status);
    const Ipopt::SmartPtr<Ipopt::SolveStatistics> statistics = app->Statistics();
    if (Ipopt::IsValid(statistics)) result.iterations = statistics->IterationCount();
    have_solution = nlp->Solution(&result.trajectory);
    result.time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  } catch (const std::exception& e) {
    result.status = IpoptStatus::kFailed;
    result.message = std::string("Ipopt failed: ") + e.what() + ".";
    return result;
  } catch (...) {
    result.status = IpoptStatus::kFailed;
    result.message = "Ipopt failed with an exception that is not a std::exception.";
    return result;
  }
  result.dlcc_kg = result.trajectory.m_l;
  std::ostringstream text;
  text.precision(9);
  text << "Ipopt ended " << ToString(result.status) << " (return code " << code << ") after "
       << result.iterations << " iterations";
  if (have_solution) {
    const DiscreteCheck check = CheckDiscrete(model, constraints, result.trajectory);
    text << " at " << result.dlcc_kg << " kg; Euler defect " << check.defect
         << " rad/s, largest violation " << check.max_violation;
    if (!check.where.empty()) text << " (" << check.where << ")";
    text << ".";
    // Ipopt's "locally infeasible" at a point that is feasible: its restoration phase stopped
    // where the problem has no interior (a zero payload on a schedule whose ZMP rows all bind),
    // which proves nothing about the problem.
    if (result.status == IpoptStatus::kInfeasible && check.max_violation <= kFeasiblePoint && check.defect <= kFeasiblePoint) {
      text << " That last point satisfies every constraint and the Euler dynamics to " << kFeasiblePoint
           << ": Ipopt stopped at a feasible point it could not move from (no interior there), not at a "
              "proof that the problem is infeasible.";
    }
  } else {
    text << " without an iterate.";
  }
  result.message = text.str();
  return result;
}

}  // namespace dlcc::engine

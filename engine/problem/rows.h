// The constraint rows of the DLCC problems (docs/METHOD.md section 3), each family written once:
// torque-speed, joint limits, ZMP and jerk. The given path (rows affine in the payload), the ILP
// (its defect, its LP rows, its check of a discrete trajectory), the continuous verification and
// the Ipopt cross-check all evaluate and linearise their rows here, so a row means the same thing,
// in the same unit, everywhere.
//
// Conventions. An excess is > 0 where a row is violated and <= 0 a margin, in the row's own unit
// (N m, rad, m, rad/s^3); its natural size (the stall torque, 1 rad, the foot's length, the jerk
// limit) makes kinds comparable: excess / size is the scaled excess the ILP's defect and the
// verification's verdict use. Sides come in the order {upper, lower}.
// Thread-safety: the functions are pure; ZmpRows and PointRows keep constants only. Callers pass
// their own DynamicsData workspace.
#pragma once

#include <array>
#include <cmath>
#include <optional>

#include <Eigen/Core>

#include "engine/dynamics/dynamics.h"
#include "engine/model/model.h"
#include "engine/problem/constraints.h"

namespace dlcc::engine {

// A scalar function at one point of an interval, linearised in the variables there:
//   value + d_x (X - X_bar) + d_tau (tau - tau_bar) + d_tau_end (tau_end - tau_end_bar)
//   + d_m (m_l - m_bar),
// X = [q; q'] the point's state, tau the interval's torque, tau_end the torque it ramps to under
// the linear hold (d_tau_end empty otherwise).
struct Linearized {
  double value = 0.0;
  Eigen::RowVectorXd d_x, d_tau, d_tau_end;
  double d_m = 0.0;
  // Under the linear hold at fraction theta: what d_tau holds (the derivative by the torque at
  // the point) splits into (1 - theta) for tau and theta for tau_end.
  void SplitTorque(bool linear, double theta) {
    if (!linear) return;
    d_tau_end = theta * d_tau;
    d_tau *= 1.0 - theta;
  }
};

// Torque-speed (Eq. 36-40): LowerTorque(q') <= tau <= UpperTorque(q'), the motor's line, which is
// |tau + k2 q'| <= k1: exactly linear in (tau, q').
struct TorqueSpeedRows {
  // {tau - UpperTorque(q'), LowerTorque(q') - tau}, N m.
  static std::array<double, 2> Excess(const Motor& motor, double tau, double qd) {
    return {tau - motor.UpperTorque(qd), motor.LowerTorque(qd) - tau};
  }
  static double Size(const Motor& motor) { return motor.stall_torque_Nm; }
  // The motor's load tau + k2 q', within [-k1, k1].
  static double Load(const Motor& motor, double tau, double qd) { return tau + motor.Slope() * qd; }
  // The load tau + k2 q' of joint i at a point of n joints, which the LP bounds to [-k1, k1]:
  // d_tau = e_i, d_x = k2 e_{n+i}.
  static Linearized LinearizeLoad(const Motor& motor, int i, int n, double tau, double qd);
  // The rows of a given path as a + m_l b <= c, with tau = tau_0 + m_l tau_p from the inverse
  // dynamics: {a, b, c} of each side.
  static std::array<std::array<double, 3>, 2> AffineInPayload(const Motor& motor, double tau_0, double tau_p,
                                                              double qd);
};

// Joint limits: q_min <= q <= q_max, rad; an infinite limit gives an excess of -inf.
struct JointLimitRows {
  static std::array<double, 2> Excess(const Model& model, int i, double q) {
    return {q - model.q_upper_rad[i], model.q_lower_rad[i] - q};
  }
  static double Size() { return 1.0; }
};

// ZMP (Eq. 32) undivided: N - upper D <= 0 and lower D - N <= 0, over the robot's weight at rest W
// (a constant), so the rows have no pole where the ground force D nears zero, and their sum says
// D >= 0 (dynamics.h ZmpTerms). Requires model.support.
class ZmpRows {
 public:
  ZmpRows(const Model& model, DynamicsData& data);
  // {(N - upper D), (lower D - N)} / W, metres.
  std::array<double, 2> Excess(const ZmpTerms& z, double m_l) const;
  // Side 0 (upper) or 1 (lower) linearised at a point with q'' = f(X, tau, m_l): the chain rule
  // through f's Jacobians `f`. *out's vectors are resized to fit; the gradient itself is a temporary.
  void Linearize(const ZmpDerivatives& z, const ForwardDynamicsJacobians& f, double m_l, int side,
                 Linearized* out) const;
  // A side undivided as a + m_l b (<= 0), without the division by W: the given path's form.
  // Every side is against the support's extent the terms carry (their time's phase).
  static std::array<double, 2> AffineInPayload(const ZmpTerms& z, int side);
  double weight() const { return weight_; }
  double Size() const { return support_.toe_m + support_.heel_m; }
  static double Bound(const ZmpTerms& z, int side) { return side == 0 ? z.upper_x_m : z.lower_x_m; }

 private:
  Support support_;
  double weight_ = 1.0;
};

// Jerk (Eq. 33 and docs/METHOD.md section 8), |q'''| <= limit per joint. Three measures, one per
// discrete model: the Euler grid's finite difference of the node speeds, the mean q''' over an
// interval (the change of q'' = f from node to node; what the continuous model's LP bounds and the
// verification measures), and under the linear hold the smooth q''' at a point.
struct JerkRows {
  // (q'(j+2) - 2 q'(j+1) + q'(j)) / p^2.
  static double Difference(double qd_0, double qd_1, double qd_2, double p) {
    return (qd_2 - 2.0 * qd_1 + qd_0) / (p * p);
  }
  // (q''(t_j+1 +) - q''(t_j +)) / p.
  static double IntervalMean(double qdd_begin, double qdd_end, double p) { return (qdd_end - qdd_begin) / p; }
  // q''' = f_q q' + f_q' q'' + f_tau tau', q'' = f, from f's Jacobians at the point.
  static Eigen::VectorXd Smooth(const ForwardDynamicsJacobians& f, const Eigen::Ref<const Eigen::VectorXd>& qd,
                                const Eigen::VectorXd& tau_dot) {
    return f.d_q * qd + f.d_qd * f.qdd + f.d_tau * tau_dot;
  }
  static double Excess(double jerk, double limit) { return std::abs(jerk) - limit; }
};

// The smooth q''' (JerkRows::Smooth) at state x under the torque tau with slope tau_dot, linearised
// in the state, the torque at the point and m_l by central differences of the exact first
// derivatives (Jets); exactly linear in tau' (coefficient f_tau).
struct SmoothJerk {
  Eigen::VectorXd value;                    // n
  Eigen::MatrixXd d_x, d_tau, d_tau_dot;    // n x 2n, n x n, n x n
  Eigen::VectorXd d_m;                      // n
};
// The value alone; leaves f's Jacobians there in *f.
Eigen::VectorXd SmoothJerkValue(const Model& model, DynamicsData& data, const Eigen::VectorXd& x,
                                const Eigen::VectorXd& tau, const Eigen::VectorXd& tau_dot, double m_l,
                                ForwardDynamicsJacobians* f);
SmoothJerk LinearizeSmoothJerk(const Model& model, DynamicsData& data, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& tau, const Eigen::VectorXd& tau_dot, double m_l);

// The rows that hold at every point of a trajectory, evaluated at one point: the torque-speed rows
// of the torque acting there, the finite joint limits, the ZMP (q'' given) and, where q''' is a
// function (the linear hold), the smooth jerk (q''' given). What a caller asks for is in `Kinds`.
class PointRows {
 public:
  struct Kinds {
    bool torque_speed = false, joint_limits = false, zmp = false, smooth_jerk = false;
  };
  PointRows(const Model& model, const ConstraintSet& constraints, DynamicsData& data);
  // Every row the set states that holds pointwise (smooth jerk only when `linear_hold`).
  Kinds Stated(bool linear_hold) const;
  // emit(kind, joint (-1 for the ZMP), side, excess, limit) for every row of `kinds` at the point
  // (q, q') under the torque tau with payload m_l, q'' = qdd (used by the ZMP) and q''' = jerk (used by the
  // smooth jerk; may be null otherwise), in the order torque-speed, joint limits, jerk per joint,
  // then the ZMP.
  template <class Emit>
  void Evaluate(const Kinds& kinds, DynamicsData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::VectorXd& tau, double m_l,
                const Eigen::VectorXd& qdd, const Eigen::VectorXd* jerk, Emit&& emit) const;
  // The natural size of a row of `kind` on `joint`.
  double Size(ConstraintKind kind, int joint) const;
  const ZmpRows& zmp() const { return *zmp_; }

 private:
  const Model& model_;
  const ConstraintSet& constraints_;
  std::optional<ZmpRows> zmp_;
};

template <class Emit>
void PointRows::Evaluate(const Kinds& kinds, DynamicsData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                         const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::VectorXd& tau, double m_l,
                         const Eigen::VectorXd& qdd, const Eigen::VectorXd* jerk, Emit&& emit) const {
  const int n = model_.dof();
  for (int i = 0; i < n; ++i) {
    if (kinds.torque_speed) {
      const Motor& motor = model_.motors[i];
      const std::array<double, 2> excess = TorqueSpeedRows::Excess(motor, tau[i], qd[i]);
      emit(ConstraintKind::kTorqueSpeed, i, Side::kUpper, excess[0], motor.UpperTorque(qd[i]));
      emit(ConstraintKind::kTorqueSpeed, i, Side::kLower, excess[1], motor.LowerTorque(qd[i]));
    }
    if (kinds.joint_limits) {
      const std::array<double, 2> excess = JointLimitRows::Excess(model_, i, q[i]);
      if (std::isfinite(model_.q_upper_rad[i])) {
        emit(ConstraintKind::kJointLimits, i, Side::kUpper, excess[0], model_.q_upper_rad[i]);
      }
      if (std::isfinite(model_.q_lower_rad[i])) {
        emit(ConstraintKind::kJointLimits, i, Side::kLower, excess[1], model_.q_lower_rad[i]);
      }
    }
    if (kinds.smooth_jerk) {
      const double limit = (*constraints_.jerk_max_rad_s3)[i], value = (*jerk)[i];
      emit(ConstraintKind::kJerk, i, value >= 0.0 ? Side::kUpper : Side::kLower, JerkRows::Excess(value, limit),
           value >= 0.0 ? limit : -limit);
    }
  }
  if (kinds.zmp) {
    const ZmpTerms z = ComputeZmp(model_, data, q, qd, qdd);
    const std::array<double, 2> excess = zmp_->Excess(z, m_l);
    emit(ConstraintKind::kZmp, -1, Side::kUpper, excess[0], ZmpRows::Bound(z, 0));
    emit(ConstraintKind::kZmp, -1, Side::kLower, excess[1], ZmpRows::Bound(z, 1));
  }
}

}  // namespace dlcc::engine

#include "engine/problem/rows.h"

#include <algorithm>

#include "engine/util/demand.h"

namespace dlcc::engine {

Linearized TorqueSpeedRows::LinearizeLoad(const Motor& motor, int i, int n, double tau, double qd) {
  Linearized load;
  load.value = Load(motor, tau, qd);
  load.d_x = Eigen::RowVectorXd::Zero(2 * n);
  load.d_x[n + i] = motor.Slope();
  load.d_tau = Eigen::RowVectorXd::Zero(n);
  load.d_tau[i] = 1.0;
  return load;
}

std::array<std::array<double, 3>, 2> TorqueSpeedRows::AffineInPayload(const Motor& motor, double tau_0,
                                                                      double tau_p, double qd) {
  // tau <= k1 - k2 q' and -tau <= k1 + k2 q'.
  return {{{tau_0, tau_p, motor.UpperTorque(qd)}, {-tau_0, -tau_p, -motor.LowerTorque(qd)}}};
}

ZmpRows::ZmpRows(const Model& model, DynamicsData& data) {
  DLCC_DEMAND(model.support.has_value());
  support_ = *model.support;
  weight_ = RestWeight(model, data);
}

std::array<double, 2> ZmpRows::Excess(const ZmpTerms& z, double m_l) const {
  return ZmpExcessBySide(z, m_l, z.lower_x_m, z.upper_x_m, weight_);
}

void ZmpRows::Linearize(const ZmpDerivatives& z, const ForwardDynamicsJacobians& f, double m_l, int side,
                        Linearized* out) const {
  const int n = static_cast<int>(f.qdd.size());
  const double sign = side == 0 ? 1.0 : -1.0;
  const double bound = Bound(z.value, side);
  const double g = sign * (z.value.N(m_l) - bound * z.value.D(m_l));
  // The gradient of the undivided side in (q, q', q''), then through q'' = f.
  const Eigen::RowVectorXd grad =
      sign * (z.numerator_0 + m_l * z.numerator_p - bound * (z.denominator_0 + m_l * z.denominator_p));
  const auto g_qdd = grad.segment(2 * n, n);
  out->value = g / weight_;
  out->d_x.resize(2 * n);
  out->d_x << grad.segment(0, n) + g_qdd * f.d_q, grad.segment(n, n) + g_qdd * f.d_qd;
  out->d_x /= weight_;
  out->d_tau = g_qdd * f.d_tau / weight_;
  out->d_tau_end.resize(0);
  out->d_m = (sign * (z.value.numerator_p - bound * z.value.denominator_p) + g_qdd.dot(f.d_m_l)) / weight_;
}

std::array<double, 2> ZmpRows::AffineInPayload(const ZmpTerms& z, int side) {
  const double upper = z.upper_x_m, lower = z.lower_x_m;
  if (side == 0) return {z.numerator_0 - upper * z.denominator_0, z.numerator_p - upper * z.denominator_p};
  return {lower * z.denominator_0 - z.numerator_0, lower * z.denominator_p - z.numerator_p};
}

Eigen::VectorXd SmoothJerkValue(const Model& model, DynamicsData& data, const Eigen::VectorXd& x,
                                const Eigen::VectorXd& tau, const Eigen::VectorXd& tau_dot, double m_l,
                                ForwardDynamicsJacobians* f) {
  const int n = model.dof();
  ForwardDynamicsDerivatives(model, data, x.head(n), x.tail(n), tau, m_l, f);
  return JerkRows::Smooth(*f, x.tail(n), tau_dot);
}

SmoothJerk LinearizeSmoothJerk(const Model& model, DynamicsData& data, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& tau, const Eigen::VectorXd& tau_dot, double m_l) {
  const int n = model.dof();
  ForwardDynamicsJacobians f(n);
  auto jerk = [&](const Eigen::VectorXd& at, const Eigen::VectorXd& torque, double mass) {
    return SmoothJerkValue(model, data, at, torque, tau_dot, mass, &f);
  };
  SmoothJerk out;
  out.value = jerk(x, tau, m_l);
  out.d_tau_dot = f.d_tau;
  out.d_x.resize(n, 2 * n);
  out.d_tau.resize(n, n);
  constexpr double kRelativeStep = 1e-6;
  for (int k = 0; k < 2 * n; ++k) {
    const double e = kRelativeStep * std::max(1.0, std::abs(x[k]));
    Eigen::VectorXd plus = x, minus = x;
    plus[k] += e;
    minus[k] -= e;
    out.d_x.col(k) = (jerk(plus, tau, m_l) - jerk(minus, tau, m_l)) / (2.0 * e);
  }
  for (int k = 0; k < n; ++k) {
    const double e = kRelativeStep * std::max(1.0, std::abs(tau[k]));
    Eigen::VectorXd plus = tau, minus = tau;
    plus[k] += e;
    minus[k] -= e;
    out.d_tau.col(k) = (jerk(x, plus, m_l) - jerk(x, minus, m_l)) / (2.0 * e);
  }
  const double e = kRelativeStep * std::max(1.0, m_l);
  out.d_m = (jerk(x, tau, m_l + e) - jerk(x, tau, m_l - e)) / (2.0 * e);
  return out;
}

PointRows::PointRows(const Model& model, const ConstraintSet& constraints, DynamicsData& data)
    : model_(model), constraints_(constraints) {
  if (constraints.zmp) zmp_.emplace(model, data);
}

PointRows::Kinds PointRows::Stated(bool linear_hold) const {
  Kinds kinds;
  kinds.torque_speed = constraints_.torque_speed;
  kinds.joint_limits = constraints_.joint_limits;
  kinds.zmp = constraints_.zmp;
  kinds.smooth_jerk = constraints_.jerk_max_rad_s3.has_value() && linear_hold;
  return kinds;
}

double PointRows::Size(ConstraintKind kind, int joint) const {
  double size = 1.0;
  switch (kind) {
    case ConstraintKind::kTorqueSpeed:
      size = TorqueSpeedRows::Size(model_.motors[joint]);
      break;
    case ConstraintKind::kJointLimits:
      size = JointLimitRows::Size();
      break;
    case ConstraintKind::kZmp:
      size = zmp_ ? zmp_->Size() : 1.0;
      break;
    case ConstraintKind::kJerk:
      size = (*constraints_.jerk_max_rad_s3)[joint];
      break;
  }
  return size > 0.0 && std::isfinite(size) ? size : 1.0;
}

}  // namespace dlcc::engine

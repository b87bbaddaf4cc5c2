#include "engine/path/joint_trajectory.h"

#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace dlcc::engine {
namespace {

// Step of the central difference for q_sss, in path parameter units.
constexpr double kThirdDerivativeStep = 1e-4;

std::string FormatPoint(const Eigen::Vector3d& p, const ToolCoordinates& coordinates) {
  std::ostringstream text;
  text.precision(6);
  text << "(";
  const char* names[] = {"x", "y", "z"};
  bool first = true;
  for (int k = 0; k < 3; ++k) {
    if (!coordinates.position[k]) continue;
    text << (first ? "" : ", ") << names[k] << " " << p[k];
    first = false;
  }
  text << ") m";
  if (coordinates.orientation == OrientationMode::kFull) text << " with the tool's orientation";
  if (coordinates.orientation == OrientationMode::kToolAxis) text << " with the tool axis' direction";
  return text.str();
}

}  // namespace

JointTrajectory::JointTrajectory(const Model& model, const Task& task)
    : model_(model),
      task_(task),
      ik_(model, task.coordinates),
      data_(model),
      tool_(model.dof()) {}

std::optional<PathFailure> JointTrajectory::Start() {
  if (task_.space == Task::Space::kJoint) {
    task_.path.Evaluate(0.0, &curve_);
    start_q_ = curve_.value;
    return std::nullopt;
  }
  task_.path.Evaluate(0.0, &curve_);
  const ToolTarget target = task_.TargetAt(0.0, curve_.value);
  const Eigen::VectorXd* seed = task_.ik_seed_rad ? &*task_.ik_seed_rad : nullptr;
  IkResult ik = ik_.SolveGlobal(target, seed);
  if (!ik.converged()) {
    PathFailure failure;
    failure.t_s = 0.0;
    failure.point_m = target.position_m;
    failure.distance_m = ik.residual_m;
    failure.message = "path point " + FormatPoint(target.position_m, task_.coordinates) +
                      " at t = 0 s is out of reach: the closest reachable point is " +
                      std::to_string(ik.residual_m) + " m away";
    return failure;
  }
  start_q_ = ik.q;
  if (task_.Redundant() && !ResolvePosture(target, &start_q_)) {
    PathFailure failure;
    failure.t_s = 0.0;
    failure.point_m = target.position_m;
    failure.message = "path point " + FormatPoint(target.position_m, task_.coordinates) +
                      " at t = 0 s: no configuration nearest the posture was found within the " +
                      "joint limits from the inverse kinematics solution";
    return failure;
  }
  return std::nullopt;
}

bool JointTrajectory::ResolvePosture(const ToolTarget& target, Eigen::VectorXd* q) {
  // Newton on the optimality conditions of min (q - p)^T W (q - p) / 2 s.t. r(q) = 0:
  //   [H  J^T] [dq]   [-W (q - p)]
  //   [J   0 ] [mu] = [   -r     ],  H = W + sum_i lambda_i d2 r_i / dq2,
  // with lambda the least-squares multipliers at q and the curvature term by central
  // differences of J^T lambda. It converges quadratically near the minimum; a step longer than
  // kMaxStep_rad falls back to the Gauss-Newton step (back to the task by the weighted
  // pseudo-inverse, towards the posture within the task's null space).
  constexpr double kMaxStep_rad = 0.3;
  constexpr double kCurvatureStep = 1e-6;
  const int n = model_.dof();
  const Eigen::VectorXd& w = task_.posture_weights;
  const Eigen::VectorXd w_inv = w.cwiseInverse();
  Eigen::VectorXd r, r_unused;
  Eigen::MatrixXd J, J_plus, J_minus;
  for (int iteration = 0; iteration < 100; ++iteration) {
    ik_.Evaluate(*q, target, &r, &J);
    const int m = static_cast<int>(r.size());
    const Eigen::VectorXd gradient = w.cwiseProduct(*q - task_.posture_rad);
    const Eigen::LDLT<Eigen::MatrixXd> JJt(J * J.transpose());
    if (JJt.info() != Eigen::Success || !(JJt.vectorD().cwiseAbs().minCoeff() > 1e-12)) return false;
    const Eigen::VectorXd lambda = -JJt.solve(J * gradient);
    Eigen::MatrixXd H = w.asDiagonal();
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd plus = *q, minus = *q;
      plus[k] += kCurvatureStep;
      minus[k] -= kCurvatureStep;
      ik_.Evaluate(plus, target, &r_unused, &J_plus);
      ik_.Evaluate(minus, target, &r_unused, &J_minus);
      H.col(k) += (J_plus - J_minus).transpose() * lambda / (2.0 * kCurvatureStep);
    }
    H = (0.5 * (H + H.transpose())).eval();
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
    K.topLeftCorner(n, n) = H;
    K.topRightCorner(n, m) = J.transpose();
    K.bottomLeftCorner(m, n) = J;
    Eigen::VectorXd rhs(n + m);
    rhs << -gradient, -r;
    Eigen::VectorXd step = Eigen::FullPivLU<Eigen::MatrixXd>(K).solve(rhs).head(n);
    if (!step.allFinite() || step.norm() > kMaxStep_rad) {
      const Eigen::MatrixXd JW = J * w_inv.asDiagonal();
      const Eigen::LDLT<Eigen::MatrixXd> A(JW * J.transpose());
      const Eigen::VectorXd pull = task_.posture_rad - *q;
      step = -JW.transpose() * A.solve(r) + (pull - JW.transpose() * A.solve(J * pull));
      if (step.norm() > kMaxStep_rad) step *= kMaxStep_rad / step.norm();
    }
    *q += step;
    if (!q->allFinite()) return false;
    if (r.norm() <= 1e-14 && step.norm() <= 1e-13) break;
  }
  ik_.Evaluate(*q, target, &r, &J);
  for (int k = 0; k < n; ++k) {
    if ((*q)[k] < model_.q_lower_rad[k] || (*q)[k] > model_.q_upper_rad[k]) return false;
  }
  return r.norm() <= 1e-12;
}

std::optional<PathFailure> JointTrajectory::RedundantGeometryAt(double s, double t_s,
                                                                const Eigen::VectorXd& seed,
                                                                Geometry* out) {
  // h trades truncation (h^4, from the five-point stencils) against the resolution's noise
  // (1e-14 / h^2 on q_ss).
  constexpr double h = 1e-3;
  Eigen::VectorXd q[5];  // at s - 2h, s - h, s, s + h, s + 2h
  const int order[] = {2, 3, 1, 4, 0};
  for (int index : order) {
    const double at = s + (index - 2) * h;
    q[index] = index == 2 ? seed : (std::abs(index - 2) == 1 ? q[2] : q[index == 4 ? 3 : 1]);
    task_.path.Evaluate(at, &curve_);
    const ToolTarget target = task_.TargetAt(at, curve_.value);
    if (!ResolvePosture(target, &q[index])) {
      PathFailure failure;
      failure.t_s = t_s;
      failure.point_m = target.position_m;
      failure.message = "path point " + FormatPoint(target.position_m, task_.coordinates) +
                        " at t = " + std::to_string(t_s) + " s: the configuration nearest the " +
                        "posture could not be followed there (out of reach, at a singularity or " +
                        "beyond a joint limit)";
      return failure;
    }
  }
  out->q = q[2];
  out->q_s = (q[0] - 8.0 * q[1] + 8.0 * q[3] - q[4]) / (12.0 * h);
  out->q_ss = (-q[0] + 16.0 * q[1] - 30.0 * q[2] + 16.0 * q[3] - q[4]) / (12.0 * h * h);
  task_.path.Evaluate(s, &curve_);
  return std::nullopt;
}

std::optional<PathFailure> JointTrajectory::GeometryAt(double s, double t_s,
                                                       const Eigen::VectorXd& seed,
                                                       Geometry* out) {
  task_.path.Evaluate(s, &curve_);
  if (task_.space == Task::Space::kJoint) {
    out->q = curve_.value;
    out->q_s = curve_.d1;
    out->q_ss = curve_.d2;
    return std::nullopt;
  }
  if (task_.Redundant()) return RedundantGeometryAt(s, t_s, seed, out);
  const ToolTarget target = task_.TargetAt(s, curve_.value);
  IkResult ik = ik_.Track(target, seed);
  if (!ik.converged()) {
    PathFailure failure;
    failure.t_s = t_s;
    failure.point_m = target.position_m;
    failure.distance_m = ik.residual_m;
    failure.message = "path point " + FormatPoint(target.position_m, task_.coordinates) +
                      " at t = " + std::to_string(t_s) + " s is out of reach within the joint " +
                      "limits: the closest reachable point is " + std::to_string(ik.residual_m) +
                      " m away";
    return failure;
  }
  out->q = ik.q;
  // Differential kinematics on the task's coordinates: A q_s = b1 and A q_ss = b2, where b2 holds
  // what the path asks of the second derivative less what q_s alone produces (tool_ at q' = q_s,
  // q'' = 0, no gravity: dJ/ds q_s for the point, the angular acceleration for the orientation).
  const ToolCoordinates& c = task_.coordinates;
  const int n = model_.dof();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  ComputeToolKinematics(model_, data_, out->q, zero, zero, &tool_);
  Eigen::MatrixXd A(c.Count(), n);
  Eigen::VectorXd b1(c.Count()), b2(c.Count());
  int row = 0;
  for (int k = 0; k < 3; ++k) {
    if (!c.position[k]) continue;
    A.row(row) = tool_.jacobian.row(k);
    b1[row++] = curve_.d1[k];
  }
  const Eigen::Vector3d axis = tool_.rotation * c.tool_axis;
  Eigen::Vector3d across[2];
  if (c.orientation == OrientationMode::kFull) {
    A.middleRows<3>(row) = tool_.angular_jacobian;
    b1.segment<3>(row) = task_.OrientationRatePerS();
  } else if (c.orientation == OrientationMode::kToolAxis) {
    AcrossDirection(target.direction, &across[0], &across[1]);
    for (int i = 0; i < 2; ++i) {
      A.row(row + i) = axis.cross(across[i]).transpose() * tool_.angular_jacobian;
      b1[row + i] = 0.0;
    }
  }
  Eigen::PartialPivLU<Eigen::MatrixXd> lu(A);
  const double det = std::abs(lu.determinant());
  if (!(det > 1e-10)) {
    PathFailure failure;
    failure.t_s = t_s;
    failure.point_m = target.position_m;
    failure.message = "the robot is at a singular configuration at t = " + std::to_string(t_s) +
                      " s, point " + FormatPoint(target.position_m, c) +
                      ": the path's velocity cannot be followed there";
    return failure;
  }
  out->q_s = lu.solve(b1);
  ComputeToolKinematics(model_, data_, out->q, out->q_s, zero, &tool_);
  row = 0;
  for (int k = 0; k < 3; ++k) {
    if (c.position[k]) b2[row++] = curve_.d2[k] - tool_.acceleration_m_s2[k];
  }
  if (c.orientation == OrientationMode::kFull) {
    // The slerp turns at a constant rate: the angular acceleration per s^2 is zero.
    b2.segment<3>(row) = -tool_.angular_acceleration_rad_s2;
  } else if (c.orientation == OrientationMode::kToolAxis) {
    // e_i . a stays 0: (a x e_i) . (w_ss) = -e_i . (w x (w x a)), w_ss = A q_ss + alpha_0.
    const Eigen::Vector3d& w = tool_.angular_velocity_rad_s;
    for (int i = 0; i < 2; ++i) {
      b2[row + i] = -axis.cross(across[i]).dot(tool_.angular_acceleration_rad_s2) -
                    across[i].dot(w.cross(w.cross(axis)));
    }
  }
  out->q_ss = lu.solve(b2);
  return std::nullopt;
}

std::optional<PathFailure> JointTrajectory::At(double t_s, const Eigen::VectorXd& seed_q,
                                               JointState* out, bool with_jerk) {
  const TimeLawValue law = EvaluateTimeLaw(task_.time_law, t_s, task_.duration_s);
  Geometry g;
  if (auto failure = GeometryAt(law.s, t_s, seed_q, &g)) return failure;
  Eigen::VectorXd q_sss;
  if (task_.space == Task::Space::kJoint) {
    q_sss = curve_.d3;
  } else if (!with_jerk) {
    q_sss = Eigen::VectorXd::Zero(model_.dof());
  } else if (auto failure = ThirdDerivative(law.s, t_s, g, &q_sss)) {
    return failure;
  }
  last_ = g;
  last_s_ = law.s;
  Assemble(t_s, law, g, q_sss, out);
  return std::nullopt;
}

std::optional<PathFailure> JointTrajectory::ThirdDerivative(double s, double t_s, const Geometry& g,
                                                            Eigen::VectorXd* q_sss) {
  // Second-order predictors make each of these a one-step Newton solve.
  const double h = kThirdDerivativeStep;
  const Eigen::VectorXd curvature = (0.5 * h * h) * g.q_ss;
  Geometry plus, minus;
  if (auto failure = GeometryAt(s + h, t_s, g.q + h * g.q_s + curvature, &plus)) return failure;
  if (auto failure = GeometryAt(s - h, t_s, g.q - h * g.q_s + curvature, &minus)) return failure;
  *q_sss = (plus.q_ss - minus.q_ss) / (2.0 * h);
  return std::nullopt;
}

void JointTrajectory::Assemble(double t_s, const TimeLawValue& law, const Geometry& g,
                               const Eigen::VectorXd& q_sss, JointState* out) {
  out->t_s = t_s;
  out->q = g.q;
  out->qd = g.q_s * law.s_t;
  out->qdd = g.q_ss * (law.s_t * law.s_t) + g.q_s * law.s_tt;
  out->qddd = q_sss * (law.s_t * law.s_t * law.s_t) + 3.0 * g.q_ss * (law.s_t * law.s_tt) +
              g.q_s * law.s_ttt;
}

std::optional<PathFailure> JointTrajectory::Sample(int samples, std::vector<JointState>* out) {
  if (start_q_.size() == 0) {
    if (auto failure = Start()) return failure;
  }
  out->resize(samples);
  std::vector<Geometry> geometry(samples);
  std::vector<TimeLawValue> laws(samples);
  std::vector<double> times(samples);
  Eigen::VectorXd seed = start_q_;
  for (int k = 0; k < samples; ++k) {
    times[k] = task_.duration_s * static_cast<double>(k) / static_cast<double>(samples - 1);
    laws[k] = EvaluateTimeLaw(task_.time_law, times[k], task_.duration_s);
    if (k > 0) {
      // Second-order predictor along the path from the previous sample.
      const double ds = laws[k].s - laws[k - 1].s;
      const Geometry& p = geometry[k - 1];
      seed = p.q + ds * p.q_s + (0.5 * ds * ds) * p.q_ss;
    }
    if (auto failure = GeometryAt(laws[k].s, times[k], seed, &geometry[k])) return failure;
  }
  // q_sss: a three-point difference of q_ss between neighbouring samples where they are far
  // enough apart in s to be accurate, a local central difference elsewhere (the ends).
  Eigen::VectorXd q_sss;
  for (int k = 0; k < samples; ++k) {
    const double h1 = k > 0 ? laws[k].s - laws[k - 1].s : 0.0;
    const double h2 = k + 1 < samples ? laws[k + 1].s - laws[k].s : 0.0;
    if (task_.space == Task::Space::kJoint) {
      task_.path.Evaluate(laws[k].s, &curve_);
      q_sss = curve_.d3;
    } else if (h1 > kThirdDerivativeStep && h2 > kThirdDerivativeStep) {
      q_sss = (-h2 / (h1 * (h1 + h2))) * geometry[k - 1].q_ss +
              ((h2 - h1) / (h1 * h2)) * geometry[k].q_ss +
              (h1 / (h2 * (h1 + h2))) * geometry[k + 1].q_ss;
    } else if (auto failure = ThirdDerivative(laws[k].s, times[k], geometry[k], &q_sss)) {
      return failure;
    }
    Assemble(times[k], laws[k], geometry[k], q_sss, &(*out)[k]);
  }
  last_ = geometry.back();
  last_s_ = laws.back().s;
  return std::nullopt;
}

}  // namespace dlcc::engine

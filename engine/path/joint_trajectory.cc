#include "engine/path/joint_trajectory.h"

#include <cmath>
#include <sstream>

#include <Eigen/LU>

namespace dlcc::engine {
namespace {

// Step of the central difference for q_sss, in path parameter units.
constexpr double kThirdDerivativeStep = 1e-4;

Eigen::VectorXd Select(const Eigen::VectorXd& v, const std::array<bool, 3>& mask) {
  Eigen::VectorXd out(static_cast<int>(mask[0]) + static_cast<int>(mask[1]) +
                      static_cast<int>(mask[2]));
  int row = 0;
  for (int k = 0; k < 3; ++k) {
    if (mask[k]) out[row++] = v[k];
  }
  return out;
}

std::string FormatPoint(const Eigen::Vector3d& p, const std::array<bool, 3>& mask) {
  std::ostringstream text;
  text.precision(6);
  text << "(";
  const char* names[] = {"x", "y", "z"};
  bool first = true;
  for (int k = 0; k < 3; ++k) {
    if (!mask[k]) continue;
    text << (first ? "" : ", ") << names[k] << " " << p[k];
    first = false;
  }
  text << ") m";
  return text.str();
}

}  // namespace

JointTrajectory::JointTrajectory(const Model& model, const Task& task)
    : model_(model),
      task_(task),
      ik_(model, task.constrained),
      data_(model),
      tool_(model.dof()) {}

std::optional<PathFailure> JointTrajectory::Start() {
  if (task_.space == Task::Space::kJoint) {
    task_.path.Evaluate(0.0, &curve_);
    start_q_ = curve_.value;
    return std::nullopt;
  }
  task_.path.Evaluate(0.0, &curve_);
  const Eigen::Vector3d target = curve_.value;
  const Eigen::VectorXd* seed = task_.ik_seed_rad ? &*task_.ik_seed_rad : nullptr;
  IkResult ik = ik_.SolveGlobal(target, seed);
  if (!ik.converged) {
    PathFailure failure;
    failure.t_s = 0.0;
    failure.point_m = target;
    failure.distance_m = ik.residual_m;
    failure.message = "path point " + FormatPoint(target, task_.constrained) +
                      " at t = 0 s is out of reach: the closest reachable point is " +
                      std::to_string(ik.residual_m) + " m away";
    return failure;
  }
  start_q_ = ik.q;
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
  const Eigen::Vector3d target = curve_.value;
  IkResult ik = ik_.Track(target, seed);
  if (!ik.converged) {
    PathFailure failure;
    failure.t_s = t_s;
    failure.point_m = target;
    failure.distance_m = ik.residual_m;
    failure.message = "path point " + FormatPoint(target, task_.constrained) + " at t = " +
                      std::to_string(t_s) + " s is out of reach within the joint limits: the " +
                      "closest reachable point is " + std::to_string(ik.residual_m) + " m away";
    return failure;
  }
  out->q = ik.q;
  Eigen::Vector3d p;
  Eigen::MatrixXd full(3, model_.dof());
  ComputeToolJacobian(model_, data_, out->q, &p, full);
  Eigen::MatrixXd J(ik_.residual_count(), model_.dof());
  int row = 0;
  for (int k = 0; k < 3; ++k) {
    if (task_.constrained[k]) J.row(row++) = full.row(k);
  }
  Eigen::PartialPivLU<Eigen::MatrixXd> lu(J);
  const double det = std::abs(lu.determinant());
  if (!(det > 1e-10)) {
    PathFailure failure;
    failure.t_s = t_s;
    failure.point_m = target;
    failure.message = "the robot is at a singular configuration at t = " + std::to_string(t_s) +
                      " s, point " + FormatPoint(target, task_.constrained) +
                      ": the path's velocity cannot be followed there";
    return failure;
  }
  out->q_s = lu.solve(Select(curve_.d1, task_.constrained));
  // (dJ/ds) q_s is the tool acceleration for q' = q_s, q'' = 0, without gravity.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model_.dof());
  ComputeToolKinematics(model_, data_, out->q, out->q_s, zero, &tool_);
  out->q_ss = lu.solve(Select(Eigen::VectorXd(curve_.d2 - Eigen::VectorXd(tool_.acceleration_m_s2)),
                              task_.constrained));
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

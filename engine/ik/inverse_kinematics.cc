#include "engine/ik/inverse_kinematics.h"

#include <cmath>
#include <limits>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/tiny_solver.h>

namespace dlcc::engine {
namespace {

// Ceres cost with the analytic position Jacobian.
class ToolCost : public ceres::CostFunction {
 public:
  ToolCost(InverseKinematics* ik, const ToolTarget& target, int dof)
      : ik_(ik), target_(target), dof_(dof) {
    set_num_residuals(ik->residual_count());
    mutable_parameter_block_sizes()->push_back(dof);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(parameters[0], dof_);
    Eigen::VectorXd r;
    Eigen::MatrixXd J;
    ik_->Evaluate(q, target_, &r, &J);
    Eigen::Map<Eigen::VectorXd>(residuals, r.size()) = r;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      // Ceres wants row-major residuals x parameters.
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], J.rows(), J.cols()) = J;
    }
    return true;
  }

 private:
  InverseKinematics* ik_;
  ToolTarget target_;
  int dof_;
};

// TinySolver function: residuals and column-major Jacobian.
struct TinyToolFunction {
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = Eigen::Dynamic };
  InverseKinematics* ik;
  ToolTarget target;
  int dof;
  int NumResiduals() const { return ik->residual_count(); }
  int NumParameters() const { return dof; }
  bool operator()(const double* parameters, double* residuals, double* jacobian) const {
    const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(parameters, dof);
    Eigen::VectorXd r;
    Eigen::MatrixXd J;
    ik->Evaluate(q, target, &r, jacobian != nullptr ? &J : nullptr);
    Eigen::Map<Eigen::VectorXd>(residuals, r.size()) = r;
    if (jacobian != nullptr) Eigen::Map<Eigen::MatrixXd>(jacobian, J.rows(), J.cols()) = J;
    return true;
  }
};

}  // namespace

InverseKinematics::InverseKinematics(const Model& model, const ToolCoordinates& coordinates,
                                     IkOptions options)
    : model_(model),
      coordinates_(coordinates),
      residual_count_(coordinates.Count()),
      options_(options),
      data_(model),
      full_jacobian_(3, model.dof()),
      angular_jacobian_(3, model.dof()),
      residual_(residual_count_),
      jacobian_(residual_count_, model.dof()),
      lu_(model.dof()) {}

InverseKinematics::~InverseKinematics() = default;

namespace {

Eigen::Vector3d Vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

Eigen::Matrix3d Cross(const Eigen::Vector3d& u) {
  Eigen::Matrix3d m;
  m << 0.0, -u.z(), u.y(), u.z(), 0.0, -u.x(), -u.y(), u.x(), 0.0;
  return m;
}

}  // namespace

void AcrossDirection(const Eigen::Vector3d& direction, Eigen::Vector3d* e1, Eigen::Vector3d* e2) {
  // The world axis least aligned with the direction seeds the first perpendicular.
  Eigen::Index least = 0;
  direction.cwiseAbs().minCoeff(&least);
  *e1 = direction.cross(Eigen::Vector3d::Unit(least)).normalized();
  *e2 = direction.cross(*e1);
}

void InverseKinematics::Evaluate(const Eigen::VectorXd& q, const ToolTarget& target,
                                 Eigen::VectorXd* residual, Eigen::MatrixXd* jacobian) {
  Eigen::Vector3d p;
  Eigen::Matrix3d R;
  ComputeToolFrameJacobian(model_, data_, q, &p, &R, full_jacobian_, angular_jacobian_);
  residual->resize(residual_count_);
  if (jacobian != nullptr) jacobian->resize(residual_count_, model_.dof());
  int row = 0;
  for (int k = 0; k < 3; ++k) {
    if (!coordinates_.position[k]) continue;
    (*residual)[row] = p[k] - target.position_m[k];
    if (jacobian != nullptr) jacobian->row(row) = full_jacobian_.row(k);
    ++row;
  }
  if (coordinates_.orientation == OrientationMode::kFull) {
    // The Rodrigues vector of B = R*^T R, doubled: e = 2 tan(theta / 2) k = 2 S / t with
    // S = vee(B - B^T) = 2 sin(theta) k and t = 1 + tr(B) = 2 (1 + cos(theta)). It is theta k
    // near the target and grows without bound towards the 180-degree twin, so no solver stops
    // there. A joint turning about world axis w gives dB = [u]x B with u = R*^T w, hence
    // dS = vee(dB - dB^T) and dt = tr(dB).
    const Eigen::Matrix3d B = target.rotation.transpose() * R;
    const Eigen::Vector3d S = Vee(B - B.transpose());
    const double t = 1.0 + B.trace();
    residual->segment<3>(row) = (2.0 / t) * S;
    if (jacobian != nullptr) {
      for (int j = 0; j < model_.dof(); ++j) {
        const Eigen::Matrix3d U = Cross(target.rotation.transpose() * angular_jacobian_.col(j));
        const Eigen::Matrix3d dB = U * B;
        const Eigen::Vector3d dS = Vee(dB - dB.transpose());
        jacobian->block<3, 1>(row, j) = (2.0 / t) * dS - (2.0 * dB.trace() / (t * t)) * S;
      }
    }
  } else if (coordinates_.orientation == OrientationMode::kToolAxis) {
    // The tool axis a = R axis must equal the direction d. Its stereographic coordinates from
    // -d, e_i = 2 (c_i . a) / (1 + d . a) with c_1, c_2 unit across d, vanish only there (the
    // opposite direction is infinitely far). da = w x a: d(c . a) = (a x c) . w.
    const Eigen::Vector3d a = R * coordinates_.tool_axis;
    const Eigen::Vector3d& d = target.direction;
    Eigen::Vector3d c[2];
    AcrossDirection(d, &c[0], &c[1]);
    const double t = 1.0 + d.dot(a);
    for (int i = 0; i < 2; ++i) {
      (*residual)[row + i] = 2.0 * c[i].dot(a) / t;
      if (jacobian != nullptr) {
        jacobian->row(row + i) = ((2.0 / t) * a.cross(c[i]) - (2.0 * c[i].dot(a) / (t * t)) * a.cross(d))
                                     .transpose() * angular_jacobian_;
      }
    }
  }
}

void InverseKinematics::Judge(const Eigen::VectorXd& q, const ToolTarget& target, IkResult* result) {
  Evaluate(q, target, &residual_, nullptr);
  result->residual_m = residual_.norm();
  bool wrong_branch = false;
  if (coordinates_.orientation != OrientationMode::kFree) {
    // The residuals are sines: they vanish again when the tool is turned by 180 degrees.
    Eigen::Vector3d p;
    Eigen::Matrix3d R;
    ComputeToolFrameJacobian(model_, data_, q, &p, &R, full_jacobian_, angular_jacobian_);
    const double cosine = coordinates_.orientation == OrientationMode::kFull
                              ? 0.5 * ((target.rotation.transpose() * R).trace() - 1.0)
                              : (R * coordinates_.tool_axis).dot(target.direction);
    wrong_branch = !(cosine > 0.0);
  }
  result->message.clear();
  if (wrong_branch) {
    result->status = IkStatus::kWrongBranch;
    result->message = "The tool ended turned by more than 90 degrees from the target orientation.";
  } else if (!(result->residual_m <= options_.tolerance_m)) {
    result->status = IkStatus::kNotConverged;
    std::ostringstream text;
    text << "The tool ended " << result->residual_m << " m from the target (tolerance " << options_.tolerance_m
         << " m).";
    result->message = text.str();
  } else if (!WithinLimits(q)) {
    result->status = IkStatus::kOutsideJointLimits;
    result->message = "The target was met outside the joint limits.";
  } else {
    result->status = IkStatus::kConverged;
  }
}

const char* ToString(IkStatus status) {
  switch (status) {
    case IkStatus::kConverged:
      return "converged";
    case IkStatus::kNotConverged:
      return "not_converged";
    case IkStatus::kWrongBranch:
      return "wrong_branch";
    case IkStatus::kOutsideJointLimits:
      return "outside_joint_limits";
  }
  return "?";
}

bool InverseKinematics::WithinLimits(const Eigen::VectorXd& q) const {
  for (int k = 0; k < model_.dof(); ++k) {
    if (q[k] < model_.q_lower_rad[k] || q[k] > model_.q_upper_rad[k]) return false;
  }
  return true;
}

IkResult InverseKinematics::SolveBounded(const ToolTarget& target,
                                         const Eigen::VectorXd& seed) {
  const int n = model_.dof();
  IkResult result;
  result.q = seed;
  for (int k = 0; k < n; ++k) {
    result.q[k] = std::clamp(result.q[k], model_.q_lower_rad[k], model_.q_upper_rad[k]);
  }
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  problem.AddResidualBlock(new ToolCost(this, target, n), nullptr, result.q.data());
  for (int k = 0; k < n; ++k) {
    if (std::isfinite(model_.q_lower_rad[k])) {
      problem.SetParameterLowerBound(result.q.data(), k, model_.q_lower_rad[k]);
    }
    if (std::isfinite(model_.q_upper_rad[k])) {
      problem.SetParameterUpperBound(result.q.data(), k, model_.q_upper_rad[k]);
    }
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options_.max_iterations;
  solver_options.function_tolerance = 1e-16;
  solver_options.gradient_tolerance = 1e-16;
  solver_options.parameter_tolerance = 1e-14;
  solver_options.logging_type = ceres::SILENT;
  solver_options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  Judge(result.q, target, &result);
  return result;
}

IkResult InverseKinematics::SolveGlobal(const ToolTarget& target,
                                        const Eigen::VectorXd* seed) {
  const int n = model_.dof();
  std::vector<Eigen::VectorXd> seeds;
  if (seed != nullptr) seeds.push_back(*seed);
  // Deterministic further seeds: the middle of the range and points around it.
  const double offsets[] = {0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 2.0, -2.0};
  for (double offset : offsets) {
    Eigen::VectorXd s(n);
    for (int k = 0; k < n; ++k) {
      const double lo = std::isfinite(model_.q_lower_rad[k]) ? model_.q_lower_rad[k] : -M_PI;
      const double hi = std::isfinite(model_.q_upper_rad[k]) ? model_.q_upper_rad[k] : M_PI;
      // Alternate the sign per joint so that elbow-up and elbow-down starts both appear.
      const double sign = (k % 2 == 0) ? 1.0 : -1.0;
      s[k] = std::clamp(0.5 * (lo + hi) + sign * offset, lo, hi);
    }
    seeds.push_back(s);
  }
  IkResult best;
  best.residual_m = std::numeric_limits<double>::infinity();
  for (const Eigen::VectorXd& s : seeds) {
    IkResult candidate = SolveBounded(target, s);
    // A solution on the orientation's far branch is no nearer than any other miss.
    const bool better = candidate.converged() || std::isinf(best.residual_m) ||
                        (!candidate.wrong_branch() && (best.wrong_branch() || candidate.residual_m < best.residual_m));
    if (better) best = candidate;
    if (best.converged()) break;
  }
  return best;
}

IkResult InverseKinematics::Track(const ToolTarget& target, const Eigen::VectorXd& seed) {
  IkResult result;
  if (residual_count_ == model_.dof()) {
    // Square task (as many constrained coordinates as joints): plain Newton steps from the
    // predicted seed converge quadratically, usually in one or two steps.
    result.q = seed;
    for (int iteration = 0; iteration < options_.max_iterations; ++iteration) {
      Evaluate(result.q, target, &residual_, &jacobian_);
      result.residual_m = residual_.norm();
      if (result.residual_m <= options_.tolerance_m) break;
      lu_.compute(jacobian_);
      result.q -= lu_.solve(residual_);
      if (!result.q.allFinite() || (result.q - seed).norm() > 1.0) break;  // diverging
    }
    Judge(result.q, target, &result);
    if (result.converged()) return result;
  }
  TinyToolFunction function{this, target, model_.dof()};
  ceres::TinySolver<TinyToolFunction> solver;
  solver.options.max_num_iterations = options_.max_iterations;
  solver.options.gradient_tolerance = 1e-16;
  solver.options.parameter_tolerance = 1e-15;
  solver.options.function_tolerance = 1e-16;
  solver.options.cost_threshold = 0.5 * options_.tolerance_m * options_.tolerance_m * 1e-4;
  Eigen::VectorXd q = seed;
  solver.Solve(function, &q);
  result.q = q;
  Judge(q, target, &result);
  if (result.converged()) return result;
  IkResult bounded = SolveBounded(target, seed);
  return bounded.converged() ? bounded : (bounded.residual_m < result.residual_m ? bounded : result);
}

}  // namespace dlcc::engine

// Inverse kinematics of the tool point, with Ceres: a bounded least-squares solve (joint limits
// respected) for a first point or a hard one; for continuation along a path, where the previous
// solution seeds the next so the branch (elbow up or down) stays continuous, Newton steps on
// square tasks and Ceres' TinySolver (Levenberg-Marquardt) otherwise, both falling back to the
// bounded solve when they fail or leave the joint limits.
// Not thread-safe: one InverseKinematics per thread; the Model may be shared.
#pragma once

#include <array>
#include <memory>

#include <Eigen/LU>

#include <Eigen/Core>

#include "engine/dynamics/dynamics.h"
#include "engine/model/model.h"

namespace dlcc::engine {

struct IkOptions {
  // Converged when the constrained coordinates are within this distance of the target (m).
  double tolerance_m = 1e-10;
  // Iteration limit of each local solve.
  int max_iterations = 100;
};

struct IkResult {
  bool converged = false;
  Eigen::VectorXd q;        // dof entries, within the joint limits
  double residual_m = 0.0;  // distance from the target in the constrained coordinates
};

class InverseKinematics {
 public:
  // `constrained`: which world coordinates (x, y, z) the tool must reach.
  InverseKinematics(const Model& model, std::array<bool, 3> constrained, IkOptions options = {});
  ~InverseKinematics();

  // Bounded solve from `seed` (Ceres), then from a fixed set of further seeds if that fails;
  // returns the best found. Deterministic.
  IkResult SolveGlobal(const Eigen::Vector3d& target, const Eigen::VectorXd* seed);
  // Continuation from `seed`: TinySolver; falls back to the bounded solve when it fails to
  // converge or leaves the joint limits.
  IkResult Track(const Eigen::Vector3d& target, const Eigen::VectorXd& seed);

  // Residual (constrained coordinates) and task Jacobian (rows of the constrained coordinates)
  // at q; used by the solvers and by differential kinematics.
  void Evaluate(const Eigen::VectorXd& q, const Eigen::Vector3d& target, Eigen::VectorXd* residual,
                Eigen::MatrixXd* jacobian);
  int residual_count() const { return residual_count_; }

 private:
  IkResult SolveBounded(const Eigen::Vector3d& target, const Eigen::VectorXd& seed);
  bool WithinLimits(const Eigen::VectorXd& q) const;

  const Model& model_;
  std::array<bool, 3> constrained_;
  int residual_count_;
  IkOptions options_;
  DynamicsData data_;
  Eigen::MatrixXd full_jacobian_;
  Eigen::VectorXd residual_;  // scratch of Track()
  Eigen::MatrixXd jacobian_;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
};

}  // namespace dlcc::engine

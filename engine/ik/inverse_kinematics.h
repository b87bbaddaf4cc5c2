// Inverse kinematics of the tool (its point, and the orientation when the task fixes it, see
// tool_coordinates.h), with Ceres: a bounded least-squares solve (joint limits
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
#include "engine/util/outcome.h"
#include "engine/ik/tool_coordinates.h"
#include "engine/model/model.h"

namespace dlcc::engine {

struct IkOptions {
  // Converged when the constrained coordinates are within this distance of the target (m; the
  // orientation coordinates, sines of angles, count as radians).
  double tolerance_m = 1e-10;
  // Iteration limit of each local solve.
  int max_iterations = 100;
};

// kConverged: within tolerance_m of the target, on the target orientation's branch, within the
// joint limits. kNotConverged: the residual stayed above tolerance_m. kWrongBranch: the tool turned
// by more than 90 degrees from the target orientation (a guard: the residuals have no zero there;
// they vanish again at 180 degrees). kOutsideJointLimits: the target met, outside the limits.
enum class IkStatus { kConverged, kNotConverged, kWrongBranch, kOutsideJointLimits };
const char* ToString(IkStatus status);  // "converged", "not_converged", "wrong_branch", "outside_joint_limits"

// status, and a message when it is not kConverged: util/outcome.h.
struct IkResult : Outcome<IkStatus, IkStatus::kNotConverged> {
  bool converged() const { return status == IkStatus::kConverged; }
  bool wrong_branch() const { return status == IkStatus::kWrongBranch; }
  Eigen::VectorXd q;        // dof entries, within the joint limits when converged
  double residual_m = 0.0;  // distance from the target in the constrained coordinates
};

// Two unit vectors e1, e2 across the unit `direction`, with e1 x e2 = direction; the tool-axis
// coordinates are the tool axis' components along them.
void AcrossDirection(const Eigen::Vector3d& direction, Eigen::Vector3d* e1, Eigen::Vector3d* e2);

class InverseKinematics {
 public:
  // `coordinates`: which coordinates of the tool the task fixes.
  InverseKinematics(const Model& model, const ToolCoordinates& coordinates, IkOptions options = {});
  ~InverseKinematics();

  // Bounded solve from `seed` (Ceres), then from a fixed set of further seeds if that fails;
  // returns the best found. Deterministic.
  IkResult SolveGlobal(const ToolTarget& target, const Eigen::VectorXd* seed);
  // Continuation from `seed`: TinySolver; falls back to the bounded solve when it fails to
  // converge or leaves the joint limits.
  IkResult Track(const ToolTarget& target, const Eigen::VectorXd& seed);

  // Residual (constrained coordinates: position differences, then the orientation's: twice the
  // Rodrigues vector of B = R_target^T R for kFull, the tool axis' stereographic coordinates
  // about the target direction for kToolAxis; both ~ the angle near the target and unbounded at
  // its opposite) and its exact Jacobian at q.
  void Evaluate(const Eigen::VectorXd& q, const ToolTarget& target, Eigen::VectorXd* residual,
                Eigen::MatrixXd* jacobian);
  int residual_count() const { return residual_count_; }

 private:
  IkResult SolveBounded(const ToolTarget& target, const Eigen::VectorXd& seed);
  bool WithinLimits(const Eigen::VectorXd& q) const;
  // Converged: residual within tolerance, on the near orientation branch, within the limits.
  void Judge(const Eigen::VectorXd& q, const ToolTarget& target, IkResult* result);

  const Model& model_;
  ToolCoordinates coordinates_;
  int residual_count_;
  IkOptions options_;
  DynamicsData data_;
  Eigen::MatrixXd full_jacobian_, angular_jacobian_;
  Eigen::VectorXd residual_;  // scratch of Track()
  Eigen::MatrixXd jacobian_;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
};

}  // namespace dlcc::engine

// Rigid-body dynamics and kinematics of a Model (model.h), in the world frame, SI units.
//
//   M(q, m_l) q'' + C(q, q', m_l) q' + G(q, m_l) = tau        (Eq. 1, D = I: every dof actuated)
//
// q, q', q'', tau have model.dof() entries, one per active joint; m_l is the payload in kg, a
// point at the tool point or a rigid body fixed to the tool body (model.h PayloadBody). Everything is computed by one recursive Newton-Euler pass (templated on the scalar
// internally, so the same code runs with ceres::Jet for exact derivatives).
//
// Ownership and threads: a DynamicsData is the per-thread workspace for one Model; it must not be
// shared between threads, while the Model may be. No function here allocates after the
// DynamicsData was constructed, except the returned Eigen objects of the convenience overloads.
#pragma once

#include <array>
#include <memory>

#include <Eigen/Core>

#include "engine/model/model.h"

namespace dlcc::engine {

namespace internal {
struct DynamicsWorkspaces;
}  // namespace internal

class DynamicsData {
 public:
  explicit DynamicsData(const Model& model);
  ~DynamicsData();
  DynamicsData(const DynamicsData&) = delete;
  DynamicsData& operator=(const DynamicsData&) = delete;
  DynamicsData(DynamicsData&&) noexcept;
  DynamicsData& operator=(DynamicsData&&) noexcept;

  internal::DynamicsWorkspaces& workspaces() { return *impl_; }

  // The time at which every call on this workspace evaluates the model's driven joints
  // (Model::driven: their angles, rates and accelerations), 0 until set. Whoever evaluates the
  // dynamics at a time (a node, a check point, an integrator's step) sets it first. A model
  // without driven joints does not depend on it.
  void SetTime(const Model& model, double t_s);
  double time_s() const { return time_s_; }

 private:
  std::unique_ptr<internal::DynamicsWorkspaces> impl_;
  double time_s_ = 0.0;
};

using Eigen::MatrixXd;
using Eigen::Ref;
using Eigen::VectorXd;

// Inverse dynamics tau(q, q', q'', m_l), Newton-Euler. tau: dof entries, N m.
void InverseDynamics(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                     const Ref<const VectorXd>& qd, const Ref<const VectorXd>& qdd, double m_l,
                     Ref<VectorXd> tau);

// The payload split of METHOD section 2: tau = tau_0 + m_l * tau_p, exactly.
void InverseDynamicsSplit(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                          const Ref<const VectorXd>& qd, const Ref<const VectorXd>& qdd,
                          Ref<VectorXd> tau_0, Ref<VectorXd> tau_p);

// Joint-space mass matrix M(q, m_l), dof x dof, symmetric positive definite.
void MassMatrix(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q, double m_l,
                Ref<MatrixXd> M);

// Forward dynamics q'' = f(q, q', tau, m_l) = M^-1 (tau - C q' - G) (Eq. 8).
void ForwardDynamics(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                     const Ref<const VectorXd>& qd, const Ref<const VectorXd>& tau, double m_l,
                     Ref<VectorXd> qdd);

// f and its four Jacobians (Eq. 15-17), exact, by forward-mode automatic differentiation.
struct ForwardDynamicsJacobians {
  VectorXd qdd;     // f, dof
  MatrixXd d_q;     // df/dq, dof x dof
  MatrixXd d_qd;    // df/dq', dof x dof
  MatrixXd d_tau;   // df/dtau, dof x dof (= M^-1)
  VectorXd d_m_l;   // df/dm_l, dof
  explicit ForwardDynamicsJacobians(int dof = 0);
};
void ForwardDynamicsDerivatives(const Model& model, DynamicsData& data,
                                const Ref<const VectorXd>& q, const Ref<const VectorXd>& qd,
                                const Ref<const VectorXd>& tau, double m_l,
                                ForwardDynamicsJacobians* out);

// The tool point's motion, and the tool link's rotation, in the world frame.
struct ToolKinematics {
  Eigen::Vector3d position_m;
  Eigen::Vector3d velocity_m_s;
  Eigen::Vector3d acceleration_m_s2;  // true acceleration (gravity not included)
  MatrixXd jacobian;                  // 3 x dof: velocity = jacobian * q'
  Eigen::Matrix3d rotation;                     // world_R_tool link
  Eigen::Vector3d angular_velocity_rad_s;       // of the tool link
  Eigen::Vector3d angular_acceleration_rad_s2;  // of the tool link
  MatrixXd angular_jacobian;                    // 3 x dof: angular velocity = it * q'
  explicit ToolKinematics(int dof = 0);
};
void ComputeToolKinematics(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                           const Ref<const VectorXd>& qd, const Ref<const VectorXd>& qdd,
                           ToolKinematics* out);
// Tool position and 3 x dof Jacobian only (what inverse kinematics needs).
void ComputeToolJacobian(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                         Eigen::Vector3d* position_m, Ref<MatrixXd> jacobian);
// The same plus the tool link's rotation world_R_tool and its 3 x dof angular Jacobian (world).
void ComputeToolFrameJacobian(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                              Eigen::Vector3d* position_m, Eigen::Matrix3d* rotation,
                              Ref<MatrixXd> jacobian, Ref<MatrixXd> angular_jacobian);

// Whole-robot ZMP in the sagittal plane (METHOD section 3), split by the payload:
//   x_zmp(m_l) = (numerator_0 + m_l numerator_p) / (denominator_0 + m_l denominator_p).
// Numerators in N m, denominators in N. Counts every body, the tip mass, the static masses.
// The denominator D is the ground's vertical force: positive while the ground pushes; the ZMP
// exists only then. The bounds lower <= x_zmp <= upper, multiplied through by D (Eq. 32 undivided:
// N - upper D <= 0 and lower D - N <= 0), need no division and also say D >= 0 (their sum is
// (lower - upper) D <= 0): the form every constraint row and check uses.
struct ZmpTerms {
  double numerator_0 = 0.0, numerator_p = 0.0;
  double denominator_0 = 0.0, denominator_p = 0.0;
  // The support's sagittal extent at the time the terms were computed at (its phase's, Support).
  double lower_x_m = 0.0, upper_x_m = 0.0;
  double N(double m_l) const { return numerator_0 + m_l * numerator_p; }
  double D(double m_l) const { return denominator_0 + m_l * denominator_p; }
  double X(double m_l) const { return N(m_l) / D(m_l); }
};
// The undivided bounds over `weight` (N, > 0; the robot's weight at rest), each side:
// {(N - upper D), (lower D - N)} / weight, in metres: the ZMP's offset beyond the bound times
// D / weight, so the offset itself where the ground carries the robot's weight. Defined where the
// ratio is not (D near or below zero), > 0 where violated, and >= 0 on one side at least where
// D <= 0 (the foot lifts). The rows, the ILP's defect and every check use this measure.
std::array<double, 2> ZmpExcessBySide(const ZmpTerms& z, double m_l, double lower, double upper, double weight);
// The larger of the two.
double ZmpUndividedExcess(const ZmpTerms& z, double m_l, double lower, double upper, double weight);
// The robot's weight at rest without the payload (N): the scale of the undivided ZMP bounds
// (driven joints standing still, at their angles at the data's time: the weight does not depend on them).
double RestWeight(const Model& model, DynamicsData& data);
ZmpTerms ComputeZmp(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                    const Ref<const VectorXd>& qd, const Ref<const VectorXd>& qdd);

// The ZMP terms and their exact gradients with respect to (q, q', q'') (3 dof entries each),
// for linearising the ZMP rows of the optimal-trajectory LP.
struct ZmpDerivatives {
  ZmpTerms value;
  Eigen::RowVectorXd numerator_0, numerator_p, denominator_0, denominator_p;
};
void ComputeZmpDerivatives(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                           const Ref<const VectorXd>& qd, const Ref<const VectorXd>& qdd,
                           ZmpDerivatives* out);

// Total mechanical energy (kinetic + potential, J) with the payload, for conservation tests.
double MechanicalEnergy(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                        const Ref<const VectorXd>& qd, double m_l);

}  // namespace dlcc::engine

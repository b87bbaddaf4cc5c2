// The discrete model the ILP optimises over, X(j+1) = Phi(X(j), tau(j), m_l; p), and its
// linearisation about an iterate (Eq. 20-23):
//   X(j+1) ~ next + A (X - X_bar) + B (tau - tau_bar) + c (m_l - m_bar).
// Two models: the paper's explicit Euler step (Eq. 13, 19), and the continuous dynamics over the
// interval under a held torque, integrated by CVODES with forward sensitivities (METHOD
// section 7: the refinement). Not thread-safe: one per ILP run; the Model may be shared.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/integrate/transition.h"
#include "engine/model/model.h"

namespace dlcc::engine {

struct LinearTransition {
  Eigen::VectorXd next;  // Phi at the iterate, 2 dof
  Eigen::MatrixXd A;     // dPhi/dX, 2 dof x 2 dof
  Eigen::MatrixXd B;     // dPhi/dtau, 2 dof x dof
  Eigen::MatrixXd B_end; // dPhi/dtau_end, 2 dof x dof under the linear hold; 0 columns otherwise
  Eigen::VectorXd c;     // dPhi/dm_l, 2 dof
};

class DiscreteDynamics {
 public:
  virtual ~DiscreteDynamics() = default;
  // X = [q; q'] over one interval of p seconds under the torque tau (held), or ramping from tau
  // to tau_end (the continuous model under the linear hold; the others ignore tau_end); false
  // (with *error) when it cannot be computed. The interval starts at t0_s in the trajectory's
  // time, where the model's driven joints (model.h) are evaluated.
  virtual bool Next(const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                    const Eigen::VectorXd& tau_end, double m_l, double t0_s, double p, Eigen::VectorXd* next,
                    std::string* error) = 0;
  virtual bool Linearize(const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                         const Eigen::VectorXd& tau_end, double m_l, double t0_s, double p,
                         LinearTransition* out, std::string* error) = 0;
  // The same at the times 0 < p[0] < ... < p.back() of one interval p.back() long (its check
  // points), one entry each; the continuous model integrates once through all of them.
  virtual bool NextThrough(const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                           const Eigen::VectorXd& tau_end, double m_l, double t0_s, const std::vector<double>& p,
                           std::vector<Eigen::VectorXd>* next, std::string* error);
  virtual bool LinearizeThrough(const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                                const Eigen::VectorXd& tau_end, double m_l,
                                double t0_s, const std::vector<double>& p, std::vector<LinearTransition>* out,
                                std::string* error);
};

std::unique_ptr<DiscreteDynamics> MakeEulerDynamics(const Model& model);
std::unique_ptr<DiscreteDynamics> MakeContinuousDynamics(const Model& model,
                                                         const TransitionOptions& options);

}  // namespace dlcc::engine

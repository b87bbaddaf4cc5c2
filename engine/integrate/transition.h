// The accurate discrete model for refining the optimal trajectory (METHOD section 7): one interval
// of the continuous dynamics under a constant (zero-order hold) torque,
//   X(t+h) = Phi(X, tau, m_l, h),   X = [q; q'],   X' = [q'; f(q, q', tau, m_l)]      (Eq. 8)
// integrated by SUNDIALS CVODES (BDF, Newton with a dense direct solver and the exact Jacobian
// [[0, I], [df/dq, df/dq']] from dynamics.h), together with its exact Jacobians from CVODES
// forward sensitivities. The 3n+1 sensitivities S = dX(t)/d(X0, tau, m_l) solve
//   S' = J_x(t) S + J_p(t),   J_x = [[0, I], [df/dq, df/dq']],   J_p = [0; df/dp],  p = (tau, m_l),
// with S(0) = [I, 0]; the right-hand side is analytic (our Jet derivatives), since CVODES'
// difference-quotient sensitivities fail at tight tolerances (DEPENDENCIES.md). Sensitivities take
// part in the error control, so the Jacobians are as accurate as the state.
//
// Ownership and threads: a ContinuousTransition is a per-thread workspace. It keeps a reference to
// the Model (which must outlive it and may be shared read-only between threads) and owns its own
// SUNDIALS context and CVODES memory, created on the first Step and reused (re-initialised) by
// every later one. No SUNDIALS type appears in this header.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/model/model.h"
#include "engine/problem/constraints.h"

namespace dlcc::engine {

struct TransitionOptions {
  // CVODES relative tolerance on the states and the sensitivities, > 0; tighter costs more steps.
  double rtol = 1e-10;
  // CVODES absolute tolerance on every state (rad, rad/s) and sensitivity entry, > 0.
  double atol = 1e-12;
  // CVODES steps allowed in one Step (mxstep), >= 1.
  long max_steps = 100000;
  // The torque over the interval: held constant (kZeroOrder), or ramping linearly from tau to
  // tau_end over the interval's length (kLinear: StepThrough with tau_end; Transition::d_tau_end is
  // filled).
  TorqueHold hold = TorqueHold::kZeroOrder;
  bool linear() const { return hold == TorqueHold::kLinear; }
  bool IsValid(std::string* why) const;
};

// X(t+h) and its Jacobians, n = model.dof().
struct Transition {
  Eigen::VectorXd next;   // X(t+h) = [q; q'], 2n (rad, rad/s)
  Eigen::MatrixXd d_x;    // dX(t+h)/dX(t), 2n x 2n
  Eigen::MatrixXd d_tau;  // dX(t+h)/dtau, 2n x n (per N m); under the linear hold tau is the start
  Eigen::MatrixXd d_tau_end;  // linear hold only: dX(t+h)/dtau_end, 2n x n
  Eigen::VectorXd d_m_l;  // dX(t+h)/dm_l, 2n (per kg)
};

class ContinuousTransition {
 public:
  ContinuousTransition(const Model& model, TransitionOptions options = {});
  ~ContinuousTransition();
  ContinuousTransition(const ContinuousTransition&) = delete;
  ContinuousTransition& operator=(const ContinuousTransition&) = delete;
  ContinuousTransition(ContinuousTransition&&) noexcept;
  ContinuousTransition& operator=(ContinuousTransition&&) noexcept;

  // Integrates one interval of length h > 0 s from x (2n) under the constant torque tau (n, N m)
  // with payload m_l (kg). With jacobians == false only out->next is computed (cheaper: no
  // sensitivities; the other fields of *out are left as they were). Returns false with the reason
  // in *error (may be null) on invalid options or inputs, or when CVODES fails; *out is then
  // unspecified.
  bool Step(const Eigen::VectorXd& x, const Eigen::VectorXd& tau, double m_l, double h,
            bool jacobians, Transition* out, std::string* error);

  // Like Step, at each of the times 0 < h[0] < h[1] < ... < h.back() in one integration to
  // h.back() (the earlier ones from CVODES' interpolating dense output between its steps, as
  // accurate as the steps): out gets h.size() Transitions. The cost is that of the longest.
  bool StepThrough(const Eigen::VectorXd& x, const Eigen::VectorXd& tau, double m_l,
                   const std::vector<double>& h, bool jacobians, std::vector<Transition>* out,
                   std::string* error);
  // Under the linear hold: the torque ramps from tau at 0 to tau_end at interval_s (>= h.back()).
  // (The other calls then hold tau: tau_end = tau, interval_s = h.back().)
  bool StepThrough(const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                   const Eigen::VectorXd& tau_end, double interval_s, double m_l,
                   const std::vector<double>& h, bool jacobians, std::vector<Transition>* out,
                   std::string* error);

  // The time in the trajectory (s) at which the next integrations start, 0 until set: a model
  // with driven joints (model.h) is evaluated at that time plus the integrator's.
  void SetStartTime(double t0_s);

  // CVODES steps taken by the last successful or failed Step.
  long last_steps() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dlcc::engine

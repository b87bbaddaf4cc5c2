// Verification of a discrete trajectory in continuous time (METHOD section 7): the torque profile
// of a DiscreteTrajectory (ilp.h), held over each interval, drives the continuous dynamics
//   X' = [q'; f(q, q', tau(t), m_l)],   X(0) = the first node,   t in [0, T]      (Eq. 8-12)
// integrated by SUNDIALS CVODES to a tight tolerance. The result says how far the continuous end
// state lands from the trajectory's last node (the target the ILP met on its Euler grid) and how
// the constraints fare in continuous time, at check points inside every interval and at the nodes.
//
// What is checked, at every check point, in the constraint's own unit (> 0 is a violation):
//   torque_speed  tau(t) - (k1 - k2 q'(t)) and (-k1 - k2 q'(t)) - tau(t), N m, per joint;
//   joint_limits  q(t) - q_max and q_min - q(t), rad, per joint with a finite limit;
//   zmp           x_zmp - (ankle + toe) and (ankle - heel) - x_zmp, m, with q'' = f at that point;
//   jerk          |q'''| - limit, rad/s^3, per joint. What a jerk limit bounds depends on the hold:
//                 (b) always: per interval j the mean q''' over it, the change of q'' from node to
//                 node divided by p, (q''(t_j+1 +) - q''(t_j +)) / p (at the last node q''(T-)),
//                 stamped at the interval's midpoint. It is exactly the ILP's jerk row (ilp.h)
//                 evaluated on the continuous solution, and unlike a difference quotient over the
//                 check points does not grow when checks_per_interval does.
//                 (a) under the linear hold only: at every check point the exact q'''(t) = d/dt f =
//                 df/dq q' + df/dq' q'' + df/dtau tau'(t), a function there since q'' is
//                 continuous (the refinement's LP bounds it too); (b) is then an average of (a).
//                 Under the zero-order hold q'' jumps at every node, so the pointwise q''' holds
//                 impulses that no finite limit bounds: the limit is on the interval mean (b),
//                 the quantity the ILP constrains, and the pointwise value is not a limit there.
// At a node the torque has two values under the zero-order hold; both sides are checked.
//
// The integration runs interval by interval: the torque (or its slope) is discontinuous at the
// nodes, so CVODES stops exactly at each node (a stop time) and is re-initialised there, which
// keeps every step inside one smooth piece. BDF and Adams both use Newton iteration with a dense
// direct linear solver and the exact Jacobian [[0, I], [df/dq, df/dq']] from our Jet derivatives
// (dynamics.h); Adams with Newton is accurate on this non-stiff problem and needs no second
// nonlinear-solver library.
//
// Threads: a call owns everything it creates (its own SUNDIALS context); the Model may be shared
// between concurrent calls. No SUNDIALS type appears in this header.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/model/model.h"
#include "engine/problem/constraints.h"
#include "engine/problem/discrete_trajectory.h"
#include "engine/util/outcome.h"

namespace dlcc::engine {

enum class IntegratorMethod {
  kBdf,    // CV_BDF, orders 1-5
  kAdams,  // CV_ADAMS, orders 1-12, Newton iteration with the same dense solver
};

struct VerifyOptions {
  TorqueHold hold = TorqueHold::kZeroOrder;
  IntegratorMethod method = IntegratorMethod::kBdf;
  double rtol = 1e-10;  // CVODES relative tolerance, > 0; tighter costs more steps
  double atol = 1e-12;  // CVODES absolute tolerance on every state (rad, rad/s), > 0
  // Check points equally spaced strictly inside each interval (dense output), >= 0; the nodes are
  // always checked too. More points find narrow violations more surely, at little cost.
  int checks_per_interval = 10;
  // CVODES steps allowed per interval before it gives up (mxstep), >= 1.
  long max_steps_per_interval = 100000;
  // What "verified" allows, > 0: the continuous final-state error (rad and rad/s) and every
  // violation over its constraint's natural size (see max_violation) at most this.
  double tolerance = 1e-6;
  bool IsValid(std::string* why) const;
};

// The worst violation strictly inside one interval (at a check point between its nodes) among
// the kinds that hold pointwise (torque_speed, joint_limits, zmp, and under the linear hold the
// smooth jerk), compared by their scaled value.
struct InteriorViolation {
  int interval = 0;
  double fraction = 0.0;  // (t - t_j) / p, in (0, 1)
  double scaled = 0.0;    // value over its natural size (see max_violation), > 0
  Violation violation;
};

// kVerified: the trajectory is valid in continuous time: it integrated, its end state meets the
// target, and every constraint holds on the dense output, each within options.tolerance.
// kNotVerified: it integrated to T, but a constraint or the end state misses (failures says which).
// kIntegrationFailed: the integration did not reach T, or could not start (message says why).
enum class VerifyStatus { kVerified, kNotVerified, kIntegrationFailed };
const char* ToString(VerifyStatus status);  // "verified", "not_verified", "integration_failed"

// status and message (a sentence for people: the verdict and the worst failure, or why the
// integration failed): util/outcome.h.
struct VerifyResult : Outcome<VerifyStatus, VerifyStatus::kIntegrationFailed> {
  // The integration reached T (the constraints may still be violated).
  bool integrated() const { return status != VerifyStatus::kIntegrationFailed; }
  bool verified() const { return status == VerifyStatus::kVerified; }
  // Why not verified: every constraint kind whose worst value exceeds the tolerance (scaled by
  // its natural size), and the final state when it misses, largest scaled first; empty when
  // verified or when the integration failed (message says why).
  std::vector<Violation> failures;
  // The continuous end state minus the trajectory's last node (the target), dof entries each.
  Eigen::VectorXd final_q_error_rad, final_qd_error_rad_s;
  double final_state_error = 0.0;  // max abs of both (rad and rad/s mixed, as METHOD reports)
  // The worst (largest value) per constraint kind that applies, even when negative (a margin), in
  // the order torque_speed, joint_limits, zmp, jerk.
  std::vector<Violation> worst;
  // The largest of `worst`, kinds compared relative to their natural size (the joint's stall
  // torque, 1 rad, the support's length, the jerk limit); constraint empty when no kind applies.
  Violation max_violation;
  double max_scaled_violation = 0.0;  // max_violation's value over its natural size
  // Every interval with a violation inside it, in interval order: where a refinement that only
  // constrains its own check points (IlpOptions::extra_checks) missed one.
  std::vector<InteriorViolation> interior_violations;
  // The continuous solution at the check points and nodes, in time order, each time once.
  std::vector<double> t_s;
  std::vector<Eigen::VectorXd> q, qd;
  // CVODES statistics summed over the intervals.
  long steps = 0, rhs_evaluations = 0, jacobian_evaluations = 0, error_test_failures = 0;
  double time_s = 0.0;  // wall clock of the call
};

// "jerk upper joint3 at t = 1.2 s exceeds its limit by 365.9 rad/s^3 (limit 80 rad/s^3)": a
// Violation (or a margin, value <= 0) in words, with its unit.
std::string DescribeViolation(const Model& model, const Violation& violation);

// Integrates `trajectory`'s torque profile (m >= 1 intervals, m + 1 nodes of model.dof() entries,
// payload trajectory.m_l) over its duration and checks `constraints` in continuous time. Bad
// options or an inconsistent trajectory give status kIntegrationFailed with the reason in message, as
// does an integration failure (then the solution and statistics up to the failure are kept).
VerifyResult VerifyTrajectory(const Model& model, const ConstraintSet& constraints,
                              const DiscreteTrajectory& trajectory,
                              const VerifyOptions& options = {});

}  // namespace dlcc::engine

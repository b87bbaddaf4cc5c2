// Single shooting onto the target (METHOD section 7): the last correction of a refined optimum
// whose torques, applied open loop, carry the robot to the end state only approximately.
//
// The refinement's ILP meets the continuous model node by node: every interval's transition from
// its node lands within the ILP's tolerance of the next node (a scaled defect of 1e-9, say). The
// verification applies the same torques open loop from the first node, so the defects add up, each
// multiplied by how much the dynamics amplify a state error over the rest of the motion. On a
// well-conditioned arm that product is far below 1e-6; on the Panda with all seven joints (light
// wrist links) it is about 1e6, and a defect of 3e-9 ends 5e-3 rad/s off the target.
//
// ShootToTarget corrects the torques, the payload fixed, until the open-loop end state meets the
// target: Newton on   e(tau) = X(T; tau) - X_target = 0,   2n equations in the m n torques, each
// step the least change of the torques (scaled by each joint's stall torque) that cancels the
// linearised error:
//   delta = -W (G W)^+ e,   W = diag(stall torques),   G = dX(T)/dtau = [Phi_m-1 ... Phi_j+1 B_j]_j,
// with the interval Jacobians Phi_j = dX_j+1/dX_j and B_j = dX_j+1/dtau_j from CVODES
// sensitivities (transition.h) about the open-loop states, and e from the verification's own
// integration (verify.h), so the correction converges to what the verification measures. The
// correction is tiny (the product of a tiny defect and the inverse of a large amplification).
//
// A trajectory tuned to one integration could meet the target only in that integration's
// numbers: an amplification of 1e6 also multiplies the integrator's own error. So the corrected
// torques are integrated a second time, by the other method (BDF against Adams) at a tenfold tighter
// tolerance, and both end states must be within the verification's tolerance for the target to
// count as reached.
//
// Threads: the interval Jacobians are computed on `threads` threads, interval j on thread
// j mod threads, each with its own CVODES workspace; the result is the same for every count.
#pragma once

#include <limits>
#include <string>

#include "engine/integrate/transition.h"
#include "engine/integrate/verify.h"
#include "engine/model/model.h"
#include "engine/problem/constraints.h"
#include "engine/problem/discrete_trajectory.h"
#include "engine/util/outcome.h"

namespace dlcc::engine {

struct ShootingOptions {
  // The verification that judges the corrected trajectory (its hold is the torques' hold too).
  VerifyOptions verify;
  // The tolerances of the interval Jacobians' integration (its hold is taken from verify).
  TransitionOptions transition;
  int max_iterations = 6;     // Newton steps, >= 1
  // The end-state error (rad, rad/s) Newton aims at, > 0: far below verify.tolerance, and above
  // the integration's noise where the end state is very sensitive (5e-10 on the Panda in 0.8 s).
  double tolerance = 1e-9;
  // The largest change of any torque, over its joint's stall torque, a correction may make, > 0:
  // beyond it the trajectory would not be the refined optimum any more, and the shooting gives up.
  double max_torque_change = 1e-3;
  int threads = 1;            // >= 1
  bool IsValid(std::string* why) const;
};

// kReached: the corrected torques meet the target within verify.tolerance, in the verification
// and in the independent integration. kNotReached: the Newton iteration ran but did not get there
// (or the two integrations disagree; message says which). kFailed: an integration failed, or
// the inputs were wrong.
enum class ShootingStatus { kReached, kNotReached, kFailed };
const char* ToString(ShootingStatus status);  // "reached", "not_reached", "failed"

struct ShootingResult : Outcome<ShootingStatus, ShootingStatus::kFailed> {
  bool reached() const { return status == ShootingStatus::kReached; }
  // The corrected trajectory: the payload as given, the torques corrected, nodes 1..m-1 the
  // open-loop states, node m the target (unchanged). Its verification (verify options as given).
  DiscreteTrajectory trajectory;
  VerifyResult verification;
  int iterations = 0;                   // Newton steps taken
  double initial_error = 0.0;           // the end-state error before (max abs, rad and rad/s)
  double final_error = 0.0;             // after, in the verification
  double independent_error = 0.0;       // after, in the independent integration
  double max_torque_change = 0.0;       // the largest |delta tau| over its stall torque, in all
  // How much the end state moves per unit change of the scaled torques (the largest singular
  // value of G W): 4e8 on the Panda in 1 s, against a few hundred on a well-conditioned arm.
  // NaN when no Newton step was needed (it comes with the first one's Jacobian).
  double sensitivity = std::numeric_limits<double>::quiet_NaN();
  double time_s = 0.0;
};

// Corrects `trajectory`'s torques (payload fixed) so that its open-loop end state meets its last
// node. The trajectory must be consistent (m >= 1 intervals, m + 1 nodes of model.dof()).
ShootingResult ShootToTarget(const Model& model, const ConstraintSet& constraints,
                             const DiscreteTrajectory& trajectory, const ShootingOptions& options);

}  // namespace dlcc::engine

#include "engine/integrate/shooting.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <thread>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "engine/util/option_checks.h"

namespace dlcc::engine {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The open-loop states at the nodes (node j at index j of a verification with no check points
// inside the intervals: it records each node once, in order).
bool NodeStates(const VerifyResult& v, int m, std::vector<VectorXd>* x) {
  if (static_cast<int>(v.q.size()) != m + 1) return false;
  x->resize(m + 1);
  for (int j = 0; j <= m; ++j) {
    (*x)[j].resize(2 * v.q[j].size());
    (*x)[j] << v.q[j], v.qd[j];
  }
  return true;
}

// dX(T)/dtau, 2n x (m n), column block k for tau(k), about the open-loop states `x`: the interval
// Jacobians on `threads` threads, then chained backwards from the end.
bool EndStateJacobian(const Model& model, const DiscreteTrajectory& t, const std::vector<VectorXd>& x,
                      const TransitionOptions& options, int threads, MatrixXd* g, std::string* error) {
  const int n = model.dof(), m = t.intervals();
  const double p = t.step_s();
  const bool linear = options.linear();
  std::vector<Transition> steps(m);
  std::vector<std::string> errors(threads);
  auto intervals = [&](int thread) {
    ContinuousTransition transition(model, options);
    std::vector<Transition> out;
    for (int j = thread; j < m; j += threads) {
      const VectorXd& tau_end = linear && j + 1 < m ? t.tau[j + 1] : t.tau[j];
      transition.SetStartTime(j * p);
      if (!transition.StepThrough(x[j], t.tau[j], tau_end, p, t.m_l, {p}, true, &out, &errors[thread])) {
        errors[thread] = "interval " + std::to_string(j) + ": " + errors[thread];
        return;
      }
      steps[j] = std::move(out.front());
    }
  };
  std::vector<std::thread> workers;
  for (int k = 1; k < threads; ++k) workers.emplace_back(intervals, k);
  intervals(0);
  for (std::thread& w : workers) w.join();
  for (const std::string& e : errors) {
    if (!e.empty()) {
      *error = e;
      return false;
    }
  }
  g->setZero(2 * n, m * n);
  MatrixXd after = MatrixXd::Identity(2 * n, 2 * n);  // dX(T)/dX(t_j+1)
  for (int j = m - 1; j >= 0; --j) {
    g->middleCols(j * n, n) += after * steps[j].d_tau;
    if (linear) {
      const int end = j + 1 < m ? j + 1 : j;  // the last interval holds its torque
      g->middleCols(end * n, n) += after * steps[j].d_tau_end;
    }
    after = after * steps[j].d_x;
  }
  return true;
}

}  // namespace

const char* ToString(ShootingStatus status) {
  switch (status) {
    case ShootingStatus::kReached:
      return "reached";
    case ShootingStatus::kNotReached:
      return "not_reached";
    case ShootingStatus::kFailed:
      return "failed";
  }
  return "?";
}

bool ShootingOptions::IsValid(std::string* why) const {
  return OptionChecks(why)
      .Nested("verify", verify)
      .Nested("transition", transition)
      .AtLeast("max_iterations", max_iterations, 1)
      .Positive("tolerance", tolerance)
      .Positive("max_torque_change", max_torque_change)
      .AtLeast("threads", threads, 1)
      .ok();
}

ShootingResult ShootToTarget(const Model& model, const ConstraintSet& constraints,
                             const DiscreteTrajectory& trajectory, const ShootingOptions& options) {
  const auto began = std::chrono::steady_clock::now();
  ShootingResult result;
  auto finish = [&](ShootingStatus status, const std::string& message) {
    result.status = status;
    result.message = message;
    result.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    return result;
  };
  std::string why;
  if (!options.IsValid(&why)) return finish(ShootingStatus::kFailed, "Invalid shooting options: " + why + ".");
  const int n = model.dof(), m = trajectory.intervals();
  if (m < 1 || static_cast<int>(trajectory.q.size()) != m + 1 || static_cast<int>(model.motors.size()) != n) {
    return finish(ShootingStatus::kFailed, "The trajectory does not fit the model.");
  }
  TransitionOptions transition = options.transition;
  transition.hold = options.verify.hold;
  // The Newton iterations need only the end state and the node states: no check points inside.
  VerifyOptions quick = options.verify;
  quick.checks_per_interval = 0;

  // W: each joint's stall torque, so that the least change is the least in every joint's own scale.
  VectorXd w(m * n);
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) {
      const double k1 = model.motors[i].stall_torque_Nm;
      w[j * n + i] = k1 > 0.0 ? k1 : 1.0;
    }
  }
  auto end_error = [&](const VerifyResult& v) {
    VectorXd e(2 * n);
    e << v.final_q_error_rad, v.final_qd_error_rad_s;
    return e;
  };

  result.trajectory = trajectory;
  DiscreteTrajectory& t = result.trajectory;
  VerifyResult v = VerifyTrajectory(model, constraints, t, quick);
  if (!v.integrated()) return finish(ShootingStatus::kFailed, "The open-loop integration failed: " + v.message);
  result.initial_error = v.final_state_error;
  std::vector<VectorXd> x;
  VectorXd change = VectorXd::Zero(m * n);  // the torques' total change, scaled
  // Near the target the end state's error is the integration's own noise (its sensitivity
  // multiplies the integrator's local errors too): the best iterate is kept, not the last.
  std::vector<VectorXd> best_tau = t.tau;
  double best_error = v.final_state_error, best_change = 0.0;
  while (v.final_state_error > options.tolerance && result.iterations < options.max_iterations) {
    if (!NodeStates(v, m, &x)) return finish(ShootingStatus::kFailed, "The open-loop node states are incomplete.");
    MatrixXd g;
    if (!EndStateJacobian(model, t, x, transition, options.threads, &g, &why)) {
      return finish(ShootingStatus::kFailed, "The end state's sensitivity could not be integrated: " + why);
    }
    // The least-norm solution of (G W) s = -e, s = W^-1 delta, by a complete orthogonal
    // decomposition of G W itself (not of its normal matrix, whose condition is squared).
    const Eigen::CompleteOrthogonalDecomposition<MatrixXd> scaled(g * w.asDiagonal());
    if (scaled.rank() < 2 * n) {
      return finish(ShootingStatus::kNotReached,
                    "The torques cannot move the end state in every direction (rank " +
                        std::to_string(scaled.rank()) + " of " + std::to_string(2 * n) + ").");
    }
    if (result.iterations == 0) {
      result.sensitivity = Eigen::JacobiSVD<MatrixXd>(g * w.asDiagonal()).singularValues()(0);
    }
    const VectorXd s = scaled.solve(-end_error(v));
    ++result.iterations;
    for (int j = 0; j < m; ++j) t.tau[j] += w.segment(j * n, n).cwiseProduct(s.segment(j * n, n));
    change += s;
    result.max_torque_change = change.cwiseAbs().maxCoeff();
    if (!(result.max_torque_change <= options.max_torque_change)) {
      std::ostringstream text;
      text << "Meeting the end state would change a torque by " << result.max_torque_change
           << " of its stall torque (more than " << options.max_torque_change << ").";
      return finish(ShootingStatus::kNotReached, text.str());
    }
    v = VerifyTrajectory(model, constraints, t, quick);
    if (!v.integrated()) return finish(ShootingStatus::kFailed, "The open-loop integration failed: " + v.message);
    if (v.final_state_error < best_error) {
      best_tau = t.tau;
      best_error = v.final_state_error;
      best_change = result.max_torque_change;
    }
  }
  if (best_error < v.final_state_error) {
    t.tau = best_tau;
    result.max_torque_change = best_change;
    v = VerifyTrajectory(model, constraints, t, quick);
    if (!v.integrated()) return finish(ShootingStatus::kFailed, "The open-loop integration failed: " + v.message);
  }
  // The nodes become the open-loop states (the last stays the target).
  if (!NodeStates(v, m, &x)) return finish(ShootingStatus::kFailed, "The open-loop node states are incomplete.");
  for (int j = 1; j < m; ++j) {
    t.q[j] = x[j].head(n);
    t.qd[j] = x[j].tail(n);
  }
  result.verification = VerifyTrajectory(model, constraints, t, options.verify);
  if (!result.verification.integrated()) {
    return finish(ShootingStatus::kFailed, "The open-loop integration failed: " + result.verification.message);
  }
  result.final_error = result.verification.final_state_error;
  // The independent integration: the other method, ten times tighter (BDF's order is lower: at
  // the same tolerance its truncation error on the Panda was 10x Adams').
  VerifyOptions other = quick;
  other.method = options.verify.method == IntegratorMethod::kBdf ? IntegratorMethod::kAdams : IntegratorMethod::kBdf;
  other.rtol = options.verify.rtol / 10;
  other.atol = options.verify.atol / 10;
  const VerifyResult independent = VerifyTrajectory(model, constraints, t, other);
  if (!independent.integrated()) {
    return finish(ShootingStatus::kFailed, "The independent integration failed: " + independent.message);
  }
  result.independent_error = independent.final_state_error;
  std::ostringstream text;
  text.precision(3);
  const char* other_name = other.method == IntegratorMethod::kAdams ? "Adams" : "BDF";
  if (result.iterations == 0) {
    // The verification's own integration missed; this tighter one did not: nothing to correct.
    text << "No correction needed: integrated again more tightly, the open-loop end state is "
         << result.final_error << " off the target (" << result.independent_error << " by " << other_name
         << " at rtol " << other.rtol << ").";
  } else {
    text << result.iterations << " Newton step" << (result.iterations == 1 ? "" : "s")
         << " on the torques (the largest change " << result.max_torque_change
         << " of a stall torque) took the open-loop end state from " << result.initial_error << " to "
         << result.final_error << " off the target (" << result.independent_error << " integrated again by "
         << other_name << " at rtol " << other.rtol << "); the end state moves by up to " << result.sensitivity
         << " (rad or rad/s) per unit change of the torques over their stall torques.";
  }
  const double tolerance = options.verify.tolerance;
  const bool reached = result.final_error <= tolerance && result.independent_error <= tolerance;
  return finish(reached ? ShootingStatus::kReached : ShootingStatus::kNotReached, text.str());
}

}  // namespace dlcc::engine

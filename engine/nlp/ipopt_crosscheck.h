// An independent check of the optimal-trajectory ILP (ilp.h): the same discrete problem, handed
// whole to Ipopt as a nonlinear program instead of being solved as a sequence of LPs.
//
// Variables, exactly as the ILP's sparse LP: the payload m_l, the torques tau(0..m-1) and the
// states q(1..m), q'(1..m); q(0), q'(0) are fixed to the start's first node and X(m) to its last
// (the final state, Eq. 44). Constraints: the explicit Euler dynamics as equality rows
//   q(j+1) - q(j) - p q'(j) = 0,   q'(j+1) - q'(j) - p f(X(j), tau(j), m_l) = 0,   p = T / m,
// the torque-speed bounds -k1 <= tau + k2 q' <= k1 at nodes 0..m-1 (Eq. 36-40), joint limits as
// variable bounds (Eq. 41-42), 0 <= m_l <= the static bound (Eq. 34) when set, the ZMP rows at
// nodes 0..m-1 in their exact (undivided) form N - toe D <= 0, heel D - N <= 0 with q'' = f, and
// the final-rest ZMP rows, and the finite-difference jerk rows. Maximise m_l (Eq. 45).
// First derivatives are exact (our Jet Jacobians, the chain rule through q'' = f); the Hessian
// of the Lagrangian is exact to the rounding of central differences of those exact gradients
// (a block per node, coupled through m_l).
//
// Thread-safety: Ipopt 3.11 with MUMPS is not thread-safe. Calls may come from any thread; they
// are serialised by one process-wide mutex, held from the creation of the Ipopt application until
// it is destroyed. The Model may be shared. A daemon runs each solve in a child process instead
// (jobs/executor/crosscheck_process.h), so that its workers' solves do not wait for each other.
#pragma once

#include <stop_token>
#include <string>

#include "engine/ilp/ilp.h"
#include "engine/model/model.h"
#include "engine/problem/constraints.h"
#include "engine/problem/discrete_trajectory.h"
#include "engine/util/outcome.h"

namespace dlcc::engine {

struct IpoptOptions {
  int max_iterations = 500;    // Ipopt iterations at most (max_iter)
  double tolerance = 1e-9;     // Ipopt's scaled NLP error at convergence (tol)
  double time_limit_s = 120;   // CPU seconds for one solve (max_cpu_time)
  bool IsValid(std::string* why) const;
};

// How a solve ended: Ipopt's return codes (kConverged: it reached `tolerance`; kAcceptable: only
// its looser acceptable level), and the ways it can end without Ipopt's word: kInvalidOptions (not
// run), kCancelled (a stop request, honoured inside Ipopt or while waiting for the lock), kFailed
// (an exception, or under dlccd a cross-check process that died or answered nonsense).
enum class IpoptStatus {
  kConverged, kAcceptable, kIterationLimit, kTimeLimit, kInfeasible, kTinyStep, kRestorationFailed,
  kDiverging, kInvalidNumber, kInvalidOptions, kCancelled, kFailed
};
// "converged", "acceptable", "iteration_limit", "time_limit", "infeasible", "tiny_step",
// "restoration_failed", "diverging", "invalid_number", "invalid_options", "cancelled", "failed".
const char* ToString(IpoptStatus status);

// status and message (a sentence for people: Ipopt's return code and the outcome): util/outcome.h.
struct IpoptResult : Outcome<IpoptStatus, IpoptStatus::kFailed> {
  bool converged() const { return status == IpoptStatus::kConverged; }
  double dlcc_kg = 0.0;    // m_l of the last iterate (trust it only when converged)
  int iterations = 0;
  double time_s = 0.0;     // wall clock of the solve, without waiting for the mutex
  DiscreteTrajectory trajectory;  // the last iterate; the start when Ipopt never returned one
};

// Solves the discrete problem of SolveIlp(model, constraints, ilp, start) with Ipopt. From `ilp`
// only static_bound_kg, zmp_mode and jerk_mode are used (rows in kPostCheck mode are left out,
// as in the ILP). `start` fixes the end states and is the initial point, m_l included; its end
// states must be at rest, as for SolveIlp. A stop request ends the solve at Ipopt's next
// iteration (or while waiting for the process-wide lock) with status kCancelled.
IpoptResult SolveWithIpopt(const Model& model, const ConstraintSet& constraints,
                           const IlpOptions& ilp, const DiscreteTrajectory& start,
                           const IpoptOptions& options = {}, std::stop_token stop = {});

}  // namespace dlcc::engine

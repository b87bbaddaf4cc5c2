// The Euler optimum of a shipped example in continuous time (docs/METHOD.md section 7): driven
// through the continuous dynamics under the zero-order hold it does not reach its target, and
// the miss is the dynamics', not the integrator's (BDF, Adams and fixed-step RK4 agree).
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "engine/dynamics/dynamics.h"
#include "engine/given_path/given_path.h"
#include "engine/integrate/verify.h"
#include "engine/study/optimal_study.h"
#include "jobs/job.h"
#include "tests/support/example_jobs.h"
#include "tests/support/verify_report.h"

namespace dlcc::engine {
namespace {

using Eigen::VectorXd;

// The zero-order-hold end state by classical RK4 with `substeps` fixed steps per interval: an
// integrator that shares nothing with CVODES.
Eigen::VectorXd Rk4EndState(const Model& model, const DiscreteTrajectory& t, int substeps) {
  DynamicsData data(model);
  const int n = model.dof();
  VectorXd x(2 * n);
  x << t.q[0], t.qd[0];
  const double h = t.step_s() / substeps;
  VectorXd qdd(n);
  auto f = [&](const VectorXd& y, const VectorXd& tau) {
    ForwardDynamics(model, data, y.head(n), y.tail(n), tau, t.m_l, qdd);
    VectorXd dy(2 * n);
    dy << y.tail(n), qdd;
    return dy;
  };
  for (int j = 0; j < t.intervals(); ++j) {
    for (int k = 0; k < substeps; ++k) {
      const VectorXd k1 = f(x, t.tau[j]);
      const VectorXd k2 = f(x + 0.5 * h * k1, t.tau[j]);
      const VectorXd k3 = f(x + 0.5 * h * k2, t.tau[j]);
      const VectorXd k4 = f(x + h * k3, t.tau[j]);
      x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }
  return x;
}

jobs::Job Load(const std::string& name) { return testing_support::LoadExample(name); }

// METHOD section 7: the Euler-ILP optimum, driven through the continuous dynamics under the
// zero-order hold, does not reach the target. The numbers are printed, not forced.
TEST(Verify, EulerOptimumMissesTheTargetInContinuousTime) {
  const jobs::Job job = Load("arm2-line.json");
  const GivenPathResult given =
      SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  std::printf("arm2-line: DLCC I %.6f kg\n", given.dlcc_kg);
  double errors[2] = {0.0, 0.0};
  const int grids[2] = {40, 80};
  for (int k = 0; k < 2; ++k) {
    OptimalStudyOptions options = job.optimal;
    options.intervals = grids[k];
    options.ipopt_crosscheck = false;
    const OptimalStudyResult study = RunOptimalStudy(job.model, job.task, job.constraints, options,
                                                     given.dlcc_kg, ThreadExecutor(2));
    ASSERT_GE(study.best, 0) << study.agreement.verdict;
    const IlpResult& best = study.starts[study.best].result;
    std::printf("m=%d: DLCC II %.6f kg (%s, %d LPs, discrete max violation %.2e)\n", grids[k],
                best.trajectory.m_l, best.stopped_by.c_str(), best.iterations, best.max_violation);
    VerifyOptions verify;
    const VerifyResult r = VerifyTrajectory(job.model, job.constraints, best.trajectory, verify);
    ASSERT_TRUE(r.integrated()) << r.message;
    Print(("arm2-line Euler optimum m=" + std::to_string(grids[k]) + " zoh BDF").c_str(), r);
    std::printf("  q error [%+.4f %+.4f] rad, qd error [%+.4f %+.4f] rad/s\n",
                r.final_q_error_rad[0], r.final_q_error_rad[1], r.final_qd_error_rad_s[0],
                r.final_qd_error_rad_s[1]);
    std::printf("  %s\n", r.message.c_str());
    std::printf("  max violation: %s %s joint %d at t = %.4f s: %+.4e\n",
                ToString(r.max_violation.kind), ToString(r.max_violation.side),
                r.max_violation.joint, r.max_violation.time_s, r.max_violation.value);
    errors[k] = r.final_state_error;
    ASSERT_NE(Find(r, "torque_speed"), nullptr);
    ASSERT_NE(Find(r, "joint_limits"), nullptr);
    ASSERT_NE(Find(r, "jerk"), nullptr);  // the job sets jerk_max_rad_s3
    EXPECT_EQ(Find(r, "zmp"), nullptr);
    VerifyOptions adams;
    adams.method = IntegratorMethod::kAdams;
    const VerifyResult ra = VerifyTrajectory(job.model, job.constraints, best.trajectory, adams);
    ASSERT_TRUE(ra.integrated()) << ra.message;
    Print(("arm2-line Euler optimum m=" + std::to_string(grids[k]) + " zoh Adams").c_str(), ra);
    // Two integrators at rtol 1e-10 on the same profile: their end states agree to about
    // rtol x the 40 intervals' growth; 1e-6 relative to a miss of order 1 holds that.
    EXPECT_NEAR(ra.final_state_error, r.final_state_error, 1e-6 * (1.0 + r.final_state_error));
    // The miss is the dynamics', not the integrator's: fixed-step RK4 lands in the same place.
    // At the tolerances a job verifies with by default (rtol 1e-12, atol 1e-14, JOB_FORMAT.md)
    // CVODES agrees with RK4 (400 steps per interval, its own error near 1e-15) to 8.0e-9
    // (measured; 6.8e-7 at this library's looser default rtol 1e-10): 3e-8 holds that with a
    // factor 3.7 and backs the README's 2e-8 at most for the refined optima of the examples.
    if (k == 0) {
      VerifyOptions shipped;
      shipped.rtol = 1e-12;
      shipped.atol = 1e-14;
      const VerifyResult tight = VerifyTrajectory(job.model, job.constraints, best.trajectory, shipped);
      ASSERT_TRUE(tight.integrated()) << tight.message;
      VectorXd end(4);
      end << best.trajectory.q.back() + tight.final_q_error_rad,
          best.trajectory.qd.back() + tight.final_qd_error_rad_s;
      const double difference =
          (Rk4EndState(job.model, best.trajectory, 400) - end).cwiseAbs().maxCoeff();
      std::printf("  RK4 (400 steps per interval) vs CVODES (rtol 1e-12) end state: %.2e\n", difference);
      EXPECT_LT(difference, 3e-8);
    }
  }
  EXPECT_GT(errors[0], 1e-3);
}

}  // namespace
}  // namespace dlcc::engine

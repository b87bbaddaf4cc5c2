// The accurate interval transition (transition.h) on arm2: the end state agrees with an
// independent fine RK4; the CVODES sensitivities agree with central differences of the state-only
// transition; for a short interval they approach the explicit Euler Jacobians at O(h^2); bad
// options and inputs are reported, not crashed on. Also prints the cost of a Step.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/dynamics/dynamics.h"
#include "engine/integrate/transition.h"
#include "engine/model/builders.h"

namespace dlcc::engine {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Case {
  Model model;
  VectorXd x, tau;
  double m_l = 0.7;
  double h = 0.025;
};

Case Arm2Case() {
  std::optional<Model> model = BuildPreset("arm2");
  EXPECT_TRUE(model.has_value());
  Case c{*model, VectorXd(4), VectorXd(2)};
  c.x << 0.3, 1.1, 0.5, -0.4;
  c.tau << 2.0, -1.0;
  return c;
}

// Classical RK4 of X' = [q'; f(q, q', tau, m_l)] with a fixed step, independent of CVODES.
VectorXd Rk4(const Model& model, const VectorXd& x0, const VectorXd& tau, double m_l, double h,
             int steps) {
  const int n = model.dof();
  DynamicsData data(model);
  VectorXd qdd(n);
  auto rhs = [&](const VectorXd& x) {
    VectorXd dx(2 * n);
    ForwardDynamics(model, data, x.head(n), x.tail(n), tau, m_l, qdd);
    dx.head(n) = x.tail(n);
    dx.tail(n) = qdd;
    return dx;
  };
  const double dt = h / steps;
  VectorXd x = x0;
  for (int k = 0; k < steps; ++k) {
    const VectorXd k1 = rhs(x);
    const VectorXd k2 = rhs(x + 0.5 * dt * k1);
    const VectorXd k3 = rhs(x + 0.5 * dt * k2);
    const VectorXd k4 = rhs(x + dt * k3);
    x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

// max |a - b| relative to max |b|.
double RelativeError(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

TEST(Transition, NextAgreesWithFineRk4) {
  const Case c = Arm2Case();
  ContinuousTransition transition(c.model);
  Transition out;
  std::string error;
  ASSERT_TRUE(transition.Step(c.x, c.tau, c.m_l, c.h, false, &out, &error)) << error;
  const VectorXd reference = Rk4(c.model, c.x, c.tau, c.m_l, c.h, 2500);  // 1e-5 s steps
  const double difference = (out.next - reference).cwiseAbs().maxCoeff();
  std::printf("next vs RK4 (1e-5 s steps): %.3e (%ld CVODES steps)\n", difference,
              transition.last_steps());
  // This library's default rtol 1e-10: 1.4e-9 measured.
  EXPECT_LT(difference, 1e-8);

  // With the sensitivities in the error control the state is at least as accurate.
  Transition with;
  ASSERT_TRUE(transition.Step(c.x, c.tau, c.m_l, c.h, true, &with, &error)) << error;
  const double with_difference = (with.next - reference).cwiseAbs().maxCoeff();
  std::printf("next (with sensitivities) vs RK4: %.3e (%ld CVODES steps)\n", with_difference,
              transition.last_steps());
  EXPECT_LT(with_difference, 1e-8);  // 1.5e-10 measured

  // At the tolerances the refinement runs with (refine.rtol 1e-12, atol 1e-14, JOB_FORMAT.md),
  // whose transitions the README's refined final-state errors rest on.
  TransitionOptions shipped;
  shipped.rtol = 1e-12;
  shipped.atol = 1e-14;
  ContinuousTransition refinement(c.model, shipped);
  Transition tight;
  ASSERT_TRUE(refinement.Step(c.x, c.tau, c.m_l, c.h, true, &tight, &error)) << error;
  const double tight_difference = (tight.next - reference).cwiseAbs().maxCoeff();
  std::printf("next at rtol 1e-12 vs RK4: %.3e (%ld CVODES steps)\n", tight_difference, refinement.last_steps());
  EXPECT_LT(tight_difference, 1e-11);  // 5.8e-13 measured
}

Case Biped10Case() {
  std::optional<Model> model = BuildPreset("biped10");
  EXPECT_TRUE(model.has_value());
  Case c{*model, VectorXd(4), VectorXd(2)};
  c.x << -0.2, 1.9, 0.8, -1.1;
  c.tau << 3.0, 1.5;
  c.m_l = 0.4;
  return c;
}

void CheckJacobians(const Case& c) {
  const int n = c.model.dof();
  ContinuousTransition transition(c.model);
  Transition exact;
  std::string error;
  ASSERT_TRUE(transition.Step(c.x, c.tau, c.m_l, c.h, true, &exact, &error)) << error;

  // The differenced runs integrate tighter so that their noise (~ tolerance / step) stays well
  // below the truncation-free accuracy we ask for.
  TransitionOptions tight;
  tight.rtol = 1e-12;
  tight.atol = 1e-14;
  ContinuousTransition fine(c.model, tight);
  auto next = [&](const VectorXd& x, const VectorXd& tau, double m_l) {
    Transition t;
    std::string why;
    EXPECT_TRUE(fine.Step(x, tau, m_l, c.h, false, &t, &why)) << why;
    return t.next;
  };
  MatrixXd d_x(2 * n, 2 * n), d_tau(2 * n, n);
  VectorXd d_m_l(2 * n);
  const double eps_x = 1e-5, eps_tau = 1e-4, eps_m = 1e-4;
  for (int j = 0; j < 2 * n; ++j) {
    VectorXd plus = c.x, minus = c.x;
    plus[j] += eps_x;
    minus[j] -= eps_x;
    d_x.col(j) = (next(plus, c.tau, c.m_l) - next(minus, c.tau, c.m_l)) / (2 * eps_x);
  }
  for (int j = 0; j < n; ++j) {
    VectorXd plus = c.tau, minus = c.tau;
    plus[j] += eps_tau;
    minus[j] -= eps_tau;
    d_tau.col(j) = (next(c.x, plus, c.m_l) - next(c.x, minus, c.m_l)) / (2 * eps_tau);
  }
  d_m_l = (next(c.x, c.tau, c.m_l + eps_m) - next(c.x, c.tau, c.m_l - eps_m)) / (2 * eps_m);

  const double e_x = RelativeError(exact.d_x, d_x);
  const double e_tau = RelativeError(exact.d_tau, d_tau);
  const double e_m = RelativeError(exact.d_m_l, d_m_l);
  std::printf("sensitivities vs central differences (max abs diff / max abs entry): d_x %.2e, "
              "d_tau %.2e, d_m_l %.2e\n", e_x, e_tau, e_m);
  std::printf("  max abs entries: d_x %.3e, d_tau %.3e, d_m_l %.3e\n",
              d_x.cwiseAbs().maxCoeff(), d_tau.cwiseAbs().maxCoeff(),
              d_m_l.cwiseAbs().maxCoeff());
  // Measured ~1e-9 (the rtol 1e-10 sensitivities and the differencing noise ~1e-12 / eps).
  EXPECT_LT(e_x, 1e-7);
  EXPECT_LT(e_tau, 1e-7);
  EXPECT_LT(e_m, 1e-7);
}

TEST(Transition, JacobiansAgreeWithCentralDifferences) { CheckJacobians(Arm2Case()); }

TEST(Transition, JacobiansAgreeWithCentralDifferencesOnTheBiped) { CheckJacobians(Biped10Case()); }

// Under the linear hold the torque ramps from tau to tau_end: the 4n+1 sensitivities (state,
// both torques, m_l) against central differences, at an interior time and at the interval's end;
// and the ramp from tau to tau itself is the held torque's transition.
void CheckLinearHoldJacobians(const Case& c) {
  const int n = c.model.dof();
  TransitionOptions linear;
  linear.hold = TorqueHold::kLinear;
  TransitionOptions tight = linear;
  tight.rtol = 1e-12;
  tight.atol = 1e-14;
  ContinuousTransition transition(c.model, linear), fine(c.model, tight);
  const VectorXd tau_end = c.tau + VectorXd::LinSpaced(n, 1.5, -2.0);
  const std::vector<double> h = {0.4 * c.h, c.h};
  std::vector<Transition> exact;
  std::string error;
  ASSERT_TRUE(transition.StepThrough(c.x, c.tau, tau_end, c.h, c.m_l, h, true, &exact, &error)) << error;
  ASSERT_EQ(exact[1].d_tau_end.cols(), n);
  auto next = [&](const VectorXd& x, const VectorXd& a, const VectorXd& b, double m_l, size_t k) {
    std::vector<Transition> t;
    std::string why;
    EXPECT_TRUE(fine.StepThrough(x, a, b, c.h, m_l, h, false, &t, &why)) << why;
    return t[k].next;
  };
  for (size_t k = 0; k < h.size(); ++k) {
    MatrixXd d_x(2 * n, 2 * n), d_tau(2 * n, n), d_end(2 * n, n);
    const double eps_x = 1e-5, eps_tau = 1e-4, eps_m = 1e-4;
    for (int j = 0; j < 2 * n; ++j) {
      VectorXd plus = c.x, minus = c.x;
      plus[j] += eps_x;
      minus[j] -= eps_x;
      d_x.col(j) = (next(plus, c.tau, tau_end, c.m_l, k) - next(minus, c.tau, tau_end, c.m_l, k)) / (2 * eps_x);
    }
    for (int j = 0; j < n; ++j) {
      VectorXd plus = c.tau, minus = c.tau;
      plus[j] += eps_tau;
      minus[j] -= eps_tau;
      d_tau.col(j) = (next(c.x, plus, tau_end, c.m_l, k) - next(c.x, minus, tau_end, c.m_l, k)) / (2 * eps_tau);
      plus = tau_end;
      minus = tau_end;
      plus[j] += eps_tau;
      minus[j] -= eps_tau;
      d_end.col(j) = (next(c.x, c.tau, plus, c.m_l, k) - next(c.x, c.tau, minus, c.m_l, k)) / (2 * eps_tau);
    }
    const VectorXd d_m = (next(c.x, c.tau, tau_end, c.m_l + eps_m, k) -
                          next(c.x, c.tau, tau_end, c.m_l - eps_m, k)) / (2 * eps_m);
    const double e_x = RelativeError(exact[k].d_x, d_x), e_tau = RelativeError(exact[k].d_tau, d_tau),
                 e_end = RelativeError(exact[k].d_tau_end, d_end), e_m = RelativeError(exact[k].d_m_l, d_m);
    std::printf("linear hold, t = %.3f s: d_x %.2e, d_tau %.2e, d_tau_end %.2e, d_m_l %.2e\n", h[k],
                e_x, e_tau, e_end, e_m);
    EXPECT_LT(e_x, 1e-7);
    EXPECT_LT(e_tau, 1e-7);
    EXPECT_LT(e_end, 1e-7);
    EXPECT_LT(e_m, 1e-7);
  }
  // A ramp from tau to tau is the held torque: the same state, d_tau + d_tau_end is the held d_tau.
  ContinuousTransition held(c.model);
  Transition zoh;
  ASSERT_TRUE(held.Step(c.x, c.tau, c.m_l, c.h, true, &zoh, &error)) << error;
  std::vector<Transition> flat;
  ASSERT_TRUE(transition.StepThrough(c.x, c.tau, c.tau, c.h, c.m_l, {c.h}, true, &flat, &error)) << error;
  EXPECT_LT((flat[0].next - zoh.next).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(RelativeError(flat[0].d_tau + flat[0].d_tau_end, zoh.d_tau), 1e-7);
}

TEST(Transition, LinearHoldJacobiansAgreeWithCentralDifferences) {
  CheckLinearHoldJacobians(Arm2Case());
  CheckLinearHoldJacobians(Biped10Case());
}

TEST(Transition, ShortIntervalApproachesEulerJacobians) {
  const Case c = Arm2Case();
  const int n = c.model.dof();
  DynamicsData data(c.model);
  ForwardDynamicsJacobians f(n);
  ForwardDynamicsDerivatives(c.model, data, c.x.head(n), c.x.tail(n), c.tau, c.m_l, &f);
  ContinuousTransition transition(c.model);
  std::string error;
  double previous[3] = {0.0, 0.0, 0.0};
  for (const double h : {1e-4, 5e-5}) {
    Transition t;
    ASSERT_TRUE(transition.Step(c.x, c.tau, c.m_l, h, true, &t, &error)) << error;
    // Explicit Euler: X+ = X + h [q'; f].
    MatrixXd euler_x = MatrixXd::Identity(2 * n, 2 * n);
    euler_x.topRightCorner(n, n) += h * MatrixXd::Identity(n, n);
    euler_x.bottomLeftCorner(n, n) += h * f.d_q;
    euler_x.bottomRightCorner(n, n) += h * f.d_qd;
    MatrixXd euler_tau = MatrixXd::Zero(2 * n, n);
    euler_tau.bottomRows(n) = h * f.d_tau;
    VectorXd euler_m = VectorXd::Zero(2 * n);
    euler_m.tail(n) = h * f.d_m_l;
    const double errors[3] = {(t.d_x - euler_x).cwiseAbs().maxCoeff(),
                              (t.d_tau - euler_tau).cwiseAbs().maxCoeff(),
                              (t.d_m_l - euler_m).cwiseAbs().maxCoeff()};
    // The O(h^2) term is (h^2 / 2) times the time derivative of the Euler slope: J_x^2 + J_x' for
    // d_x, J_x J_p + J_p' for the parameters. Bound it by the sizes that enter it.
    const double jx = 1.0 + std::max(f.d_q.cwiseAbs().maxCoeff(), f.d_qd.cwiseAbs().maxCoeff());
    const double bound_x = h * h * 10.0 * jx * jx;
    const double bound_tau = h * h * 10.0 * jx * f.d_tau.cwiseAbs().maxCoeff();
    const double bound_m = h * h * 10.0 * jx * f.d_m_l.cwiseAbs().maxCoeff();
    std::printf("h = %.0e: |d_x - Euler| %.3e (/h^2 %.3f), |d_tau - Euler| %.3e (/h^2 %.3f), "
                "|d_m_l - Euler| %.3e (/h^2 %.3f)\n",
                h, errors[0], errors[0] / (h * h), errors[1], errors[1] / (h * h), errors[2],
                errors[2] / (h * h));
    EXPECT_LT(errors[0], bound_x);
    EXPECT_LT(errors[1], bound_tau);
    EXPECT_LT(errors[2], bound_m);
    if (previous[0] > 0.0) {
      for (int k = 0; k < 3; ++k) {
        const double ratio = previous[k] / errors[k];
        std::printf("  error ratio h = 1e-4 / 5e-5 [%d]: %.3f\n", k, ratio);
        EXPECT_GT(ratio, 3.5);  // second order: 4
        EXPECT_LT(ratio, 4.5);
      }
    }
    for (int k = 0; k < 3; ++k) previous[k] = errors[k];
  }
}

TEST(Transition, BadOptionsAndInputsAreReportedNotCrashedOn) {
  const Case c = Arm2Case();
  Transition out;
  auto expect_failure = [&](const TransitionOptions& options, const char* expected) {
    std::string why;
    EXPECT_FALSE(options.IsValid(&why));
    EXPECT_NE(why.find(expected), std::string::npos) << why;
    ContinuousTransition transition(c.model, options);
    std::string error;
    EXPECT_FALSE(transition.Step(c.x, c.tau, c.m_l, c.h, true, &out, &error));
    EXPECT_NE(error.find("invalid options"), std::string::npos) << error;
    EXPECT_NE(error.find(expected), std::string::npos) << error;
  };
  TransitionOptions options;
  options.rtol = -1.0;
  expect_failure(options, "rtol must be > 0, got -1");
  options = {};
  options.rtol = std::nan("");
  expect_failure(options, "rtol must be > 0");
  options = {};
  options.atol = 0.0;
  expect_failure(options, "atol must be > 0, got 0");
  options = {};
  options.max_steps = 0;
  expect_failure(options, "max_steps must be >= 1, got 0");

  ContinuousTransition transition(c.model);
  std::string error;
  EXPECT_FALSE(transition.Step(VectorXd::Zero(3), c.tau, c.m_l, c.h, true, &out, &error));
  EXPECT_NE(error.find("x must have"), std::string::npos) << error;
  EXPECT_FALSE(transition.Step(c.x, VectorXd::Zero(1), c.m_l, c.h, false, &out, &error));
  EXPECT_NE(error.find("tau must have"), std::string::npos) << error;
  EXPECT_FALSE(transition.Step(c.x, c.tau, c.m_l, -0.1, true, &out, &error));
  EXPECT_NE(error.find("h must be > 0"), std::string::npos) << error;
  EXPECT_FALSE(transition.Step(c.x, c.tau, std::nan(""), c.h, true, &out, &error));
  EXPECT_NE(error.find("m_l is not finite"), std::string::npos) << error;
  EXPECT_FALSE(transition.Step(c.x, c.tau, c.m_l, c.h, true, nullptr, &error));
  // The same object still works after refused calls.
  EXPECT_TRUE(transition.Step(c.x, c.tau, c.m_l, c.h, true, &out, &error)) << error;

  // Too few steps allowed: CVODES gives up, and that is reported.
  TransitionOptions few;
  few.max_steps = 2;
  ContinuousTransition starved(c.model, few);
  EXPECT_FALSE(starved.Step(c.x, c.tau, c.m_l, c.h, true, &out, &error));
  std::printf("max_steps = 2: %s\n", error.c_str());
  EXPECT_NE(error.find("CV_TOO_MUCH_WORK"), std::string::npos) << error;
  // A failed integration leaves the reused CVODES memory usable: it fails the same way again.
  error.clear();
  EXPECT_FALSE(starved.Step(c.x, c.tau, c.m_l, c.h, false, &out, &error));
  EXPECT_NE(error.find("CV_TOO_MUCH_WORK"), std::string::npos) << error;
}

// StepThrough's earlier outputs come from CVODES' interpolation between its steps: they must
// agree with separate integrations to each time (state and Jacobians). Its last output is Step's
// to the same end up to the tolerance: CVODES chooses its first step from the first output time.
TEST(Transition, StepThroughAgreesWithSeparateSteps) {
  for (const Case& c : {Arm2Case(), Biped10Case()}) {
    ContinuousTransition transition(c.model), separate(c.model);
    const std::vector<double> h = {c.h / 7, c.h / 3, 0.5 * c.h, 0.9 * c.h, c.h};
    std::vector<Transition> through;
    std::string error;
    ASSERT_TRUE(transition.StepThrough(c.x, c.tau, c.m_l, h, true, &through, &error)) << error;
    ASSERT_EQ(through.size(), h.size());
    for (size_t k = 0; k < h.size(); ++k) {
      Transition alone;
      ASSERT_TRUE(separate.Step(c.x, c.tau, c.m_l, h[k], true, &alone, &error)) << error;
      const double state = (through[k].next - alone.next).cwiseAbs().maxCoeff();
      const double jacobian = std::max({RelativeError(through[k].d_x, alone.d_x),
                                        RelativeError(through[k].d_tau, alone.d_tau),
                                        RelativeError(through[k].d_m_l, alone.d_m_l)});
      EXPECT_LT(state, 1e-9) << "h = " << h[k];
      EXPECT_LT(jacobian, 1e-7) << "h = " << h[k];
    }
    std::vector<Transition> states;
    ASSERT_TRUE(transition.StepThrough(c.x, c.tau, c.m_l, h, false, &states, &error)) << error;
    EXPECT_LT((states.back().next - through.back().next).cwiseAbs().maxCoeff(), 5e-9);
    // Times must be positive and ascending.
    EXPECT_FALSE(transition.StepThrough(c.x, c.tau, c.m_l, {0.5 * c.h, 0.2 * c.h}, true, &states, &error));
    EXPECT_NE(error.find("ascending"), std::string::npos) << error;
    EXPECT_FALSE(transition.StepThrough(c.x, c.tau, c.m_l, {}, true, &states, &error));
  }
}

TEST(Transition, ReusedMemoryGivesTheSameAnswerAndCost) {
  const Case c = Arm2Case();
  ContinuousTransition transition(c.model);
  Transition first, again, plain;
  std::string error;
  ASSERT_TRUE(transition.Step(c.x, c.tau, c.m_l, c.h, true, &first, &error)) << error;
  ASSERT_TRUE(transition.Step(c.x, c.tau, c.m_l, c.h, false, &plain, &error)) << error;
  ASSERT_TRUE(transition.Step(c.x, c.tau, c.m_l, c.h, true, &again, &error)) << error;
  EXPECT_EQ((first.next - again.next).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((first.d_x - again.d_x).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((first.d_tau - again.d_tau).cwiseAbs().maxCoeff(), 0.0);
  // Different step sequences, each within ~1e-9 of the true end state (see the RK4 test).
  EXPECT_LT((first.next - plain.next).cwiseAbs().maxCoeff(), 5e-9);

  for (const bool jacobians : {false, true}) {
    const int repeats = 200;
    long steps = 0;
    const auto begin = std::chrono::steady_clock::now();
    for (int k = 0; k < repeats; ++k) {
      VectorXd x = c.x;
      x[0] += 1e-3 * k;  // a different state each call
      ASSERT_TRUE(transition.Step(x, c.tau, c.m_l, c.h, jacobians, &again, &error)) << error;
      steps += transition.last_steps();
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    std::printf("Step(jacobians = %s), h = %.3f s: %.1f us per call, %.1f CVODES steps\n",
                jacobians ? "true" : "false", c.h, 1e6 * seconds / repeats,
                static_cast<double>(steps) / repeats);
  }
}

}  // namespace
}  // namespace dlcc::engine

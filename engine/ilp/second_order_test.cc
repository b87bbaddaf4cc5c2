// The SLQP step on an LP's working set (second_order.h) against an independent dense solution of
// the same equality-constrained QP (its KKT system by a full-pivoting LU), on a random problem
// whose LP is solved by CLP: the dense null-space path and the projected conjugate gradients give
// the same Newton step; with negative curvature both stop on the radius with the working rows
// held; a row outside the working set cuts the step exactly where it binds; the second-order
// correction cancels given residuals on the working rows with the least-norm change.
#include "engine/ilp/second_order.h"

#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "engine/lp/lp.h"

namespace dlcc::engine {
namespace {

constexpr int kColumns = 90;
constexpr int kEqualities = 20;  // null space 70: past the dense limit of 64

struct Problem {
  LinearProgram lp;
  LpSolution solution;
  Eigen::MatrixXd a;  // the equality rows
  Eigen::VectorXd b, c;
  QpStepInput input;
};

// maximise c^T x, A x = b, natural bounds [-10, 10], trust box |x_i - x0_i| <= 0.5 about x0 = 0;
// curvature W = `curvature` (dense, symmetric), scales S random in [0.5, 2].
Problem MakeProblem(const Eigen::MatrixXd& curvature, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Problem p;
  p.a = Eigen::MatrixXd::Zero(kEqualities, kColumns);
  for (int r = 0; r < kEqualities; ++r) {
    for (int k = 0; k < 6; ++k) p.a(r, (r * 7 + k * 13) % kColumns) = uniform(random);
  }
  Eigen::VectorXd feasible(kColumns);
  for (int i = 0; i < kColumns; ++i) feasible[i] = 0.1 * uniform(random);
  p.b = p.a * feasible;
  p.c = Eigen::VectorXd(kColumns);
  for (int i = 0; i < kColumns; ++i) p.c[i] = uniform(random);
  p.lp.maximize = true;
  for (int i = 0; i < kColumns; ++i) p.lp.AddColumn(-0.5, 0.5, p.c[i]);
  for (int r = 0; r < kEqualities; ++r) {
    const int row = p.lp.AddRow(p.b[r], p.b[r]);
    for (int i = 0; i < kColumns; ++i) {
      if (p.a(r, i) != 0.0) p.lp.Add(row, i, p.a(r, i));
    }
  }
  p.solution = MakeLpSolver(LpBackend::kClp)->Solve(p.lp);
  p.input.lp = &p.lp;
  p.input.solution = &p.solution;
  p.input.primary = kColumns;
  p.input.natural_lower.assign(kColumns, -10.0);
  p.input.natural_upper.assign(kColumns, 10.0);
  p.input.x0.assign(kColumns, 0.0);
  std::uniform_real_distribution<double> scale(0.5, 2.0);
  for (int i = 0; i < kColumns; ++i) p.input.scale.push_back(scale(random));
  p.input.curvature = curvature.sparseView();
  p.input.radius = 1e3;
  return p;
}

Eigen::MatrixXd PositiveDefiniteCurvature(unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(kColumns, kColumns);
  for (int i = 0; i < kColumns; ++i) {
    w(i, i) = 2.0 + uniform(random);
    if (i + 1 < kColumns) w(i, i + 1) = w(i + 1, i) = 0.3 * uniform(random);
  }
  return w;
}

// The maximiser of c^T d - 1/2 d^T W d subject to A d = b from its KKT system, densely.
Eigen::VectorXd DenseKktSolution(const Problem& p, const Eigen::MatrixXd& w) {
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(kColumns + kEqualities, kColumns + kEqualities);
  kkt.topLeftCorner(kColumns, kColumns) = w;
  kkt.topRightCorner(kColumns, kEqualities) = p.a.transpose();
  kkt.bottomLeftCorner(kEqualities, kColumns) = p.a;
  Eigen::VectorXd rhs(kColumns + kEqualities);
  rhs << p.c, p.b;
  return kkt.fullPivLu().solve(rhs).head(kColumns);
}

Eigen::VectorXd AsVector(const std::vector<double>& x) { return Eigen::Map<const Eigen::VectorXd>(x.data(), x.size()); }

TEST(WorkingSet, DenseAndProjectedCgGiveTheKktSystemsNewtonStep) {
  const Eigen::MatrixXd w = PositiveDefiniteCurvature(3);
  Problem p = MakeProblem(w, 7);
  ASSERT_EQ(p.solution.status, LpStatus::kOptimal);
  const Eigen::VectorXd expected = DenseKktSolution(p, w);
  for (const int limit : {100, 64}) {  // 70 free directions: dense, then projected CG
    SCOPED_TRACE(limit);
    p.input.dense_null_space_limit = limit;
    const QpStep step = WorkingSet(p.input).Step();
    ASSERT_TRUE(step.ok) << step.why;
    EXPECT_EQ(step.null_space, kColumns - kEqualities);
    EXPECT_EQ(step.active_rows, kEqualities);
    EXPECT_TRUE(step.newton);
    EXPECT_DOUBLE_EQ(step.alpha, 1.0);  // no row outside the working set, bounds far away
    // Two factorisations (sparse QR and null space, a dense KKT solve) of one well-conditioned
    // system: round-off near 1e-13; 1e-9 leaves room for the conditioning and for CG's 1e-10 stop.
    EXPECT_LE((AsVector(step.x) - expected).cwiseAbs().maxCoeff(), 1e-9 * expected.cwiseAbs().maxCoeff());
  }
}

TEST(WorkingSet, NegativeCurvatureStopsOnTheRadiusWithTheWorkingRowsHeld) {
  const Eigen::MatrixXd w = -PositiveDefiniteCurvature(5);
  Problem p = MakeProblem(w, 11);
  ASSERT_EQ(p.solution.status, LpStatus::kOptimal);
  p.input.radius = 3.0;
  for (const int limit : {100, 64}) {
    SCOPED_TRACE(limit);
    p.input.dense_null_space_limit = limit;
    const QpStep step = WorkingSet(p.input).Step();
    ASSERT_TRUE(step.ok) << step.why;
    EXPECT_FALSE(step.newton);
    EXPECT_TRUE(step.at_boundary);
    const Eigen::VectorXd x = AsVector(step.x);
    EXPECT_LE((p.a * x - p.b).cwiseAbs().maxCoeff(), 1e-9);
    double norm2 = 0.0;
    for (int i = 0; i < kColumns; ++i) norm2 += std::pow(x[i] / p.input.scale[i], 2);
    // More-Sorensen bisects to 1e-14, CG's boundary step solves its quadratic exactly.
    EXPECT_NEAR(std::sqrt(norm2), p.input.radius, 1e-9 * p.input.radius);
  }
}

TEST(WorkingSet, ARowOutsideTheWorkingSetCutsTheStepWhereItBinds) {
  const Eigen::MatrixXd w = PositiveDefiniteCurvature(3);
  Problem p = MakeProblem(w, 7);
  const Eigen::VectorXd expected = DenseKktSolution(p, w);
  const Eigen::VectorXd lp_x = AsVector(p.solution.x);
  // sum x <= halfway between its value at the LP's optimum and at the QP's point (whichever is
  // larger), added after the LP was solved: inactive there, binding on the way.
  const double at_lp = lp_x.sum(), at_qp = expected.sum();
  ASSERT_GT(std::abs(at_qp - at_lp), 1e-3);
  const double bound = 0.5 * (at_lp + at_qp);
  const int row = at_qp > at_lp ? p.lp.AddRow(-1e30, bound) : p.lp.AddRow(bound, 1e30);
  for (int i = 0; i < kColumns; ++i) p.lp.Add(row, i, 1.0);
  p.solution.row_duals.push_back(0.0);
  const QpStep step = WorkingSet(p.input).Step();
  ASSERT_TRUE(step.ok) << step.why;
  EXPECT_NEAR(step.alpha, 0.5, 1e-9);
  EXPECT_NEAR(AsVector(step.x).sum(), bound, 1e-9);
}

TEST(WorkingSet, TheCorrectionCancelsTheWorkingRowsResidualsWithTheLeastNormChange) {
  const Eigen::MatrixXd w = PositiveDefiniteCurvature(3);
  Problem p = MakeProblem(w, 7);
  const WorkingSet working(p.input);
  // A "relinearised" LP whose equality rows are off by a known residual at the LP's optimum.
  LinearProgram shifted = p.lp;
  Eigen::VectorXd residual(kEqualities);
  for (int r = 0; r < kEqualities; ++r) {
    residual[r] = 1e-3 * (r % 5 - 2);
    shifted.row_lower[r] -= residual[r];
    shifted.row_upper[r] -= residual[r];
  }
  const std::vector<double> r = working.Residuals(shifted, p.solution.x);
  ASSERT_EQ(r.size(), static_cast<size_t>(kEqualities));
  for (int k = 0; k < kEqualities; ++k) EXPECT_NEAR(r[k], residual[k], 1e-9);
  const std::optional<std::vector<double>> corrected = working.Correct(p.solution.x, r);
  ASSERT_TRUE(corrected);
  const Eigen::VectorXd d = AsVector(*corrected) - AsVector(p.solution.x);
  EXPECT_LE((p.a * d + residual).cwiseAbs().maxCoeff(), 1e-12);
  // Least norm in the scaled variables: d / S lies in the row space of A S.
  Eigen::MatrixXd as = p.a;
  for (int i = 0; i < kColumns; ++i) as.col(i) *= p.input.scale[i];
  Eigen::VectorXd e(kColumns);
  for (int i = 0; i < kColumns; ++i) e[i] = d[i] / p.input.scale[i];
  const Eigen::VectorXd in_row_space = as.transpose() * (as * as.transpose()).ldlt().solve(as * e);
  EXPECT_LE((e - in_row_space).cwiseAbs().maxCoeff(), 1e-12);
}

}  // namespace
}  // namespace dlcc::engine

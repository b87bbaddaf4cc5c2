// The second-order step of the ILP (sequential linear-quadratic programming, SLQP; Byrd, Gould,
// Nocedal and Waltz 2003): the LP of an iteration picks the working set, the rows and variable
// bounds active at its optimum (the trust box's bounds excepted), and an equality-constrained QP
// on that set, with the Hessian of the Lagrangian, makes a Newton step that the trust box does not
// cut short. At an optimum that is not a vertex of the linearised constraints (fewer active
// constraints than free variables: ZMP, jerk, fine meshes) an LP step always ends on the box, so
// progress per LP is the radius; the QP step converges fast there. The multipliers come from the
// LP's duals.
//
// The problem, in variables scaled by S (d = S e, every entry O(1)):
//   maximise  c^T d - 1/2 d^T W d   subject to  A_W d = r_W  (active rows),  d_c fixed (active bounds)
// with W = sum_r y_r Hess g_r, the rows' curvature weighted by their duals (LpSolution's
// convention), so that at a strict local maximum W is positive definite on the null space of
// A_W, within a trust region |d / S|_2 <= radius. It is solved by the null-space method: a sparse
// QR of the active rows gives the least-norm step onto them and an orthonormal basis Z of their
// null space; on it the reduced Hessian Z^T S W S Z (by its eigenvalues) gives Newton's step when
// it is positive definite and the step fits, else the trust-region step (H + mu I) u = g with the
// smallest mu that makes it fit and positive definite: shifted on the null space only, and only as
// far as needed (convexifying more, or the whole Hessian, would lose the Newton property).
// Pure function of its inputs; no state.
#pragma once

#include <string>
#include <vector>

#include <Eigen/SparseCore>

#include "engine/lp/lp.h"

namespace dlcc::engine {

struct QpStepInput {
  const LinearProgram* lp = nullptr;
  const LpSolution* solution = nullptr;  // optimal, with duals
  int primary = 0;                       // columns [0, primary) are the variables; the rest slacks
  // The variables' own bounds (without the trust box), and the iterate the LP was linearised at.
  std::vector<double> natural_lower, natural_upper, x0;
  std::vector<double> scale;             // S, > 0 per variable
  Eigen::SparseMatrix<double> curvature;  // W, primary x primary, symmetric (both triangles)
  double radius = 1.0;  // the QP's trust region: |e|_2 <= radius for the scaled step e = d / S
};

struct QpStep {
  bool ok = false;
  std::string why;             // why there is no step, when !ok
  std::vector<double> x;       // x0 + d, the primary variables after the step
  double scaled_norm = 0.0;    // max |d / S|
  int active_rows = 0, fixed_variables = 0;
  int null_space = 0;           // dimension of the null space the QP steps in
  double regularization = 0.0;  // the shift mu of the reduced Hessian (0: none)
  bool newton = false;          // the step is Newton's (mu = 0): curvature positive, inside the radius
  bool at_boundary = false;     // the radius cut it short (so a larger one may be worth trying)
};

QpStep SolveQpStep(const QpStepInput& input);

// The first-order optimality residual that an LP's optimum certifies for the nonlinear problem it
// linearises: the largest multiplier of a trust-box bound (a bound the problem itself does not
// have), |z_c| S_c, over the objective's own scaled size max |c_c| S_c. Zero when the box binds
// nowhere: then the LP's duals satisfy the KKT conditions of the linearisation at its optimum,
// which are the problem's own at a fixed point.
double TrustBoxMultiplier(const LinearProgram& lp, const LpSolution& solution, int primary,
                          const std::vector<double>& natural_lower,
                          const std::vector<double>& natural_upper, const std::vector<double>& scale);

}  // namespace dlcc::engine

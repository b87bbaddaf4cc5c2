// The second-order step of the ILP (sequential linear-quadratic programming, SLQP; Byrd, Gould,
// Nocedal and Waltz 2003): the LP of an iteration picks the working set, the rows and variable
// bounds active at its optimum (the trust box's bounds excepted), and an equality-constrained QP
// on that set, with the Hessian of the Lagrangian, gives a second point; the step runs from the
// LP's optimum towards it as far as the linearised constraints outside the working set allow
// (the Cauchy point d_C plus alpha (d_Q - d_C)). At an optimum that is not a vertex of the
// linearised constraints (fewer active constraints than free variables: ZMP, jerk, fine meshes)
// an LP step always ends on the trust box, so progress per LP is the radius; the QP's steps
// converge fast there, and where another row binds first the ratio test stops on it, so that the
// next LP's working set holds it. The multipliers come from the LP's duals.
//
// The problem, in variables scaled by S (d = S e, every entry O(1)):
//   maximise  c^T d - 1/2 d^T W d   subject to  A_W d = r_W  (active rows),  d_c fixed (active bounds)
// with W = sum_r y_r Hess g_r, the rows' curvature weighted by their duals (LpSolution's
// convention), so that at a strict local maximum W is positive definite on the null space of
// A_W, within a trust region |d / S|_2 <= radius. It is solved by the null-space method on a
// sparse rank-revealing QR of the active rows (Eigen's SparseQR): the least-norm step onto them,
// then on their null space either (small) the reduced Hessian by its eigenvalues, Newton's step
// when it is positive definite and fits, else the More-Sorensen trust-region step (H + mu I) u = g
// with the smallest mu that makes it fit and positive definite, or (large) Steihaug-Toint
// projected conjugate gradients, which stop on the radius at negative curvature.
//
// The same factorisation gives the second-order correction of a trial point (Fletcher): the
// least-norm change that cancels the working rows' nonlinear residuals there, which a step along
// curved constraints leaves at second order, so that the filter can accept steps as long as the
// model is good rather than as long as the curvature is negligible.
#pragma once

#include <memory>
#include <optional>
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
  // Null spaces up to this dimension are handled densely (a basis, the reduced Hessian's
  // eigenvalues: exact inertia), larger ones by projected conjugate gradients (a few sparse
  // products per iteration).
  int dense_null_space_limit = 64;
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
  // x is the LP's optimum + alpha (QP point - LP's optimum), alpha in (0, 1] the largest that
  // breaks no linearised constraint outside the working set (1: the QP's point itself).
  double alpha = 0.0;
};

// The working set of an LP's optimum, factorised once (a sparse QR of its active rows): what the
// QP step and the second-order correction of a trial point both stand on.
class WorkingSet {
 public:
  explicit WorkingSet(const QpStepInput& input);  // keeps a reference to input: it must outlive this
  bool ok() const { return ok_; }  // a working set could be formed and factorised (else Step() says why)

  // The QP step: the LP's optimum moved towards the QP's maximiser on the working set, as far as
  // the linearised constraints outside it allow (QpStep::alpha). !ok with why when there is none.
  QpStep Step() const;

  // The second-order correction of a trial point x (primary columns; Fletcher's SOC): the
  // working rows' nonlinear residuals at x, from `relinearised` (the same LP assembled about x),
  // one per working row, activity minus the bound it is held at...
  std::vector<double> Residuals(const LinearProgram& relinearised, const std::vector<double>& x) const;
  // ... and x moved by the least-norm change of the free variables (scaled by S) that cancels
  // them on this working set's linearisation, within the variables' own bounds.
  std::optional<std::vector<double>> Correct(const std::vector<double>& x, const std::vector<double>& residual) const;

 private:
  struct Factors;
  Eigen::VectorXd LeastNorm(const std::vector<double>& rhs) const;

  const QpStepInput& in_;
  bool ok_ = false;
  std::string why_;
  std::vector<int> free_index_, free_columns_;
  std::vector<double> fixed_step_;  // d_c of a variable fixed on its own bound
  int fixed_variables_ = 0;
  std::vector<std::vector<std::pair<int, double>>> rows_;  // A on the primary columns
  std::vector<int> held_;           // per LP row: -1 held at its lower bound, +1 upper, 0 free
  std::vector<int> working_rows_;   // rows held, with a free variable
  std::vector<double> working_rhs_;  // A_r d = rhs on the free variables, from x0
  std::shared_ptr<Factors> factors_;
  int rank_ = 0;
};


// The first-order optimality residual that an LP's optimum certifies for the nonlinear problem it
// linearises: the largest multiplier of a trust-box bound (a bound the problem itself does not
// have), |z_c| S_c, over the objective's own scaled size max |c_c| S_c. Zero when the box binds
// nowhere: then the LP's duals satisfy the KKT conditions of the linearisation at its optimum,
// which are the problem's own at a fixed point.
// A row that is only a trust-box bound on a quantity with the given scale (the condensed LP's box
// on the eliminated states): its multiplier counts as a box column's would.
struct TrustBoxRow {
  int row = 0;
  double scale = 1.0;
};
double TrustBoxMultiplier(const LinearProgram& lp, const LpSolution& solution, int primary,
                          const std::vector<double>& natural_lower,
                          const std::vector<double>& natural_upper, const std::vector<double>& scale,
                          const std::vector<TrustBoxRow>& box_rows = {});

}  // namespace dlcc::engine

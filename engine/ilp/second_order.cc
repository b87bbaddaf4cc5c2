#include "engine/ilp/second_order.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <Eigen/SparseQR>
#include <Eigen/OrderingMethods>

namespace dlcc::engine {
namespace {

// How near a bound counts as on it: relative to the bound's size.
bool AtBound(double x, double bound) {
  return std::isfinite(bound) && std::abs(x - bound) <= 1e-9 * std::max(1.0, std::abs(bound));
}

}  // namespace

QpStep SolveQpStep(const QpStepInput& in) {
  QpStep out;
  const LinearProgram& lp = *in.lp;
  const LpSolution& s = *in.solution;
  const int primary = in.primary;
  if (s.status != LpStatus::kOptimal || static_cast<int>(s.x.size()) != lp.num_cols() ||
      s.row_duals.size() != static_cast<size_t>(lp.num_rows()) || !lp.maximize) {
    out.why = "no optimal LP with duals";
    return out;
  }
  // A slack in use means the linearisation cannot be met: there is no working set to step on.
  for (int c = primary; c < lp.num_cols(); ++c) {
    if (s.x[c] > 1e-9) {
      out.why = "an elastic slack is in use";
      return out;
    }
  }
  // Variables: fixed where the LP put them on one of their own bounds, free otherwise.
  std::vector<int> free_index(primary, -1);
  std::vector<int> free_columns;
  std::vector<double> fixed_step(primary, 0.0);  // d_c of a fixed variable
  for (int c = 0; c < primary; ++c) {
    const bool fixed = in.natural_lower[c] == in.natural_upper[c] || AtBound(s.x[c], in.natural_lower[c]) ||
                       AtBound(s.x[c], in.natural_upper[c]);
    if (fixed) {
      fixed_step[c] = s.x[c] - in.x0[c];
      ++out.fixed_variables;
    } else {
      free_index[c] = static_cast<int>(free_columns.size());
      free_columns.push_back(c);
    }
  }
  const int nf = static_cast<int>(free_columns.size());
  if (nf == 0) {
    out.why = "no free variable";
    return out;
  }
  // Rows of A on the primary columns, and which are active at the LP's optimum.
  std::vector<std::vector<std::pair<int, double>>> rows(lp.num_rows());
  for (const LinearProgram::Entry& e : lp.entries) {
    if (e.col < primary && e.value != 0.0) rows[e.row].push_back({e.col, e.value});
  }
  std::vector<Eigen::Triplet<double>> kkt;
  std::vector<double> rhs_rows;
  for (int r = 0; r < lp.num_rows(); ++r) {
    double activity = 0.0;
    for (const auto& [c, a] : rows[r]) activity += a * s.x[c];
    double target = 0.0;
    if (lp.row_lower[r] == lp.row_upper[r] || AtBound(activity, lp.row_lower[r])) {
      target = lp.row_lower[r];
    } else if (AtBound(activity, lp.row_upper[r])) {
      target = lp.row_upper[r];
    } else {
      continue;
    }
    // A_r (x0 + d) = target, fixed variables' steps moved to the right-hand side.
    double rhs = target;
    bool any = false;
    const int k = nf + static_cast<int>(rhs_rows.size());
    for (const auto& [c, a] : rows[r]) {
      rhs -= a * (in.x0[c] + fixed_step[c]);
      if (free_index[c] >= 0) {
        kkt.emplace_back(k, free_index[c], a * in.scale[c]);
        any = true;
      }
    }
    if (!any) continue;  // only fixed variables: nothing to solve for
    rhs_rows.push_back(rhs);
  }
  const int nw = static_cast<int>(rhs_rows.size());
  out.active_rows = nw;
  // The null space is handled densely: past this many dimensions its cost (a dense basis, an
  // eigendecomposition) outgrows the LP's, and such working sets are far from an optimum's.
  constexpr int kMaxNullSpace = 64;
  if (nf - nw > kMaxNullSpace) {
    out.why = "the working set leaves more than 64 free directions";
    return out;
  }
  // Right-hand side of the stationarity rows: S c - S W d_fixed.
  Eigen::VectorXd rhs(nf + nw);
  for (int f = 0; f < nf; ++f) rhs[f] = in.scale[free_columns[f]] * lp.objective[free_columns[f]];
  std::vector<Eigen::Triplet<double>> hessian;
  for (int k = 0; k < in.curvature.outerSize(); ++k) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(in.curvature, k); it; ++it) {
      const int row = static_cast<int>(it.row()), col = static_cast<int>(it.col());
      if (free_index[row] < 0) continue;
      if (free_index[col] < 0) {
        rhs[free_index[row]] -= in.scale[row] * it.value() * fixed_step[col];
      } else if (row >= col) {
        hessian.emplace_back(free_index[row], free_index[col], in.scale[row] * it.value() * in.scale[col]);
      }
    }
  }
  for (int w = 0; w < nw; ++w) rhs[nf + w] = rhs_rows[w];
  // The null-space method: A_W S = P R^T Q^T by a sparse QR of (A_W S)^T = Q R P^T (rank r); the
  // last nf - r columns of Q span the null space, Z. The step e = e_p + Z u: e_p the least-norm
  // solution of the active rows, u maximises the QP on the null space, where the reduced Hessian
  // Z^T W Z must be positive definite: its eigenvalues say whether it is (exact inertia), and
  // delta is added to it there only, until it is.
  Eigen::SparseMatrix<double> transposed(nf, std::max(nw, 1));
  {
    std::vector<Eigen::Triplet<double>> entries;
    for (const Eigen::Triplet<double>& t : kkt) entries.emplace_back(t.col(), t.row() - nf, t.value());
    transposed.setFromTriplets(entries.begin(), entries.end());
  }
  Eigen::VectorXd e_p = Eigen::VectorXd::Zero(nf);
  Eigen::MatrixXd z;  // nf x (nf - rank)
  if (nw > 0) {
    Eigen::SparseQR<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>> qr;
    transposed.makeCompressed();
    qr.compute(transposed);
    if (qr.info() != Eigen::Success) {
      out.why = "the QR factorisation of the active rows failed";
      return out;
    }
    const int rank = static_cast<int>(qr.rank());
    // R11^T u1 = (P^T r)_1, e_p = Q [u1; 0].
    const Eigen::VectorXd permuted = qr.colsPermutation().transpose() * rhs.tail(nw);
    const Eigen::SparseMatrix<double> r11 = qr.matrixR().topLeftCorner(rank, rank);
    Eigen::VectorXd u = Eigen::VectorXd::Zero(nf);
    u.head(rank) = r11.transpose().triangularView<Eigen::Lower>().solve(permuted.head(rank));
    e_p = qr.matrixQ() * u;
    Eigen::MatrixXd tail = Eigen::MatrixXd::Zero(nf, nf - rank);
    for (int k = 0; k < nf - rank; ++k) tail(rank + k, k) = 1.0;
    z = qr.matrixQ() * tail;
  } else {
    z = Eigen::MatrixXd::Identity(nf, nf);
  }
  Eigen::SparseMatrix<double> w(nf, nf);
  {
    std::vector<Eigen::Triplet<double>> entries;
    for (const Eigen::Triplet<double>& t : hessian) {
      entries.push_back(t);
      if (t.row() != t.col()) entries.emplace_back(t.col(), t.row(), t.value());
    }
    w.setFromTriplets(entries.begin(), entries.end());
  }
  if (!e_p.allFinite() || !z.allFinite()) {
    out.why = "the active rows' factorisation is not finite";
    return out;
  }
  Eigen::VectorXd e = e_p;
  if (z.cols() > 0) {
    const Eigen::MatrixXd wz = w * z;
    Eigen::MatrixXd reduced = z.transpose() * wz;
    reduced = 0.5 * (reduced + reduced.transpose());
    const Eigen::VectorXd gradient = z.transpose() * (rhs.head(nf) - w * e_p);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(reduced);
    if (eigen.info() != Eigen::Success) {
      out.why = "the reduced Hessian's eigenvalues failed";
      return out;
    }
    // The trust-region subproblem on the null space (More and Sorensen): u(mu) = (H + mu I)^-1 g,
    // mu = 0 (Newton's step) when H is positive definite and u(0) fits the radius left after e_p
    // (e_p is orthogonal to the null space), else the mu > max(0, -lambda_min) that puts u on it,
    // found by bisection on the secular equation |u(mu)| = radius, decreasing in mu.
    const Eigen::VectorXd lambda = eigen.eigenvalues();
    const Eigen::VectorXd g = eigen.eigenvectors().transpose() * gradient;
    const double size = std::max(1.0, lambda.cwiseAbs().maxCoeff());
    const double floor = 1e-10 * size;  // curvature below this counts as none
    const double room2 = in.radius * in.radius - e_p.squaredNorm();
    if (!(room2 > 0.0)) {
      out.why = "the step onto the active rows alone leaves the trust region";
      return out;
    }
    auto norm2 = [&](double mu) {
      double sum = 0.0;
      for (int k = 0; k < lambda.size(); ++k) sum += g[k] * g[k] / ((lambda[k] + mu) * (lambda[k] + mu));
      return sum;
    };
    double mu = 0.0;
    if (lambda.minCoeff() <= floor || norm2(0.0) > room2) {
      double lo = std::max(0.0, floor - lambda.minCoeff()), hi = std::max(2.0 * lo, size);
      while (norm2(hi) > room2 && hi < 1e30) hi *= 4.0;
      for (int k = 0; k < 200 && hi - lo > 1e-14 * hi; ++k) {
        const double mid = 0.5 * (lo + hi);
        (norm2(mid) > room2 ? lo : hi) = mid;
      }
      mu = hi;
      out.regularization = mu;
    }
    Eigen::VectorXd u(lambda.size());
    for (int k = 0; k < lambda.size(); ++k) u[k] = g[k] / (lambda[k] + mu);
    e += z * (eigen.eigenvectors() * u);
    out.newton = mu == 0.0;
    out.at_boundary = !out.newton && (e_p.squaredNorm() + u.squaredNorm()) >= 0.98 * in.radius * in.radius;
    out.null_space = static_cast<int>(z.cols());
  }
  if (!e.allFinite()) {
    out.why = "the QP step is not finite";
    return out;
  }
  out.x.resize(primary);
  for (int c = 0; c < primary; ++c) {
    const double d = free_index[c] >= 0 ? in.scale[c] * e[free_index[c]] : fixed_step[c];
    out.x[c] = in.x0[c] + d;
    out.scaled_norm = std::max(out.scaled_norm, std::abs(d) / in.scale[c]);
  }
  out.ok = true;
  return out;
}

double TrustBoxMultiplier(const LinearProgram& lp, const LpSolution& solution, int primary,
                          const std::vector<double>& natural_lower,
                          const std::vector<double>& natural_upper, const std::vector<double>& scale) {
  if (solution.reduced_costs.size() != static_cast<size_t>(lp.num_cols())) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  double largest = 0.0, size = 0.0;
  for (int c = 0; c < primary; ++c) {
    size = std::max(size, std::abs(lp.objective[c]) * scale[c]);
    const double x = solution.x[c];
    const bool box_lower = lp.col_lower[c] != natural_lower[c] && AtBound(x, lp.col_lower[c]);
    const bool box_upper = lp.col_upper[c] != natural_upper[c] && AtBound(x, lp.col_upper[c]);
    if (box_lower || box_upper) largest = std::max(largest, std::abs(solution.reduced_costs[c]) * scale[c]);
  }
  return size > 0.0 ? largest / size : largest;
}

}  // namespace dlcc::engine

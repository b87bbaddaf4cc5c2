#include "engine/ilp/second_order.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/Dense>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseQR>

namespace dlcc::engine {
namespace {

// How near a bound counts as on it: relative to the bound's size.
bool AtBound(double x, double bound) {
  return std::isfinite(bound) && std::abs(x - bound) <= 1e-9 * std::max(1.0, std::abs(bound));
}


// How the null-space part u of the step was found, in the null space's coordinates of the free
// variables (scaled).
struct NullSpaceStep {
  bool ok = false;
  std::string why;
  Eigen::VectorXd u;
  bool newton = false;       // u maximises the QP on the null space, inside the radius
  bool at_boundary = false;  // u lies on the radius (negative curvature, or Newton's step too long)
  double regularization = 0.0;
};

// Eigen's SparseQR (rank-revealing, COLAMD): bit-reproducible. SuiteSparseQR factorised the 6-joint
// arm's active rows at m = 160 several times faster (Eigen's was 58% of that run's time, perf),
// but the same job gave results differing in the last bits (2e-15) from run to run under load,
// which breaks "a sweep's job equals the same single job" (docs/PERFORMANCE.md).
using ActiveRowsQr = Eigen::SparseQR<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>>;

// Projection of v onto the null space N of the active rows: Q [0; (Q^T v)_tail].
Eigen::VectorXd ProjectOntoNullSpace(const ActiveRowsQr& qr, bool has_rows, int rank, const Eigen::VectorXd& v) {
  if (!has_rows) return v;
  Eigen::VectorXd t = qr.matrixQ().transpose() * v;
  t.head(rank).setZero();
  return qr.matrixQ() * t;
}

// Dense: Z (an orthonormal basis of N) from Q, the reduced Hessian Z^T W Z by its eigenvalues, and
// the trust-region subproblem on it (More and Sorensen): u = Z (H + mu I)^-1 Z^T g, mu = 0
// (Newton's step) when H is positive definite and the step fits, else the mu > max(0, -lambda_min)
// that puts it on the radius, by bisection on the secular equation |u(mu)| = radius.
NullSpaceStep DenseNullSpaceStep(const ActiveRowsQr& qr, bool has_rows, int rank,
                                 const Eigen::SparseMatrix<double>& w, const Eigen::VectorXd& gradient,
                                 double radius) {
  NullSpaceStep out;
  const int nf = static_cast<int>(gradient.size());
  Eigen::MatrixXd z;
  if (has_rows) {
    Eigen::MatrixXd tail = Eigen::MatrixXd::Zero(nf, nf - rank);
    for (int k = 0; k < nf - rank; ++k) tail(rank + k, k) = 1.0;
    z = qr.matrixQ() * tail;
  } else {
    z = Eigen::MatrixXd::Identity(nf, nf);
  }
  if (!z.allFinite()) {
    out.why = "the active rows' factorisation is not finite";
    return out;
  }
  Eigen::MatrixXd reduced = z.transpose() * (w * z);
  reduced = 0.5 * (reduced + reduced.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(reduced);
  if (eigen.info() != Eigen::Success) {
    out.why = "the reduced Hessian's eigenvalues failed";
    return out;
  }
  const Eigen::VectorXd lambda = eigen.eigenvalues();
  const Eigen::VectorXd g = eigen.eigenvectors().transpose() * (z.transpose() * gradient);
  const double size = std::max(1.0, lambda.cwiseAbs().maxCoeff());
  const double floor = 1e-10 * size;  // curvature below this counts as none
  const double room2 = radius * radius;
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
  }
  Eigen::VectorXd v(lambda.size());
  for (int k = 0; k < lambda.size(); ++k) v[k] = g[k] / (lambda[k] + mu);
  out.u = z * (eigen.eigenvectors() * v);
  out.newton = mu == 0.0;
  out.regularization = mu;
  out.at_boundary = !out.newton && v.squaredNorm() >= 0.98 * room2;
  out.ok = true;
  return out;
}

// Large null spaces: Steihaug-Toint conjugate gradients on N (projected CG, Gould, Hribar and
// Nocedal 2001), maximising g^T u - 1/2 u^T W u within |u| <= radius. It ends at Newton's step when
// the projected residual falls below 1e-10 of its start with positive curvature throughout, and on
// the radius along a direction of non-positive curvature or when the next iterate would leave it.
NullSpaceStep ProjectedCgStep(const ActiveRowsQr& qr, bool has_rows, int rank,
                              const Eigen::SparseMatrix<double>& w, const Eigen::VectorXd& gradient,
                              double radius) {
  NullSpaceStep out;
  const int nf = static_cast<int>(gradient.size());
  Eigen::VectorXd u = Eigen::VectorXd::Zero(nf);
  Eigen::VectorXd r = -gradient;  // the gradient of the minimised -QP at u
  Eigen::VectorXd g = ProjectOntoNullSpace(qr, has_rows, rank, r);
  Eigen::VectorXd p = -g;
  double rg = r.dot(g);
  const double start = std::sqrt(std::max(rg, 0.0));
  // To the radius from u along p: the tau >= 0 with |u + tau p| = radius.
  auto to_boundary = [&](const Eigen::VectorXd& from, const Eigen::VectorXd& direction) {
    const double a = direction.squaredNorm(), b = 2.0 * from.dot(direction), c = from.squaredNorm() - radius * radius;
    return (-b + std::sqrt(std::max(0.0, b * b - 4.0 * a * c))) / (2.0 * a);
  };
  const int max_iterations = std::min(2 * (nf - rank) + 10, 1000);
  for (int k = 0; k < max_iterations; ++k) {
    if (!(rg > 0.0) || std::sqrt(rg) <= 1e-10 * start) {
      out.newton = true;
      break;
    }
    const Eigen::VectorXd wp = w * p;
    const double curvature = p.dot(wp);
    if (curvature <= 1e-12 * p.squaredNorm()) {
      u += to_boundary(u, p) * p;
      out.at_boundary = true;
      break;
    }
    const double alpha = rg / curvature;
    if ((u + alpha * p).norm() >= radius) {
      u += to_boundary(u, p) * p;
      out.at_boundary = true;
      break;
    }
    u += alpha * p;
    r += alpha * wp;
    // Re-projected each time: the projection's rounding would otherwise let u drift off N.
    g = ProjectOntoNullSpace(qr, has_rows, rank, r);
    const double rg_next = r.dot(g);
    p = -g + (rg_next / rg) * p;
    rg = rg_next;
    // At the cap the iterate is kept (Steihaug): it already improves the model, as a step that is
    // not Newton's.
  }
  out.u = ProjectOntoNullSpace(qr, has_rows, rank, u);
  out.ok = out.u.allFinite();
  if (!out.ok) out.why = "the QP step is not finite";
  return out;
}

}  // namespace

struct WorkingSet::Factors {
  ActiveRowsQr qr;
};

WorkingSet::WorkingSet(const QpStepInput& in) : in_(in) {
  const LinearProgram& lp = *in.lp;
  const LpSolution& s = *in.solution;
  const int primary = in.primary;
  if (s.status != LpStatus::kOptimal || static_cast<int>(s.x.size()) != lp.num_cols() ||
      s.row_duals.size() != static_cast<size_t>(lp.num_rows()) || !lp.maximize) {
    why_ = "no optimal LP with duals";
    return;
  }
  // A slack in use means the linearisation cannot be met: there is no working set to step on.
  for (int c = primary; c < lp.num_cols(); ++c) {
    if (s.x[c] > 1e-9) {
      why_ = "an elastic slack is in use";
      return;
    }
  }
  // Variables: fixed where the LP put them on one of their own bounds, free otherwise.
  free_index_.assign(primary, -1);
  fixed_step_.assign(primary, 0.0);
  for (int c = 0; c < primary; ++c) {
    const bool fixed = in.natural_lower[c] == in.natural_upper[c] || AtBound(s.x[c], in.natural_lower[c]) ||
                       AtBound(s.x[c], in.natural_upper[c]);
    if (fixed) {
      fixed_step_[c] = s.x[c] - in.x0[c];
      ++fixed_variables_;
    } else {
      free_index_[c] = static_cast<int>(free_columns_.size());
      free_columns_.push_back(c);
    }
  }
  const int nf = static_cast<int>(free_columns_.size());
  if (nf == 0) {
    why_ = "no free variable";
    return;
  }
  // Rows of A on the primary columns, and which are active at the LP's optimum (on which side).
  rows_.resize(lp.num_rows());
  for (const LinearProgram::Entry& e : lp.entries) {
    if (e.col < primary && e.value != 0.0) rows_[e.row].push_back({e.col, e.value});
  }
  held_.assign(lp.num_rows(), 0);
  std::vector<Eigen::Triplet<double>> entries;  // of (A_W S)^T on the free variables
  for (int r = 0; r < lp.num_rows(); ++r) {
    double activity = 0.0;
    for (const auto& [c, a] : rows_[r]) activity += a * s.x[c];
    double target = 0.0;
    if (lp.row_lower[r] == lp.row_upper[r] || AtBound(activity, lp.row_lower[r])) {
      target = lp.row_lower[r];
      held_[r] = -1;
    } else if (AtBound(activity, lp.row_upper[r])) {
      target = lp.row_upper[r];
      held_[r] = 1;
    } else {
      continue;
    }
    // A_r (x0 + d) = target, fixed variables' steps moved to the right-hand side.
    double rhs = target;
    const int k = static_cast<int>(working_rows_.size());
    bool any = false;
    for (const auto& [c, a] : rows_[r]) {
      rhs -= a * (in.x0[c] + fixed_step_[c]);
      if (free_index_[c] >= 0) {
        entries.emplace_back(free_index_[c], k, a * in.scale[c]);
        any = true;
      }
    }
    if (!any) continue;  // only fixed variables: nothing to solve for
    working_rows_.push_back(r);
    working_rhs_.push_back(rhs);
  }
  const int nw = static_cast<int>(working_rows_.size());
  // (A_W S)^T = Q R P^T (rank r); the last nf - r columns of Q span the null space N.
  factors_ = std::make_shared<Factors>();
  if (nw > 0) {
    Eigen::SparseMatrix<double> transposed(nf, nw);
    transposed.setFromTriplets(entries.begin(), entries.end());
    transposed.makeCompressed();
    factors_->qr.compute(transposed);
    if (factors_->qr.info() != Eigen::Success) {
      why_ = "the QR factorisation of the active rows failed";
      return;
    }
    rank_ = static_cast<int>(factors_->qr.rank());
  }
  ok_ = true;
}

Eigen::VectorXd WorkingSet::LeastNorm(const std::vector<double>& rhs) const {
  const int nf = static_cast<int>(free_columns_.size());
  Eigen::VectorXd e = Eigen::VectorXd::Zero(nf);
  if (working_rows_.empty()) return e;
  // e = Q [R11^-T (P^T rhs)_1; 0]: the least-norm solution of the working rows (orthogonal to N).
  const ActiveRowsQr& qr = factors_->qr;
  const Eigen::Map<const Eigen::VectorXd> b(rhs.data(), static_cast<Eigen::Index>(rhs.size()));
  const Eigen::VectorXd permuted = qr.colsPermutation().transpose() * b;
  const Eigen::SparseMatrix<double, Eigen::ColMajor, ActiveRowsQr::StorageIndex> r11 =
      qr.matrixR().topLeftCorner(rank_, rank_);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(nf);
  u.head(rank_) = r11.transpose().triangularView<Eigen::Lower>().solve(permuted.head(rank_));
  e = qr.matrixQ() * u;
  return e;
}

QpStep WorkingSet::Step() const {
  QpStep out;
  out.fixed_variables = fixed_variables_;
  out.active_rows = static_cast<int>(working_rows_.size());
  if (!ok_) {
    out.why = why_;
    return out;
  }
  const LinearProgram& lp = *in_.lp;
  const LpSolution& s = *in_.solution;
  const int primary = in_.primary, nf = static_cast<int>(free_columns_.size());
  // The QP's gradient on the free variables at e = 0 (for maximisation), S c - S W d_fixed, and
  // W on the free variables, scaled: S W S.
  Eigen::VectorXd objective(nf);
  for (int f = 0; f < nf; ++f) objective[f] = in_.scale[free_columns_[f]] * lp.objective[free_columns_[f]];
  std::vector<Eigen::Triplet<double>> hessian;
  for (int k = 0; k < in_.curvature.outerSize(); ++k) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(in_.curvature, k); it; ++it) {
      const int row = static_cast<int>(it.row()), col = static_cast<int>(it.col());
      if (free_index_[row] < 0) continue;
      if (free_index_[col] < 0) {
        objective[free_index_[row]] -= in_.scale[row] * it.value() * fixed_step_[col];
      } else {
        hessian.emplace_back(free_index_[row], free_index_[col], in_.scale[row] * it.value() * in_.scale[col]);
      }
    }
  }
  Eigen::SparseMatrix<double> w(nf, nf);
  w.setFromTriplets(hessian.begin(), hessian.end());
  w = (0.5 * (Eigen::SparseMatrix<double>(w.transpose()) + w)).eval();
  // The step e = e_p + u: e_p onto the working rows, u in N maximises the QP there.
  const Eigen::VectorXd e_p = LeastNorm(working_rhs_);
  if (!e_p.allFinite()) {
    out.why = "the active rows' factorisation is not finite";
    return out;
  }
  const double room2 = in_.radius * in_.radius - e_p.squaredNorm();
  if (!(room2 > 0.0)) {
    out.why = "the step onto the active rows alone leaves the trust region";
    return out;
  }
  const Eigen::VectorXd gradient = objective - w * e_p;
  const bool has_rows = !working_rows_.empty();
  out.null_space = nf - rank_;
  Eigen::VectorXd e = e_p;
  if (out.null_space > 0) {
    const NullSpaceStep step =
        out.null_space <= in_.dense_null_space_limit
            ? DenseNullSpaceStep(factors_->qr, has_rows, rank_, w, gradient, std::sqrt(room2))
            : ProjectedCgStep(factors_->qr, has_rows, rank_, w, gradient, std::sqrt(room2));
    if (!step.ok) {
      out.why = step.why;
      return out;
    }
    e += step.u;
    out.newton = step.newton;
    out.regularization = step.regularization;
    out.at_boundary = step.at_boundary;
  }
  if (!e.allFinite()) {
    out.why = "the QP step is not finite";
    return out;
  }
  // The QP's point, and the segment to it from the LP's: both meet the working rows, so every point
  // between does; the constraints outside the working set (rows, the variables' own bounds; not
  // the trust box) cut the segment at the first that it would break (Byrd et al.'s step
  // d_C + alpha (d_Q - d_C), alpha by a ratio test). Rows in the working set are not tested: the
  // LP's optimum meets them only to its own tolerance.
  std::vector<double> qp_x(primary);
  for (int c = 0; c < primary; ++c) {
    qp_x[c] = in_.x0[c] + (free_index_[c] >= 0 ? in_.scale[c] * e[free_index_[c]] : fixed_step_[c]);
  }
  double alpha = 1.0;
  auto limit = [&alpha](double from, double to, double lower, double upper) {
    const double change = to - from;
    if (change > 0.0 && std::isfinite(upper) && to > upper) {
      alpha = std::min(alpha, std::max(0.0, (upper - from) / change));
    } else if (change < 0.0 && std::isfinite(lower) && to < lower) {
      alpha = std::min(alpha, std::max(0.0, (lower - from) / change));
    }
  };
  for (int c = 0; c < primary; ++c) {
    if (free_index_[c] >= 0) limit(s.x[c], qp_x[c], in_.natural_lower[c], in_.natural_upper[c]);
  }
  for (int r = 0; r < lp.num_rows(); ++r) {
    if (held_[r] != 0) continue;
    double from = 0.0, to = 0.0;
    for (const auto& [c, a] : rows_[r]) {
      from += a * s.x[c];
      to += a * qp_x[c];
    }
    // A row the LP's optimum already leaves (within the LP's own tolerance, beyond AtBound's) is
    // active there, not a constraint the step runs into.
    if (from > lp.row_upper[r] || from < lp.row_lower[r]) continue;
    limit(from, to, lp.row_lower[r], lp.row_upper[r]);
  }
  out.alpha = alpha;
  out.x.resize(primary);
  for (int c = 0; c < primary; ++c) {
    out.x[c] = s.x[c] + alpha * (qp_x[c] - s.x[c]);
    out.scaled_norm = std::max(out.scaled_norm, std::abs(out.x[c] - in_.x0[c]) / in_.scale[c]);
  }
  out.ok = alpha > 0.0;
  if (!out.ok) out.why = "a constraint outside the working set blocks the QP step at once";
  return out;
}

std::vector<double> WorkingSet::Residuals(const LinearProgram& relinearised, const std::vector<double>& x) const {
  std::vector<double> residual(working_rows_.size(), 0.0);
  std::vector<double> activity(relinearised.num_rows(), 0.0);
  for (const LinearProgram::Entry& e : relinearised.entries) {
    if (e.col < in_.primary) activity[e.row] += e.value * x[e.col];
  }
  for (size_t k = 0; k < working_rows_.size(); ++k) {
    const int r = working_rows_[k];
    residual[k] = activity[r] - (held_[r] < 0 ? relinearised.row_lower[r] : relinearised.row_upper[r]);
  }
  return residual;
}

std::optional<std::vector<double>> WorkingSet::Correct(const std::vector<double>& x,
                                                       const std::vector<double>& residual) const {
  if (!ok_ || residual.size() != working_rows_.size()) return std::nullopt;
  std::vector<double> rhs(residual.size());
  for (size_t k = 0; k < residual.size(); ++k) rhs[k] = -residual[k];
  const Eigen::VectorXd e = LeastNorm(rhs);
  if (!e.allFinite()) return std::nullopt;
  std::vector<double> corrected = x;
  for (size_t f = 0; f < free_columns_.size(); ++f) {
    const int c = free_columns_[f];
    corrected[c] = std::clamp(x[c] + in_.scale[c] * e[static_cast<Eigen::Index>(f)], in_.natural_lower[c],
                              in_.natural_upper[c]);
  }
  return corrected;
}

double TrustBoxMultiplier(const LinearProgram& lp, const LpSolution& solution, int primary,
                          const std::vector<double>& natural_lower,
                          const std::vector<double>& natural_upper, const std::vector<double>& scale,
                          const std::vector<TrustBoxRow>& box_rows) {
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
  if (!box_rows.empty()) {
    if (solution.row_duals.size() != static_cast<size_t>(lp.num_rows())) {
      return std::numeric_limits<double>::quiet_NaN();
    }
    std::vector<double> activity(lp.num_rows(), 0.0);
    for (const LinearProgram::Entry& e : lp.entries) activity[e.row] += e.value * solution.x[e.col];
    for (const TrustBoxRow& box : box_rows) {
      if (AtBound(activity[box.row], lp.row_lower[box.row]) || AtBound(activity[box.row], lp.row_upper[box.row])) {
        largest = std::max(largest, std::abs(solution.row_duals[box.row]) * box.scale);
      }
    }
  }
  return size > 0.0 ? largest / size : largest;
}

}  // namespace dlcc::engine

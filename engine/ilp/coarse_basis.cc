#include "engine/ilp/internal/ilp_solver.h"

#include <algorithm>
#include <map>

#include "engine/util/demand.h"

namespace dlcc::engine::ilp_internal {
namespace {

// Where block b of an LP with `rows` and `cols` lies: from its mark to the next one's (or the end).
struct BlockExtent {
  int first_row, rows, first_col, cols;
};
BlockExtent ExtentOf(const BlockMarks& marks, size_t b, int rows, int cols) {
  const int end_row = b + 1 < marks.size() ? marks[b + 1].first_row : rows;
  const int end_col = b + 1 < marks.size() ? marks[b + 1].first_col : cols;
  return {marks[b].first_row, end_row - marks[b].first_row, marks[b].first_col, end_col - marks[b].first_col};
}

// The optimal basis of an LP on m_coarse intervals, marked by `coarse_marks`, mapped onto the
// same LP on m intervals with `rows` and `cols` marked by `marks`: each entry takes the status of
// the same entry of the coarse grid point that stands for its own (below). Entries without a
// counterpart get a basic logical, a column at its lower bound. `x` receives the coarse primal values mapped the same way, a guess of the fine
// solution. The count of basics is only about right (BalanceBasis).
// `counterpart(mark)` is the index j of the coarse block that stands for a fine block.
template <typename Counterpart>
LpBasis MapBasis(const BlockMarks& coarse_marks, const LpBasis& coarse, const std::vector<double>& coarse_x,
                 const BlockMarks& marks, int rows, int cols, const Counterpart& counterpart,
                 std::vector<double>* x) {
  std::map<std::pair<Block, int>, BlockExtent> coarse_blocks;
  for (size_t b = 0; b < coarse_marks.size(); ++b) {
    coarse_blocks[{coarse_marks[b].block, coarse_marks[b].j}] =
        ExtentOf(coarse_marks, b, static_cast<int>(coarse.rows.size()), static_cast<int>(coarse.columns.size()));
  }
  LpBasis basis;
  basis.rows.assign(rows, BasisStatus::kBasic);
  basis.columns.assign(cols, BasisStatus::kAtLower);
  x->assign(cols, 0.0);
  for (size_t b = 0; b < marks.size(); ++b) {
    const BlockMark& k = marks[b];
    const BlockExtent f = ExtentOf(marks, b, rows, cols);
    const auto found = coarse_blocks.find({k.block, counterpart(k)});
    if (found == coarse_blocks.end()) continue;
    const BlockExtent& c = found->second;
    for (int r = 0; r < std::min(f.rows, c.rows); ++r) basis.rows[f.first_row + r] = coarse.rows[c.first_row + r];
    for (int q = 0; q < std::min(f.cols, c.cols); ++q) {
      basis.columns[f.first_col + q] = coarse.columns[c.first_col + q];
      (*x)[f.first_col + q] = coarse_x[c.first_col + q];
    }
  }
  return basis;
}

}  // namespace

std::optional<LpBasis> IlpSolver::CoarseBasis(double radius, double penalty,
                                              const LinearProgram& fine, const BlockMarks& marks,
                                              std::stop_token stop) const {
  const int m = layout_.m;
  if (!CoarseStartApplies() || stop.stop_requested()) return std::nullopt;
  // Every other node of the iterate, the mean torque of the fine intervals in each coarse one.
  const int m_coarse = m / 2;
  DiscreteTrajectory coarse;
  coarse.duration_s = x_.duration_s;
  coarse.m_l = x_.m_l;
  for (int k = 0; k <= m_coarse; ++k) {
    const int j = k == m_coarse ? m : 2 * k;
    coarse.q.push_back(x_.q[j]);
    coarse.qd.push_back(x_.qd[j]);
    if (k == m_coarse) break;
    const int end = k + 1 == m_coarse ? m : j + 2;
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(layout_.n);
    for (int i = j; i < end; ++i) tau += x_.tau[i];
    coarse.tau.push_back(tau / (end - j));
  }
  IlpOptions options = options_;
  options.extra_checks.clear();  // they are per fine interval
  IlpSolver solver(model_, constraints_, options, coarse);
  solver.scales_ = scales_;
  std::string error;
  if (!solver.Linearize(&error)) return std::nullopt;
  BlockMarks coarse_marks;
  const LinearProgram lp = solver.Assemble(radius, penalty, &coarse_marks);
  const std::optional<LpBasis> start = solver.CoarseBasis(radius, penalty, lp, coarse_marks, stop);
  const LpSolution solution = solver.lp_->Solve(lp, start ? &*start : nullptr);
  if (solution.status != LpStatus::kOptimal || !solution.basis.Fits(lp)) return std::nullopt;
  // Interval j and node j + 1 (which interval j's dynamics rows reach) go together: interval j
  // to coarse interval j / 2, but the last to the last, whose end state is fixed, and the one
  // before it to a regular one (so coarse interval m_c - 2 serves three fine ones, four for
  // odd m).
  auto interval = [&](int j) { return j == m - 1 ? m_coarse - 1 : std::min(j / 2, m_coarse - 2); };
  auto counterpart = [&](const BlockMark& k) { return k.node ? (k.j == 0 ? 0 : interval(k.j - 1) + 1) : interval(k.j); };
  std::vector<double> x;
  LpBasis basis = MapBasis(coarse_marks, solution.basis, solution.x, marks, fine.num_rows(), fine.num_cols(),
                           counterpart, &x);
  BalanceBasis(fine, x, &basis);
  return basis;
}

LpBasis IlpSolver::WarmBasis(const IlpWarmStart& warm, const LinearProgram& lp, const BlockMarks& marks) const {
  DLCC_DEMAND(warm.intervals == layout_.m);
  std::vector<double> x;
  LpBasis basis = MapBasis(warm.marks, warm.basis, warm.x, marks, lp.num_rows(), lp.num_cols(),
                           [](const BlockMark& k) { return k.j; }, &x);
  // Where interval j has check points the earlier LP did not (the refinement adds them where its
  // verification found a violation), its per-check blocks hold the same rows and columns for every
  // check point, in the order of the fractions: each check point takes the statuses of the earlier
  // check point at the same fraction, a new one a basic logical (the row is not expected to bind).
  std::map<std::pair<Block, int>, BlockExtent> earlier;
  for (size_t b = 0; b < warm.marks.size(); ++b) {
    earlier[{warm.marks[b].block, warm.marks[b].j}] =
        ExtentOf(warm.marks, b, static_cast<int>(warm.basis.rows.size()), static_cast<int>(warm.basis.columns.size()));
  }
  for (size_t b = 0; b < marks.size(); ++b) {
    const BlockMark& k = marks[b];
    if ((k.block != Block::kInterior && k.block != Block::kSmoothJerk) || k.j >= static_cast<int>(warm.fractions.size()) ||
        k.j >= static_cast<int>(interior_fractions_.size())) {
      continue;
    }
    const std::vector<double>& was = warm.fractions[k.j];
    const std::vector<double>& now = interior_fractions_[k.j];
    const auto found = earlier.find({k.block, k.j});
    if (was == now || found == earlier.end()) continue;
    // The smooth jerk's block has the node first, then the check points.
    const int lead = k.block == Block::kSmoothJerk ? 1 : 0;
    const BlockExtent f = ExtentOf(marks, b, lp.num_rows(), lp.num_cols());
    const BlockExtent& c = found->second;
    const int points_now = lead + static_cast<int>(now.size()), points_was = lead + static_cast<int>(was.size());
    if (f.rows % points_now != 0 || f.cols % points_now != 0 || c.rows % points_was != 0 || c.cols % points_was != 0 ||
        f.rows / points_now != c.rows / points_was || f.cols / points_now != c.cols / points_was) {
      continue;  // not laid out per check point: keep the positional copy
    }
    const int rows = f.rows / points_now, cols = f.cols / points_now;
    for (int point = 0; point < points_now; ++point) {
      int from = point < lead ? point : -1;
      if (point >= lead) {
        const auto same = std::find(was.begin(), was.end(), now[point - lead]);
        if (same != was.end()) from = lead + static_cast<int>(same - was.begin());
      }
      for (int r = 0; r < rows; ++r) {
        basis.rows[f.first_row + point * rows + r] =
            from < 0 ? BasisStatus::kBasic : warm.basis.rows[c.first_row + from * rows + r];
      }
      for (int q = 0; q < cols; ++q) {
        const int to = f.first_col + point * cols + q;
        basis.columns[to] = from < 0 ? BasisStatus::kAtLower : warm.basis.columns[c.first_col + from * cols + q];
        x[to] = from < 0 ? 0.0 : warm.x[c.first_col + from * cols + q];
      }
    }
  }
  BalanceBasis(lp, x, &basis);
  return basis;
}

}  // namespace dlcc::engine::ilp_internal

#include "engine/lp/lp.h"

#include <algorithm>
#include <cmath>

namespace dlcc::engine {

int LinearProgram::AddColumn(double lower, double upper, double cost) {
  col_lower.push_back(lower);
  col_upper.push_back(upper);
  objective.push_back(cost);
  return num_cols() - 1;
}

int LinearProgram::AddRow(double lower, double upper) {
  row_lower.push_back(lower);
  row_upper.push_back(upper);
  return num_rows() - 1;
}

void NormalizeDuals(const LinearProgram& lp, LpSolution* solution) {
  if (static_cast<int>(solution->row_duals.size()) != lp.num_rows() ||
      static_cast<int>(solution->reduced_costs.size()) != lp.num_cols()) {
    solution->row_duals.clear();
    solution->reduced_costs.clear();
    return;
  }
  // Residuals of objective = A^T y + z and of objective = -(A^T y + z): keep the smaller.
  std::vector<double> aty(lp.num_cols(), 0.0);
  for (const LinearProgram::Entry& e : lp.entries) aty[e.col] += e.value * solution->row_duals[e.row];
  double same = 0.0, flipped = 0.0;
  for (int j = 0; j < lp.num_cols(); ++j) {
    const double sum = aty[j] + solution->reduced_costs[j];
    same = std::max(same, std::abs(lp.objective[j] - sum));
    flipped = std::max(flipped, std::abs(lp.objective[j] + sum));
  }
  if (flipped < same) {
    for (double& y : solution->row_duals) y = -y;
    for (double& z : solution->reduced_costs) z = -z;
  }
}

void BalanceBasis(const LinearProgram& lp, const std::vector<double>& x, LpBasis* basis) {
  const int rows = lp.num_rows();
  int basics = 0;
  for (BasisStatus s : basis->columns) basics += s == BasisStatus::kBasic;
  for (BasisStatus s : basis->rows) basics += s == BasisStatus::kBasic;
  if (basics == rows) return;
  std::vector<double> activity(rows, 0.0);
  for (const LinearProgram::Entry& e : lp.entries) activity[e.row] += e.value * x[e.col];
  // How far row i is from its bound `b`, relative to the bound's size.
  auto distance = [&](int i, double b) { return std::abs(activity[i] - b) / (1.0 + std::abs(b)); };
  auto nearest = [&](int i) {
    return std::min(std::isfinite(lp.row_lower[i]) ? distance(i, lp.row_lower[i]) : INFINITY,
                    std::isfinite(lp.row_upper[i]) ? distance(i, lp.row_upper[i]) : INFINITY);
  };
  std::vector<std::pair<double, int>> candidates;  // (sort key, row)
  for (int i = 0; i < rows; ++i) {
    if (lp.row_lower[i] == lp.row_upper[i]) continue;  // an equality row's logical stays put
    const bool basic = basis->rows[i] == BasisStatus::kBasic;
    if (basics > rows && basic) candidates.push_back({nearest(i), i});
    if (basics < rows && !basic) {
      const double bound = basis->rows[i] == BasisStatus::kAtUpper ? lp.row_upper[i] : lp.row_lower[i];
      if (std::isfinite(bound)) candidates.push_back({-distance(i, bound), i});
    }
  }
  const size_t change = std::min(candidates.size(), static_cast<size_t>(std::abs(basics - rows)));
  std::partial_sort(candidates.begin(), candidates.begin() + change, candidates.end());
  for (size_t c = 0; c < change; ++c) {
    const int i = candidates[c].second;
    if (basics < rows) {
      basis->rows[i] = BasisStatus::kBasic;
    } else {
      const bool lower = std::isfinite(lp.row_lower[i]) &&
                         (!std::isfinite(lp.row_upper[i]) ||
                          distance(i, lp.row_lower[i]) <= distance(i, lp.row_upper[i]));
      basis->rows[i] = lower ? BasisStatus::kAtLower : BasisStatus::kAtUpper;
    }
  }
}

const char* ToString(LpStatus status) {
  switch (status) {
    case LpStatus::kOptimal:
      return "optimal";
    case LpStatus::kInfeasible:
      return "infeasible";
    case LpStatus::kUnbounded:
      return "unbounded";
    case LpStatus::kIterationLimit:
      return "iteration_limit";
    case LpStatus::kNumericalFailure:
      return "numerical_failure";
  }
  return "?";
}

const char* ToString(LpBackend backend) { return backend == LpBackend::kClp ? "clp" : "glpk"; }

std::unique_ptr<LpSolver> MakeClpSolver();
std::unique_ptr<LpSolver> MakeGlpkSolver();

std::unique_ptr<LpSolver> MakeLpSolver(LpBackend backend) {
  return backend == LpBackend::kClp ? MakeClpSolver() : MakeGlpkSolver();
}

int PivotLimit(const LinearProgram& lp) { return std::max(20000, 10 * (lp.num_rows() + lp.num_cols())); }

}  // namespace dlcc::engine

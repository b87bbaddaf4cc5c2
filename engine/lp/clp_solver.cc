// CLP behind LpSolver. dual() on a fresh ClpSimplex per solve: no signal handler, no globals,
// so separate solvers are safe in separate threads (DEPENDENCIES.md). A solver remembers the
// last optimal basis and starts the next LP of the same shape from it.
#include <cmath>
#include <limits>

#include <ClpDualRowDantzig.hpp>
#include <ClpSimplex.hpp>
#include <CoinPackedMatrix.hpp>

#include "engine/lp/lp.h"

namespace dlcc::engine {
namespace {

double ToClp(double value) {
  if (value == std::numeric_limits<double>::infinity()) return COIN_DBL_MAX;
  if (value == -std::numeric_limits<double>::infinity()) return -COIN_DBL_MAX;
  return value;
}

ClpSimplex::Status ToClp(BasisStatus status, double lower, double upper) {
  switch (status) {
    case BasisStatus::kBasic:
      return ClpSimplex::basic;
    case BasisStatus::kAtLower:
      return lower > -COIN_DBL_MAX ? ClpSimplex::atLowerBound : ClpSimplex::isFree;
    case BasisStatus::kAtUpper:
      return upper < COIN_DBL_MAX ? ClpSimplex::atUpperBound : ClpSimplex::isFree;
    case BasisStatus::kSuperbasic:
      return lower > -COIN_DBL_MAX || upper < COIN_DBL_MAX ? ClpSimplex::superBasic : ClpSimplex::isFree;
  }
  return ClpSimplex::basic;
}

BasisStatus FromClp(ClpSimplex::Status status) {
  switch (status) {
    case ClpSimplex::basic:
      return BasisStatus::kBasic;
    case ClpSimplex::atUpperBound:
      return BasisStatus::kAtUpper;
    case ClpSimplex::atLowerBound:
    case ClpSimplex::isFixed:
      return BasisStatus::kAtLower;
    default:
      return BasisStatus::kSuperbasic;
  }
}

class ClpSolver : public LpSolver {
 public:
  bool UsesStartingBasis() const override { return true; }

  LpSolution Solve(const LinearProgram& lp, const LpBasis* start) override {
    const int rows = lp.num_rows(), cols = lp.num_cols();
    std::vector<int> row_index, col_index;
    std::vector<double> values;
    row_index.reserve(lp.entries.size());
    col_index.reserve(lp.entries.size());
    values.reserve(lp.entries.size());
    for (const auto& e : lp.entries) {
      row_index.push_back(e.row);
      col_index.push_back(e.col);
      values.push_back(e.value);
    }
    CoinPackedMatrix matrix(true, row_index.data(), col_index.data(), values.data(),
                            static_cast<CoinBigIndex>(values.size()));
    matrix.setDimensions(rows, cols);
    std::vector<double> col_lower(cols), col_upper(cols), row_lower(rows), row_upper(rows);
    for (int j = 0; j < cols; ++j) {
      col_lower[j] = ToClp(lp.col_lower[j]);
      col_upper[j] = ToClp(lp.col_upper[j]);
    }
    for (int i = 0; i < rows; ++i) {
      row_lower[i] = ToClp(lp.row_lower[i]);
      row_upper[i] = ToClp(lp.row_upper[i]);
    }
    ClpSimplex model;
    model.setLogLevel(0);
    model.loadProblem(matrix, col_lower.data(), col_upper.data(), lp.objective.data(),
                      row_lower.data(), row_upper.data());
    model.setOptimizationDirection(lp.maximize ? -1.0 : 1.0);
    // Successive LPs of one ILP share their shape: start from the last optimal basis, unless
    // the caller gives one.
    const bool given = start != nullptr && start->Fits(lp);
    const bool warm = given || (basis_.size() == static_cast<size_t>(rows + cols) && rows == last_rows_);
    if (given) {
      std::vector<unsigned char> status(cols + rows);  // CLP's order: columns, then rows
      for (int j = 0; j < cols; ++j) status[j] = ToClp(start->columns[j], col_lower[j], col_upper[j]);
      for (int i = 0; i < rows; ++i) status[cols + i] = ToClp(start->rows[i], row_lower[i], row_upper[i]);
      model.copyinStatus(status.data());
    } else if (warm) {
      model.copyinStatus(basis_.data());
    }
    model.scaling(3);
    model.setPrimalTolerance(1e-10);
    model.setDualTolerance(1e-10);
    model.setMaximumIterations(PivotLimit(lp));
    if (!warm) {
      // A cold LP from the slack basis takes a number of pivots that grows with its size, and
      // Dantzig's rule prices them more cheaply than steepest edge: the first LP of arm2's line at
      // m = 1280 took about 25% less time (docs/PERFORMANCE.md). Warm LPs keep CLP's steepest
      // edge, which needs few pivots from the last basis (Dantzig there: 20x slower on arm6).
      ClpDualRowDantzig dantzig;
      model.setDualRowPivotAlgorithm(dantzig);
    }
    model.dual();
    LpSolution solution;
    solution.iterations = model.numberIterations();
    switch (model.status()) {
      case 0:
        solution.status = LpStatus::kOptimal;
        break;
      case 1:
        solution.status = LpStatus::kInfeasible;
        break;
      case 2:
        solution.status = LpStatus::kUnbounded;
        break;
      case 3:
        solution.status = LpStatus::kIterationLimit;
        break;
      default:
        solution.status = LpStatus::kNumericalFailure;
        break;
    }
    if (solution.status != LpStatus::kOptimal) {
      solution.message = std::string("CLP's dual simplex ended ") + ToString(solution.status) + " (status " +
                         std::to_string(model.status()) + ", secondary status " +
                         std::to_string(model.secondaryStatus()) + ") after " +
                         std::to_string(solution.iterations) + " pivots.";
    }
    if (solution.status == LpStatus::kOptimal) {
      basis_.assign(model.statusArray(), model.statusArray() + rows + cols);
      last_rows_ = rows;
      solution.basis.columns.resize(cols);
      solution.basis.rows.resize(rows);
      for (int j = 0; j < cols; ++j) solution.basis.columns[j] = FromClp(model.getColumnStatus(j));
      for (int i = 0; i < rows; ++i) solution.basis.rows[i] = FromClp(model.getRowStatus(i));
      const double* x = model.primalColumnSolution();
      solution.x.assign(x, x + cols);
      solution.objective = model.objectiveValue();
      const double* y = model.dualRowSolution();
      const double* z = model.dualColumnSolution();
      solution.row_duals.assign(y, y + rows);
      solution.reduced_costs.assign(z, z + cols);
      NormalizeDuals(lp, &solution);
    }
    if (solution.status != LpStatus::kOptimal) basis_.clear();
    return solution;
  }

 private:
  std::vector<unsigned char> basis_;  // column then row statuses of the last optimal solve
  int last_rows_ = -1;
};

}  // namespace

std::unique_ptr<LpSolver> MakeClpSolver() { return std::make_unique<ClpSolver>(); }

}  // namespace dlcc::engine

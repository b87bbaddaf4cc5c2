#include "engine/lp/lp.h"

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

}  // namespace dlcc::engine

// Linear programs and the solvers behind one small interface: CLP (default) and GLPK.
//
//   maximise (or minimise) c^T x   subject to   row_lower <= A x <= row_upper,
//                                                col_lower <= x <= col_upper
//
// A is given as triplets. Infinite bounds are +-infinity. Thread-safety: an LpSolver is used by
// one thread at a time; separate solvers may run concurrently (each backend is set up for that,
// see DEPENDENCIES.md). A solver's outcome is data (LpStatus), never an exception.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace dlcc::engine {

struct LinearProgram {
  struct Entry {
    int row, col;
    double value;
  };
  bool maximize = true;
  std::vector<double> objective;               // one per column
  std::vector<double> col_lower, col_upper;    // one per column
  std::vector<double> row_lower, row_upper;    // one per row
  std::vector<Entry> entries;                  // A, duplicates are summed

  int AddColumn(double lower, double upper, double cost);
  int AddRow(double lower, double upper);
  void Add(int row, int col, double value) { entries.push_back({row, col, value}); }
  int num_cols() const { return static_cast<int>(objective.size()); }
  int num_rows() const { return static_cast<int>(row_lower.size()); }
};

enum class LpStatus { kOptimal, kInfeasible, kUnbounded, kIterationLimit, kNumericalFailure };
const char* ToString(LpStatus status);

struct LpSolution {
  LpStatus status = LpStatus::kNumericalFailure;
  std::vector<double> x;  // primal values, one per column (when optimal)
  double objective = 0.0;
  int iterations = 0;
};

enum class LpBackend { kClp, kGlpk };
const char* ToString(LpBackend backend);

// A solver may keep state between solves (CLP reuses the last optimal basis when the next LP
// has the same shape, which is what successive ILP iterations produce).
class LpSolver {
 public:
  virtual ~LpSolver() = default;
  virtual LpSolution Solve(const LinearProgram& lp) = 0;
};

std::unique_ptr<LpSolver> MakeLpSolver(LpBackend backend);

// Frees per-thread solver state (GLPK's environment); call before a worker thread exits.
void ReleaseLpThreadResources();

}  // namespace dlcc::engine

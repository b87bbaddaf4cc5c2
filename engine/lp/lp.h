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

#include "engine/util/outcome.h"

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

// A simplex basis: where each column and each row's logical variable is. An LP can start from
// the basis of another one: the previous ILP iterate's (the same shape), or a coarser grid's
// mapped onto this one (a guess that need not even have the right number of basics).
enum class BasisStatus : unsigned char {
  kBasic,
  kAtLower,
  kAtUpper,
  kSuperbasic,  // nonbasic between its bounds, or free
};

struct LpBasis {
  std::vector<BasisStatus> columns;  // one per column
  std::vector<BasisStatus> rows;     // one per row: its logical (slack) variable
  bool Fits(const LinearProgram& lp) const {
    return static_cast<int>(columns.size()) == lp.num_cols() &&
           static_cast<int>(rows.size()) == lp.num_rows();
  }
};

// Makes the number of basics in `basis` equal the number of rows, as a basis needs, when it is a
// guess mapped from another LP: demotes the basic logicals of the inequality rows nearest to one
// of their bounds at the primal guess `x` (to that bound), or promotes the logicals of the rows
// farthest from the bound they are put at. A simplex solver would repair the count itself, but
// blindly, and on a large LP that can cost thousands of pivots where this costs a handful.
void BalanceBasis(const LinearProgram& lp, const std::vector<double>& x, LpBasis* basis);

// status, and a message when it is not kOptimal (the backend's own codes): util/outcome.h.
struct LpSolution : Outcome<LpStatus, LpStatus::kNumericalFailure> {
  std::vector<double> x;  // primal values, one per column (when optimal)
  double objective = 0.0;
  int iterations = 0;
  LpBasis basis;  // the optimal basis, when optimal and the backend reports one (CLP)
  // The multipliers at the optimum, in one convention for every backend and both senses:
  //   objective = A^T row_duals + reduced_costs   (exactly, up to the solver's tolerances),
  // so a row's dual is the objective's rate of change per unit of its active bound, and a
  // column's reduced cost that of its own bound (zero for a basic column).
  std::vector<double> row_duals;      // one per row
  std::vector<double> reduced_costs;  // one per column
};

// Brings a backend's row duals and reduced costs to LpSolution's convention (flips both signs
// when the backend's own convention is the opposite one); used by the backends.
void NormalizeDuals(const LinearProgram& lp, LpSolution* solution);

enum class LpBackend { kClp, kGlpk };
const char* ToString(LpBackend backend);

// A solver may keep state between solves (CLP reuses the last optimal basis when the next LP
// has the same shape, which is what successive ILP iterations produce).
class LpSolver {
 public:
  virtual ~LpSolver() = default;
  LpSolution Solve(const LinearProgram& lp) { return Solve(lp, nullptr); }
  // Starts from `start` when it is given and fits the LP, instead of what the solver remembers.
  virtual LpSolution Solve(const LinearProgram& lp, const LpBasis* start) = 0;
  // Whether a start is used (CLP) or ignored (GLPK, which solves every LP cold). A start that
  // is not a basis (a wrong count of basics, singular) is repaired by the solver.
  virtual bool UsesStartingBasis() const = 0;
};

// The simplex pivots an LP may take before it ends kIterationLimit: far above what any LP of the
// ILP needs (cold, arm2 at m = 1280: 10574 pivots, about one per row and column), so that only a
// cycling or stalling simplex reaches it (GLPK was seen to pivot for minutes on a degenerate LP of
// the biped's circle at m = 80).
int PivotLimit(const LinearProgram& lp);

std::unique_ptr<LpSolver> MakeLpSolver(LpBackend backend);

// Frees per-thread solver state (GLPK's environment); call before a worker thread exits.
void ReleaseLpThreadResources();

}  // namespace dlcc::engine

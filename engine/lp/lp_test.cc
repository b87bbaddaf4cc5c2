// The LP backends against one shared catalogue of problems with known optima, and against each
// other on generated ones (DEPENDENCIES.md: CLP and GLPK behind one interface).
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "engine/lp/lp.h"

namespace dlcc::engine {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Known {
  const char* name;
  LinearProgram lp;
  LpStatus status;
  double objective;
};

std::vector<Known> Catalogue() {
  std::vector<Known> out;
  {  // max x + y, x + 2y <= 4, 3x + y <= 6: vertex (1.6, 1.2)
    LinearProgram lp;
    lp.AddColumn(0, kInf, 1);
    lp.AddColumn(0, kInf, 1);
    lp.AddRow(-kInf, 4);
    lp.Add(0, 0, 1);
    lp.Add(0, 1, 2);
    lp.AddRow(-kInf, 6);
    lp.Add(1, 0, 3);
    lp.Add(1, 1, 1);
    out.push_back({"two_constraints", lp, LpStatus::kOptimal, 2.8});
  }
  {  // min x + 2y, x + y = 1, x - y >= 0.2, free variables
    LinearProgram lp;
    lp.maximize = false;
    lp.AddColumn(-kInf, kInf, 1);
    lp.AddColumn(-kInf, kInf, 2);
    lp.AddRow(1, 1);
    lp.Add(0, 0, 1);
    lp.Add(0, 1, 1);
    lp.AddRow(0.2, kInf);
    lp.Add(1, 0, 1);
    lp.Add(1, 1, -1);
    // Unbounded below along x -> +inf, y -> -inf: x + 2y = 1 + y.
    out.push_back({"unbounded_min", lp, LpStatus::kUnbounded, 0.0});
  }
  {  // bounds only: max -x, x in [3, 5]
    LinearProgram lp;
    lp.AddColumn(3, 5, -1);
    out.push_back({"bounds_only", lp, LpStatus::kOptimal, -3.0});
  }
  {  // duplicate entries are summed: (1 + 1) x <= 4
    LinearProgram lp;
    lp.AddColumn(0, kInf, 1);
    lp.AddRow(-kInf, 4);
    lp.Add(0, 0, 1);
    lp.Add(0, 0, 1);
    out.push_back({"duplicates_summed", lp, LpStatus::kOptimal, 2.0});
  }
  {  // infeasible: x >= 2 and x <= 1 as rows
    LinearProgram lp;
    lp.AddColumn(-kInf, kInf, 1);
    lp.AddRow(2, kInf);
    lp.Add(0, 0, 1);
    lp.AddRow(-kInf, 1);
    lp.Add(1, 0, 1);
    out.push_back({"infeasible", lp, LpStatus::kInfeasible, 0.0});
  }
  {  // transportation: 2 sources (supply 20, 30), 3 sinks (demand 10, 25, 15), min cost
    const double cost[2][3] = {{8, 6, 10}, {9, 12, 13}};
    LinearProgram lp;
    lp.maximize = false;
    for (int s = 0; s < 2; ++s) for (int d = 0; d < 3; ++d) lp.AddColumn(0, kInf, cost[s][d]);
    const double supply[2] = {20, 30}, demand[3] = {10, 25, 15};
    for (int s = 0; s < 2; ++s) {
      const int row = lp.AddRow(-kInf, supply[s]);
      for (int d = 0; d < 3; ++d) lp.Add(row, s * 3 + d, 1);
    }
    for (int d = 0; d < 3; ++d) {
      const int row = lp.AddRow(demand[d], demand[d]);
      for (int s = 0; s < 2; ++s) lp.Add(row, s * 3 + d, 1);
    }
    // Optimum by hand: source 1 sends 20 to sink 2; source 2 sends 10, 5, 15 -> 120+90+60+195.
    out.push_back({"transportation", lp, LpStatus::kOptimal, 465.0});
  }
  return out;
}

TEST(LpBackends, SolveTheCatalogue) {
  for (LpBackend backend : {LpBackend::kClp, LpBackend::kGlpk}) {
    auto solver = MakeLpSolver(backend);
    for (const Known& k : Catalogue()) {
      const LpSolution s = solver->Solve(k.lp);
      EXPECT_EQ(s.status, k.status) << ToString(backend) << " " << k.name << ": " << ToString(s.status);
      if (k.status == LpStatus::kOptimal && s.status == LpStatus::kOptimal) {
        EXPECT_NEAR(s.objective, k.objective, 1e-9) << ToString(backend) << " " << k.name;
        ASSERT_EQ(static_cast<int>(s.x.size()), k.lp.num_cols());
      }
    }
  }
}

TEST(LpBackends, AgreeOnRandomFeasibleLps) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.1, 2.0);
  auto clp = MakeLpSolver(LpBackend::kClp), glpk = MakeLpSolver(LpBackend::kGlpk);
  for (int trial = 0; trial < 20; ++trial) {
    // max c x, A x <= b with A, b, c > 0, 0 <= x <= 10: feasible (x = 0) and bounded.
    LinearProgram lp;
    const int cols = 8, rows = 6;
    for (int j = 0; j < cols; ++j) lp.AddColumn(0.0, 10.0, u(rng));
    for (int i = 0; i < rows; ++i) {
      lp.AddRow(-kInf, 5.0 * u(rng));
      for (int j = 0; j < cols; ++j) lp.Add(i, j, u(rng));
    }
    const LpSolution a = clp->Solve(lp), b = glpk->Solve(lp);
    ASSERT_EQ(a.status, LpStatus::kOptimal);
    ASSERT_EQ(b.status, LpStatus::kOptimal);
    EXPECT_NEAR(a.objective, b.objective, 1e-9 * std::max(1.0, std::abs(a.objective)));
  }
}

// A random LP like the ones above, larger: max c x, A x <= b, 0 <= x <= 10.
LinearProgram RandomLp(std::mt19937& rng, int rows, int cols) {
  std::uniform_real_distribution<double> u(0.1, 2.0);
  LinearProgram lp;
  for (int j = 0; j < cols; ++j) lp.AddColumn(0.0, 10.0, u(rng));
  for (int i = 0; i < rows; ++i) {
    lp.AddRow(-kInf, 5.0 * u(rng));
    for (int j = 0; j < cols; ++j) lp.Add(i, j, u(rng));
  }
  return lp;
}

int Basics(const LpBasis& basis) {
  int count = 0;
  for (BasisStatus s : basis.columns) count += s == BasisStatus::kBasic;
  for (BasisStatus s : basis.rows) count += s == BasisStatus::kBasic;
  return count;
}

// The multipliers (LpSolution::row_duals, reduced_costs) in one convention on both backends and
// both senses: objective = A^T y + z, and each active row's dual is the optimal objective's rate
// of change with its bound, checked by re-solving with the bound moved.
TEST(LpBackends, DualsAreTheObjectivesRateOfChangeInOneConvention) {
  for (LpBackend backend : {LpBackend::kClp, LpBackend::kGlpk}) {
    for (const bool maximize : {true, false}) {
      SCOPED_TRACE(std::string(ToString(backend)) + (maximize ? " max" : " min"));
      // max x + y (or min -x - y), x + 2y <= 4, 3x + y <= 6, 0 <= x <= 1.5: x at its upper bound.
      LinearProgram lp;
      lp.maximize = maximize;
      const double sign = maximize ? 1.0 : -1.0;
      lp.AddColumn(0, 1.5, sign);
      lp.AddColumn(0, kInf, sign);
      lp.AddRow(-kInf, 4);
      lp.Add(0, 0, 1);
      lp.Add(0, 1, 2);
      lp.AddRow(-kInf, 6);
      lp.Add(1, 0, 3);
      lp.Add(1, 1, 1);
      const LpSolution s = MakeLpSolver(backend)->Solve(lp);
      ASSERT_EQ(s.status, LpStatus::kOptimal);
      ASSERT_EQ(s.row_duals.size(), 2u);
      ASSERT_EQ(s.reduced_costs.size(), 2u);
      // x = 1.5, y = 1.25: row 0 active (dual 0.5 sign), row 1 slack (0), x's bound 0.5 sign.
      EXPECT_NEAR(s.row_duals[0], 0.5 * sign, 1e-9);
      EXPECT_NEAR(s.row_duals[1], 0.0, 1e-9);
      EXPECT_NEAR(s.reduced_costs[0], 0.5 * sign, 1e-9);
      EXPECT_NEAR(s.reduced_costs[1], 0.0, 1e-9);
      LinearProgram moved = lp;
      moved.row_upper[0] += 1e-3;
      const LpSolution t = MakeLpSolver(backend)->Solve(moved);
      ASSERT_EQ(t.status, LpStatus::kOptimal);
      EXPECT_NEAR((t.objective - s.objective) / 1e-3, s.row_duals[0], 1e-6);
    }
  }
}

TEST(LpBasis, ClpStartsFromAGivenBasisAndRepairsOneThatIsNot) {
  std::mt19937 rng(11);
  const LinearProgram lp = RandomLp(rng, 30, 40);
  auto clp = MakeLpSolver(LpBackend::kClp);
  ASSERT_TRUE(clp->UsesStartingBasis());
  const LpSolution cold = clp->Solve(lp);
  ASSERT_EQ(cold.status, LpStatus::kOptimal);
  ASSERT_TRUE(cold.basis.Fits(lp));
  EXPECT_EQ(Basics(cold.basis), lp.num_rows());
  EXPECT_GT(cold.iterations, 0);
  // From its own optimal basis, in a fresh solver (nothing remembered): no pivot at all.
  const LpSolution again = MakeLpSolver(LpBackend::kClp)->Solve(lp, &cold.basis);
  ASSERT_EQ(again.status, LpStatus::kOptimal);
  EXPECT_EQ(again.iterations, 0);
  EXPECT_NEAR(again.objective, cold.objective, 1e-9 * std::abs(cold.objective));
  // From a start that is not a basis (every column basic: too many basics): still the optimum.
  LpBasis wrong = cold.basis;
  for (BasisStatus& s : wrong.columns) s = BasisStatus::kBasic;
  const LpSolution repaired = MakeLpSolver(LpBackend::kClp)->Solve(lp, &wrong);
  ASSERT_EQ(repaired.status, LpStatus::kOptimal);
  EXPECT_NEAR(repaired.objective, cold.objective, 1e-9 * std::abs(cold.objective));
  // GLPK ignores a start and solves cold.
  auto glpk = MakeLpSolver(LpBackend::kGlpk);
  EXPECT_FALSE(glpk->UsesStartingBasis());
  const LpSolution g = glpk->Solve(lp, &wrong);
  ASSERT_EQ(g.status, LpStatus::kOptimal);
  EXPECT_NEAR(g.objective, cold.objective, 1e-9 * std::abs(cold.objective));
}

TEST(LpBasis, BalanceBasisFixesTheCountWhereTheGuessSaysSo) {
  std::mt19937 rng(12);
  const LinearProgram lp = RandomLp(rng, 30, 40);
  const LpSolution optimum = MakeLpSolver(LpBackend::kClp)->Solve(lp);
  ASSERT_EQ(optimum.status, LpStatus::kOptimal);
  // One active row's logical made basic: one basic too many. At the optimum that row is at its
  // bound (distance 0), so it is the one demoted, and the optimal basis comes back.
  int active = -1;
  for (int i = 0; i < lp.num_rows() && active < 0; ++i) {
    if (optimum.basis.rows[i] != BasisStatus::kBasic) active = i;
  }
  ASSERT_GE(active, 0);
  LpBasis extra = optimum.basis;
  extra.rows[active] = BasisStatus::kBasic;
  BalanceBasis(lp, optimum.x, &extra);
  EXPECT_EQ(Basics(extra), lp.num_rows());
  EXPECT_EQ(extra.rows, optimum.basis.rows);
  EXPECT_EQ(extra.columns, optimum.basis.columns);
  // Two basic columns made nonbasic: two basics short; two logicals are promoted, and CLP goes on
  // from there to the same optimum.
  LpBasis short_two = optimum.basis;
  int demoted = 0;
  for (size_t j = 0; j < short_two.columns.size() && demoted < 2; ++j) {
    if (short_two.columns[j] == BasisStatus::kBasic) {
      short_two.columns[j] = BasisStatus::kAtLower;
      ++demoted;
    }
  }
  ASSERT_EQ(demoted, 2);
  BalanceBasis(lp, optimum.x, &short_two);
  EXPECT_EQ(Basics(short_two), lp.num_rows());
  const LpSolution from = MakeLpSolver(LpBackend::kClp)->Solve(lp, &short_two);
  ASSERT_EQ(from.status, LpStatus::kOptimal);
  EXPECT_NEAR(from.objective, optimum.objective, 1e-9 * std::abs(optimum.objective));
  // A basis with the right count is left alone.
  LpBasis right = optimum.basis;
  BalanceBasis(lp, optimum.x, &right);
  EXPECT_EQ(right.rows, optimum.basis.rows);
}

}  // namespace
}  // namespace dlcc::engine

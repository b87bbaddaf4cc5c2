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

}  // namespace
}  // namespace dlcc::engine

// The robustness corpus (robustness_corpus.h) as a property test, on statuses and agreement, never
// on times, with the default method (SLQP). What every start must do:
//   * end converged (a small defect and a small KKT residual), infeasible (saying where its least
//     violation sits), unbounded (only without the static bound, saying that nothing limits the
//     payload), stalled (feasible, not certified) or at the iteration limit, never with an LP or
//     model failure;
//   * be classified honestly by the agreement: a converged start agrees with the best or is a
//     local optimum below it (with its KKT residual), any other is "not_converged", and the
//     verdict names every start that does not agree.
// And, as a floor measured on this corpus (docs/PERFORMANCE.md; not yet the goal of every start
// converging), at least 75% of the starts converge (79% measured 2026-12-20) and at least 60% of
// the cases have every start converged and agreeing (66%). In CI every 33rd case runs (DLCC_CORPUS_STRIDE=1 runs all of them).
#include <algorithm>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "tests/corpus/robustness_corpus.h"

namespace dlcc::testing_support {
namespace {

int Stride() {
  const char* value = std::getenv("DLCC_CORPUS_STRIDE");
  return value != nullptr ? std::max(1, std::atoi(value)) : 33;
}

TEST(RobustnessCorpus, EveryStartEndsHonestlyAndTheConvergedOnesAreClassified) {
  const std::vector<CorpusCase> corpus = RobustnessCorpus(Stride());
  ASSERT_GE(corpus.size(), 30u);
  int starts = 0, converged = 0, clean_cases = 0;
  double max_defect = 0.0, max_violation = 0.0;  // over the converged starts, by CheckDiscrete
  for (const CorpusCase& c : corpus) {
    SCOPED_TRACE(c.name);
    const CaseResult r = RunCorpusCase(c, engine::IlpMethod::kSlqp);
    const engine::Agreement& a = r.study.agreement;
    ASSERT_EQ(a.outcomes.size(), r.study.starts.size());
    bool clean = true;
    for (size_t k = 0; k < r.study.starts.size(); ++k) {
      const engine::StartOutcome& s = r.study.starts[k];
      ++starts;
      ASSERT_FALSE(s.error) << *s.error;
      const engine::IlpResult& ilp = s.result;
      const std::string label = s.spec.label + ": " + ilp.message;
      const std::string& outcome = a.outcomes[k];
      if (outcome != "agrees") {
        clean = false;
        EXPECT_NE(a.verdict.find("Start " + std::to_string(k + 1) + " (" + s.spec.label + ")"), std::string::npos)
            << a.verdict;
      }
      switch (ilp.status) {
        case engine::IlpStatus::kConverged:
          ++converged;
          EXPECT_TRUE(outcome == "agrees" || outcome == "local_optimum") << outcome;
          // Converged means feasible, recomputed here by CheckDiscrete (not the solver's own
          // scaled defect, which its stopping rule already bounds by construction): the Euler
          // defect and every row's violation, unscaled. The solver stops at 1e-8 of each row's
          // natural size (stall torques to 150 N m, jerk limits to 100 rad/s^3, speeds scaled
          // by their no-load speeds); measured 2026-12-20: Euler defect 1.9e-8, violation 4.8e-9
          // at most. 1e-6 absolute holds those with a factor 50, and no real violation hides
          // under it (a violated row is 1e-3 of its size or more).
          {
            const engine::DiscreteCheck check = engine::CheckDiscrete(c.job.model, c.job.constraints, ilp.trajectory);
            EXPECT_LE(check.defect, 1e-6) << label;
            EXPECT_LE(check.max_violation, 1e-6) << label << ": " << check.where;
            max_defect = std::max(max_defect, check.defect);
            max_violation = std::max(max_violation, check.max_violation);
          }
          if (outcome == "local_optimum") {
            EXPECT_NE(a.verdict.find("KKT residual"), std::string::npos) << a.verdict;
          }
          break;
        case engine::IlpStatus::kInfeasible:
          EXPECT_EQ(outcome, "not_converged");
          EXPECT_NE(ilp.stopped_by == "defect_stalled" ? ilp.message.find("No feasible trajectory found from this start")
                                                       : ilp.message.find("No trajectory satisfies"),
                    std::string::npos)
              << label;
          // Its message speaks for its own search; where another start converged, the verdict
          // says that the problem is feasible after all.
          if (r.study.best >= 0) {
            EXPECT_NE(a.verdict.find("so the problem is feasible"), std::string::npos) << a.verdict;
          }
          break;
        case engine::IlpStatus::kUnbounded:
          EXPECT_EQ(outcome, "not_converged");
          EXPECT_FALSE(c.job.optimal.static_bound) << label;
          EXPECT_NE(ilp.message.find("Nothing in this problem limits it"), std::string::npos) << label;
          break;
        case engine::IlpStatus::kStalled:
          EXPECT_EQ(outcome, "not_converged");
          EXPECT_LE(engine::CheckDiscrete(c.job.model, c.job.constraints, ilp.trajectory).defect, 1e-6) << label;
          EXPECT_NE(a.verdict.find("did not converge: stalled"), std::string::npos) << a.verdict;
          break;
        case engine::IlpStatus::kIterationLimit:
          EXPECT_EQ(outcome, "not_converged");
          EXPECT_NE(a.verdict.find("did not converge: iteration_limit"), std::string::npos) << a.verdict;
          break;
        default:
          ADD_FAILURE() << "ended " << engine::ToString(ilp.status) << ": " << label;
      }
    }
    clean_cases += clean ? 1 : 0;
  }
  std::printf("%zu cases, %d starts, %d converged, %d cases with every start converged and agreeing; "
              "converged starts' largest Euler defect %.2g, largest violation %.2g\n",
              corpus.size(), starts, converged, clean_cases, max_defect, max_violation);
  EXPECT_GE(converged, starts * 75 / 100);
  EXPECT_GE(clean_cases, static_cast<int>(corpus.size()) * 60 / 100);
}

}  // namespace
}  // namespace dlcc::testing_support

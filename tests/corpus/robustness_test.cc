// The robustness corpus (robustness_corpus.h) as a property test, on statuses and agreement, never
// on times: with the default method (SLQP) every start ends converged, infeasible (with an
// explanation) or unbounded (only without the static bound), never at the iteration limit; a
// converged start takes at most 30 LPs; and every converged start agrees with the best within the
// agreement tolerance, or is a certified local optimum (a KKT residual of at most 1e-6). In CI
// every 11th case runs (DLCC_CORPUS_STRIDE=1 runs all of them).
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "tests/corpus/robustness_corpus.h"

namespace dlcc::testing_support {
namespace {

int Stride() {
  const char* value = std::getenv("DLCC_CORPUS_STRIDE");
  return value != nullptr ? std::max(1, std::atoi(value)) : 11;
}

TEST(RobustnessCorpus, EveryStartConvergesOrSaysWhyAndTheConvergedOnesAgree) {
  const std::vector<CorpusCase> corpus = RobustnessCorpus(Stride());
  ASSERT_GE(corpus.size(), 90u);  // the sample covers every example and variant axis
  int starts = 0, converged = 0;
  std::vector<int> lps;
  for (const CorpusCase& c : corpus) {
    SCOPED_TRACE(c.name);
    const CaseResult r = RunCorpusCase(c, engine::IlpMethod::kSlqp);
    ASSERT_EQ(r.study.agreement.outcomes.size(), r.study.starts.size());
    for (size_t k = 0; k < r.study.starts.size(); ++k) {
      const engine::StartOutcome& s = r.study.starts[k];
      ++starts;
      ASSERT_FALSE(s.error) << *s.error;
      const engine::IlpResult& ilp = s.result;
      const std::string label = s.spec.label + ": " + ilp.explanation;
      switch (ilp.status) {
        case engine::IlpStatus::kConverged: {
          ++converged;
          lps.push_back(ilp.iterations);
          EXPECT_LE(ilp.iterations, 30) << label;
          const std::string& outcome = r.study.agreement.outcomes[k];
          EXPECT_TRUE(outcome == "agrees" || (outcome == "local_optimum" && ilp.kkt_residual <= 1e-6))
              << label << " | " << r.study.agreement.verdict;
          break;
        }
        case engine::IlpStatus::kInfeasible:
          EXPECT_NE(ilp.explanation.find("No trajectory satisfies"), std::string::npos) << label;
          break;
        case engine::IlpStatus::kUnbounded:
          EXPECT_FALSE(c.job.optimal.static_bound) << label;
          EXPECT_NE(ilp.explanation.find("Nothing in this problem limits it"), std::string::npos) << label;
          break;
        default:
          ADD_FAILURE() << "ended " << engine::ToString(ilp.status) << ": " << label;
      }
    }
  }
  std::sort(lps.begin(), lps.end());
  ASSERT_FALSE(lps.empty());
  const int median = lps[lps.size() / 2];
  std::printf("%zu cases, %d starts, %d converged, LPs per converged start: median %d, max %d\n",
              corpus.size(), starts, converged, median, lps.back());
  EXPECT_LE(median, 10);
  EXPECT_GT(converged, starts / 2);  // a corpus of mostly infeasible cases would prove little
}

}  // namespace
}  // namespace dlcc::testing_support

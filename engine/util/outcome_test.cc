// Every solver's status word reads back as its status (what crosses a process boundary), and
// what a result says before its solver fills it in is a failure.
#include "engine/util/outcome.h"

#include <set>
#include <string>

#include <gtest/gtest.h>

#include "engine/given_path/given_path.h"
#include "engine/ik/inverse_kinematics.h"
#include "engine/ilp/ilp.h"
#include "engine/integrate/verify.h"
#include "engine/lp/lp.h"
#include "engine/nlp/ipopt_crosscheck.h"

namespace dlcc::engine {
namespace {

// Each status of the enum: ToString a distinct word, ParseStatus back the same status; the word
// past the last enumerator is "?", and a word no status has parses to nothing.
template <typename Status>
int RoundTrips() {
  std::set<std::string> words;
  int k = 0;
  for (;; ++k) {
    const std::string word = ToString(static_cast<Status>(k));
    if (word == "?") break;
    EXPECT_TRUE(words.insert(word).second) << word << " twice";
    EXPECT_EQ(ParseStatus<Status>(word), static_cast<Status>(k)) << word;
  }
  EXPECT_FALSE(ParseStatus<Status>("no such status"));
  EXPECT_FALSE(ParseStatus<Status>("?"));
  return k;
}

TEST(Outcome, EveryStatusWordReadsBackAsItsStatus) {
  EXPECT_EQ(RoundTrips<LpStatus>(), 5);
  EXPECT_EQ(RoundTrips<IkStatus>(), 4);
  EXPECT_EQ(RoundTrips<GivenPathStatus>(), 3);
  EXPECT_EQ(RoundTrips<IlpStatus>(), 8);
  EXPECT_EQ(RoundTrips<VerifyStatus>(), 3);
  EXPECT_EQ(RoundTrips<IpoptStatus>(), 12);
  EXPECT_STREQ(ToString(IlpStatus::kStalled), "stalled");
  EXPECT_STREQ(ToString(IpoptStatus::kInvalidOptions), "invalid_options");
}

TEST(Outcome, AResultNobodyFilledInSaysItFailed) {
  EXPECT_EQ(LpSolution{}.status, LpStatus::kNumericalFailure);
  EXPECT_FALSE(IkResult{}.converged());
  EXPECT_EQ(GivenPathResult{}.status, GivenPathStatus::kPathFailed);
  EXPECT_EQ(IlpResult{}.status, IlpStatus::kLpFailure);
  EXPECT_FALSE(VerifyResult{}.integrated());
  EXPECT_FALSE(VerifyResult{}.verified());
  EXPECT_FALSE(IpoptResult{}.converged());
  EXPECT_EQ(IpoptResult{}.status, IpoptStatus::kFailed);
}

}  // namespace
}  // namespace dlcc::engine

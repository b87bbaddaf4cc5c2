// Every options struct's IsValid, built from OptionChecks: the defaults pass, and a bad field or a
// broken rule between fields is reported by its name, nested structs with their path.
#include <string>

#include <gtest/gtest.h>

#include "engine/given_path/given_path.h"
#include "engine/study/optimal_study.h"

namespace dlcc::engine {
namespace {

template <class Options>
std::string Why(const Options& options) {
  std::string why;
  EXPECT_FALSE(options.IsValid(&why));
  return why;
}

TEST(OptionChecks, DefaultsAreValid) {
  std::string why;
  EXPECT_TRUE(GivenPathOptions{}.IsValid(&why)) << why;
  EXPECT_TRUE(OptimalStudyOptions{}.IsValid(&why)) << why;
  EXPECT_TRUE(IlpOptions{}.IsValid(&why)) << why;
  EXPECT_TRUE(VerifyOptions{}.IsValid(&why)) << why;
  EXPECT_TRUE(IpoptOptions{}.IsValid(&why)) << why;
  EXPECT_TRUE(TransitionOptions{}.IsValid(&why)) << why;
}

TEST(OptionChecks, AFieldIsNamedWithTheValueItGot) {
  GivenPathOptions given;
  given.samples = 10;  // the header's and the decoder's bound alike
  EXPECT_EQ(Why(given), "samples must be >= 11, got 10");
  given.samples = 11;
  given.refine_tolerance_s = 0.0;
  EXPECT_EQ(Why(given), "refine_tolerance_s must be > 0, got 0");
  IlpOptions ilp;
  ilp.interior_checks = 101;
  EXPECT_EQ(Why(ilp), "interior_checks must be 0 to 100, got 101");
  VerifyOptions verify;
  verify.rtol = std::nan("");
  EXPECT_EQ(Why(verify), "rtol must be > 0, got nan");
}

TEST(OptionChecks, NestedStructsAndRulesBetweenFieldsSayWhere) {
  OptimalStudyOptions study;
  study.refine_ilp.assembly = Assembly::kCondensed;
  study.refine_ilp.transition.hold = TorqueHold::kLinear;
  EXPECT_EQ(Why(study), "refine_ilp: the linear hold needs the continuous discrete model and the sparse assembly");
  study = {};
  study.refine_ilp.transition.rtol = -1.0;
  EXPECT_EQ(Why(study), "refine_ilp: transition: rtol must be > 0, got -1");
  study = {};
  study.refine = false;
  study.mesh_study = {40, 80};
  EXPECT_EQ(Why(study), "mesh_study needs refine");
  study = {};
  study.starts.clear();
  EXPECT_EQ(Why(study), "starts must not be empty");
}

}  // namespace
}  // namespace dlcc::engine

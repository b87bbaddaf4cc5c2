// Sweep expansion: a range's values are the numbers a person would type, not float noise.
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "jobs/sweep.h"

namespace dlcc::jobs {
namespace {

nlohmann::json Template() {
  std::ifstream file(std::string(DLCC_EXAMPLES_DIR) + "/valid/arm2-line.json");
  std::ostringstream text;
  text << file.rdbuf();
  return nlohmann::json::parse(text.str());
}

std::vector<double> Values(const nlohmann::json& range) {
  const nlohmann::json sweep = {{"schema", "dlcc.sweep/1"},
                                {"name", "tidy"},
                                {"template", Template()},
                                {"parameters", {{{"pointer", "/task/duration_s"}, {"range", range}}}}};
  const SweepDecodeResult decoded = DecodeSweep(sweep, 1000);
  EXPECT_TRUE(decoded.sweep.has_value()) << SweepProblemsToJson(decoded.problems).dump();
  std::vector<double> out;
  if (!decoded.sweep) return out;
  for (const SweepMember& member : decoded.sweep->members) {
    out.push_back(member.job["task"]["duration_s"].get<double>());
  }
  return out;
}

TEST(SweepRange, ValuesAreTheDecimalsAPersonTypesNotFloatNoise) {
  // 0.9 + 4 x 0.1 is 1.3000000000000003 in doubles, 0.9 + 3 x (0.45 / 3) 1.3499999999999999.
  EXPECT_EQ(Values({{"start", 0.9}, {"stop", 1.3}, {"step", 0.1}}), (std::vector<double>{0.9, 1.0, 1.1, 1.2, 1.3}));
  EXPECT_EQ(Values({{"start", 0.9}, {"stop", 1.35}, {"count", 4}}), (std::vector<double>{0.9, 1.05, 1.2, 1.35}));
  // What is not a short decimal keeps 12 significant digits.
  const std::vector<double> thirds = Values({{"start", 1.0}, {"stop", 2.0}, {"count", 4}});
  ASSERT_EQ(thirds.size(), 4u);
  EXPECT_NEAR(thirds[1], 4.0 / 3.0, 5e-12 * 4.0 / 3.0);  // 12 digits: half a unit of the 12th
  EXPECT_EQ(nlohmann::json(thirds[1]).dump(), "1.33333333333");
}

}  // namespace
}  // namespace dlcc::jobs

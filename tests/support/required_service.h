// Test support: what a test does when a real service it needs (PostgreSQL, Slurm, a tmpfs mount)
// is not there. By hand it skips, naming the service and how to start it. When
// DLCC_TEST_REQUIRE_SERVICES is set (deploy/test.sh and CI set it to 1), it fails instead, so a
// CI run that lost a service or an environment variable cannot pass by skipping its tests.
#pragma once

#include <cstdlib>
#include <string_view>

namespace dlcc::testing_support {

inline bool ServicesRequired() {
  const char* value = std::getenv("DLCC_TEST_REQUIRE_SERVICES");
  return value != nullptr && std::string_view(value) != "" && std::string_view(value) != "0";
}

}  // namespace dlcc::testing_support

// Use as a statement in a test body or a fixture's SetUp: `DLCC_SKIP_OR_FAIL("why");`
#define DLCC_SKIP_OR_FAIL(reason)                                                         \
  do {                                                                                    \
    if (::dlcc::testing_support::ServicesRequired()) {                                    \
      GTEST_FAIL() << "DLCC_TEST_REQUIRE_SERVICES is set, and a service is missing: "     \
                   << (reason);                                                           \
    }                                                                                     \
    GTEST_SKIP() << (reason);                                                             \
  } while (false)

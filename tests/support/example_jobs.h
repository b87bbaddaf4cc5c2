// Test support: a shipped example job (schemas/examples/valid/NAME), decoded. Tests that use it
// define DLCC_EXAMPLES_DIR (tests/CMakeLists.txt).
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "jobs/job.h"

namespace dlcc::testing_support {

inline jobs::Job LoadExample(const std::string& name) {
  std::ifstream file(std::filesystem::path(DLCC_EXAMPLES_DIR) / "valid" / name);
  std::ostringstream text;
  text << file.rdbuf();
  jobs::DecodeResult decoded = jobs::DecodeJobText(text.str());
  EXPECT_TRUE(decoded.job) << name;
  return std::move(*decoded.job);
}

}  // namespace dlcc::testing_support

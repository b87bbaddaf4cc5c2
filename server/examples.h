// The example jobs shipped in schemas/examples/valid/ (the paper's tasks among them), compiled
// into dlccd so GET /v1/examples can offer them to every client with no files at run time.
#pragma once

#include <string>
#include <vector>

namespace dlcc::server {

struct ShippedExample {
  std::string name;  // file name without .json, e.g. "biped10-line"
  std::string text;  // the job JSON
};

const std::vector<ShippedExample>& ShippedExamples();

}  // namespace dlcc::server

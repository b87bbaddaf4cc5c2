// The benchmarks' main: Google Benchmark's, with the allocator tuned as dlccd and dlcc tune it,
// so the numbers are the programs'.
#include <benchmark/benchmark.h>

#include "engine/util/allocator.h"

int main(int argc, char** argv) {
  dlcc::engine::RetainFreedMemory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

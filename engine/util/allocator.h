// Process-wide tuning of glibc's malloc for a program that solves: call once at the top of main
// (dlccd, dlcc, the benchmarks), before any thread starts.
//
// Every ILP iteration allocates and frees its LP, CLP's model and the linearisation; by default
// glibc gives the freed top of each heap back to the kernel and takes it again a moment later
// (brk, page faults: about 5% of the biped's parallel starts under perf). Keeping up to 512 MiB
// of freed memory, growing heaps 64 MiB at a time and taking blocks below 32 MiB from the heap
// rather than from mmap made 8 starts 6% faster on 1 thread and 12% on 2 (docs/PERFORMANCE.md).
// Memory freed stays with the process for reuse.
#pragma once

namespace dlcc::engine {

void RetainFreedMemory();

}  // namespace dlcc::engine

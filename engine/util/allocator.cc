#include "engine/util/allocator.h"

#include <malloc.h>

namespace dlcc::engine {

void RetainFreedMemory() {
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  mallopt(M_TOP_PAD, 64 << 20);
  // Setting either of those stops glibc from raising the mmap threshold as it goes, so blocks
  // from 128 KiB up (a large LP's arrays) would be mapped and unmapped on every solve: keep
  // blocks below 32 MiB in the heap.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
}

}  // namespace dlcc::engine

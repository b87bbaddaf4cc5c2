#include "engine/util/allocator.h"

#include <malloc.h>

namespace dlcc::engine {

void RetainFreedMemory() {
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  mallopt(M_TOP_PAD, 64 << 20);
}

}  // namespace dlcc::engine

#include "core/allocator.h"

#include <malloc.h>

namespace flatland {

void retainFreedMemory() {
  constexpr int kMmapThresholdBytes = 32 << 20;  // glibc's largest mmap threshold on 64 bits
  mallopt(M_MMAP_THRESHOLD, kMmapThresholdBytes);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

}  // namespace flatland

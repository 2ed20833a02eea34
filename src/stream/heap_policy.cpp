#include "heap_policy.hpp"

#include <climits>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace gravifix {

void keep_freed_heap_memory() {
#if defined(__GLIBC__)
  // 32 MiB is glibc's largest mmap threshold on 64-bit; blocks above it still get their own
  // mapping (only the largest arrays, allocated a few times per run).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, INT_MAX);  // in effect never: the top is trimmed past 2 GiB free
  mallopt(M_TOP_PAD, 256 << 20);
#endif
}

}  // namespace gravifix

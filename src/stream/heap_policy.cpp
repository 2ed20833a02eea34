#include "heap_policy.hpp"

#include <climits>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace gravifix {

void keep_freed_heap_memory() {
#if defined(__GLIBC__)
  // No block gets a mapping of its own (glibc still maps one when the heap cannot grow, and for
  // threads' heaps past their 64 MiB), so a freed array of the input's size is reused by the
  // next one instead of the kernel faulting in fresh pages for it.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, INT_MAX);  // in effect never: the top is trimmed past 2 GiB free
  mallopt(M_TOP_PAD, 256 << 20);
#endif
}

}  // namespace gravifix

#include "heap_policy.hpp"

#include <climits>
#include <cstdlib>

#include "mapped_file.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace gravifix {

void keep_freed_heap_memory() {
#if defined(__GLIBC__)
  // No block gets a mapping of its own (glibc still maps one when the heap cannot grow), so a
  // freed array of the input's size is reused by the next one instead of the kernel faulting in
  // fresh pages for it. One arena: a worker thread's array past 64 MiB would otherwise get a
  // fresh mapping each time (the intersection search's boxes, twice per clean); small blocks
  // still come from each thread's cache without the arena's lock.
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, INT_MAX);  // in effect never: the top is trimmed past 2 GiB free
  mallopt(M_TOP_PAD, 256 << 20);
  // The heap's first 1.5 GiB of address space (below the trim threshold with the top pad, or
  // free() would hand it straight back) asks for transparent huge pages and is kept for reuse.
  // Its pages stay untouched until an array uses them, then fault in 2 MiB at a time: on virtual
  // machines a 4 KiB first-touch fault costs far more than zeroing the page. Arrays past it get
  // ordinary pages; strict overcommit may refuse the address space, which only loses the hint.
  if (void* p = std::malloc(std::size_t{1536} << 20)) {  // from the top chunk: nothing touched
    advise_huge_pages(p, std::size_t{1536} << 20);
    std::free(p);
  }
#endif
}

}  // namespace gravifix

#include "core/memory.hpp"

#include <sys/mman.h>
#include <sys/resource.h>

#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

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

void advise_huge_pages(void* data, std::size_t bytes) {
  constexpr std::size_t kHuge = std::size_t(2) << 20;
  if (bytes < 2 * kHuge) return;
  auto begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) / kHuge * kHuge;
  auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes) / kHuge * kHuge;
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

uint64_t peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return uint64_t(u.ru_maxrss) * 1024;
}

uint64_t take_stage_peak() {
  static const bool enabled = [] {
    const char* e = std::getenv("GRAVIFIX_STAGE_PEAKS");
    return e && std::strcmp(e, "1") == 0;
  }();
  if (!enabled) return 0;
  uint64_t kib = 0;
  if (std::FILE* f = std::fopen("/proc/self/status", "r")) {
    char line[256];
    while (std::fgets(line, sizeof line, f))
      if (std::strncmp(line, "VmHWM:", 6) == 0) {
        kib = std::strtoull(line + 6, nullptr, 10);
        break;
      }
    std::fclose(f);
  }
  if (std::FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
    std::fputs("5", f);
    std::fclose(f);
  }
  return kib * 1024;
}

void trim_heap() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

}  // namespace gravifix

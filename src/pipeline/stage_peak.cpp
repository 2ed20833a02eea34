#include "stage_peak.hpp"

#include <malloc.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace gravifix {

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

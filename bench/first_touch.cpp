// What fresh memory costs on this machine: one GiB written three times, the first pass on pages
// the process has never touched (the kernel, and on a virtual machine the host, must supply them),
// the next two on the same pages. Usage: first_touch [MiB]
#include <sys/mman.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

int main(int argc, char** argv) {
  const std::size_t mib = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1024;
  const std::size_t n = mib << 20;
  char* p = static_cast<char*>(std::aligned_alloc(std::size_t(2) << 20, n));
  if (!p) return 1;
  madvise(p, n, MADV_HUGEPAGE);  // as the library's large arrays: huge pages where the kernel has them
  for (int pass = 0; pass < 3; ++pass) {
    const auto t0 = std::chrono::steady_clock::now();
    std::memset(p, pass + 1, n);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s %zu MiB: %.3f s (%.2f GB/s)\n", pass == 0 ? "first touch" : "rewrite    ", mib, s, n / s / 1e9);
  }
  std::free(p);
  return 0;
}

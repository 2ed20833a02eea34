#pragma once
// The memory helpers every module uses: how the in-core commands use the C heap, transparent huge
// pages for large arrays, the process's peak resident set and each stage's own.
//
// The heap policy of the in-core commands (clean, simplify):
// They allocate and free arrays of the input's size many times (edge maps, incidence lists,
// marks per face). glibc hands blocks above its mmap threshold back to the system on free and
// trims the heap's top, so every new array is fresh pages: a page fault per page, each page
// zeroed by the kernel. On the 4M-face benchmark that was a quarter of the wall time of `clean`
// (bench/bench_clean, docs/benchmarks.md). Keeping freed memory for reuse costs resident memory
// instead (the high-water mark of the arrays alive at once plus what fragmentation keeps), so it
// is not done in `run`, whose stages are sized to a memory budget and trim the heap between them.
#include <cstddef>
#include <cstdint>

namespace gravifix {

/// Makes freed heap memory stay in the process for reuse: large blocks come from the one heap
/// (every thread's) rather than their own mappings, the heap's top is not trimmed, it grows in
/// 256 MiB steps (address space; pages become resident when used), and its first 1.5 GiB use
/// transparent huge pages. glibc only; a no-op elsewhere.
/// Call once, before the large allocations; process-wide. Measured on the 4M-face benchmark
/// (docs/benchmarks.md): `clean` about 1.4x faster, peak RSS about 1.0 GiB instead of 650 MiB.
void keep_freed_heap_memory();

/// Asks for transparent huge pages on a large buffer about to be filled: on a 4M-face read, the
/// 4 KB page faults of fresh output arrays cost more than decoding (measured: docs/benchmarks.md).
void advise_huge_pages(void* data, std::size_t bytes);

/// Hands the allocator's free pages back to the system (malloc_trim). Between stages, freed work
/// arrays otherwise stay resident in the heaps of the threads that used them.
void trim_heap();

/// The process's peak resident set so far (getrusage), in bytes.
uint64_t peak_rss_bytes();

/// With GRAVIFIX_STAGE_PEAKS=1: the peak resident set (bytes) since the previous call (or the
/// process start), then resets it. Otherwise 0.
///
/// getrusage's peak only grows, so a later stage under an earlier one's peak is invisible in it;
/// the kernel's VmHWM can be reset (/proc/self/clear_refs, "5"), which gives each stage its own
/// peak. The reset also resets what getrusage and /usr/bin/time report afterwards, so it is only
/// done when asked for: benchmarks measure the whole process from outside.
uint64_t take_stage_peak();

}  // namespace gravifix

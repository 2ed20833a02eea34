#pragma once
// How the in-core commands (clean, simplify) use the C heap.
//
// They allocate and free arrays of the input's size many times (edge maps, incidence lists,
// marks per face). glibc hands blocks above its mmap threshold back to the system on free and
// trims the heap's top, so every new array is fresh pages: a page fault per page, each page
// zeroed by the kernel. On the 4M-face benchmark that was a quarter of the wall time of `clean`
// (bench/bench_clean, docs/benchmarks.md). Keeping freed memory for reuse costs resident memory
// instead (the high-water mark of the arrays alive at once plus what fragmentation keeps), so it
// is not done in `run`, whose stages are sized to a memory budget and trim the heap between them.

namespace gravifix {

/// Makes freed heap memory stay in the process for reuse: large blocks come from the one heap
/// (every thread's) rather than their own mappings, the heap's top is not trimmed, it grows in
/// 256 MiB steps (address space; pages become resident when used), and its first 1.5 GiB use
/// transparent huge pages. glibc only; a no-op elsewhere.
/// Call once, before the large allocations; process-wide. Measured on the 4M-face benchmark
/// (docs/benchmarks.md): `clean` about 1.4x faster, peak RSS about 1.0 GiB instead of 650 MiB.
void keep_freed_heap_memory();

}  // namespace gravifix

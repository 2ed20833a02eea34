#pragma once
// Memory per stage of `run`.
//
// getrusage's peak only grows, so a later stage under an earlier one's peak is invisible in it;
// the kernel's VmHWM can be reset (/proc/self/clear_refs, "5"), which gives each stage its own
// peak. The reset also resets what getrusage and /usr/bin/time report afterwards, so it is only
// done when asked for (GRAVIFIX_STAGE_PEAKS=1 in the environment): benchmarks measure the whole
// process from outside.
#include <cstdint>

namespace gravifix {

/// With GRAVIFIX_STAGE_PEAKS=1: the peak resident set (bytes) since the previous call (or the
/// process start), then resets it. Otherwise 0.
uint64_t take_stage_peak();

/// Hands the allocator's free pages back to the system (malloc_trim). Between stages, freed work
/// arrays otherwise stay resident in the heaps of the threads that used them.
void trim_heap();

}  // namespace gravifix

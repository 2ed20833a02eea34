#pragma once
// Memory-mapped inputs that shrink or fail under the reader. Reading a page of a mapping past the
// file's new end (another tool truncated or is rewriting it) or a page the disk cannot read (EIO)
// raises SIGBUS, which kills the process. A watched mapping instead gets a zero page mapped over
// the faulting page by the signal handler (mmap is async-signal-safe), the read goes on with
// zeros, and the watch is marked: its owner (MappedFile::check_unchanged) then throws
// InputChangedError at the next check, so the run stops with a typed error instead of a signal.
#include <cstddef>

namespace gravifix {

/// Watches [data, data + bytes) (page-aligned start) until unwatch_mapping. Returns a slot id, or
/// -1 when every slot is taken (the mapping is then unwatched: a fault kills as before). Installs
/// the SIGBUS handler on first use; a SIGBUS outside every watched mapping keeps its default
/// action (the previous handler's).
int watch_mapping(const void* data, std::size_t bytes) noexcept;
void unwatch_mapping(int slot) noexcept;
/// Whether a read inside the slot's mapping faulted since it was watched.
bool mapping_faulted(int slot) noexcept;

}  // namespace gravifix

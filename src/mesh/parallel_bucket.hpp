#pragma once
// Counting sort in parallel, deterministic: items are cut into fixed chunks, one count array per
// chunk, so every bucket receives its values in item order whatever the threads do.
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "stream/mapped_file.hpp"
#include "core/memory.hpp"

namespace gravifix {

/// Buckets the values that `visit(i, emit)` emits (`emit(bucket, value)`) for items i in [0, n),
/// bucket < buckets. `out` is resized to the number of values; bucket b's values end up at
/// [offsets[b], offsets[b + 1]) of `out`, in item order (and emission order within an item).
/// `visit` is called twice per item (count, then fill) and must emit the same both times.
/// Returns the offsets (buckets + 1 entries). Memory: 4 bytes per bucket and chunk on top.
template <class Offset, class Out, class Visit>
std::vector<Offset> parallel_bucket(std::size_t n, std::size_t buckets, Out& out, Visit visit) {
  const std::size_t chunks = n < (std::size_t(1) << 16) ? 1 : std::size_t(std::clamp(tbb::this_task_arena::max_concurrency(), 1, 8));
  const std::size_t per_chunk = (n + chunks - 1) / chunks;
  std::vector<uint32_t> count(chunks * buckets, 0);  // chunk-major
  auto each_chunk = [&](auto&& body) {
    tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
      const std::size_t i0 = c * per_chunk, i1 = std::min(n, i0 + per_chunk);
      uint32_t* cnt = count.data() + c * buckets;
      for (std::size_t i = i0; i < i1; ++i) body(i, cnt);
    });
  };
  each_chunk([&](std::size_t i, uint32_t* cnt) { visit(i, [&](std::size_t b, const auto&) { ++cnt[b]; }); });
  std::vector<Offset> offsets(buckets + 1, 0);
  Offset total = 0;
  for (std::size_t b = 0; b < buckets; ++b) {
    offsets[b] = total;
    for (std::size_t c = 0; c < chunks; ++c) {
      const uint32_t k = count[c * buckets + b];
      count[c * buckets + b] = static_cast<uint32_t>(total - offsets[b]);  // chunk c's start in the bucket
      total += k;
    }
  }
  offsets[buckets] = total;
  out.resize(total);
  advise_huge_pages(out.data(), out.size() * sizeof(out[0]));  // large, and filled at random
  each_chunk([&](std::size_t i, uint32_t* cursor) {
    visit(i, [&](std::size_t b, const auto& value) { out[offsets[b] + cursor[b]++] = value; });
  });
  return offsets;
}

}  // namespace gravifix

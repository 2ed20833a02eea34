#include "edge_map.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

namespace gravifix {

// A counting sort on the smaller vertex, then insertion sorts inside each (tiny) bucket: the same
// order as sorting by (key, he), several times faster than a comparison sort of 3F 12-byte
// records (which was 40% of a clean run). Counting and filling run on fixed chunks of faces, one
// count array per chunk, so each bucket receives its entries in face order whatever the threads
// do, and the bucket sort makes the order exact anyway.
void EdgeMap::build(const std::vector<uint32_t>& T, const std::vector<uint8_t>* alive) {
  entries_.clear();
  const std::size_t nf = T.size() / 3;
  auto usable = [&](std::size_t f) { return !(alive && !(*alive)[f]) && !has_repeated_index(&T[3 * f]); };
  const uint32_t nv = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, T.size(), 1 << 16), uint32_t(0),
      [&](const tbb::blocked_range<std::size_t>& r, uint32_t m) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) m = std::max(m, T[i] + 1);
        return m;
      },
      [](uint32_t a, uint32_t b) { return std::max(a, b); });
  // Chunks: one per thread when the mesh is large enough to be worth it, else one.
  const std::size_t chunks =
      nf < (std::size_t(1) << 16) ? 1 : std::size_t(std::clamp(tbb::this_task_arena::max_concurrency(), 1, 8));
  const std::size_t per_chunk = (nf + chunks - 1) / chunks;
  std::vector<uint32_t> count(chunks * std::size_t(nv), 0);  // chunk-major
  auto each_chunk = [&](auto&& body) {
    tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
      const std::size_t f0 = c * per_chunk, f1 = std::min(nf, f0 + per_chunk);
      body(c, f0, f1);
    });
  };
  each_chunk([&](std::size_t c, std::size_t f0, std::size_t f1) {
    uint32_t* cnt = count.data() + c * nv;
    for (std::size_t f = f0; f < f1; ++f)
      if (usable(f))
        for (uint32_t k = 0; k < 3; ++k) ++cnt[std::min(T[3 * f + k], T[3 * f + (k + 1) % 3])];
  });
  // Bucket v starts at start[v]; within it, chunk c's entries start after those of chunks < c.
  // 32-bit offsets suffice: a half-edge id 3f + k is 32-bit, so there are fewer than 2^32 entries.
  std::vector<uint32_t> start(std::size_t(nv) + 1, 0);
  uint32_t total = 0;
  for (std::size_t v = 0; v < nv; ++v) {
    start[v] = total;
    for (std::size_t c = 0; c < chunks; ++c) {
      const uint32_t n = count[c * nv + v];
      count[c * nv + v] = total - start[v];  // offset inside the bucket
      total += n;
    }
  }
  start[nv] = total;
  entries_.resize(total);
  advise_huge_pages(entries_.data(), entries_.size() * sizeof(HalfEdgeEntry));
  each_chunk([&](std::size_t c, std::size_t f0, std::size_t f1) {
    uint32_t* cursor = count.data() + c * nv;
    for (std::size_t f = f0; f < f1; ++f)
      if (usable(f))
        for (uint32_t k = 0; k < 3; ++k) {
          const uint32_t a = T[3 * f + k], b = T[3 * f + (k + 1) % 3], lo = std::min(a, b);
          entries_[start[lo] + cursor[lo]++] = {edge_key(a, b), static_cast<uint32_t>(3 * f + k)};
        }
  });
  std::vector<uint32_t>().swap(count);
  auto less = [](const HalfEdgeEntry& x, const HalfEdgeEntry& y) {
    return x.key != y.key ? x.key < y.key : x.he < y.he;
  };
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      if (start[v + 1] - start[v] > 32) {  // a high-valence vertex: insertion sort would be quadratic
        std::sort(entries_.begin() + start[v], entries_.begin() + start[v + 1], less);
        continue;
      }
      for (std::size_t i = start[v] + 1; i < start[v + 1]; ++i) {
        const HalfEdgeEntry x = entries_[i];
        std::size_t j = i;
        for (; j > start[v] && less(x, entries_[j - 1]); --j) entries_[j] = entries_[j - 1];
        entries_[j] = x;
      }
    }
  });
}

}  // namespace gravifix

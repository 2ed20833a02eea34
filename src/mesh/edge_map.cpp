// EdgeMap::build: the half-edges of the faces sorted by undirected edge key.
#include "edge_map.hpp"

#include "parallel_bucket.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

namespace gravifix {

// A counting sort on the smaller vertex (parallel_bucket; offsets are 32-bit, as half-edge ids
// are), then insertion sorts inside each (tiny) bucket: the same order as sorting by (key, he),
// several times faster than a comparison sort of 3F 12-byte records (40% of a clean run once).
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
  const std::vector<uint32_t> start = parallel_bucket<uint32_t>(nf, nv, entries_, [&](std::size_t f, auto&& emit) {
    if (!usable(f)) return;
    for (uint32_t k = 0; k < 3; ++k) {
      const uint32_t a = T[3 * f + k], b = T[3 * f + (k + 1) % 3];
      emit(std::min(a, b), HalfEdgeEntry{edge_key(a, b), static_cast<uint32_t>(3 * f + k)});
    }
  });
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

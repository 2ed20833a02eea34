#pragma once
// Undirected edges of a triangle list as a sorted array of half-edges keyed by their vertex pair:
// the flat replacement for a half-edge structure in whole-mesh passes (diagnose, clean).
#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "../stream/mapped_file.hpp"

namespace gravifix {

/// Half-edge h = 3f + k runs from corner k to corner k+1 of face f.
inline uint32_t next_corner(uint32_t h) { return h % 3 == 2 ? h - 2 : h + 1; }
inline uint32_t prev_corner(uint32_t h) { return h % 3 == 0 ? h + 2 : h - 1; }
inline uint64_t edge_key(uint64_t a, uint64_t b) { return a < b ? (a << 32) | b : (b << 32) | a; }
inline bool has_repeated_index(const uint32_t* t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }

// Packed to 12 bytes: at 27M faces this array is the largest allocation of a pass.
struct __attribute__((packed)) HalfEdgeEntry {
  uint64_t key;  // edge_key(from, to)
  uint32_t he;   // 3 * face + corner
};

/// Leaves elements uninitialised on resize: the edge array is overwritten completely right after,
/// and zeroing 3F packed records showed up at 12% of a clean run.
template <class T>
struct UninitialisedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitialisedAllocator<U>;
  };
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

class EdgeMap {
 public:
  using Entries = std::vector<HalfEdgeEntry, UninitialisedAllocator<HalfEdgeEntry>>;

  /// Builds from faces `T` (3 per face); faces with a repeated index, or with alive[f] == 0 when
  /// `alive` is given, are left out. Entries are sorted by (key, he), so the order is deterministic.
  void build(const std::vector<uint32_t>& T, const std::vector<uint8_t>* alive = nullptr) {
    // A counting sort on the smaller vertex, then insertion sorts inside each (tiny) bucket: the
    // same order as sorting by (key, he), several times faster than a comparison sort of 3F
    // 12-byte records (which was 40% of a clean run).
    entries_.clear();
    const std::size_t nf = T.size() / 3;
    auto usable = [&](std::size_t f) { return !(alive && !(*alive)[f]) && !has_repeated_index(&T[3 * f]); };
    uint32_t nv = 0;
    for (uint32_t v : T) nv = std::max(nv, v + 1);
    std::vector<uint32_t> start(std::size_t(nv) + 1, 0);
    for (std::size_t f = 0; f < nf; ++f)
      if (usable(f))
        for (uint32_t k = 0; k < 3; ++k) ++start[std::min(T[3 * f + k], T[3 * f + (k + 1) % 3]) + 1];
    for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
    entries_.resize(start[nv]);
    advise_huge_pages(entries_.data(), entries_.size() * sizeof(HalfEdgeEntry));
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < nf; ++f)
      if (usable(f))
        for (uint32_t k = 0; k < 3; ++k) {
          const uint32_t a = T[3 * f + k], b = T[3 * f + (k + 1) % 3];
          entries_[fill[std::min(a, b)]++] = {edge_key(a, b), static_cast<uint32_t>(3 * f + k)};
        }
    auto less = [](const HalfEdgeEntry& x, const HalfEdgeEntry& y) {
      return x.key != y.key ? x.key < y.key : x.he < y.he;
    };
    for (std::size_t v = 0; v < nv; ++v) {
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
  }

  const Entries& entries() const { return entries_; }

  /// [begin, end) of the entries of edge {a, b}.
  std::pair<std::size_t, std::size_t> find(uint32_t a, uint32_t b) const {
    const uint64_t k = edge_key(a, b);
    std::size_t lo = 0, hi = entries_.size();
    while (lo < hi) {
      std::size_t mid = (lo + hi) / 2;
      if (entries_[mid].key < k) lo = mid + 1; else hi = mid;
    }
    std::size_t end = lo;
    while (end < entries_.size() && entries_[end].key == k) ++end;
    return {lo, end};
  }

  /// Calls f(begin, end) for every run of entries sharing one edge.
  template <class F>
  void for_each_edge(F&& f) const {
    for (std::size_t i = 0; i < entries_.size();) {
      std::size_t j = i + 1;
      while (j < entries_.size() && entries_[j].key == entries_[i].key) ++j;
      f(i, j);
      i = j;
    }
  }

  void clear() { Entries().swap(entries_); }

 private:
  Entries entries_;
};

}  // namespace gravifix

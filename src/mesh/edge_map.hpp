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
  void build(const std::vector<uint32_t>& T, const std::vector<uint8_t>* alive = nullptr);

  const Entries& entries() const { return entries_; }

  /// Leaves out the entries of faces with alive[f] == 0 (as build would, if no face kept in the
  /// map changed its vertices since): faster than building again when a pass only removed faces.
  void drop_dead(const std::vector<uint8_t>& alive) {
    entries_.erase(std::remove_if(entries_.begin(), entries_.end(),
                                  [&](const HalfEdgeEntry& e) { return !alive[e.he / 3]; }),
                   entries_.end());
  }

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

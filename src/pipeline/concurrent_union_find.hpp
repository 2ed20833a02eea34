#pragma once
// Disjoint sets over dense uint32 ids that many threads may unite at once (the partition's shells,
// found in its parallel pass over the faces). A root is only ever linked under a smaller root, so
// every set's root is its lowest id whatever the order or the interleaving of the unions: the
// answers of find() after the unions are those of the serial UnionFind (mesh/union_find.hpp).
#include <atomic>
#include <cstdint>
#include <numeric>
#include <vector>

namespace gravifix {

class ConcurrentUnionFind {
 public:
  explicit ConcurrentUnionFind(std::size_t n = 0) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }

  /// Thread-safe; with path halving (a parent is only ever replaced by one of its ancestors).
  uint32_t find(uint32_t x) {
    for (;;) {
      uint32_t p = at(x).load(std::memory_order_relaxed);
      if (p == x) return x;
      const uint32_t g = at(p).load(std::memory_order_relaxed);
      if (g != p) at(x).compare_exchange_weak(p, g, std::memory_order_relaxed);
      x = g;
    }
  }

  /// Joins the sets of a and b; thread-safe.
  void unite(uint32_t a, uint32_t b) {
    for (;;) {
      a = find(a);
      b = find(b);
      if (a == b) return;
      if (a > b) std::swap(a, b);
      uint32_t expected = b;  // b is still a root: it goes under the smaller root a
      if (at(b).compare_exchange_strong(expected, a, std::memory_order_relaxed)) return;
    }
  }

  std::size_t size() const { return parent_.size(); }

 private:
  std::atomic_ref<uint32_t> at(uint32_t x) { return std::atomic_ref<uint32_t>(parent_[x]); }
  std::vector<uint32_t> parent_;  // parent_[x] == x marks a root
};

}  // namespace gravifix

#pragma once
// Disjoint sets over dense uint32 ids with path halving and union by index (smaller root wins),
// which keeps results deterministic whatever order unions arrive in.
#include <cstdint>
#include <numeric>
#include <vector>

namespace gravifix {

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }

  uint32_t find(uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }

  /// Joins the sets of a and b; returns true when they were separate.
  bool unite(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    if (a < b) parent_[b] = a; else parent_[a] = b;
    return true;
  }

  std::size_t size() const { return parent_.size(); }

 private:
  std::vector<uint32_t> parent_;  // parent_[x] == x marks a root
};

}  // namespace gravifix

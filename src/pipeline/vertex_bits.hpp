#pragma once
// One bit per vertex id: per-vertex flags of a scan of tens of millions of vertices, where a byte
// each would be the largest array of a stage.
#include <atomic>
#include <bit>
#include <cstdint>
#include <vector>

namespace gravifix {

class VertexBits {
 public:
  explicit VertexBits(uint64_t n = 0) : words_((n + 63) / 64, 0) {}
  bool operator[](uint64_t v) const { return (words_[v >> 6] >> (v & 63)) & 1; }
  void set(uint64_t v) { words_[v >> 6] |= uint64_t(1) << (v & 63); }
  /// set(), safe against other threads setting bits of the same word.
  void set_atomic(uint64_t v) {
    std::atomic_ref<uint64_t>(words_[v >> 6]).fetch_or(uint64_t(1) << (v & 63), std::memory_order_relaxed);
  }
  uint64_t count() const {
    uint64_t n = 0;
    for (uint64_t w : words_) n += static_cast<uint64_t>(std::popcount(w));
    return n;
  }

 private:
  std::vector<uint64_t> words_;
};

}  // namespace gravifix

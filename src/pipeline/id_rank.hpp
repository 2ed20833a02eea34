#pragma once
// Renumbers a set of vertex ids (the corners of a cluster or a block of faces, repeats allowed)
// to 0 .. n-1 in ascending order: one bit per id of the set's range, and the count of ids before
// each 64, so an id's new number is a popcount. Sorting the corners and a binary search per corner
// cost 5-10 % of a 27M run (clusters, verify, level errors). The range is at most the file's
// vertex ids: 1.5 bits per id, 2.5 MB at 13.4M vertices.
#include <bit>
#include <cstdint>
#include <vector>

namespace gravifix {

class IdRank {
 public:
  /// For ids in [lo, hi]; lo > hi is the empty set.
  IdRank(uint32_t lo, uint32_t hi) : lo_(lo), words_(lo <= hi ? (uint64_t(hi - lo) >> 6) + 1 : 0, 0) {}
  void mark(uint32_t id) {
    const uint32_t i = id - lo_;
    words_[i >> 6] |= uint64_t(1) << (i & 63);
  }
  /// After the marks, before any rank.
  void finish() {
    before_.resize(words_.size());
    uint32_t n = 0;
    for (std::size_t w = 0; w < words_.size(); ++w) before_[w] = n, n += static_cast<uint32_t>(std::popcount(words_[w]));
    size_ = n;
  }
  std::size_t size() const { return size_; }
  /// The new number of a marked id.
  uint32_t operator()(uint32_t id) const {
    const uint32_t i = id - lo_;
    return before_[i >> 6] + static_cast<uint32_t>(std::popcount(words_[i >> 6] & ((uint64_t(1) << (i & 63)) - 1)));
  }
  /// The marked ids, ascending (entry k has number k).
  std::vector<uint32_t> ids() const {
    std::vector<uint32_t> out;
    out.reserve(size_);
    for (std::size_t w = 0; w < words_.size(); ++w)
      for (uint64_t bits = words_[w]; bits; bits &= bits - 1)
        out.push_back(lo_ + static_cast<uint32_t>(64 * w) + static_cast<uint32_t>(std::countr_zero(bits)));
    return out;
  }

 private:
  uint32_t lo_;
  std::vector<uint64_t> words_;
  std::vector<uint32_t> before_;
  std::size_t size_ = 0;
};

}  // namespace gravifix

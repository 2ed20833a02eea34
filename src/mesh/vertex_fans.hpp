#pragma once
// The fans (edge-connected sets of face corners) around each vertex, found vertex by vertex in
// parallel: shared by clean's non-manifold-vertex repair and diagnose's count, so both name the
// same vertices. A global union-find over all corners across the edge map cost 4x as much.
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <utility>
#include <vector>

#include "edge_map.hpp"
#include "parallel_bucket.hpp"

namespace gravifix {

/// A face corner c = 3f + k at vertex v, in the fan `root` (the fan's smallest corner).
struct FanCorner {
  uint32_t v, root, c;
  bool operator<(const FanCorner& o) const { return v != o.v ? v < o.v : root != o.root ? root < o.root : c < o.c; }
};

/// Corners at vertices with more than one fan, sorted by (vertex, fan, corner); empty when every
/// vertex is manifold. Faces are `T` (3 per face, indices < nv); only faces with usable(f) and
/// vertices with looked_at(v) take part. Faces with a repeated index must not be usable.
namespace fans_detail {

constexpr uint32_t kQuick = 16;

// Whether the n <= kQuick corners at one vertex form a single fan: faces sharing another vertex
// are neighbours, and the fan of the first face grows by bit masks. Most vertices are decided here,
// without the sort below (which cost most of a whole-mesh pass).
inline bool one_fan(const uint32_t* T, const uint32_t* corners, uint32_t n) {
  uint32_t p[kQuick], q[kQuick], adj[kQuick];
  for (uint32_t i = 0; i < n; ++i) {
    p[i] = T[next_corner(corners[i])], q[i] = T[prev_corner(corners[i])];
    adj[i] = 1u << i;
    for (uint32_t j = 0; j < i; ++j)
      if (p[i] == p[j] || p[i] == q[j] || q[i] == p[j] || q[i] == q[j]) adj[i] |= 1u << j, adj[j] |= 1u << i;
  }
  uint32_t reach = adj[0], before = 0;
  while (reach != before) {
    before = reach;
    for (uint32_t m = before; m; m &= m - 1) reach |= adj[std::countr_zero(m)];
  }
  return reach == (n == 32 ? ~0u : (1u << n) - 1);
}

}  // namespace fans_detail

template <class UsableFace, class LookedAt>
std::vector<FanCorner> vertex_fans(const uint32_t* T, std::size_t nf, std::size_t nv, UsableFace usable,
                                   LookedAt looked_at) {
  // Corners per vertex by a counting sort (each list in increasing corner order), then each
  // vertex on its own: its corners are in one fan when their faces are connected through shared
  // neighbours (two faces at v with a common other vertex x share the edge vx).
  using fans_detail::kQuick, fans_detail::one_fan;
  std::vector<uint32_t, UninitialisedAllocator<uint32_t>> corner;  // overwritten whole: no zero-fill
  const std::vector<uint32_t> start = parallel_bucket<uint32_t>(nf, nv, corner, [&](std::size_t f, auto&& emit) {
    if (usable(f))
      for (uint32_t k = 0; k < 3; ++k)
        if (looked_at(T[3 * f + k])) emit(T[3 * f + k], static_cast<uint32_t>(3 * f + k));
  });
  struct Scratch {
    std::vector<std::pair<uint32_t, uint32_t>> by_other;  // (other vertex, corner position)
    std::vector<uint32_t> parent;
    std::vector<FanCorner> found;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 8192), [&](const tbb::blocked_range<std::size_t>& r) {
    Scratch& s = scratch.local();
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      const uint32_t b = start[v], n = start[v + 1] - b;
      if (n < 2) continue;
      if (n <= kQuick && one_fan(T, corner.data() + b, n)) continue;
      s.by_other.clear();
      for (uint32_t i = 0; i < n; ++i) {
        const uint32_t c = corner[b + i];
        s.by_other.push_back({T[next_corner(c)], i});
        s.by_other.push_back({T[prev_corner(c)], i});
      }
      std::sort(s.by_other.begin(), s.by_other.end());
      s.parent.resize(n);
      for (uint32_t i = 0; i < n; ++i) s.parent[i] = i;
      auto find = [&](uint32_t i) {
        while (s.parent[i] != i) i = s.parent[i] = s.parent[s.parent[i]];
        return i;
      };
      uint32_t groups = n;
      for (std::size_t k = 1; k < s.by_other.size(); ++k)
        if (s.by_other[k].first == s.by_other[k - 1].first) {
          const uint32_t x = find(s.by_other[k].second), y = find(s.by_other[k - 1].second);
          if (x != y) s.parent[std::max(x, y)] = std::min(x, y), --groups;
        }
      if (groups == 1) continue;
      // The lists are in corner order, and each union keeps the smaller position as the root.
      for (uint32_t i = 0; i < n; ++i)
        s.found.push_back({static_cast<uint32_t>(v), corner[b + find(i)], corner[b + i]});
    }
  });
  std::vector<FanCorner> cs;
  for (Scratch& s : scratch) cs.insert(cs.end(), s.found.begin(), s.found.end());
  std::sort(cs.begin(), cs.end());
  return cs;
}

}  // namespace gravifix

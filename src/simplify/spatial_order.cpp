#include "spatial_order.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

namespace gravifix {
namespace {

// Spreads the low 21 bits of x so that two zero bits follow each (bit i to bit 3i).
uint64_t spread3(uint64_t x) {
  x &= 0x1FFFFF;
  x = (x | x << 32) & 0x1F00000000FFFFull;
  x = (x | x << 16) & 0x1F0000FF0000FFull;
  x = (x | x << 8) & 0x100F00F00F00F00Full;
  x = (x | x << 4) & 0x10C30C30C30C30C3ull;
  x = (x | x << 2) & 0x1249249249249249ull;
  return x;
}

struct Keyed {
  uint64_t key;
  uint32_t v;
};

}  // namespace

std::vector<uint32_t> spatial_vertex_order(const double* P, std::size_t n, const uint8_t* used) {
  auto usable = [&](std::size_t v) {
    return used[v] && std::isfinite(P[3 * v]) && std::isfinite(P[3 * v + 1]) && std::isfinite(P[3 * v + 2]);
  };
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t v = 0; v < n; ++v) {
    if (!usable(v)) continue;
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], P[3 * v + k]);
      hi[k] = std::max(hi[k], P[3 * v + k]);
    }
  }
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 0.0});
  // One scale for the three axes keeps the curve's cells cubes; 2^21 - 1 steps fill 63 bits.
  const double steps = double((1u << 21) - 1);
  const double s = extent > 0 && std::isfinite(extent) ? steps / extent : 0.0;
  std::vector<Keyed> keyed(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v < r.end(); ++v) {
      uint64_t key = std::numeric_limits<uint64_t>::max();
      if (usable(v)) {
        key = 0;
        for (int k = 0; k < 3; ++k) {
          const double q = std::clamp((P[3 * v + k] - lo[k]) * s, 0.0, steps);
          key |= spread3(static_cast<uint64_t>(q)) << (2 - k);
        }
      }
      keyed[v] = {key, static_cast<uint32_t>(v)};
    }
  });
  const uint64_t unused = std::numeric_limits<uint64_t>::max();  // above every usable key (< 2^63)
  tbb::parallel_sort(keyed.begin(), keyed.end(), [&](const Keyed& a, const Keyed& b) {
    if (a.key != b.key) return a.key < b.key;
    if (a.key != unused) {
      const double* pa = &P[3 * std::size_t(a.v)];
      const double* pb = &P[3 * std::size_t(b.v)];
      for (int k = 0; k < 3; ++k)
        if (pa[k] != pb[k]) return pa[k] < pb[k];
    }
    return a.v < b.v;
  });
  std::vector<uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = keyed[i].v;
  return order;
}

std::vector<uint32_t> canonical_face_order(const uint32_t* T, std::size_t nf, const std::vector<uint32_t>& rank,
                                           std::vector<uint32_t>& out) {
  const std::size_t nv = rank.size();
  // Each face renumbered and rotated to its smallest id, then a counting sort on that id: faces
  // sharing a smallest id are few (about two per vertex), sorted among themselves afterwards.
  std::vector<uint32_t> rotated(3 * nf);
  std::vector<uint32_t> start(nv + 1, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    uint32_t c[3] = {rank[T[3 * f]], rank[T[3 * f + 1]], rank[T[3 * f + 2]]};
    const int m = c[0] <= c[1] && c[0] <= c[2] ? 0 : (c[1] <= c[2] ? 1 : 2);
    for (int k = 0; k < 3; ++k) rotated[3 * f + k] = c[(m + k) % 3];
    ++start[rotated[3 * f] + 1];
  }
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> order(nf);
  {
    std::vector<uint32_t> at(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < nf; ++f) order[at[rotated[3 * f]]++] = static_cast<uint32_t>(f);
  }
  auto less = [&](uint32_t a, uint32_t b) {
    const uint32_t* x = &rotated[3 * std::size_t(a)];
    const uint32_t* y = &rotated[3 * std::size_t(b)];
    if (x[1] != y[1]) return x[1] < y[1];
    if (x[2] != y[2]) return x[2] < y[2];
    return a < b;
  };
  for (std::size_t v = 0; v < nv; ++v)
    if (start[v + 1] - start[v] > 1) std::sort(order.begin() + start[v], order.begin() + start[v + 1], less);
  out.resize(3 * nf);
  for (std::size_t i = 0; i < nf; ++i) std::copy_n(&rotated[3 * std::size_t(order[i])], 3, &out[3 * i]);
  return order;
}

}  // namespace gravifix

// The canonical numbering of a mesh: vertices along a Morton curve, faces rotated and sorted.
#include "spatial_order.hpp"

#include "parallel_bucket.hpp"
#include "core/indexed_mesh.hpp"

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
    return (!used || used[v]) && std::isfinite(P[3 * v]) && std::isfinite(P[3 * v + 1]) && std::isfinite(P[3 * v + 2]);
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
          // An extent past the double range gives s = 0 and may give inf * 0 = NaN: cell 0 then
          // (the exact coordinates still order such vertices).
          double q = (P[3 * v + k] - lo[k]) * s;
          q = q > 0 ? std::min(q, steps) : 0.0;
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
  constexpr uint32_t kOut = std::numeric_limits<uint32_t>::max();  // an index out of range stays so
  // Each face renumbered and rotated to its smallest id (into `out`), then a parallel counting
  // sort on that id: faces sharing a smallest id are few (about two per vertex), sorted among
  // themselves afterwards. Bucket nv holds faces whose every index is out of range.
  std::vector<uint32_t> rotated(3 * nf);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nf, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t f = r.begin(); f < r.end(); ++f) {
      uint32_t c[3];
      for (int k = 0; k < 3; ++k) c[k] = T[3 * f + k] < nv ? rank[T[3 * f + k]] : kOut;
      const int m = c[0] <= c[1] && c[0] <= c[2] ? 0 : (c[1] <= c[2] ? 1 : 2);
      for (int k = 0; k < 3; ++k) rotated[3 * f + k] = c[(m + k) % 3];
    }
  });
  std::vector<uint32_t> order;
  const std::vector<std::size_t> start = parallel_bucket<std::size_t>(nf, nv + 1, order, [&](std::size_t f, auto&& emit) {
    emit(std::min<std::size_t>(rotated[3 * f], nv), static_cast<uint32_t>(f));
  });
  auto less = [&](uint32_t a, uint32_t b) {
    const uint32_t* x = &rotated[3 * std::size_t(a)];
    const uint32_t* y = &rotated[3 * std::size_t(b)];
    if (x[1] != y[1]) return x[1] < y[1];
    if (x[2] != y[2]) return x[2] < y[2];
    return a < b;
  };
  out.resize(3 * nf);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv + 1, 1 << 12), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t b = r.begin(); b < r.end(); ++b) {
      if (start[b + 1] - start[b] > 1) std::sort(order.begin() + start[b], order.begin() + start[b + 1], less);
      for (std::size_t i = start[b]; i < start[b + 1]; ++i)
        for (int k = 0; k < 3; ++k) {
          const uint32_t c = rotated[3 * std::size_t(order[i]) + k];
          // An out-of-range index keeps its value, so that readers still see it as out of range.
          out[3 * i + k] = c != kOut ? c : T[3 * std::size_t(order[i]) + k];
        }
    }
  });
  return order;
}

bool numbering_is_local(const IndexedMesh& m) {
  const std::size_t nf = m.face_count(), nv = m.vertex_count();
  // Below this the passes' working sets fit in cache whatever the order.
  if (nf < (1u << 15)) return true;
  const std::size_t samples = 4096, step = (nf - 1) / samples;
  std::size_t shared = 0;
  std::vector<uint32_t> spread;
  spread.reserve(samples);
  for (std::size_t i = 0; i < samples; ++i) {
    const uint32_t* a = &m.triangles[3 * (i * step)];
    const uint32_t* b = a + 3;
    bool share = false;
    for (int j = 0; j < 3; ++j) share = share || a[j] == b[0] || a[j] == b[1] || a[j] == b[2];
    shared += share;
    spread.push_back(std::max({a[0], a[1], a[2]}) - std::min({a[0], a[1], a[2]}));
  }
  std::nth_element(spread.begin(), spread.begin() + samples / 2, spread.end());
  // A scan's rows put a face's corners about one row apart, sqrt(nv) ids; a random numbering
  // puts them nv / 3 apart.
  return 4 * shared >= samples && spread[samples / 2] <= std::max<std::size_t>(4096, nv / 64);
}

CanonicalMesh canonical_order(const IndexedMesh& in, IndexedMesh& out) {
  const std::size_t nv = in.vertex_count(), nf = in.face_count();
  std::vector<uint8_t> used(nv, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    const uint32_t* t = &in.triangles[3 * f];
    if (t[0] < nv && t[1] < nv && t[2] < nv) used[t[0]] = used[t[1]] = used[t[2]] = 1;
  }
  CanonicalMesh c;
  c.vertex_order = spatial_vertex_order(in.positions.data(), nv, used.data());
  std::vector<uint32_t> rank(nv);
  tbb::parallel_for(std::size_t(0), nv, [&](std::size_t i) { rank[c.vertex_order[i]] = static_cast<uint32_t>(i); });
  c.face_order = canonical_face_order(in.triangles.data(), nf, rank, out.triangles);
  c.face_rotation.resize(nf);
  tbb::parallel_for(std::size_t(0), nf, [&](std::size_t i) {
    const uint32_t* t = &in.triangles[3 * std::size_t(c.face_order[i])];
    const uint32_t first = out.triangles[3 * i];
    auto canonical = [&](uint32_t v) { return v < nv ? rank[v] : v; };
    c.face_rotation[i] = canonical(t[0]) == first ? 0 : (canonical(t[1]) == first ? 1 : 2);
  });
  out.double_precision = in.double_precision;
  out.positions.resize(in.positions.size());
  out.colors.resize(in.colors.size());
  out.quality.resize(in.quality.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const std::size_t v = c.vertex_order[i];
      std::copy_n(&in.positions[3 * v], 3, &out.positions[3 * i]);
      if (in.has_colors()) std::copy_n(&in.colors[4 * v], 4, &out.colors[4 * i]);
      if (!in.quality.empty()) out.quality[i] = in.quality[v];
    }
  });
  out.face_flags.resize(in.face_flags.size());
  if (!in.face_flags.empty())
    for (std::size_t i = 0; i < nf; ++i) out.face_flags[i] = in.face_flags[c.face_order[i]];
  return c;
}

}  // namespace gravifix

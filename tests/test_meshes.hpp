#pragma once
// Small generated meshes shared by several test files.
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "stream/indexed_mesh.hpp"

namespace gftest {

/// Appends a flat grid of nx x ny square cells of side `step` in z = 0, from (x0, 0), two
/// triangles per cell, wound towards +z.
inline void append_flat_grid(gravifix::IndexedMesh& m, double x0, double step, uint32_t nx, uint32_t ny) {
  const uint32_t base = static_cast<uint32_t>(m.vertex_count());
  for (uint32_t j = 0; j <= ny; ++j)
    for (uint32_t i = 0; i <= nx; ++i) m.positions.insert(m.positions.end(), {x0 + step * i, step * j, 0.0});
  for (uint32_t j = 0; j < ny; ++j)
    for (uint32_t i = 0; i < nx; ++i) {
      const uint32_t a = base + j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
      m.triangles.insert(m.triangles.end(), {a, b, c, a, c, d});
    }
}

/// A closed plate of thickness t over [-1, 1]^2 (n x n vertices per side), both sides bent by the
/// same bumps plus their own small deterministic noise, joined by a one-strip rim: the shape of a
/// thin sherd, whose two sides an unguarded simplification pushes through each other.
inline gravifix::IndexedMesh thin_plate(uint32_t n, double t, uint32_t seed) {
  gravifix::IndexedMesh m;
  uint64_t state = 0x9e3779b97f4a7c15ull * (seed + 1);
  auto noise = [&] {  // splitmix64, uniform in [-1, 1)
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return double((z ^ (z >> 31)) >> 11) / double(uint64_t(1) << 52) - 1.0;
  };
  for (int side = 0; side < 2; ++side)
    for (uint32_t j = 0; j < n; ++j)
      for (uint32_t i = 0; i < n; ++i) {
        const double x = -1 + 2.0 * i / (n - 1), y = -1 + 2.0 * j / (n - 1);
        const double z = 0.2 * (x * x + y * y) + 0.01 * std::sin(7 * x + seed) * std::cos(5 * y) +
                         (side ? -t / 2 : t / 2) + 0.15 * t * noise();
        m.positions.insert(m.positions.end(), {x, y, z});
      }
  auto id = [&](int side, uint32_t i, uint32_t j) { return uint32_t(side * n * n + j * n + i); };
  for (uint32_t j = 0; j + 1 < n; ++j)
    for (uint32_t i = 0; i + 1 < n; ++i) {
      const uint32_t a = id(0, i, j), b = id(0, i + 1, j), c = id(0, i, j + 1), d = id(0, i + 1, j + 1);
      m.triangles.insert(m.triangles.end(), {a, b, d, a, d, c});
      const uint32_t e = id(1, i, j), f = id(1, i + 1, j), g = id(1, i, j + 1), h = id(1, i + 1, j + 1);
      m.triangles.insert(m.triangles.end(), {e, h, f, e, g, h});
    }
  std::vector<std::pair<uint32_t, uint32_t>> rim;  // the border, counter-clockwise seen from above
  for (uint32_t i = 0; i + 1 < n; ++i) rim.emplace_back(i, 0);
  for (uint32_t j = 0; j + 1 < n; ++j) rim.emplace_back(n - 1, j);
  for (uint32_t i = n - 1; i > 0; --i) rim.emplace_back(i, n - 1);
  for (uint32_t j = n - 1; j > 0; --j) rim.emplace_back(0, j);
  for (std::size_t k = 0; k < rim.size(); ++k) {
    const auto [i0, j0] = rim[k];
    const auto [i1, j1] = rim[(k + 1) % rim.size()];
    const uint32_t a = id(0, i0, j0), b = id(0, i1, j1), c = id(1, i0, j0), d = id(1, i1, j1);
    m.triangles.insert(m.triangles.end(), {a, c, b, b, c, d});
  }
  return m;
}

}  // namespace gftest

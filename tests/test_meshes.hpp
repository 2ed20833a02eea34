#pragma once
// Small generated meshes shared by several test files.
#include <cstdint>

#include "core/indexed_mesh.hpp"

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

}  // namespace gftest
